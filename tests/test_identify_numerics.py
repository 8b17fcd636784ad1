"""Identification at extreme magnitudes (issue 11, findings 4 and 5): scaled least squares, refusals, no hang.

Oracles: the closed-form law the data are made from (viscous 79.58, Coulomb
5 times the scale), the scale equivariance of least squares (scaling position
and drive by s scales Coulomb and offset by s and leaves inertia and viscous
alone), and np.linalg.lstsq / np.linalg.cond on columns scaled by hand.
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from stribeck import identify
from stribeck.identify.identifiability import solve

J_TRUE, B_TRUE, TC_TRUE, OFFSET_TRUE = 2.0, 79.58, 5.0, 0.3


def law(scale=1.0, n=4000, ts=1e-3):
    """``u = J a + B v + Tc sgn(v) + offset`` on a two-sine motion; position and drive times ``scale``."""
    t = np.arange(n) * ts
    w1, w2 = 2 * np.pi * 0.5, 2 * np.pi * 1.7
    q = np.sin(w1 * t) + 0.3 * np.sin(w2 * t + 1)
    v = w1 * np.cos(w1 * t) + 0.3 * w2 * np.cos(w2 * t + 1)
    a = -(w1**2) * np.sin(w1 * t) - 0.3 * w2**2 * np.sin(w2 * t + 1)
    u = J_TRUE * a + B_TRUE * v + TC_TRUE * np.sign(v) + OFFSET_TRUE
    return t, scale * q, scale * u


def per_unit(fit, scale):
    return np.array([fit["inertia"], fit["viscous"], fit["coulomb"] / scale, fit["offset"] / scale])


@pytest.fixture(scope="module")
def unscaled():
    return identify.inverse_dynamics(*law(), sensitivity=False)


@pytest.mark.parametrize("scale", [1e8, 1e14, 1e-8, 1e140])
def test_scaled_fits_recover_the_law_and_match_the_unscaled_fit(unscaled, scale):
    # before: x1e14 gave viscous 90.06 and Coulomb 1.9e-12 (lstsq dropped the unit sgn column), x1e8 0.26 % off
    fit = identify.inverse_dynamics(*law(scale), sensitivity=False)
    np.testing.assert_allclose(per_unit(fit, scale), per_unit(unscaled, 1.0), rtol=1e-8)
    assert fit["viscous"] == pytest.approx(B_TRUE, rel=1e-4)
    assert fit["coulomb"] == pytest.approx(TC_TRUE * scale, rel=1e-4)
    assert fit["inertia"] == pytest.approx(J_TRUE, rel=1e-4)
    # the condition number is of the unit-scaled problem, so it does not move with the units
    assert fit.kept_condition_number == pytest.approx(unscaled.kept_condition_number, rel=1e-6)
    np.testing.assert_allclose(fit.stderr[:2], unscaled.stderr[:2], rtol=1e-6)


def test_solve_on_columns_1e14_apart_matches_lstsq_on_columns_scaled_by_hand():
    rng = np.random.default_rng(11)
    X = rng.normal(size=(500, 3))
    theta = np.array([1.5, -2.0, 0.7])
    y = X @ theta + 1e-3 * rng.normal(size=500)
    sizes = np.array([1e14, 1.0, 1e-9])
    W = X * sizes  # the same regression in units 1e14 and 1e-9 apart
    s = solve(W, y, ["a", "b", "c"])
    oracle, *_ = np.linalg.lstsq(X, y, rcond=None)
    np.testing.assert_allclose(s.values * sizes, oracle, rtol=1e-10)
    assert s.reasons == {}
    unit = W / np.linalg.norm(W, axis=0)
    assert s.kept_condition_number == pytest.approx(np.linalg.cond(unit), rel=1e-10)
    r = y - X @ oracle
    cov = float(r @ r) / (500 - 3) * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(s.stderr * sizes, np.sqrt(np.diag(cov)), rtol=1e-8)


def test_fit_friction_at_large_speeds_keeps_the_coulomb_column():
    speed = np.r_[np.linspace(1e8, 5e8, 20), -np.linspace(1e8, 5e8, 20)]
    torque = 3.0 * np.sign(speed) + 2e-8 * speed
    fit = identify.fit_friction(speed, torque, asymmetric=False)
    assert fit["coulomb"] == pytest.approx(3.0, rel=1e-9) and fit["viscous"] == pytest.approx(2e-8, rel=1e-9)


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda t, q, u: (t, np.full_like(q, 0.25), u), r"position is constant \(every sample = 0\.25\): the log "
                                                         r"does not move"),
        (lambda t, q, u: (t, q, np.full_like(u, -1.0)), r"drive is constant \(every sample = -1\)"),
        (lambda t, q, u: (t, q * 1e155, u), r"position is too large to fit: position\[\d+\] = .*e\+155, beyond "
                                            r"1e\+150"),
        (lambda t, q, u: (t, q, u * 1e152), r"gain\*drive is too large to fit"),
        (lambda t, q, u: (t, q, np.where(t > 1, np.nan, u)), r"drive must be finite: drive\[1001\] = nan"),
        (lambda t, q, u: (t, q, np.where(t > 1, np.inf, u)), r"drive must be finite"),
    ],
)
def test_data_a_fit_cannot_use_are_refused_by_name(change, match):
    with pytest.raises(ValueError, match=match):
        identify.inverse_dynamics(*change(*law()))


def test_a_constant_velocity_log_and_a_constant_run_among_several_are_refused_by_name():
    t, q, u = law()
    with pytest.raises(ValueError, match=r"velocity is constant \(every sample = 3\)"):
        identify.inverse_dynamics(t, velocity=np.full_like(t, 3.0), drive=u)
    runs = [(t, q, u), (t, np.zeros_like(q), u)]
    with pytest.raises(ValueError, match=r"position of run 1 is constant"):
        identify.inverse_dynamics(runs)
    # a constant drive in one run of several is information (the others fix the scale); in all of them, not
    c, v0, tau = 500.0, 0.1, J_TRUE / B_TRUE  # a run at a held drive: J v' + B v + Tc + offset = c from v0
    v_end = (c - TC_TRUE - OFFSET_TRUE) / B_TRUE
    q_held = v_end * t + (v0 - v_end) * tau * (1 - np.exp(-t / tau))
    fit = identify.inverse_dynamics([(t, q, u), (t, q_held, np.full_like(u, c))], sensitivity=False)
    assert fit["viscous"] == pytest.approx(B_TRUE, rel=1e-3) and fit["inertia"] == pytest.approx(J_TRUE, rel=1e-3)
    with pytest.raises(ValueError, match=r"drive of run 0 is constant .* in every run with no change of input"):
        identify.inverse_dynamics([(t, q, np.full_like(u, 2.0))] * 2)


def test_columns_that_overflow_after_differentiation_are_refused_not_solved():
    # 1e140 is accepted, but at 1e-90 s per sample the acceleration leaves the float range
    t, q, u = law(1e140)
    with pytest.raises(ValueError, match=r"the acceleration of run 0 leaves the float range .* rescale the position"):
        identify.inverse_dynamics(t * 1e-87, q, u)


def test_fits_at_1e155_return_an_error_instead_of_hanging(tmp_path):
    # before: inverse_dynamics and the CLI spun at 100 % CPU in pinv/SVD on inf/NaN, and ignored Ctrl-C;
    # a hang is the thing tested, so a subprocess with a timeout
    t, q, u = law(1e155)
    np.savetxt(tmp_path / "huge.csv", np.column_stack([t, q, u]), delimiter=",", header="t,q,u", comments="")
    code = textwrap.dedent(f"""
        import numpy as np
        from stribeck import cli, identify
        d = np.loadtxt({str(tmp_path / "huge.csv")!r}, delimiter=",", skiprows=1)
        try:
            identify.inverse_dynamics(d[:, 0], d[:, 1], d[:, 2])
        except ValueError as e:
            print("refused:", e)
        for cutoff in ("auto", "50"):
            try:
                cli.main(["identify", {str(tmp_path / "huge.csv")!r}, "--position", "q", "--drive", "u",
                          "--cutoff", cutoff, "--out", {str(tmp_path / "out")!r}])
            except SystemExit as e:
                print("exit", e.code)
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "refused: position is too large to fit" in done.stdout
    assert done.stdout.count("exit 2") == 2
    assert done.stderr.count("stribeck: error: position of huge.csv is too large to fit") == 2
    assert not (tmp_path / "out").exists()
