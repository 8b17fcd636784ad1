"""load_log on unreadable files (issue 11, finding 7): a ValueError that names the file, never a parser's error.

Before: IndexError for a truncated .mat, OSError('could not read bytes'),
MatReadError for an empty .mat, UnicodeDecodeError for a binary CSV, and
tolerance=nan accepting an uneven log. The files here are the real EMPS and
rack-and-pinion logs (../shared/data), cut and damaged.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.io

from stribeck import io

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
EMPS = DATA / "EMPS" / "DATA_EMPS.mat"
RACK = DATA / "KonradMnich_rack_pinion_friction" / "a3MR.csv"
EMPS_COLUMNS = {"position": "qm", "drive": "vir", "gain": "gtau"}
RACK_READ = dict(time="Time", time_scale=1e-3, skip=3)


@pytest.mark.parametrize("fraction", [0.0005, 0.01, 0.2, 0.5, 0.9, 0.9999])
def test_a_truncated_mat_file_is_a_value_error_naming_it(tmp_path, fraction):
    raw = EMPS.read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(raw[: int(len(raw) * fraction)])
    with pytest.raises(ValueError, match=r"cut\.mat is not a readable MATLAB 5/7 \.mat file \(truncated or damaged"):
        io.load_log(cut, EMPS_COLUMNS)


@pytest.mark.parametrize("content", [b"", b"\x00" * 128, b"MATLAB 5.0 MAT-file" + b"\xff" * 200])
def test_an_empty_or_garbage_mat_file_is_a_value_error_naming_it(tmp_path, content):
    bad = tmp_path / "garbage.mat"
    bad.write_bytes(content)
    with pytest.raises(ValueError, match=r"garbage\.mat is not a readable MATLAB 5/7 \.mat file"):
        io.load_log(bad, EMPS_COLUMNS)


def test_a_mat_variable_that_is_not_numbers_is_refused_by_name(tmp_path):
    path = tmp_path / "odd.mat"
    t = np.arange(10) * 0.1
    scipy.io.savemat(path, {"t": t[:, None], "note": "a string", "cell": np.array([[1, "a"]], dtype=object),
                            "z": (t + 1j)[:, None]})
    for name in ("note", "cell", "z"):
        with pytest.raises(ValueError, match=rf"x = '{name}': '{name}' in odd\.mat is not an array of real numbers"):
            io.load_log(path, {"x": name})


def test_a_binary_or_wrongly_encoded_csv_is_a_value_error_naming_it_and_the_byte(tmp_path):
    binary = tmp_path / "binary.csv"
    binary.write_bytes(EMPS.read_bytes()[:4000])  # a .mat file under a .csv name
    with pytest.raises(ValueError, match=r"binary\.csv is not a UTF-8 text log: byte \d+ is b'\\x"):
        io.load_log(binary, {"x": "x"})
    latin = tmp_path / "latin.csv"
    latin.write_bytes(RACK.read_bytes()[:2000].replace(b"Servo motor speed", b"Drehzahl \xb0/s"))
    with pytest.raises(ValueError, match=r"latin\.csv is not a UTF-8 text log"):
        io.load_log(latin, {"v": "Analog 1"}, **RACK_READ)


def test_an_unreadable_file_is_a_value_error_naming_it(tmp_path, monkeypatch):
    # whoever runs the tests may read anything (root in CI), so the OS's refusal is simulated
    path = tmp_path / "locked.csv"
    path.write_bytes(RACK.read_bytes())

    def refuse(self):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", refuse)
    with pytest.raises(ValueError, match=r"locked\.csv cannot be read: Permission denied"):
        io.load_log(path, {"v": "Analog 1"}, **RACK_READ)


def test_content_errors_name_the_file(tmp_path):
    lines = RACK.read_text().splitlines()
    nan = tmp_path / "nan.csv"
    cells = lines[300].split(",")
    nan.write_text("\n".join(lines[:300] + [",".join([cells[0], "nan", *cells[2:]])] + lines[301:]) + "\n")
    with pytest.raises(ValueError, match=r"nan\.csv: v \('Analog 1'\) must be finite: .*\[295\] = nan"):
        io.load_log(nan, {"v": "Analog 1", "f": "Analog 2"}, **RACK_READ)
    header = tmp_path / "empty.csv"
    header.write_text("\n".join(lines[:5]) + "\n")  # the preamble and header, no data
    with pytest.raises(ValueError, match=r"empty\.csv: time \('Time'\) must have at least 2 samples, got 0"):
        io.load_log(header, {"v": "Analog 1"}, **RACK_READ)
    with pytest.raises(ValueError, match=r"v = 'Speed': no column 'Speed' in a3MR\.csv; it has \['Time', 'Analog 1'"):
        io.load_log(RACK, {"v": "Speed"}, **RACK_READ)


def test_tolerance_is_validated_and_nan_no_longer_accepts_an_uneven_log(tmp_path):
    m = scipy.io.loadmat(EMPS)
    t = m["t"].ravel()[:2000].copy()
    t[1000] += 0.3e-3  # a step 30 % off
    path = tmp_path / "uneven.mat"
    scipy.io.savemat(path, {"t": t[:, None], "qm": m["qm"][:2000]})
    with pytest.raises(ValueError, match=r"uneven\.mat: time \('t'\) is not evenly sampled"):
        io.load_log(path, {"position": "qm"})
    assert len(io.load_log(path, {"position": "qm"}, tolerance=0.5)) == 2000  # a wider tolerance, on purpose
    for bad in (float("nan"), -1e-3, float("inf")):
        with pytest.raises(ValueError, match=r"tolerance = .* is out of range: must be finite and >= 0"):
            io.load_log(path, {"position": "qm"}, tolerance=bad)
        with pytest.raises(ValueError, match=r"tolerance = .* is out of range"):
            io.check_time(t, tolerance=bad)
    with pytest.raises(TypeError, match="tolerance"):
        io.load_log(path, {"position": "qm"}, tolerance="0.1")


def test_a_bad_delimiter_is_refused_by_name():
    with pytest.raises(ValueError, match=r"delimiter = '' is out of range: must be None or a non-empty string"):
        io.load_log(RACK, {"v": "Analog 1"}, delimiter="", **RACK_READ)
