"""The command line's errors (issue 11, finding 6): one line ``stribeck: error: ...``, status 2, no traceback.

Every case is a mistake a user makes with a real log (../shared/data) or a
file made from one: the oracle is the contract itself: exit status 2, exactly
one line on stderr that names the file, column or option, nothing on
stdout, and no output folder left behind.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from stribeck import cli

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
EMPS = DATA / "EMPS" / "DATA_EMPS.mat"
EMPS_COLUMNS = ["--position", "qm", "--drive", "vir", "--gain", "gtau"]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Broken files made from the EMPS log: a CSV excerpt and its damaged twins."""
    d = tmp_path_factory.mktemp("logs")
    m = scipy.io.loadmat(EMPS)
    t, q, u = (m[k].ravel()[:3000] for k in ("t", "qm", "vir"))
    rows = np.column_stack([t, q, u])

    def csv(name, data=rows, header="t,qm,vir"):
        np.savetxt(d / name, data, delimiter=",", header=header, comments="", fmt="%.17g")
        return d / name

    csv("good.csv")
    nan = rows.copy()
    nan[1234, 2] = np.nan
    csv("nan.csv", nan)
    back = rows.copy()
    back[100, 0] = back[98, 0]
    csv("backwards.csv", back)
    flat = rows.copy()
    flat[:, 1] = flat[0, 1]
    csv("flat.csv", flat)
    huge = rows.copy()
    huge[:, 1:] *= 1e155
    csv("huge.csv", huge)
    text = (d / "good.csv").read_text().splitlines()
    (d / "words.csv").write_text("\n".join(text[:500] + ["0.5,oops,1"] + text[500:]) + "\n")
    (d / "ragged.csv").write_text("\n".join(text[:500] + ["0.5,1"] + text[500:]) + "\n")
    (d / "binary.csv").write_bytes(bytes(range(256)) * 40)
    raw = EMPS.read_bytes()
    (d / "truncated.mat").write_bytes(raw[: len(raw) // 3])
    (d / "empty.mat").write_bytes(b"")
    (d / "log.xlsx").write_bytes(b"PK\x03\x04")
    (d / "bad.json").write_text(json.dumps({"path": "good.csv"}))
    (d / "a-file").write_text("not a folder\n")
    (d / "a-folder.csv").mkdir()
    return d


def cases(d):
    """(arguments, the name the line must contain): 32 kinds of mistake."""
    good = [str(d / "good.csv"), "--position", "qm", "--drive", "vir"]
    mat = ["identify", str(EMPS), *EMPS_COLUMNS]
    return [
        (["identify", "nope.mat", "--position", "qm", "--drive", "vir"], "nope.mat"),  # the example
        (["identify", str(d / "runs" / "*.mat"), "--position", "qm", "--drive", "vir"], "*.mat"),
        (["identify", str(d / "log.xlsx"), "--position", "qm", "--drive", "vir"], "log.xlsx"),
        (["identify", str(d / "a-folder.csv"), "--position", "qm", "--drive", "vir"], "a-folder.csv"),
        (["identify", str(EMPS), "--position", "nope", "--drive", "vir"], "nope"),  # a missing column
        (["identify", str(EMPS), "--position", "qm", "--drive", "vir", "--gain", "gtau2"], "gtau2"),
        (["identify", str(EMPS), "--position", "qm", "--drive", "vir", "--time", "clock"], "clock"),
        (["identify", str(d / "nan.csv"), "--position", "qm", "--drive", "vir"], "nan.csv"),  # NaN in the data
        (["identify", str(d / "truncated.mat"), *EMPS_COLUMNS], "truncated.mat"),
        (["identify", str(d / "empty.mat"), *EMPS_COLUMNS], "empty.mat"),
        (["identify", str(d / "binary.csv"), "--position", "qm", "--drive", "vir"], "binary.csv"),
        (["identify", str(d / "words.csv"), "--position", "qm", "--drive", "vir"], "words.csv"),
        (["identify", str(d / "ragged.csv"), "--position", "qm", "--drive", "vir"], "ragged.csv"),
        (["identify", str(d / "backwards.csv"), "--position", "qm", "--drive", "vir"], "backwards.csv"),
        (["identify", str(d / "flat.csv"), "--position", "qm", "--drive", "vir"], "flat.csv"),
        (["identify", str(d / "huge.csv"), "--position", "qm", "--drive", "vir"], "huge.csv"),
        (["identify", str(d / "bad.json"), "--position", "qm", "--drive", "vir"], "bad.json"),
        ([*mat, "--validate", str(d / "missing.mat")], "missing.mat"),
        ([*mat[:-2], "--gain", "-1"], "--gain"),  # the example
        ([*mat[:-2], "--gain", "nan"], "--gain"),
        ([*mat, "--out", str(d / "a-file")], "--out"),  # --out at an existing file
        (["identify", *good, "--cutoff", "fast"], "--cutoff"),
        (["identify", *good, "--cutoff", "-5"], "--cutoff"),
        (["identify", *good, "--cutoff", "5000"], "cutoff"),  # above Nyquist: known once the log is read
        (["identify", *good, "--ts", "-1"], "--ts"),
        (["identify", *good, "--decimation", "0"], "--decimation"),
        (["identify", *good, "--delay", "20"], "--delay"),
        (["identify", *good, "--skip", "-1"], "--skip"),
        (["identify", *good, "--time-scale", "inf"], "--time-scale"),
        (["identify", *good, "--min-speed", "nan"], "--min-speed"),
        (["identify", str(d / "good.csv"), "--speed", "qm", "--torque", "vir", "--tolerance", "nan"], "--tolerance"),
        (["identify", str(d / "good.csv"), "--speed", "qm", "--torque", "vir", "--window", "0"], "--window"),
        (["identify", *good, "--method", "iv", "--reference", "qm"], "--reference"),
        (["identify", str(d / "good.csv"), "--position", "qm"], "--drive"),
        (["identify", *good, "--resample", "-1"], "--resample"),
        (["identify", *good, "--bogus"], "--bogus"),
        (["compare", "--out", str(d / "x"), "--threads", "0"], "--threads"),
        (["compare", "--out", str(d / "a-file")], "--out"),
        (["paper", "--out", str(d / "a-file")], "--out"),
    ]


def test_every_anticipated_error_is_one_line_naming_its_cause(logs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # identify's default --out (identify-out) would land here
    for argv, name in cases(logs):
        if "--out" not in argv:
            argv = [*argv, "--out", str(tmp_path / "out")]
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        out, err = capsys.readouterr()
        lines = err.splitlines()
        assert e.value.code == 2, (argv, err)
        assert len(lines) == 1 and lines[0].startswith("stribeck: error: "), (argv, err)
        assert name in lines[0], (argv, lines[0])
        assert str(e.value) == lines[0] and out == ""
        assert not (tmp_path / "out").exists(), argv  # created only when there is something to write


def test_the_console_script_prints_one_line_and_the_traceback_only_with_debug(logs, tmp_path):
    argv = [sys.executable, "-m", "stribeck", "identify", str(logs / "truncated.mat"), *EMPS_COLUMNS]
    env = {**os.environ, "PYTHONWARNINGS": "error"}
    done = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith("stribeck: error: ") and "truncated.mat is not a readable MATLAB" in done.stderr
    assert not (tmp_path / "identify-out").exists()  # the default --out is not left behind empty
    debug = subprocess.run([*argv, "--debug"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert debug.returncode == 1  # the exception itself, as Python reports it
    assert "Traceback (most recent call last)" in debug.stderr and "ValueError: " in debug.stderr
    assert "truncated.mat" in debug.stderr.splitlines()[-1]


def test_an_unexpected_failure_is_one_line_too_and_points_at_debug(logs, tmp_path, capsys, monkeypatch):
    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "identify_log", broken)
    argv = ["identify", str(logs / "good.csv"), "--position", "qm", "--drive", "vir", "--out", str(tmp_path)]
    assert cli.main(argv) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line == ("stribeck: internal error: ZeroDivisionError: a bug (rerun with --debug for the traceback, "
                    "and please report it)")
    with pytest.raises(ZeroDivisionError):
        cli.main([*argv, "--debug"])
