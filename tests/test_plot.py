"""stribeck.plot: lazy matplotlib, (figure, artists), the data drawn is the data given, units on axes."""

import io as stdio
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.figure import Figure

import stribeck
from stribeck import analysis, identify, plot, scenarios

TABLE1 = stribeck.paper_table1()


def png(fig):
    buf = stdio.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    return buf.getvalue()


def axes(n=1):
    fig = Figure()
    return fig, (fig.subplots() if n == 1 else list(fig.subplots(n, 1)))


def test_importing_the_module_does_not_import_matplotlib():
    code = "import sys, stribeck, stribeck.plot; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_friction_draws_the_points_and_the_fit_in_rpm_and_mN_m():
    w = np.r_[-np.geomspace(1, 150, 8), np.geomspace(1, 150, 8)]
    tau = TABLE1.friction.torque(w)
    fit = identify.fit_friction(w, tau)
    fig, ax = axes()
    out, artists = plot.friction(w, tau, fit=fit, ax=ax)
    assert out is fig and len(artists) == 3
    np.testing.assert_allclose(artists[0].get_xdata(), w / stribeck.RPM)
    np.testing.assert_allclose(artists[0].get_ydata(), tau * 1e3)
    for line in artists[1:]:
        x = line.get_xdata() * stribeck.RPM
        np.testing.assert_allclose(line.get_ydata(), fit.predict(x) * 1e3, rtol=1e-12)
    assert ax.get_xlabel() == "speed (rpm)" and ax.get_ylabel() == "friction torque (mN·m)"
    fig, _ = plot.friction(w, tau, unit="rad/s")
    assert fig.axes[0].get_xlabel() == "speed (rad/s)"
    assert png(fig).startswith(b"\x89PNG")
    fig, _ = plot.friction(w, tau, unit="m/s", torque_unit="N")
    assert fig.axes[0].get_ylabel() == "friction force (mN)"
    with pytest.raises(ValueError, match="unit = 'Hz' is not known"):
        plot.friction(w, tau, unit="Hz")


def test_root_locus_in_both_planes():
    cfg = replace(TABLE1, controller="velocity")
    locus = analysis.root_locus(cfg, ("observer.cutoff", "observer.reaction_cutoff"), [50.0, 200.0, 1000.0])
    fig, ax = axes()
    _, (scatter, circle) = plot.root_locus(locus, plane="z", ax=ax)
    np.testing.assert_allclose(scatter.get_offsets()[:, 0], locus.poles.real.ravel())
    np.testing.assert_allclose(np.hypot(*circle.get_data()), 1.0)
    assert ax.get_xlabel() == "Re z"
    fig, ax = axes()
    _, (scatter,) = plot.root_locus(locus, ax=ax)
    p = locus.poles.ravel()
    s = np.log(p[p != 0]) / cfg.ts
    np.testing.assert_allclose(np.sort(scatter.get_offsets()[:, 0]), np.sort(s.real), rtol=1e-12)
    assert ax.get_xlabel().startswith("Re s (1/s)") and ax.get_ylabel() == "Im s (rad/s)"
    assert png(fig).startswith(b"\x89PNG")


def test_traces_one_line_per_run_and_signal():
    tau = scenarios.pulse(TABLE1, 1.0)
    runs = {m: stribeck.simulate(replace(TABLE1, compensation=m), 1.0, tau_ext=tau) for m in ("none", "dob_rtob")}
    fig, ax = axes(2)
    out, artists = plot.traces(runs, ("tau_ext", "omega"), ax=ax, title="pulse")
    assert out is fig and len(artists) == 4
    k = max(1, len(runs["none"].t) // 5000)
    np.testing.assert_array_equal(artists[3].get_ydata(), runs["dob_rtob"].omega[::k])
    assert [a.get_ylabel() for a in ax] == ["external torque (N·m)", "speed (rad/s)"]
    assert ax[1].get_xlabel() == "time (s)" and ax[0].get_title() == "pulse"
    with pytest.raises(ValueError, match="ax must be a sequence of 2 Axes, got 1"):
        plot.traces(runs, ("tau_ext", "omega"), ax=ax[0])
    with pytest.raises(ValueError, match=r"signals = \['torque'\]: each must be one of"):
        plot.traces(runs, ("torque",))
    with pytest.raises(ValueError, match="at least one SimulationResult"):
        plot.traces({})


def test_observers_against_the_truth():
    cfg = replace(TABLE1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.02, ki=0.1))
    r = stribeck.simulate(cfg, 1.0, omega_ref=scenarios.sine(cfg, 1.0, amplitude=2.0), tau_ext=0.002)
    fig, ax = axes(2)
    _, artists = plot.observers(r, ax=ax)
    np.testing.assert_allclose(artists[0].get_ydata(), (r.tau_fric - r.tau_ext)[::2])  # J = Jn, Kt = Ktn
    np.testing.assert_array_equal(artists[3].get_ydata(), r.tau_ext_hat[::2])
    assert ax[0].get_ylabel() == "disturbance torque (N·m)" and ax[1].get_ylabel() == "external torque (N·m)"


def test_torque_fit_shows_the_regression():
    t = np.arange(4000) * 1e-3
    q = np.sin(2 * np.pi * 0.5 * t) + 0.3 * np.sin(2 * np.pi * 1.7 * t)
    _, v, a = identify.differentiate(t, q, cutoff=50.0)
    drive = 2.0 * a + 0.5 * v + 0.1 * np.sign(v)
    fit = identify.inverse_dynamics(t, q, drive)
    fig, _ = plot.torque_fit(fit, unit="N")
    top, bottom = fig.axes
    np.testing.assert_array_equal(top.lines[0].get_ydata(), fit.torque)
    np.testing.assert_array_equal(top.lines[1].get_ydata(), fit.fitted)
    np.testing.assert_allclose(bottom.lines[0].get_ydata(), fit.residuals)
    assert top.get_ylabel() == "drive force (N)" and bottom.get_xlabel() == "time (s)"
    assert png(fig).startswith(b"\x89PNG")
