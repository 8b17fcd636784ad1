import json
import subprocess
import sys

import numpy as np
import pytest

from stribeck import cli, paper_table1


def test_paper_command_writes_traces_and_a_report(tmp_path):
    out = tmp_path / "paper"
    done = subprocess.run(
        [sys.executable, "-m", "stribeck", "paper", "--out", str(out)], capture_output=True, text=True, check=True
    )
    assert "impulse/J" in done.stdout
    report = json.loads((out / "report.json").read_text())
    assert report == cli.paper(tmp_path / "again")  # the numbers are what the API returns
    j = paper_table1().motor.inertia
    comp = report["pulse_dob_rtob"]
    assert comp["impulse_over_inertia_rad_s"] == pytest.approx(0.001 / j)
    assert comp["speed_after_pulse_rad_s"] == pytest.approx(comp["impulse_over_inertia_rad_s"], rel=0.03)
    none = report["pulse_none"]
    assert none["stop_time_after_pulse_s"] <= none["closed_form_stop_time_s"]
    assert none["revolutions"] < 1.0
    two = report["two_way_pulses"]
    assert two["largest_speed_from_0.5_s_after_second_pulse_rad_s"] < 0.03 * two["peak_speed_rad_s"]
    trace = np.genfromtxt(out / "pulse_dob_rtob.csv", delimiter=",", names=True)
    assert trace["omega"][-1] == pytest.approx(comp["speed_at_end_rad_s"], rel=1e-8)
    assert np.all(np.diff(trace["t"]) > 0)


def test_cli_refuses_a_missing_folder_argument(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["paper"])
    assert e.value.code == 2
    assert "--out" in capsys.readouterr().err
