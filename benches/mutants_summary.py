#!/usr/bin/env python3
"""Summary of benches/mutants.sh: per file and in all, with the equivalent mutants left out.

Only the mutants of the code as it is now count (``cargo mutants --list``). A recorded
outcome is matched to a mutant of today's code by its name without the line and column
and by its diff without the hunk header: the mutation and the ten lines around it. So an
outcome survives edits elsewhere in the file, and a mutant whose neighbourhood changed
has no outcome until it is tested again (``untested``; ``RECHECK=1 bash
benches/mutants.sh`` tests those and the survivors against the whole suite).

Passes are read in order (quick, full, recheck-quick, recheck); caught or unviable is final, a later
pass decides a mutant an earlier one did not catch. benches/mutants_equivalent.txt
names the mutants judged equivalent, each with its reason, as ``--list`` names them
today: re-judge an entry when its lines change.

    python3 benches/mutants_summary.py [files...]            # the table
    python3 benches/mutants_summary.py --seed DIR files...   # caught/unviable lists for --iterate
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PASSES = ("quick", "full", "recheck-quick", "recheck")
KINDS = ("caught", "missed", "timeout", "unviable")
FILES = "dob lowpass pid friction controller rtob fixed scalar blocks lanes".split()


def lines(path: Path) -> list[str]:
    return [x.strip() for x in path.read_text().splitlines() if x.strip()] if path.exists() else []


def key(name: str, diff: str) -> tuple[str, str]:
    """What a mutant is, wherever its lines are: the name without position, the diff without @@."""
    body = "\n".join(x for x in diff.splitlines()[2:] if not x.startswith("@@"))
    return re.sub(r":\d+:\d+:", ":", name, count=1), body


def equivalent() -> dict[str, str]:
    known = {}
    for line in lines(ROOT / "benches" / "mutants_equivalent.txt"):
        if not line.startswith("#"):
            mutant, _, reason = line.partition(" -- ")
            known[mutant.strip()] = reason.strip()
    return known


def current(f: str) -> list[dict[str, str]]:
    """The mutants of crates/stribeck-core/src/<f>.rs as the code is now, with their diffs."""
    out = subprocess.run(["cargo", "mutants", "-p", "stribeck-core", "--list", "--json", "--diff", "--file",
                          f"crates/stribeck-core/src/{f}.rs"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return list(json.loads(out))


def outcomes(f: str) -> dict[tuple[str, str], str]:
    """Each recorded mutant's outcome over the passes, by key."""
    seen: dict[tuple[str, str], str] = {}
    for p in PASSES:
        out = ROOT / "target" / "mutants" / f / p / "mutants.out"
        if not (out / "mutants.json").exists():
            continue
        diffs = {m["name"]: m["diff"] for m in json.loads((out / "mutants.json").read_text())}
        for kind in KINDS:
            for name in lines(out / f"{kind}.txt"):
                k = key(name, diffs.get(name, ""))
                if seen.get(k) not in ("caught", "unviable"):
                    seen[k] = kind
    return seen


def classify(f: str) -> list[tuple[str, str]]:
    """(name, outcome or "untested") for every mutant of today's code."""
    seen = outcomes(f)
    return [(m["name"], seen.get(key(m["name"], m["diff"]), "untested")) for m in current(f)]


def row_line(name: str, row: dict[str, int]) -> str:
    viable = row["caught"] + row["missed"] + row["timeout"] - row["equivalent"]
    score = 100.0 * row["caught"] / viable if viable else float("nan")
    return (f"{name:12s} caught {row['caught']:3d}  missed {row['missed']:3d} "
            f"(equivalent {row['equivalent']:2d})  timeout {row['timeout']:2d}  "
            f"unviable {row['unviable']:3d}  untested {row['untested']:3d}  score {score:5.1f} %")


def table(files: list[str]) -> int:
    known = equivalent()
    total = dict.fromkeys((*KINDS, "equivalent", "untested"), 0)
    for f in files:
        row = dict.fromkeys(total, 0)
        notes = []
        for name, kind in classify(f):
            row[kind] += 1
            if kind in ("missed", "timeout"):
                if name in known:
                    row["equivalent"] += 1
                else:
                    notes.append(f"    {kind}: {name}")
            elif kind == "untested":
                notes.append(f"    untested: {name}")
        for k in total:
            total[k] += row[k]
        print(row_line(f, row))
        print("\n".join(notes)) if notes else None
    print(row_line("all", total))
    return 0


def seed(directory: Path, files: list[str]) -> int:
    """caught.txt and unviable.txt of today's names, for cargo mutants --iterate."""
    (directory / "mutants.out").mkdir(parents=True, exist_ok=True)
    done = {"caught": [], "unviable": []}
    for f in files:
        for name, kind in classify(f):
            if kind in done:
                done[kind].append(name)
    for kind, names in done.items():
        (directory / "mutants.out" / f"{kind}.txt").write_text("".join(n + "\n" for n in names))
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--seed"]:
        sys.exit(seed(Path(args[1]), args[2:] or FILES))
    sys.exit(table(args or FILES))
