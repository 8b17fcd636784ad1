"""stribeck.robustness: seeded draws, closed forms, a Dask LocalCluster and the histogram."""

from dataclasses import replace

import numpy as np
import pytest

import stribeck
from stribeck.plot import histogram as plot_histogram


def _same(a, b):
    assert a.params.keys() == b.params.keys() and a.metrics.keys() == b.metrics.keys()
    for k in a.params:
        np.testing.assert_array_equal(a.params[k], b.params[k])
    for k in a.metrics:
        np.testing.assert_array_equal(a.metrics[k], b.metrics[k])


def test_inertia_uncertainty_keeps_impulse_over_true_inertia(table1):
    """dob_rtob adds g/(s+g) F_hat/Ktn: with a perfect friction model the rotor
    gets impulse/J of its own (drawn) J, whatever the observers' nominal Jn."""
    r = stribeck.robustness(table1, {"motor.inertia": 0.2}, n=300, seed=2)
    assert r.config.observer.nominal_inertia == table1.motor.inertia  # the model stays nominal
    assert r.config.friction_model == table1.friction
    j = r.params["motor.inertia"]
    assert j.min() >= 0.4 * 9.1e-5 and j.max() <= 1.6 * 9.1e-5  # truncated at 3 sigma
    assert np.all((r.metrics["relative_speed_error"] > -0.05) & (r.metrics["relative_speed_error"] < 0))
    np.testing.assert_allclose(r.metrics["speed_error"], r.metrics["final_omega"] - 0.001 / j, rtol=0, atol=1e-12)
    s = r.summary["relative_speed_error"]
    assert s["count"] == 300 and s["min"] <= s["p5"] <= s["p50"] <= s["p95"] <= s["max"]
    assert "| relative_speed_error | 1 | 300 |" in r.table()


def test_draws_follow_their_specs(table1):
    spec = {
        "motor.inertia": 0.1,
        "friction.coulomb": {"absolute": 1e-4, "distribution": "uniform"},
        "motor.torque_constant": (0.12, 0.14),
    }
    r = stribeck.robustness(table1, spec, n=4000, seed=7, duration=0.15)
    j, tc, kt = (r.params[k] for k in ("motor.inertia", "friction.coulomb", "motor.torque_constant"))
    assert abs(j.mean() / 9.1e-5 - 1) < 0.01 and abs(j.std() / 9.1e-6 - 0.986) < 0.05  # 3-sigma truncation
    assert tc.min() >= 0.0043119 - 1e-4 and tc.max() <= 0.0043119 + 1e-4 and abs(tc.mean() - 0.0043119) < 1e-5
    assert kt.min() >= 0.12 and kt.max() <= 0.14
    assert r.nominal == {"friction.coulomb": 0.0043119, "motor.inertia": 9.1e-5, "motor.torque_constant": 0.134}
    # same seed, same draws; another order of the keys too
    again = stribeck.robustness(table1, dict(reversed(list(spec.items()))), n=4000, seed=7, duration=0.15, threads=1)
    _same(r, again)
    assert r.seed == 7
    other = stribeck.robustness(table1, spec, n=10, duration=0.15)
    assert isinstance(other.seed, int)


def test_step_scenario_reports_overshoot_and_settling(table1):
    vel = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05, ki=0.5))
    r = stribeck.robustness(vel, {"motor.inertia": 0.2}, n=50, seed=1, scenario="step")
    assert set(r.metrics) >= {"overshoot", "settling_time", "tracking_error"}
    assert np.all(np.isfinite(r.metrics["overshoot"])) and np.all(r.metrics["settling_time"] > 0)
    # friction compensated: the PI loop on Kt/(J s) of each drawn J (python-control as the oracle;
    # the discrete loop and the observer's lag leave a fraction of a percent)
    control = pytest.importorskip("control")
    kt = vel.motor.torque_constant
    t = np.linspace(0.0, 0.5, 2001)
    for j, overshoot, settling in list(zip(r.params["motor.inertia"], r.metrics["overshoot"],
                                           r.metrics["settling_time"]))[:10]:
        loop = control.tf([kt * 0.05, kt * 0.5], [j, kt * 0.05, kt * 0.5])
        info = control.step_info(loop, T=t, SettlingTimeThreshold=0.02)
        assert abs(overshoot - info["Overshoot"]) < 0.5
        assert abs(settling / info["SettlingTime"] - 1) < 0.05
    with pytest.raises(ValueError, match="controller = 'velocity'"):
        stribeck.robustness(table1, {"motor.inertia": 0.2}, n=5, scenario="step")


def test_bad_input_is_named(table1):
    with pytest.raises(ValueError, match="unknown parameter 'motor.mass'.*motor.inertia"):
        stribeck.robustness(table1, {"motor.mass": 0.1}, n=5)
    with pytest.raises(ValueError, match="scenario"):
        stribeck.robustness(table1, {"motor.inertia": 0.1}, n=5, scenario="ramp")
    with pytest.raises(ValueError, match="n = 0"):
        stribeck.robustness(table1, {"motor.inertia": 0.1}, n=0)
    with pytest.raises(ValueError, match="relative spread = -0.1"):
        stribeck.robustness(table1, {"motor.inertia": -0.1}, n=5)
    with pytest.raises(ValueError, match="exactly one of"):
        stribeck.robustness(table1, {"motor.inertia": {"relative": 0.1, "absolute": 1e-6}}, n=5)
    with pytest.raises(ValueError, match="low <= high"):
        stribeck.robustness(table1, {"motor.inertia": (2e-4, 1e-4)}, n=5)
    with pytest.raises(ValueError, match="motor .* motor.inertia = .* is out of range"):
        stribeck.robustness(table1, {"motor.inertia": {"absolute": 1.0}}, n=50, seed=0)
    with pytest.raises(ValueError, match="non-empty"):
        stribeck.robustness(table1, {}, n=5)


def test_a_dask_cluster_gives_the_local_result(table1):
    distributed = pytest.importorskip("distributed")
    # with noise: each chunk of draws takes its own draws' seeds
    table1 = replace(table1, sensor=replace(table1.sensor, velocity_noise=0.01))
    spec = {"motor.inertia": 0.2, "friction.viscous": 0.3}
    local = stribeck.robustness(table1, spec, n=203, seed=11, duration=0.3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = stribeck.robustness(table1, spec, n=203, seed=11, duration=0.3, client=client, chunk_size=40)
        default_chunks = stribeck.robustness(table1, spec, n=203, seed=11, duration=0.3, client=client)
    _same(local, remote)
    _same(local, default_chunks)
    assert remote.summary == local.summary


def test_histogram(table1):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = stribeck.robustness(table1, {"motor.inertia": 0.2}, n=100, seed=3, duration=0.3)
    fig, artists = plot_histogram(r, bins=10)
    ax = fig.axes[0]
    assert len(artists) == 13 and ax.get_xlabel() == "relative_speed_error"
    assert sum(p.get_height() for p in artists[:10]) == 100
    fig2, ax2 = plt.subplots()
    same_fig, _ = plot_histogram(r, "rtob_rms", ax=ax2, percentiles=False)
    assert same_fig is fig2 and ax2.get_xlabel() == "rtob_rms (N*m)"
    with pytest.raises(ValueError, match="metric = 'nope'"):
        plot_histogram(r, "nope")
    plt.close("all")


def test_unstable_draws_are_counted_not_raised(table1):
    """A draw whose loop is unstable is marked diverged with NaN metrics, and
    the other draws are what simulate gives them: the oracle is each draw run
    alone (simulate raises FloatingPointError exactly for the diverged ones)."""
    # P gain per period kp*Kt*ts/J: unstable above about 2, i.e. kp above ~14 A*s/rad.
    vel = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=1.0), current_limit=None)
    r = stribeck.robustness(vel, {"velocity_pid.kp": (1.0, 30.0)}, n=12, seed=3, scenario="step", duration=0.05)
    assert 0 < r.diverged.sum() < 12
    for kp, diverged, final in zip(r.params["velocity_pid.kp"], r.diverged, r.metrics["final_omega"]):
        one = replace(r.config, velocity_pid=stribeck.Pid(kp=float(kp)))
        ref = stribeck.scenarios.step(one, 0.05, amplitude=r.amplitude)
        if diverged:
            assert np.isnan(final)
            with pytest.raises(FloatingPointError, match="diverged"):
                stribeck.simulate(one, 0.05, omega_ref=ref)
        else:
            assert final == stribeck.simulate(one, 0.05, omega_ref=ref).omega[-1]
    assert r.summary["final_omega"]["count"] == 12 - r.diverged.sum()
    with pytest.raises(ValueError, match="on_divergence"):
        stribeck.simulate_batch(vel, 0.01, motors=2, on_divergence="ignore")


def test_draws_get_independent_noise_by_default_reproducible_from_the_seed(table1):
    """With a zero spread every draw is the same plant: only the noise can tell them apart."""
    cfg = replace(table1, sensor=replace(table1.sensor, current_noise=0.003, velocity_noise=0.02, seed=4))
    options = dict(n=6, seed=9, duration=0.15)
    r = stribeck.robustness(cfg, {"motor.inertia": 0.0}, **options)
    rms = r.metrics["rtob_rms"]
    assert len(set(rms.tolist())) == 6  # each draw its own noise
    np.testing.assert_array_equal(r.noise_seeds, stribeck.batch.independent_seeds(9, 6))
    again = stribeck.robustness(cfg, {"motor.inertia": 0.0}, **options)
    _same(r, again)
    np.testing.assert_array_equal(r.noise_seeds, again.noise_seeds)
    # draw d is simulate_batch with its seed, and its noise is simulate's with that seed
    d = 4
    alone = stribeck.simulate_batch(r.config, 0.15, params={"sensor.seed": r.noise_seeds[d:d + 1]},
                                    tau_ext=stribeck.scenarios.pulse(r.config, 0.15), record="metrics")
    assert alone.metrics["rtob_rms"][0] == rms[d]
    other = stribeck.robustness(cfg, {"motor.inertia": 0.0}, n=6, seed=10, duration=0.15)
    assert not np.isin(other.metrics["rtob_rms"], rms).any()
    shared = stribeck.robustness(cfg, {"motor.inertia": 0.0}, noise="shared", **options)
    assert shared.noise_seeds is None and (shared.metrics["rtob_rms"] == shared.metrics["rtob_rms"][0]).all()
    with pytest.raises(ValueError, match="noise = 'none' is not known"):
        stribeck.robustness(cfg, {"motor.inertia": 0.0}, noise="none", **options)
