"""
Identify a motor from a log (EMPS)
==================================

Inverse dynamics by least squares (IDIM-LS) on a logged motion:
:func:`stribeck.identify.inverse_dynamics` fits

``gain*u = J a + B v + Tc sgn(v) + offset``

to the position and drive signal of a log, here the EMPS benchmark drive
(Janot, Gautier and Brunot: a prismatic axis, position ``qm`` in m, drive
``vir`` in V, force ``gtau*vir`` in N), then checks the fit on a second log it
was not fitted to.

The EMPS files are not part of this package. The example looks for them in
the folder named by the ``STRIBECK_EMPS`` environment variable, else in
``data/EMPS`` of the repository. Without them it says so and runs the
same identification on a log simulated by :func:`stribeck.simulate`, whose
true parameters are known.
"""

import os
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import stribeck
from stribeck import identify, io, plot, scenarios


def emps_folder():
    """Where the EMPS logs are: $STRIBECK_EMPS, else data/EMPS in the repository; None if neither has them."""
    here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
    for candidate in (os.environ.get("STRIBECK_EMPS"), here.parent / "data" / "EMPS"):
        if candidate and (Path(candidate) / "DATA_EMPS.mat").is_file():
            return Path(candidate)
    return None


folder = emps_folder()
if folder is not None:
    cols = {"position": "qm", "drive": "vir", "gain": "gtau"}
    log = io.load_log(folder / "DATA_EMPS.mat", cols)
    fit = identify.inverse_dynamics(log.t, log["position"], log["drive"], gain=log["gain"])
    other = io.load_log(folder / "DATA_EMPS_PULSES.mat", cols)
    check = fit.validate(other.t, other["position"], other["drive"])
    unit = "N"
    print(f"EMPS: {len(log)} samples at {1 / log.ts:.0f} Hz")
else:
    print("The EMPS logs were not found (set STRIBECK_EMPS to the folder holding DATA_EMPS.mat):")
    print("identifying a simulated log instead, whose true parameters are known.")
    true = stribeck.Friction(coulomb=0.0043119, viscous=2.0054e-5)
    cfg = replace(stribeck.paper_table1(), friction=true, controller="velocity", compensation="none",
                  velocity_pid=stribeck.Pid(kp=0.02, ki=0.2), sensor=stribeck.Sensor(counts_per_revolution=2**17))
    ref = scenarios.sine(cfg, 8.0, amplitude=60.0, frequency=0.5) + scenarios.sine(cfg, 8.0, amplitude=20.0,
                                                                                    frequency=3.1)
    r = stribeck.simulate(cfg, 8.0, omega_ref=ref)
    half = len(r.t) // 2
    kt = cfg.motor.torque_constant
    fit = identify.inverse_dynamics(r.t[:half], r.theta_meas[:half], r.i_ref[:half], gain=kt, delay=0.5,
                                    cutoff_hz=100.0)
    check = fit.validate(r.t[half:], r.theta_meas[half:], r.i_ref[half:])
    unit = "N·m"
    print(f"true: J = {cfg.motor.inertia:.4g}, B = {true.viscous:.4g}, Tc = {true.coulomb:.4g}, offset = 0")

for name, value, err in zip(fit.names, fit.values, fit.stderr):
    print(f"{name:10s} {value: .5g} +- {err:.2g} (standard error)")
print(f"fit error {fit.relative_error:.1%}, on the other log {check:.1%}")

fig, _ = plot.torque_fit(fit, unit=unit)
plt.show()
