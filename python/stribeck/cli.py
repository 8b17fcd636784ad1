"""The ``stribeck`` command line.

``stribeck paper --out DIR`` runs the paper's pulse experiments on
``paper_table1()``, writes each trace as CSV plus ``report.json``, and prints a
summary with the closed-form figure each result is held against.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import __version__, scenarios
from ._simulate import SimulationResult, simulate
from .presets import paper_table1

_COLUMNS = ("t", "theta", "omega", "omega_meas", "i_ref", "tau_ext", "tau_fric", "tau_dis_hat", "tau_ext_hat",
            "p", "i", "d", "compensation")

AMPLITUDE, START, WIDTH, PERIOD = 0.01, 0.1, 0.1, 3.0  # N*m, s, s, s


def write_csv(result: SimulationResult, path: Path) -> None:
    """One column per signal, SI units in the header."""
    data = np.column_stack([getattr(result, c) for c in _COLUMNS])
    np.savetxt(path, data, delimiter=",", header=",".join(_COLUMNS), comments="", fmt="%.9g")


def paper(out: Path) -> Dict[str, Dict[str, float]]:
    """Run Figs. 10-13 and return the key numbers."""
    out.mkdir(parents=True, exist_ok=True)
    cfg = paper_table1()
    j, tc, g = cfg.motor.inertia, cfg.friction.coulomb, cfg.observer.cutoff
    impulse = AMPLITUDE * WIDTH
    report: Dict[str, Dict[str, float]] = {}

    duration = 5.5
    tau = scenarios.pulse(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH)
    end = int(round((START + WIDTH) / cfg.ts))
    for compensation in ("none", "dob_rtob"):
        r = simulate(replace(cfg, compensation=compensation), duration, tau_ext=tau)
        write_csv(r, out / f"pulse_{compensation}.csv")
        entry = {
            "impulse_over_inertia_rad_s": impulse / j,
            "speed_after_pulse_rad_s": float(r.omega[end + int(round(0.2 / cfg.ts))]),
            "speed_at_end_rad_s": float(r.omega[-1]),
            "revolutions": float(r.theta[-1] / (2 * math.pi)),
        }
        if compensation == "none":
            stopped = np.flatnonzero(r.omega[end:] == 0.0)
            entry["stop_time_after_pulse_s"] = float(stopped[0] * cfg.ts) if stopped.size else math.inf
            entry["closed_form_stop_time_s"] = float(r.omega[end] * j / tc)
        else:
            entry["impulse_lost_N_m_s"] = impulse - entry["speed_after_pulse_rad_s"] * j
            entry["observer_lag_Tc_over_g_N_m_s"] = tc / g
        report[f"pulse_{compensation}"] = entry

    duration = START + PERIOD + WIDTH + 5.5
    tau = scenarios.pulse_train(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH, period=PERIOD)
    r = simulate(cfg, duration, tau_ext=tau)
    write_csv(r, out / "two_way_pulses.csv")
    peak = float(np.max(np.abs(r.omega)))
    after = int(round((START + PERIOD + WIDTH + 0.5) / cfg.ts))
    report["two_way_pulses"] = {
        "peak_speed_rad_s": peak,
        "largest_speed_from_0.5_s_after_second_pulse_rad_s": float(np.max(np.abs(r.omega[after:]))),
        "speed_at_end_rad_s": float(r.omega[-1]),
    }
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return report


def _print_paper(report: Dict[str, Dict[str, float]], out: Path) -> None:
    none, comp, two = report["pulse_none"], report["pulse_dob_rtob"], report["two_way_pulses"]
    lines = [
        f"stribeck {__version__}: the paper's pulse experiments on Table I (0.01 N*m for 0.1 s)",
        f"  impulse/J                          {comp['impulse_over_inertia_rad_s']:10.4f} rad/s",
        f"  dob_rtob: speed after the pulse    {comp['speed_after_pulse_rad_s']:10.4f} rad/s "
        f"({100 * comp['speed_after_pulse_rad_s'] / comp['impulse_over_inertia_rad_s']:.1f} % of impulse/J)",
        f"            impulse lost             {comp['impulse_lost_N_m_s']:10.3e} N*m*s "
        f"(observer lag Tc/g = {comp['observer_lag_Tc_over_g_N_m_s']:.3e})",
        f"            speed 5 s later          {comp['speed_at_end_rad_s']:10.4f} rad/s",
        f"  none:     stops after the pulse in {none['stop_time_after_pulse_s']:10.4f} s "
        f"(closed form omega*J/Tc = {none['closed_form_stop_time_s']:.4f} s), "
        f"{none['revolutions']:.3f} revolutions in all",
        f"  two-way:  peak {two['peak_speed_rad_s']:.4f} rad/s, at most "
        f"{two['largest_speed_from_0.5_s_after_second_pulse_rad_s']:.2e} rad/s from 0.5 s after the second pulse",
        f"  wrote {', '.join(sorted(p.name for p in out.iterdir()))} to {out}",
    ]
    print("\n".join(lines))


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="stribeck", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"stribeck {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    p = commands.add_parser("paper", help="reproduce the paper's pulse experiments (Figs. 10-13)")
    p.add_argument("--out", type=Path, required=True, help="folder for the CSV traces and report.json")
    args = parser.parse_args(argv)
    if args.command == "paper":
        report = paper(args.out)
        _print_paper(report, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
