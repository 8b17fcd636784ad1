"""The paper reproduced: ``stribeck paper --out DIR``.

On ``paper_table1()``: the friction sweep (Fig. 2), eq. 13 and the stability
of the loop (Fig. 9), the pulse experiments (Figs. 10-13), the four
compensation modes, the observers against the truth, and the Fig. 14
analogue (the pulses with the Q7.24 controller on ``hardware_realistic()``).
Writes CSV traces, every figure as PNG, ``report.md`` and ``report.json``.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any, Dict, List, Optional, cast

import numpy as np

from . import __version__, scenarios
from ._config import Pid, Sensor
from ._simulate import SimulationResult, simulate
from .comparison.report import IDENTITY
from .presets import hardware_realistic, paper_table1

_COLUMNS = ("t", "theta", "omega", "omega_meas", "i_ref", "tau_ext", "tau_fric", "tau_dis_hat", "tau_ext_hat",
            "p", "i", "d", "compensation")

AMPLITUDE, START, WIDTH, PERIOD = 0.01, 0.1, 0.1, 3.0  # N*m, s, s, s
#: The "noisy" sweep: quantised encoder, speed from the count difference, seeded current noise.
NOISY_SENSOR = Sensor(counts_per_revolution=10000, velocity="difference", velocity_filter_cutoff=1000.0,
                      current_noise=0.01, seed=1)
SWEEP_BANDWIDTH = 50.0  # rad/s, velocity loop of the sweep
MODES_BANDWIDTH = 20.0  # rad/s, velocity loop of the compensation-mode comparison


def write_csv(result: SimulationResult, path: Path) -> None:
    """One column per signal, SI units in the header."""
    data = np.column_stack([getattr(result, c) for c in _COLUMNS])
    np.savetxt(path, data, delimiter=",", header=",".join(_COLUMNS), comments="", fmt="%.9g")


def _num(x: Any) -> Optional[float]:
    """A JSON-safe float: None for inf and NaN."""
    x = float(x)
    return x if math.isfinite(x) else None


def _save(fig: Any, path: Path, figures: List[str]) -> None:
    fig.savefig(path, dpi=110)
    figures.append(path.name)
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close(fig)


def _stop_time(omega: float, inertia: float, coulomb: float, viscous: float) -> float:
    """Time for Coulomb and viscous friction to stop a free rotor at ``omega`` (rad/s), s.

    ``J domega/dt = -Tc - B omega`` gives ``(J/B) ln(1 + B omega/Tc)``; it
    tends to ``omega J/Tc`` as ``B -> 0``.
    """
    if viscous == 0.0:
        return omega * inertia / coulomb
    return inertia / viscous * math.log1p(viscous * omega / coulomb)


def _pulses(out: Path, report: Dict[str, Any]) -> Dict[str, SimulationResult]:
    cfg = paper_table1()
    j, tc, g = cfg.motor.inertia, cfg.friction.coulomb, cfg.observer.cutoff
    impulse = AMPLITUDE * WIDTH
    duration = 5.5
    tau = scenarios.pulse(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH)
    end = int(round((START + WIDTH) / cfg.ts))
    runs: Dict[str, SimulationResult] = {}
    for compensation in ("none", "dob_rtob"):
        r = runs[compensation] = simulate(replace(cfg, compensation=compensation), duration, tau_ext=tau)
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
            entry["closed_form_stop_time_s"] = _stop_time(float(r.omega[end]), j, tc, cfg.friction.viscous)
        else:
            entry["impulse_lost_N_m_s"] = impulse - entry["speed_after_pulse_rad_s"] * j
            entry["observer_lag_Tc_over_g_N_m_s"] = tc / g
        report[f"pulse_{compensation}"] = entry

    duration = START + PERIOD + WIDTH + 5.5
    tau = scenarios.pulse_train(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH, period=PERIOD)
    r = runs["two_way"] = simulate(cfg, duration, tau_ext=tau)
    write_csv(r, out / "two_way_pulses.csv")
    after = int(round((START + PERIOD + WIDTH + 0.5) / cfg.ts))
    report["two_way_pulses"] = {
        "peak_speed_rad_s": float(np.max(np.abs(r.omega))),
        "largest_speed_from_0.5_s_after_second_pulse_rad_s": float(np.max(np.abs(r.omega[after:]))),
        "speed_at_end_rad_s": float(r.omega[-1]),
    }
    return runs


def _hardware(out: Path, report: Dict[str, Any]) -> Dict[str, SimulationResult]:
    """Fig. 14 analogue: the pulses with the Q7.24 controller on the hardware-realistic plant."""
    cfg = hardware_realistic()
    j = cfg.motor.inertia
    duration = START + PERIOD + WIDTH + 2.0
    single = scenarios.pulse(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH)
    two_way = scenarios.pulse_train(cfg, duration, amplitude=AMPLITUDE, start=START, width=WIDTH, period=PERIOD)
    runs = {
        "q": simulate(cfg, duration, tau_ext=single, precision="q"),
        "f64": simulate(cfg, duration, tau_ext=single),
        "q_two_way": simulate(cfg, duration, tau_ext=two_way, precision="q"),
    }
    write_csv(runs["q"], out / "hardware_pulse_q.csv")
    after = int(round((START + WIDTH + 0.2) / cfg.ts))
    coast = int(round((START + PERIOD) / cfg.ts))
    q, f = runs["q"], runs["f64"]
    settled = int(round((START + PERIOD + WIDTH + 0.5) / cfg.ts))
    report["hardware_realistic"] = {
        "plant": "voltage-driven, 24 V supply, 1 kHz PI current loop, 2^17 counts/rev, speed from count difference "
                 "low-passed at 2000 rad/s, one sample of computation delay, 5 mA seeded current noise",
        "impulse_over_inertia_rad_s": AMPLITUDE * WIDTH / j,
        "q_speed_after_pulse_rad_s": float(q.omega[after]),
        "q_speed_before_second_pulse_rad_s": float(q.omega[coast]),
        "f64_speed_after_pulse_rad_s": float(f.omega[after]),
        "q_vs_f64_largest_speed_difference_rad_s": float(np.max(np.abs(q.omega - f.omega))),
        "q_two_way_largest_speed_from_0.5_s_after_second_pulse_rad_s":
            float(np.max(np.abs(runs["q_two_way"].omega[settled:]))),
    }
    return runs


def _sweeps(report: Dict[str, Any]) -> Dict[str, Any]:
    from .analysis import tune_velocity_pid
    from .identify import velocity_sweep

    cfg = paper_table1()
    true = {"coulomb": cfg.friction.coulomb, "viscous": cfg.friction.viscous}
    cases = {"ideal": cfg, "noisy": replace(cfg, sensor=NOISY_SENSOR), "hardware_realistic": hardware_realistic(cfg)}
    fits: Dict[str, Any] = {}
    entry: Dict[str, Any] = {
        "true_coulomb_N_m": true["coulomb"],
        "true_viscous_N_m_s_rad": true["viscous"],
        "velocity_loop_kp_A_s_rad": tune_velocity_pid(cfg, bandwidth=SWEEP_BANDWIDTH).kp,
        "velocity_loop_bandwidth_rad_s": SWEEP_BANDWIDTH,
    }
    for name, c in cases.items():
        sweep = velocity_sweep(c, bandwidth=SWEEP_BANDWIDTH)
        fit = fits[name] = sweep.fit()
        e: Dict[str, Any] = {"points": int(sweep.converged.size), "converged": int(sweep.converged.sum()),
                             "r_squared": fit.r_squared, "largest_settle_time_s": float(sweep.settle_time.max())}
        for n in fit.names:
            e[n] = fit[n]
            e[f"{n}_stderr"] = fit.error(n)
            e[f"{n}_error_percent"] = 100.0 * (fit[n] / true[n.replace("_negative", "")] - 1.0)
        e["sweep"] = sweep
        entry[name] = e
    report["friction_sweep"] = entry
    return fits


def _stability(report: Dict[str, Any]) -> Dict[str, Any]:
    from . import analysis

    cfg = paper_table1()
    eq13 = analysis.compensated_plant(cfg)
    ideal = analysis.compensated_plant(replace(cfg, friction=replace(cfg.friction, viscous=0.0),
                                               friction_model=replace(cfg.friction, viscous=0.0)))
    report["eq13"] = {
        "gain_1_per_kg_m2": eq13.gain,
        "minus_one_over_J_1_per_kg_m2": -1.0 / cfg.motor.inertia,
        # the name of earlier reports; the value was always -1/J (J = Jn in Table I, and Jn cancels)
        "minus_one_over_Jn_1_per_kg_m2": -1.0 / cfg.motor.inertia,
        "gain_without_viscous_1_per_kg_m2": ideal.gain,
        "poles_1_per_s": sorted(float(p.real) for p in eq13.stability.poles),
        "pole_at_origin_without_viscous_1_per_s": float(ideal.stability.poles.real[0]),
        "verdict": eq13.stability.verdict,
    }
    stiff = replace(cfg, controller="velocity", compensation="dob",
                    velocity_pid=analysis.tune_velocity_pid(cfg, bandwidth=SWEEP_BANDWIDTH))
    loops = {"preset_pid_dob_rtob": replace(cfg, controller="velocity"), "sweep_loop_dob": stiff}
    report["velocity_loop"] = {}
    for name, c in loops.items():
        for delay in (False, True):
            st = analysis.check_stability(analysis.linearize(c, delay=delay))
            m = analysis.margins(c, delay=delay)
            s_plane = np.log(st.poles[np.abs(st.poles) > 0]) / c.ts  # continuous equivalents, 1/s
            report["velocity_loop"][f"{name}{'_delay' if delay else ''}"] = {
                "verdict": st.verdict, "largest_pole_magnitude": st.margin,
                "slowest_poles_1_per_s": sorted(float(p) for p in s_plane.real)[-2:],
                "gain_margin": _num(m.gain_margin), "phase_margin_deg": _num(m.phase_margin),
                "gain_crossover_rad_s": _num(m.gain_crossover), "phase_crossover_rad_s": _num(m.phase_crossover),
                "sensitivity_peak": _num(m.sensitivity_peak),
            }
    encoder = replace(stiff, sensor=Sensor(velocity="difference"))
    mismatch = replace(stiff, observer=replace(stiff.observer, nominal_inertia=2 * cfg.motor.inertia))
    report["max_stable_cutoff_rad_s"] = {"note": "searched up to 5/ts; the core accepts g*ts <= 1 (zoh)"}
    for name, c in {"preset": cfg, "sweep_loop_difference_speed": encoder, "sweep_loop_Jn_2J": mismatch}.items():
        for delay in (False, True):
            lim = analysis.max_stable_cutoff(c, delay=delay, upper=5.0 / c.ts)
            report["max_stable_cutoff_rad_s"][f"{name}{'_delay' if delay else ''}"] = (
                None if lim.bounded else lim.cutoff)
    kp = analysis.root_locus(replace(cfg, controller="velocity", velocity_pid=Pid()), "velocity_pid.kp",
                             np.geomspace(1e-5, 30.0, 60))
    g = analysis.root_locus(replace(encoder, sensor=replace(encoder.sensor, computation_delay=True)),
                            ("observer.cutoff", "observer.reaction_cutoff"), np.geomspace(20.0, 5.0 / cfg.ts, 60))
    unstable = kp.values[~kp.stable]
    report["root_locus"] = {"kp_first_unstable_A_s_rad": _num(unstable[0]) if unstable.size else None}
    return {"kp": kp, "g": g}


def _modes(out: Path, report: Dict[str, Any]) -> Dict[str, SimulationResult]:
    from .analysis import tune_velocity_pid

    cfg = paper_table1()
    pid = tune_velocity_pid(cfg, bandwidth=MODES_BANDWIDTH)
    base = replace(cfg, controller="velocity", velocity_pid=replace(pid, ki=pid.kp * MODES_BANDWIDTH / 4),
                   friction_model=replace(cfg.friction, coulomb=0.9 * cfg.friction.coulomb))
    duration = 4.0
    ref = scenarios.sine(base, duration, amplitude=2.0, frequency=0.5)
    tau = scenarios.step(base, duration, amplitude=0.002, start=2.5)
    runs = {m: simulate(replace(base, compensation=m), duration, omega_ref=ref, tau_ext=tau)
            for m in ("none", "model", "dob", "dob_rtob")}
    step = int(round(2.5 / base.ts))
    report["compensation_modes"] = {
        "scenario": "velocity loop (20 rad/s), 2 rad/s sine at 0.5 Hz, friction model 10 % low, 2 mN*m step at 2.5 s",
        **{f"{m}_rms_speed_error_before_step_rad_s": float(np.sqrt(np.mean((r.omega - ref)[:step] ** 2)))
           for m, r in runs.items()},
        **{f"{m}_rms_speed_error_after_step_rad_s": float(np.sqrt(np.mean((r.omega - ref)[step:] ** 2)))
           for m, r in runs.items()},
    }
    return runs


def _figures(out: Path, runs: Dict[str, Any], fits: Dict[str, Any], loci: Dict[str, Any],
             report: Dict[str, Any]) -> List[str]:
    from matplotlib.figure import Figure

    from . import plot

    figures: List[str] = []
    sweep = report["friction_sweep"]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    for name, marker in (("ideal", "o"), ("noisy", "x")):
        s = sweep[name]["sweep"]
        plot.friction(s.speed, s.torque, fit=fits[name] if name == "ideal" else None, ax=ax,
                      label=f"DOB, {name} sensors", marker=marker)
    ax.set_title("Fig. 2: friction against speed, Table I motor")
    _save(fig, out / "fig02_friction.png", figures)

    fig = Figure(figsize=(11, 4.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    plot.root_locus(loci["kp"], ax=a)
    a.set_title("Fig. 9: compensated inertia under P speed control, over kp")
    plot.root_locus(loci["g"], ax=b)
    b.set_title("DOB loop, difference speed and delay, over g")
    _save(fig, out / "fig09_root_locus.png", figures)

    fig, _ = plot.traces({"no compensation": runs["none"], "DOB + RTOB": runs["dob_rtob"]}, ("tau_ext", "omega"),
                         title="Figs. 10-11: a 0.01 N·m pulse for 0.1 s")
    _save(fig, out / "fig10_11_pulse.png", figures)
    fig, _ = plot.traces({"DOB + RTOB": runs["two_way"]}, ("tau_ext", "omega", "tau_ext_hat"),
                         title="Figs. 12-13: a pulse, then the opposite one")
    _save(fig, out / "fig12_13_two_way.png", figures)
    fig, _ = plot.traces(runs["modes"], ("omega", "i_ref"),
                         title="Compensation modes: 2 rad/s sine, model 10 % low, 2 mN·m step at 2.5 s")
    _save(fig, out / "compensation_modes.png", figures)
    fig, _ = plot.observers(runs["modes"]["dob_rtob"])
    fig.axes[0].set_title("Observers against the truth (dob_rtob run of the mode comparison)")
    _save(fig, out / "observers.png", figures)
    hw = runs["hardware"]
    fig, _ = plot.traces({"Q7.24, single pulse": hw["q"], "Q7.24, two-way pulses": hw["q_two_way"],
                          "f64, single pulse": hw["f64"]}, ("tau_ext", "omega", "i_ref"),
                         title="Fig. 14 analogue: hardware-realistic plant, fixed-point controller")
    _save(fig, out / "fig14_hardware.png", figures)
    return figures


def paper(out: Path) -> Dict[str, Any]:
    """Run everything ``stribeck paper`` reports; return the numbers written to report.json."""
    out.mkdir(parents=True, exist_ok=True)
    report: Dict[str, Any] = {}
    runs: Dict[str, Any] = dict(_pulses(out, report))
    fits = _sweeps(report)
    loci = _stability(report)
    runs["modes"] = _modes(out, report)
    runs["hardware"] = _hardware(out, report)
    figures = _figures(out, runs, fits, loci, report)
    for name in ("ideal", "noisy", "hardware_realistic"):
        del report["friction_sweep"][name]["sweep"]
    report["figures"] = figures
    report = cast(Dict[str, Any], json.loads(json.dumps(report)))  # what report.json holds, exactly
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "report.md").write_text(_markdown(report))
    return report


def _markdown(r: Dict[str, Any]) -> str:
    sw, e13, vl, ms = r["friction_sweep"], r["eq13"], r["velocity_loop"], r["max_stable_cutoff_rad_s"]
    none, comp, two, modes = r["pulse_none"], r["pulse_dob_rtob"], r["two_way_pulses"], r["compensation_modes"]

    def fmt(x: Any, spec: str = ".4g") -> str:
        return "inf" if x is None else format(x, spec)

    lines = [f"# stribeck {__version__}: the paper reproduced on Table I", "",
             "## Fig. 2: friction by constant-velocity sweep", "",
             f"DOB as torque sensor, velocity loop kp = {sw['velocity_loop_kp_A_s_rad']:.4g} A·s/rad "
             f"({sw['velocity_loop_bandwidth_rad_s']:g} rad/s) with DOB compensation, steady state detected per speed.",
             "", "| sensors | Tc+ (mN·m) | Tc- (mN·m) | B+ (µN·m·s/rad) | B- (µN·m·s/rad) | worst error |",
             "|---|---|---|---|---|---|",
             f"| true | {1e3 * sw['true_coulomb_N_m']:.4f} | {1e3 * sw['true_coulomb_N_m']:.4f} | "
             f"{1e6 * sw['true_viscous_N_m_s_rad']:.4f} | {1e6 * sw['true_viscous_N_m_s_rad']:.4f} | |"]
    for name in ("ideal", "noisy", "hardware_realistic"):
        s = sw[name]
        worst = max(abs(s[f"{n}_error_percent"]) for n in ("coulomb", "coulomb_negative", "viscous",
                                                             "viscous_negative"))
        lines.append(f"| {name} | {1e3 * s['coulomb']:.4f} | {1e3 * s['coulomb_negative']:.4f} | "
                     f"{1e6 * s['viscous']:.4f} | {1e6 * s['viscous_negative']:.4f} | {worst:.3f} % |")
    lines += ["", "noisy: 10000 counts/rev, speed from the count difference low-passed at 1000 rad/s, "
              "10 mA seeded current noise; hardware_realistic: `stribeck.presets.hardware_realistic()`.", "",
              "![Fig. 2](fig02_friction.png)", "", "## Eq. 13 and Fig. 9: stability", "",
              f"With DOB + RTOB compensation and no speed controller, disturbance to speed is "
              f"`-1/(J s)` = {e13['minus_one_over_J_1_per_kg_m2']:.4g}/s (the paper writes `-1/(Jn s)`, but `Jn` "
              f"cancels: see below); with the viscous term compensated through "
              f"the observer's low-pass the residue at the origin is {e13['gain_1_per_kg_m2']:.4g} and the poles are "
              f"{', '.join(fmt(p) for p in e13['poles_1_per_s'])} 1/s. One pole at the origin: "
              f"**{e13['verdict']}**, not stable (a constant disturbance makes the speed ramp). "
              f"The paper's -1.4e-21 is that pole, numerically zero "
              f"(here {e13['pole_at_origin_without_viscous_1_per_s']:.2g}).",
              "", "Closed loop with the velocity controller, discrete at ts = 0.1 ms:", "",
              "| loop | verdict | max abs(z) | slowest poles ln(z)/ts (1/s) | gain margin | phase margin (deg) | "
              "crossover (rad/s) | Ms |", "|---|---|---|---|---|---|---|---|"]
    for name, v in vl.items():
        slow = ", ".join(format(p, ".4g") for p in v["slowest_poles_1_per_s"])
        lines.append(f"| {name} | {v['verdict']} | {v['largest_pole_magnitude']:.6f} | {slow} | "
                     f"{fmt(v['gain_margin'])} | {fmt(v['phase_margin_deg'])} | {fmt(v['gain_crossover_rad_s'])} | "
                     f"{fmt(v['sensitivity_peak'])} |")
    lines += ["", "Largest stable observer cutoff g (rad/s; 'none' = stable up to 5/ts = 50000 rad/s):", ""]
    lines += [f"- {k}: {'none' if v is None else format(v, '.4g')}" for k, v in ms.items() if k != "note"]
    lines += ["", "![Fig. 9](fig09_root_locus.png)", "", "## Figs. 10-13: external torque pulses", "",
              f"- impulse/J = {comp['impulse_over_inertia_rad_s']:.4f} rad/s; DOB+RTOB keeps "
              f"{comp['speed_after_pulse_rad_s']:.4f} rad/s "
              f"({100 * comp['speed_after_pulse_rad_s'] / comp['impulse_over_inertia_rad_s']:.1f} %), "
              f"{comp['speed_at_end_rad_s']:.4f} rad/s 5 s later",
              f"- no compensation: stops {none['stop_time_after_pulse_s']:.4f} s after the pulse "
              f"(closed form (J/B) ln(1 + B omega/Tc) = {none['closed_form_stop_time_s']:.4f} s), "
              f"{none['revolutions']:.3f} revolutions",
              f"- two-way: peak {two['peak_speed_rad_s']:.4f} rad/s, then at most "
              f"{two['largest_speed_from_0.5_s_after_second_pulse_rad_s']:.2e} rad/s", "",
              "![Figs. 10-11](fig10_11_pulse.png)", "", "![Figs. 12-13](fig12_13_two_way.png)", "",
              "## Compensation modes and observers", "", modes["scenario"] + ":", ""]
    lines += ["| mode | rms speed error before the step (rad/s) | after (rad/s) |", "|---|---|---|"]
    lines += [f"| {m} | {modes[f'{m}_rms_speed_error_before_step_rad_s']:.4g} | "
              f"{modes[f'{m}_rms_speed_error_after_step_rad_s']:.4g} |" for m in ("none", "model", "dob", "dob_rtob")]
    lines += ["", "`model` and `dob_rtob` evaluate the friction model at the measured speed, whose Coulomb term "
              "fades to zero inside the zero-speed band: at each reversal the rotor sticks until the PI integrator "
              "breaks it away (`friction_from_reference=True` avoids it). `dob` rejects the external step too; "
              "`dob_rtob` lets it act, by design.", "", "### What DOB+RTOB is", "", IDENTITY, "",
              "So the 'frictionless inertia' of the pulse experiments is the model's feedforward, delayed by the "
              "filter (the impulse lost above is that lag), not an observer property; `stribeck compare` measures "
              "what it does at low speed.", "",
              "![modes](compensation_modes.png)", "", "![observers](observers.png)", ""]
    hw = r["hardware_realistic"]
    lines += ["## Fig. 14 analogue: fixed-point controller on a hardware-realistic plant", "",
              f"Plant: {hw['plant']}. Controller: Q7.24, torque mode, DOB + RTOB.", "",
              f"- impulse/J = {hw['impulse_over_inertia_rad_s']:.4f} rad/s; after the pulse "
              f"{hw['q_speed_after_pulse_rad_s']:.4f} rad/s "
              f"({100 * hw['q_speed_after_pulse_rad_s'] / hw['impulse_over_inertia_rad_s']:.1f} %), "
              f"{hw['q_speed_before_second_pulse_rad_s']:.4f} rad/s about 3 s later",
              f"- the same plant with the f64 controller: {hw['f64_speed_after_pulse_rad_s']:.4f} rad/s; "
              f"largest speed difference Q - f64: {hw['q_vs_f64_largest_speed_difference_rad_s']:.3g} rad/s",
              f"- two-way pulses: at most {hw['q_two_way_largest_speed_from_0.5_s_after_second_pulse_rad_s']:.3g} "
              "rad/s from 0.5 s after the second pulse", "",
              "![Fig. 14 analogue](fig14_hardware.png)", ""]
    return "\n".join(lines)


