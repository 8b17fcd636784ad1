"""Fuzz of load_log and ``stribeck identify`` over mutated real logs (issue 11).

The real EMPS and HSM150 .mat files and the rack-and-pinion CSV
(../shared/data, see each PROVENANCE.md) are cut, bit-flipped, spliced,
given wrong columns and huge, NaN or malformed numbers. The property: every
outcome is a result that passes the log's own checks (finite, evenly sampled,
one length) or a ValueError that names the file; from the command line, exit
0 with a fit.json, or exit 2 with one line ``stribeck: error: ...`` naming it.

Bounded and derandomized for CI; ``python benches/fuzz_io.py`` runs the same
properties longer with fresh random seeds (STRIBECK_FUZZ_EXAMPLES,
STRIBECK_FUZZ_RANDOM).
"""

import collections
import json
import os
import re
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from stribeck import cli, identify, io

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
EMPS = DATA / "EMPS" / "DATA_EMPS.mat"
HSM = DATA / "HSM150" / "Identification" / "idf_neg_0.045_1.mat"
RACK = DATA / "KonradMnich_rack_pinion_friction" / "a3MR.csv"

EXAMPLES = int(os.environ.get("STRIBECK_FUZZ_EXAMPLES", "0"))
FUZZ = settings(
    max_examples=EXAMPLES or 60, deadline=None, derandomize=not os.environ.get("STRIBECK_FUZZ_RANDOM"),
    database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                          HealthCheck.function_scoped_fixture],  # capsys is read per example
)
CLI_FUZZ = settings(FUZZ, max_examples=EXAMPLES // 4 if EXAMPLES else 12)

# What each file is read with, right and wrong: a source may be missing or of the wrong shape
MAT_SOURCES = {EMPS: ["qm", "vir", "qg", "gtau", "t", "kp", "nope", "qm:0", "qm:1"],
               HSM: ["data:0", "data:2", "data:4", "data:6", "data:7", "data", "nope"]}
MAT_TIME = {EMPS: ["t", "qm", "gtau"], HSM: ["data:0", "data:1", "data:9"]}
RACK_SOURCES = ["Analog 1", "Analog 2", "Analog 3", "Digital 1", "Time", 0, 3, 40, "nope"]
NUMBERS = ["nan", "inf", "-inf", "1e400", "1e155", "-1e155", "1e308", "1e-320", "", "abc", "0x1f", "1_0", "--1",
           "1e", "\x00", "9" * 400]


#: Outcomes of every execution, written to STRIBECK_FUZZ_REPORT (benches/fuzz_io.py) at the end
OUTCOMES: "collections.Counter[str]" = collections.Counter()
#: The kinds of error met (the message without the file's path and numbers), for the same report
ERRORS: "collections.Counter[str]" = collections.Counter()


def kind_of(message: str, path: Path) -> str:
    text = re.sub(r"[-+.\de]*\d[-+.\de]*", "#", message.replace(str(path), "FILE").replace(path.name, "FILE"))
    return text[:70]


@pytest.fixture(scope="module", autouse=True)
def report_outcomes():
    yield
    if os.environ.get("STRIBECK_FUZZ_REPORT"):
        report = {"outcomes": dict(OUTCOMES), "errors": dict(ERRORS.most_common())}
        Path(os.environ["STRIBECK_FUZZ_REPORT"]).write_text(json.dumps(report, indent=2) + "\n")


@st.composite
def mutated_bytes(draw, raw: bytes) -> bytes:
    """Truncations, bit flips, random splices, deletions and insertions, one to three of them."""
    data = bytearray(raw)
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["truncate", "flip", "splice", "delete", "insert"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "truncate":
            del data[at:]
        elif kind == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif kind == "splice":
            piece = draw(st.binary(min_size=1, max_size=64))
            data[at : at + len(piece)] = piece
        elif kind == "delete":
            del data[at : at + draw(st.integers(1, 4096))]
        else:
            data[at:at] = draw(st.binary(min_size=1, max_size=64))
    return bytes(data)


@st.composite
def mutated_csv(draw, text: str) -> str:
    """Cells replaced by huge, NaN or malformed numbers, cells and lines dropped or doubled, header names
    swapped, the text cut in a line; or byte-level damage."""
    if draw(st.integers(0, 4)) == 0:
        return draw(mutated_bytes(text.encode())).decode("utf-8", errors="surrogateescape")
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        if len(lines) < 5:  # cut to the preamble already
            break
        k = draw(st.integers(0, len(lines) - 1))
        cells = lines[k].split(",")
        kind = draw(st.sampled_from(["number", "drop_cell", "drop_line", "double_line", "header", "cut"]))
        if kind == "number":
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(NUMBERS))
            lines[k] = ",".join(cells)
        elif kind == "drop_cell":
            del cells[draw(st.integers(0, len(cells) - 1))]
            lines[k] = ",".join(cells)
        elif kind == "drop_line":
            del lines[k]
        elif kind == "double_line":
            lines.insert(k, lines[k])
        elif kind == "header":
            head = lines[3].split(",")
            i, j = draw(st.integers(0, len(head) - 1)), draw(st.integers(0, len(head) - 1))
            head[i], head[j] = head[j], head[i]
            lines[3] = ",".join(head)
        else:
            lines = lines[:k] + [lines[k][: draw(st.integers(0, len(lines[k])))]]
    return "\n".join(lines) + "\n"


@st.composite
def mutated_mat(draw, source: Path) -> bytes:
    """The real variables with NaN, inf or huge values, cut, reshaped or replaced, saved uncompressed (so
    that byte damage on top lands in the numbers); or byte damage to the original, compressed file."""
    import scipy.io

    if draw(st.integers(0, 2)) == 0:
        return draw(mutated_bytes(source.read_bytes()))
    variables = {k: v for k, v in scipy.io.loadmat(source).items() if not k.startswith("__")}
    for _ in range(draw(st.integers(1, 3))):
        numeric = sorted(k for k, v in variables.items() if not isinstance(v, str))
        if not numeric:
            break
        name = draw(st.sampled_from(numeric))
        x = np.array(variables[name], dtype=float)
        kind = draw(st.sampled_from(["value", "value", "cut", "transpose", "text", "empty", "drop"]))
        if kind == "value" and x.size:
            x.flat[draw(st.integers(0, x.size - 1))] = draw(st.sampled_from(
                [np.nan, np.inf, -np.inf, 1e155, -1e300, 5e-324, 0.0]))
        elif kind == "cut":
            x = x[: draw(st.integers(0, len(x)))]
        elif kind == "transpose":
            x = x.T
        variables[name] = {"text": "not numbers", "empty": np.zeros((0, 0))}.get(kind, x)
        if kind == "drop":
            del variables[name]
    raw = io_bytes(variables)
    return draw(mutated_bytes(raw)) if draw(st.booleans()) else raw


def io_bytes(variables) -> bytes:
    import io as _io

    import scipy.io

    buffer = _io.BytesIO()
    scipy.io.savemat(buffer, variables)
    return buffer.getvalue()


def check_log(log: io.Log) -> None:
    """What a returned log promises."""
    assert np.all(np.isfinite(log.t)) and np.all(np.diff(log.t) > 0)
    for x in log.signals.values():
        assert x.shape == log.t.shape and np.all(np.isfinite(x))
    assert all(np.isfinite(v) for v in log.scalars.values())


def load(path: Path, columns, **read):
    """load_log's outcome: a checked log or None after a ValueError naming the file; anything else fails."""
    kind = path.suffix[1:]
    OUTCOMES[f"load_log {kind}: executions"] += 1
    try:
        log = io.load_log(path, columns, **read)
    except ValueError as e:
        assert path.name in str(e), f"the error does not name {path.name}: {e!r}"
        OUTCOMES[f"load_log {kind}: ValueError naming the file"] += 1
        ERRORS[kind_of(str(e), path)] += 1
        return None
    check_log(log)
    OUTCOMES[f"load_log {kind}: a checked log"] += 1
    return log


@FUZZ
@given(data=st.data(), source=st.sampled_from([EMPS, HSM]))
def test_load_log_on_mutated_mat_files(tmp_path_factory, data, source):
    path = tmp_path_factory.mktemp("mat") / f"mutated_{source.name}"
    path.write_bytes(data.draw(mutated_mat(source)))
    names = st.sampled_from(MAT_SOURCES[source])
    right = {EMPS: {"position": "qm", "drive": "vir", "gain": "gtau"}, HSM: {"position": "data:2", "drive": "data:4"}}
    columns = data.draw(st.one_of(st.just(right[source]), st.dictionaries(
        st.sampled_from(["position", "drive", "gain", "x"]), names, min_size=1)))
    load(path, columns, time=data.draw(st.sampled_from(MAT_TIME[source][:1] * 3 + MAT_TIME[source])))


@FUZZ
@given(data=st.data())
def test_load_log_on_mutated_csv_files(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("csv") / "mutated_a3MR.csv"
    path.write_bytes(data.draw(mutated_csv(RACK.read_text())).encode("utf-8", errors="surrogateescape"))
    columns = data.draw(st.one_of(st.just({"v": "Analog 1", "f": "Analog 2"}), st.dictionaries(
        st.sampled_from(["v", "f", "x"]), st.sampled_from(RACK_SOURCES), min_size=1)))
    load(path, columns, time=data.draw(st.sampled_from(["Time", "Time", 0, "Analog 1", "nope"])), time_scale=1e-3,
         skip=data.draw(st.sampled_from([3, 3, 3, 0, 2, 4])))


def run_cli(argv, out: Path, log: Path, capsys):
    """``stribeck identify``'s outcome: a fit.json (exit 0) or exit 2 with one line naming the log."""
    with warnings.catch_warnings(), mock.patch.object(Figure, "savefig", lambda self, p, **kw: Path(p).touch()):
        warnings.simplefilter("ignore", identify.IdentifiabilityWarning)  # a real outcome, not an error
        try:
            code = cli.main([*argv, "--out", str(out)])
        except SystemExit as e:
            code = e.code
    stdout, stderr = capsys.readouterr()
    OUTCOMES["identify: executions"] += 1
    if code == 0:
        report = json.loads((out / "fit.json").read_text())
        assert report["logs"] == [str(log)]
        OUTCOMES["identify: exit 0 with fit.json"] += 1
        return report
    lines = stderr.splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("stribeck: error: "), (code, stderr)
    assert log.name in lines[0], lines[0]
    assert not out.exists()
    OUTCOMES["identify: exit 2, one line naming the log"] += 1
    ERRORS["identify: " + kind_of(lines[0], log)] += 1
    return None


@CLI_FUZZ
@given(data=st.data())
def test_identify_command_on_mutated_logs(tmp_path_factory, capsys, data):
    folder = tmp_path_factory.mktemp("cli")
    if data.draw(st.booleans()):
        log = folder / "a3MR.csv"
        log.write_bytes(data.draw(mutated_csv(RACK.read_text())).encode("utf-8", errors="surrogateescape"))
        argv = ["identify", str(log), "--time", "Time", "--time-scale", "1e-3", "--skip", "3", "--velocity",
                data.draw(st.sampled_from(["Analog 1", "Analog 3"])), "--drive", "Analog 2", "--cutoff", "30"]
    else:
        log = folder / HSM.name
        log.write_bytes(data.draw(mutated_mat(HSM)))
        argv = ["identify", str(log), "--time", "data:0", "--position", "data:2", "--drive",
                data.draw(st.sampled_from(["data:4", "data:3"])), "--cutoff", "20"]
    run_cli(argv, folder / "out", log, capsys)
