"""The ``stribeck`` command line.

``stribeck paper --out DIR`` reproduces the paper (see :mod:`stribeck.paper`)
and prints its key numbers. ``stribeck compare --out DIR`` compares the
friction compensators at low speed (see :mod:`stribeck.comparison`).
``stribeck identify LOG ...`` identifies friction on a user's own log and
writes a fit report and a figure.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, cast

from . import __version__
from ._cli_args import CliError, Parser, fail, integer, number, one_line
from .paper import NOISY_SENSOR, SWEEP_BANDWIDTH, paper, write_csv

__all__ = ["main", "paper", "write_csv", "identify_log", "compare_command", "NOISY_SENSOR", "SWEEP_BANDWIDTH"]


def _print_paper(report: Dict[str, Any], out: Path, seconds: float) -> None:
    none, comp, two = report["pulse_none"], report["pulse_dob_rtob"], report["two_way_pulses"]
    sw, e13 = report["friction_sweep"], report["eq13"]
    worst = {n: max(abs(sw[n][f"{k}_error_percent"]) for k in ("coulomb", "coulomb_negative", "viscous",
                                                                 "viscous_negative")) for n in ("ideal", "noisy")}
    lines = [
        f"stribeck {__version__}: the paper's pulse experiments on Table I (0.01 N*m for 0.1 s)",
        f"  impulse/J                          {comp['impulse_over_inertia_rad_s']:10.4f} rad/s",
        f"  dob_rtob: speed after the pulse    {comp['speed_after_pulse_rad_s']:10.4f} rad/s "
        f"({100 * comp['speed_after_pulse_rad_s'] / comp['impulse_over_inertia_rad_s']:.1f} % of impulse/J)",
        f"            impulse lost             {comp['impulse_lost_N_m_s']:10.3e} N*m*s "
        f"(observer lag Tc/g = {comp['observer_lag_Tc_over_g_N_m_s']:.3e})",
        f"            speed 5 s later          {comp['speed_at_end_rad_s']:10.4f} rad/s",
        f"  none:     stops after the pulse in {none['stop_time_after_pulse_s']:10.4f} s "
        f"(closed form (J/B) ln(1 + B omega/Tc) = {none['closed_form_stop_time_s']:.4f} s), "
        f"{none['revolutions']:.3f} revolutions in all",
        f"  two-way:  peak {two['peak_speed_rad_s']:.4f} rad/s, at most "
        f"{two['largest_speed_from_0.5_s_after_second_pulse_rad_s']:.2e} rad/s from 0.5 s after the second pulse",
        f"  sweep:    Tc, B within {worst['ideal']:.3f} % (ideal sensors), {worst['noisy']:.3f} % (quantised, noisy)",
        f"  eq. 13:   -1/(J s) = {e13['minus_one_over_J_1_per_kg_m2']:.4g}/s, {e13['verdict']}",
        f"  fig. 14:  Q7.24 controller on the hardware-realistic plant keeps "
        f"{report['hardware_realistic']['q_speed_after_pulse_rad_s']:.4f} rad/s after the pulse",
        f"  wrote {len(list(out.iterdir()))} files ({len(report['figures'])} figures, report.md, report.json) "
        f"to {out} in {seconds:.1f} s",
    ]
    print("\n".join(lines))


# --- stribeck compare -----------------------------------------------------------------------


def compare_command(args: argparse.Namespace) -> Dict[str, Any]:
    """``stribeck compare``: the comparison on the chosen plants, written to ``args.out``."""
    from .comparison import PLANTS, compare, report

    presets = args.preset or list(PLANTS)
    started = time.perf_counter()
    result = compare({name: PLANTS[name]() for name in presets}, scenarios=args.scenario,
                     compensations=args.compensation, threads=args.threads or os.cpu_count() or 1)
    written = report.write(result, args.out, seconds=time.perf_counter() - started)
    print(result.table())
    for w in written["winners"]:
        print(f"{w['plant']}/{w['scenario']}: {' = '.join(w['winners'])} wins; {w['why']}")
    return written


# --- stribeck identify -----------------------------------------------------------------------


def identify_log(args: argparse.Namespace) -> Dict[str, Any]:
    """``stribeck identify``: inverse dynamics (--position/--drive) or steady states (--speed/--torque)."""
    from matplotlib.figure import Figure

    from . import identify, plot

    out: Path = args.out
    read = dict(time=args.time, ts=args.ts, time_scale=args.time_scale, skip=args.skip, delimiter=args.delimiter)
    args.log = _expand(args.log)
    report: Dict[str, Any] = {"logs": [str(p) for p in args.log]}
    if args.position or args.velocity or args.drive:
        if not ((args.position or args.velocity) and args.drive):
            raise CliError("--position and --drive go together (or --velocity and --drive)")
        if args.position and args.velocity:
            raise CliError("give --position or --velocity, not both")
        kind = "position" if args.position else "velocity"
        columns: Dict[str, Any] = {kind: args.position or args.velocity, "drive": args.drive}
        gain = _gain(args.gain, columns)
        loop: Dict[str, Any] = {}
        if args.method == "iv":
            if not (args.reference and args.kp and args.kv):
                raise CliError("--method iv needs --reference, --kp and --kv (the P position / "
                               "P velocity loop the log was recorded in)")
            columns["reference"] = args.reference
            gains = {"kp": _gain(args.kp, columns, "kp"), "kv": _gain(args.kv, columns, "kv")}
        logs = [_read(path, columns, read, args.resample) for path in args.log]
        # the validation log is read before the fit: a bad one fails in a second, not after the fit
        other = None if args.validate is None else _read(args.validate, columns, read, args.resample)
        if args.method == "iv":
            first = logs[0]
            kp, kv = (float(first[k]) if v is None else v for k, v in gains.items())
            loop = dict(method="iv", reference=[g["reference"] for g in logs], controller=identify.CascadeController(
                kp=kp, kv=kv, ts=first.ts, limit=args.limit))
        try:
            fit = identify.inverse_dynamics(logs, gain=gain, cutoff_hz=_cutoff(args.cutoff),
                                            decimation=args.decimation, asymmetric=args.asymmetric,
                                            delay=args.delay, min_speed=args.min_speed, offset=args.offset, **loop)
        except ValueError as e:  # the API's name for what the command line calls --cutoff
            if str(e).startswith("cutoff_hz = "):
                raise ValueError("--cutoff " + str(e)[len("cutoff_hz = "):]) from e
            raise
        report["inverse_dynamics"] = _fit_report(fit)
        if other is not None:
            report["inverse_dynamics"]["validation_relative_error"] = fit.validate(other)
        fig, _ = plot.identification(fit, unit="N" if args.linear else "N·m")
        table = fit.table()
        skip = set(fit.names) | set(fit.levels) | {f"{n}_stderr" for n in (*fit.names, *fit.levels)} | {
            f"{n}_relative_stderr_percent" for n in fit.names}
    elif args.speed and args.torque:
        speeds, torques = [], []
        for path in args.log:
            log = _read(path, {"speed": args.speed, "torque": args.torque}, read, args.resample)
            edges = [log.t[0]] + [log.t[0] + s for s in args.split] + [log.t[-1]]
            for a, b in zip(edges[:-1], edges[1:]):
                found = identify.find_steady_state(log.t, log["speed"], log["torque"], window=args.window,
                                                   tolerance=args.tolerance, start=a - log.t[0], stop=b - log.t[0])
                if found is not None:
                    speeds.append(found.speed)
                    torques.append(found.torque)
        if not speeds:
            raise ValueError(f"no steady state found in {len(args.log)} log(s) with --window {args.window} s and "
                             f"--tolerance {args.tolerance}: the speed never holds still that long (a shorter "
                             f"--window, --split between the levels, or inverse dynamics with --velocity/--drive)")
        law = identify.fit_friction(speeds, torques, model=args.model, asymmetric=not args.symmetric)
        report["friction_fit"] = {"model": law.model, "points": len(speeds), "r_squared": law.r_squared,
                                  **{n: law[n] for n in law.names}, **{f"{n}_stderr": law.error(n) for n in law.names}}
        table, skip = "", set()
        fig = Figure(figsize=(6.4, 4.2), layout="constrained")
        plot.friction(speeds, torques, fit=law, unit="m/s" if args.linear else "rad/s",
                      torque_unit="N" if args.linear else "N·m", ax=fig.subplots(), label="steady states")
    else:
        raise CliError("give --position and --drive, or --speed and --torque")
    report = cast(Dict[str, Any], json.loads(json.dumps(report)))
    out.mkdir(parents=True, exist_ok=True)  # only now: a failed run leaves no empty folder behind
    (out / "fit.json").write_text(json.dumps(report, indent=2) + "\n")
    fig.savefig(out / "fit.png", dpi=110)
    if "matplotlib.pyplot" in sys.modules:  # plot made a pyplot figure: main() called again must not pile them up
        import matplotlib.pyplot as plt

        plt.close(fig)
    numbers = next(v for k, v in report.items() if k != "logs")
    rows = [f"| {k} | {v:.6g} |" if isinstance(v, float) else f"| {k} | {v} |" for k, v in numbers.items()
            if not isinstance(v, dict) and k not in skip]
    (out / "fit.md").write_text("\n".join([f"# stribeck identify: {', '.join(Path(p).name for p in report['logs'])}",
                                            "", *([table, ""] if table else []), "| quantity | value |", "|---|---|",
                                            *rows, "", "![fit](fit.png)", ""]))
    return report


def _read(path: Path, columns: Dict[str, Any], read: Dict[str, Any], resample: Any) -> Any:
    """One log: a CSV or .mat file, or a ``.json`` list of files read as one.

    Each entry of the JSON list holds the fields of :class:`stribeck.io.File`
    (``path`` relative to the JSON file); the column options (``--velocity``,
    ``--drive``, ...) then name signals of the merged log.
    """
    from . import io

    if path.suffix.lower() != ".json":
        return io.load_log(path, columns, **read)
    try:
        spec = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable JSON list of files ({e})") from None
    if not isinstance(spec, list) or not spec or not all(isinstance(e, dict) and "path" in e for e in spec):
        raise ValueError(f"{path.name} must hold a list of files, each a mapping with a path, columns, time, ...")
    files = []
    for entry in spec:
        entry = dict(entry)
        where = Path(entry.pop("path"))
        try:
            files.append(io.File(where if where.is_absolute() else path.parent / where, **entry))
        except TypeError as e:
            raise ValueError(f"{path.name}: {e}") from None
    merged = io.load_log(files, resample=resample)
    signals, scalars = {}, {}
    for role, name in columns.items():
        if name in merged.signals:
            signals[role] = merged.signals[name]
        elif name in merged.scalars:
            scalars[role] = merged.scalars[name]
        else:
            raise ValueError(f"{role} = {name!r}: no signal {name!r} in {path.name}; it has "
                             f"{sorted({**merged.signals, **merged.scalars})}")
    return io.Log(t=merged.t, signals=signals, scalars=scalars, path=path, paths=merged.paths)


def _finite(x: float) -> Optional[float]:
    return float(x) if math.isfinite(x) else None  # JSON has no NaN


def _fit_report(fit: Any) -> Dict[str, Any]:
    """The numbers of an inverse-dynamics fit; ``null`` for what the data do not determine."""
    report: Dict[str, Any] = {n: _finite(fit[n]) for n in fit.names}
    report.update({f"{n}_relative_stderr_percent": _finite(100 * float(v)) for n, v in zip(fit.names,
                                                                                          fit.relative_stderr)})
    report.update({f"{n}_stderr": _finite(float(v)) for n, v in zip(fit.names, fit.stderr)})
    report.update({n: _finite(v) for n, (v, _) in fit.levels.items()})
    report.update({f"{n}_stderr": _finite(s) for n, (_, s) in fit.levels.items()})
    report.update({
        "condition_number": _finite(fit.condition_number), "kept_condition_number": _finite(fit.kept_condition_number),
        "relative_error": fit.relative_error, "cutoff_Hz": fit.cutoff, "decimation": fit.decimation,
        "gain": fit.gain, "delay_samples": fit.delay, "offset_mode": fit.offset, "method": fit.method,
        "iv_iterations": fit.iterations, "runs": len(fit.run_names),
        "not_identifiable": dict(fit.reasons),
        "combinations": {c.name: {"value": c.value, "stderr": c.stderr} for c in fit.combinations},
    })
    if fit.cross_validation:
        report["leave_one_run_out_relative_error"] = {n: _finite(e) for n, e in zip(fit.run_names,
                                                                                   fit.cross_validation)}
    if fit.sensitivity is not None:
        report["cutoff_sensitivity"] = {
            "cutoffs_Hz": [float(c) for c in fit.sensitivity.cutoffs],
            "values": {n: [_finite(v) for v in series] for n, series in fit.sensitivity.quantities.items()},
            "largest_relative_change": {n: _finite(v) for n, v in fit.sensitivity.spread.items()},
        }
    return report


def _cutoff(text: Optional[str]) -> Any:
    if text is None or text == "auto":
        return text
    try:
        value = float(text)
    except ValueError:
        raise CliError(f"--cutoff {text!r}: must be a number of Hz or 'auto'") from None
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"--cutoff {text} is out of range: must be a finite number of Hz > 0, or 'auto'")
    return value


def _expand(paths: Sequence[Path]) -> List[Path]:
    """Each LOG as given, or the files a glob pattern in it matches (sorted); a pattern matching nothing is an error."""
    found: List[Path] = []
    for p in paths:
        text = str(p)
        if any(ch in text for ch in "*?["):
            matches = sorted(glob.glob(text))
            if not matches:
                raise CliError(f"{text!r} matches no file")
            found.extend(Path(m) for m in matches)
        else:
            found.append(p)
    return found


def _gain(text: str, columns: Dict[str, Any], name: str = "gain") -> Optional[float]:
    try:
        value = float(text)
    except ValueError:
        columns[name] = text  # a variable of the log holding one number
        return None
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"--{name} {text} is out of range: must be a finite number > 0, or the name of a "
                       f"variable of the log holding one")
    return value


def _resample(text: str) -> Any:
    if text in ("first", "finest", "coarsest"):
        return text
    return number("--resample", unit="s (or first, finest, coarsest)")(text)


def _plant_names() -> Sequence[str]:
    from .comparison import PLANTS

    return tuple(PLANTS)


def _parser() -> argparse.ArgumentParser:
    parser = Parser(prog="stribeck", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"stribeck {__version__}")
    parser.add_argument("--debug", action="store_true", help="a traceback instead of a one-line error")
    common = Parser(add_help=False)  # --debug after the command too
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="a traceback instead of a one-line error")
    commands = parser.add_subparsers(dest="command", required=True)
    p = commands.add_parser("paper", parents=[common],
                            help="reproduce the paper (Figs. 2, 9-13, eq. 13) on Table I")
    p.add_argument("--out", type=Path, required=True, help="folder for the CSV traces, figures and reports")
    c = commands.add_parser("compare", parents=[common],
                            help="compare the friction compensators at low speed (issue 9's study)")
    c.add_argument("--out", type=Path, required=True, help="folder for the figures, report.md and report.json")
    c.add_argument("--preset", action="append", choices=_plant_names(), default=None,
                   help="plant (repeatable; default all): table1 = Table I with Stribeck friction, "
                        "lugre = the same law as LuGre friction (lugre_table1()), "
                        "hardware = table1 on hardware_realistic()")
    c.add_argument("--scenario", action="append", default=None,
                   help="scenario (repeatable; default all): slow_sine, hunting, circle, pulses")
    c.add_argument("--threads", type=integer("--threads", low=1), default=None,
                   help="simulations at once (default: the CPU count)")
    c.add_argument("--compensation", action="append", default=None,
                   help="compensator (repeatable; default all): see stribeck.comparison.COMPENSATORS")
    i = commands.add_parser("identify", parents=[common], help="identify friction on your own log (CSV or .mat)")
    i.add_argument("log", type=Path, nargs="+",
                   help="the log file(s), or glob patterns ('runs/*.mat'); several logs are one machine's runs; "
                        "a .json list of files (the fields of stribeck.io.File) is one log from several files")
    i.add_argument("--resample", type=_resample, default="first",
                   help="a .json log: time base 'first', 'finest', 'coarsest' or a sample period, s")
    i.add_argument("--out", type=Path, default=Path("identify-out"), help="folder for fit.json, fit.md and fit.png")
    i.add_argument("--time", default="t", help="time column (default t; 'data:0' for column 0 of a .mat matrix)")
    i.add_argument("--ts", type=number("--ts", unit="s"), default=None,
                   help="sample period, s, when the log has no time column")
    i.add_argument("--time-scale", type=number("--time-scale"), default=1.0, help="factor to seconds (1e-3 for ms)")
    i.add_argument("--skip", type=integer("--skip", low=0), default=0, help="CSV lines before the header")
    i.add_argument("--delimiter", default=None, help="CSV delimiter (default: guessed)")
    i.add_argument("--linear", action="store_true", help="a linear axis: m, m/s and N in the figure labels")
    i.add_argument("--position", help="inverse dynamics: position column (rad or m)")
    i.add_argument("--velocity", help="inverse dynamics: velocity column (rad/s or m/s), instead of --position")
    i.add_argument("--drive", help="inverse dynamics: drive column (torque, current or voltage)")
    i.add_argument("--gain", default="1", help="torque per drive unit, a number or a variable of the log")
    i.add_argument("--cutoff", default=None, help="low-pass cutoff, Hz, or 'auto' (cross-validated; default rate/20)")
    i.add_argument("--decimation", type=integer("--decimation", low=1), default=None,
                   help="decimation factor (default rate/(4 cutoff))")
    i.add_argument("--delay", type=number("--delay", low=0.0, low_open=False, high=10.0, unit="samples"),
                   default=0.0, help="samples the drive acts after it is logged")
    i.add_argument("--asymmetric", action="store_true", help="inverse dynamics: viscous per direction")
    i.add_argument("--offset", choices=("shared", "per_run"), default="shared",
                   help="inverse dynamics: one offset for all logs, or one per log")
    i.add_argument("--min-speed", type=number("--min-speed", low_open=False), default=0.0,
                   help="inverse dynamics: leave out slower samples")
    i.add_argument("--validate", type=Path, default=None, help="another log for validation")
    i.add_argument("--method", choices=("ls", "iv"), default="ls",
                   help="inverse dynamics: least squares, or IDIM-IV for a log recorded in closed loop")
    i.add_argument("--reference", help="--method iv: the position reference column")
    i.add_argument("--kp", help="--method iv: position gain, 1/s (a number or a variable of the log)")
    i.add_argument("--kv", help="--method iv: velocity gain, drive per (position/s) (a number or a variable)")
    i.add_argument("--limit", type=number("--limit"), default=None, help="--method iv: drive saturation")
    i.add_argument("--speed", help="steady states: speed column")
    i.add_argument("--torque", help="steady states: torque column")
    i.add_argument("--window", type=number("--window", unit="s"), default=1.0, help="steady-state window, s")
    i.add_argument("--tolerance", type=number("--tolerance"), default=0.01, help="relative steadiness tolerance")
    i.add_argument("--split", type=number("--split", low_open=False, unit="s"), nargs="*", default=[],
                   help="times (s from the start) between segments")
    i.add_argument("--model", choices=("coulomb_viscous", "stribeck"), default="coulomb_viscous")
    i.add_argument("--symmetric", action="store_true", help="one parameter set for both directions")
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run a command; an anticipated error is one line ``stribeck: error: ...`` and ``SystemExit(2)``."""
    args = _parser().parse_args(argv)
    try:
        return _command(args)
    except (ValueError, OSError) as e:  # bad input or data that cannot give a fit: say so, without a traceback
        if args.debug:
            raise
        fail(e)
    except Warning:  # turned into an error (python -W error): the caller asked for it as it is
        raise
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("stribeck: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: still one line, and the way to the traceback
        if args.debug:
            raise
        print(f"stribeck: internal error: {type(e).__name__}: {one_line(e)} (rerun with --debug for the "
              f"traceback, and please report it)", file=sys.stderr)
        return 1


def _command(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    out: Path = args.out
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {str(out)!r} is an existing file: give a folder (new or existing)")
    if args.command == "paper":
        report = paper(out)
        _print_paper(report, out, time.perf_counter() - started)
    elif args.command == "compare":
        report = compare_command(args)
        print(f"wrote {len(report['figures'])} figures, report.md and report.json to {out} "
              f"in {time.perf_counter() - started:.1f} s")
    else:
        try:
            report = identify_log(args)
        except CliError:
            raise
        except ValueError as e:  # the data of these logs cannot give a fit: say which logs
            names = [Path(p).name for p in args.log]
            if any(n in str(e) for n in names):
                raise
            raise ValueError(f"{', '.join(names)}: {e}") from None
        print(json.dumps(report, indent=2))
        print(f"wrote fit.json, fit.md and fit.png to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
