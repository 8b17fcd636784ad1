#!/usr/bin/env python3
"""Summary of benches/mutants.sh: per file and in all, with the equivalent mutants left out.

A mutant is named as cargo-mutants names it, with its line and column (two mutants of
one line can differ only there), so benches/mutants_equivalent.txt names a version of
the code: re-judge its entries when the files change.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def name(line: str) -> str:
    return line.strip()


def lines(path: Path) -> list[str]:
    return [name(x) for x in path.read_text().splitlines()] if path.exists() else []


def equivalent() -> dict[str, str]:
    known = {}
    path = ROOT / "benches" / "mutants_equivalent.txt"
    for line in path.read_text().splitlines() if path.exists() else []:
        if line.strip() and not line.startswith("#"):
            mutant, _, reason = line.partition(" -- ")
            known[name(mutant)] = reason.strip()
    return known


def main(files: list[str]) -> int:
    known = equivalent()
    total = {"caught": 0, "missed": 0, "timeout": 0, "unviable": 0, "equivalent": 0}
    for f in files:
        out = ROOT / "target" / "mutants" / f
        counts = {kind: lines(out / "quick" / "mutants.out" / f"{kind}.txt")
                  for kind in ("caught", "unviable")}
        # The second pass (absent after FAST=1) re-tests the first pass's survivors.
        second = out / "full" / "mutants.out"
        survivors = second if (second / "missed.txt").exists() else out / "quick" / "mutants.out"
        counts["caught"] += lines(second / "caught.txt") if survivors == second else []
        for kind in ("missed", "timeout"):
            counts[kind] = lines(survivors / f"{kind}.txt")
        same = [m for m in counts["missed"] if m in known]
        row = {k: len(v) for k, v in counts.items()}
        row["equivalent"] = len(same)
        for k in total:
            total[k] += row[k]
        viable = row["caught"] + row["missed"] + row["timeout"] - row["equivalent"]
        score = 100.0 * row["caught"] / viable if viable else float("nan")
        print(f"{f:12s} caught {row['caught']:3d}  missed {row['missed']:3d} "
              f"(equivalent {row['equivalent']:2d})  timeout {row['timeout']:2d}  "
              f"unviable {row['unviable']:3d}  score {score:5.1f} %")
        for m in counts["missed"]:
            if m not in known:
                print(f"    missed: {m}")
    viable = total["caught"] + total["missed"] + total["timeout"] - total["equivalent"]
    score = 100.0 * total["caught"] / viable if viable else float("nan")
    print(f"{'all':12s} caught {total['caught']:3d}  missed {total['missed']:3d} "
          f"(equivalent {total['equivalent']:2d})  timeout {total['timeout']:2d}  "
          f"unviable {total['unviable']:3d}  score {score:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or "dob lowpass pid friction compensator rtob fixed scalar".split()))
