"""simulate_batch with per-motor inputs and noise: motor m against stribeck.simulate of its own
row and seed, bit for bit, through the lane kernel and through the scalar group loop."""

from dataclasses import replace

import numpy as np
import pytest

import stribeck
from stribeck import batch, scenarios
from stribeck.batch import independent_seeds


def _noisy(config, seed=3):
    return replace(config, sensor=replace(config.sensor, current_noise=0.003, velocity_noise=0.02, seed=seed))


def _assert_motor(config, duration, result, m, inertia=None, seed=None, precision="f64", **inputs):
    """Motor m of the batch against simulate of its config and its inputs."""
    if inertia is not None:
        config = replace(config, motor=replace(config.motor, inertia=float(inertia[m])))
    if seed is not None:
        config = replace(config, sensor=replace(config.sensor, seed=int(seed)))
    own = {k: v[m] if np.ndim(v) == 2 else v for k, v in inputs.items()}
    single = stribeck.simulate(config, duration, precision=precision, **own)
    for name in result.traces:
        np.testing.assert_array_equal(result.traces[name][m], getattr(single, name), err_msg=f"{name} motor {m}")


def _rows(rng, motors, steps, scale):
    """Pulses of random sign and width, one row per motor."""
    out = np.zeros((motors, steps))
    for row in out:
        for start in rng.integers(0, steps - 100, 3):
            row[start:start + int(rng.integers(50, 400))] = rng.uniform(-scale, scale)
    return out


# The lane kernel takes Table I in f64; an encoder sends every group through the scalar loop,
# and so does another number type.
PATHS = {
    "kernel": ("f64", None),
    "scalar": ("f64", 4096),
    "f32": ("f32", None),
    "q": ("q", None),
}


@pytest.mark.parametrize("path", PATHS)
def test_per_motor_torque_and_reference_match_single_runs(table1, path):
    precision, counts = PATHS[path]
    cfg = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.03, ki=0.8))
    if counts:
        cfg = replace(cfg, sensor=replace(cfg.sensor, counts_per_revolution=counts))
    duration, motors = 0.2, 19  # a full group of 16 and a part of one
    steps = cfg.steps(duration)
    rng = np.random.default_rng(11)
    tau = _rows(rng, motors, steps, 0.012)
    ref = np.array([scenarios.step(cfg, duration, amplitude=float(a), start=float(s))
                    for a, s in zip(rng.uniform(-20, 20, motors), rng.uniform(0.0, 0.1, motors))])
    inertia = table1.motor.inertia * rng.uniform(0.7, 1.3, motors)
    result = stribeck.simulate_batch(cfg, duration, params={"motor.inertia": inertia}, tau_ext=tau, omega_ref=ref,
                                     precision=precision, threads=2)
    for m in range(motors):
        _assert_motor(cfg, duration, result, m, inertia, precision=precision, tau_ext=tau, omega_ref=ref)
    # each motor's metrics follow its own reference: those of a batch of that motor alone
    for m in (0, 5, 17):
        alone = stribeck.simulate_batch(cfg, duration, params={"motor.inertia": inertia[m:m + 1]}, tau_ext=tau[m],
                                        omega_ref=ref[m], precision=precision, record="metrics")
        for name in batch.METRICS:
            np.testing.assert_array_equal(result.metrics[name][m], alone.metrics[name][0], err_msg=f"{name} {m}")
    assert np.isfinite(result.overshoot).all() and np.ptp(result.overshoot) > 0


def test_per_motor_angle_reference_in_position_mode(table1):
    cfg = replace(table1, controller="position", position_pid=stribeck.Pid(kp=20.0),
                  velocity_pid=stribeck.Pid(kp=0.03, ki=0.8))
    duration, motors = 0.1, 5
    steps = cfg.steps(duration)
    theta = np.outer(np.linspace(-1.0, 1.0, motors), np.ones(steps))
    shared_tau = scenarios.pulse(cfg, duration, amplitude=0.002)
    result = stribeck.simulate_batch(cfg, duration, motors=motors, theta_ref=theta, tau_ext=shared_tau)
    for m in range(motors):
        _assert_motor(cfg, duration, result, m, theta_ref=theta, tau_ext=shared_tau)
    assert np.all(np.diff(result.final_theta) > 0)  # each followed its own angle


@pytest.mark.parametrize("path", ["kernel", "scalar", "f32"])
def test_per_motor_seeds_match_simulate_with_that_seed(table1, path):
    precision, counts = PATHS[path]
    cfg = _noisy(table1)
    if counts:
        cfg = replace(cfg, sensor=replace(cfg.sensor, counts_per_revolution=counts))
    duration, seeds = 0.1, np.array([5, 0, 2**40, 5, 17, 99, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12])
    push = scenarios.pulse(cfg, duration, start=0.02, width=0.03)
    result = stribeck.simulate_batch(cfg, duration, params={"sensor.seed": seeds}, tau_ext=push,
                                     precision=precision)
    assert result.motors == seeds.size
    np.testing.assert_array_equal(result.params["sensor.seed"], seeds)
    for m in range(seeds.size):
        _assert_motor(cfg, duration, result, m, seed=seeds[m], precision=precision, tau_ext=push)
    noise = result.omega_meas - result.omega
    assert np.array_equal(noise[0], noise[3]) and not np.array_equal(noise[0], noise[1])


def test_independent_noise_is_simulate_with_derived_seeds(table1):
    cfg = _noisy(table1, seed=42)
    duration, motors = 0.05, 20
    shared = stribeck.simulate_batch(cfg, duration, motors=motors)
    assert "sensor.seed" not in shared.params
    noise = shared.omega_meas - shared.omega
    assert (noise == noise[0]).all()  # the default: one sequence for every motor, the config's
    independent = stribeck.simulate_batch(cfg, duration, motors=motors, noise="independent")
    seeds = independent.params["sensor.seed"]
    np.testing.assert_array_equal(seeds, independent_seeds(42, motors))
    assert len(set(seeds.tolist())) == motors and (seeds >= 0).all()
    for m in (0, 7, 19):
        _assert_motor(cfg, duration, independent, m, seed=seeds[m])
    noise = independent.omega_meas - independent.omega
    assert all(not np.array_equal(noise[a], noise[b]) for a in range(motors) for b in range(a))
    # the derivation: motor m's seed depends on m only, not on the number of motors
    np.testing.assert_array_equal(independent_seeds(42, 5), seeds[:5])
    assert not np.array_equal(independent_seeds(43, 5), seeds[:5])


def test_per_motor_noise_does_not_depend_on_chunks(table1, monkeypatch, capsys):
    cfg = _noisy(table1)
    duration, motors = 0.05, 40
    tau = _rows(np.random.default_rng(2), motors, cfg.steps(duration), 0.01)
    whole = stribeck.simulate_batch(cfg, duration, motors=motors, noise="independent", tau_ext=tau)
    monkeypatch.setattr(batch, "_NOISE_BYTES", 1)  # a group of motors per chunk
    chunked = stribeck.simulate_batch(cfg, duration, motors=motors, noise="independent", tau_ext=tau, progress=True)
    assert "simulate_batch" in capsys.readouterr().err
    for name in batch.SIGNALS:
        np.testing.assert_array_equal(whole.traces[name], chunked.traces[name], err_msg=name)
    for name in batch.METRICS:
        np.testing.assert_array_equal(whole.metrics[name], chunked.metrics[name], err_msg=name)


def test_shared_inputs_as_rows_are_the_shared_run(table1):
    """A (motors, steps) array of equal rows runs exactly like the (steps,) series: the per-lane
    feed and the broadcast agree, and so do the metrics."""
    duration, motors = 0.2, 7
    push = scenarios.pulse(table1, duration)
    params = {"motor.inertia": np.linspace(7e-5, 1.2e-4, motors)}
    shared = stribeck.simulate_batch(table1, duration, params=params, tau_ext=push, at=0.15)
    rows = stribeck.simulate_batch(table1, duration, params=params, tau_ext=np.tile(push, (motors, 1)), at=0.15)
    for name in batch.SIGNALS:
        np.testing.assert_array_equal(shared.traces[name], rows.traces[name], err_msg=name)
    for name in batch.METRICS:
        np.testing.assert_array_equal(shared.metrics[name], rows.metrics[name], err_msg=name)


def test_bad_shapes_and_seeds_are_named(table1, monkeypatch):
    steps, motors = 100, 3
    ok = np.zeros((motors, steps))
    for name in ("tau_ext", "omega_ref", "theta_ref"):
        for shape in [(motors + 1, steps), (motors, steps - 1), (1, steps), (motors, steps, 1)]:
            with pytest.raises(ValueError, match=rf"{name} has shape \({', '.join(map(str, shape))}\): must be a "
                                                 rf"float, a \(100,\) array .* or a \(3, 100\) array"):
                stribeck.simulate_batch(table1, 0.01, motors=motors, **{name: np.zeros(shape)})
        with pytest.raises(ValueError, match=rf"{name} has 7 values, shape \(7,\): must be a float"):
            stribeck.simulate_batch(table1, 0.01, motors=motors, **{name: np.zeros(7)})
        with pytest.raises(TypeError, match=f"{name} must be a float or an array of real numbers"):
            stribeck.simulate_batch(table1, 0.01, motors=motors, **{name: ok.astype(complex)})
        bad = ok.copy()
        bad[2, 40] = np.inf
        with pytest.raises(ValueError, match=rf"{name}\[2, 40\] = inf must be finite"):
            stribeck.simulate_batch(table1, 0.01, motors=motors, **{name: bad})
    seed = "sensor.seed"
    with pytest.raises(TypeError, match=r'params\["sensor.seed"\] must hold integers'):
        stribeck.simulate_batch(table1, 0.01, params={seed: [1.0, 2.0]})
    with pytest.raises(ValueError, match=r'params\["sensor.seed"\]\[1\] = -2 is out of range: must be >= 0'):
        stribeck.simulate_batch(table1, 0.01, params={seed: [1, -2]})
    with pytest.raises(ValueError, match=r'params\["sensor.seed"\] has 2 values: must have one per motor \(3\)'):
        stribeck.simulate_batch(table1, 0.01, params={seed: [1, 2]}, motors=3)
    with pytest.raises(ValueError, match=r'params\["motor.inertia"\] has 3 values: must have one per motor \(2\)'):
        stribeck.simulate_batch(table1, 0.01, params={seed: [1, 2], "motor.inertia": [1e-4] * 3})
    with pytest.raises(ValueError, match="both choose the noise"):
        stribeck.simulate_batch(table1, 0.01, params={seed: [1, 2]}, noise="independent")
    with pytest.raises(ValueError, match=r"noise = 'own' is not known: must be one of \('shared', 'independent'\)"):
        stribeck.simulate_batch(table1, 0.01, motors=2, noise="own")
    with pytest.raises(ValueError, match="independent noise needs an integer >= 0"):
        independent_seeds(-1, 2)
    # the memory check counts the rows of per-motor inputs and noise, each with its native copy
    monkeypatch.setattr(stribeck._simulate, "_available_memory", lambda: 300_000)
    tau = np.zeros((20, 1000))
    stribeck.simulate_batch(table1, 0.1, motors=20, tau_ext=tau[0], record="metrics")  # fits
    with pytest.raises(MemoryError, match=r"20 rows x 1000 steps x 2 copies x 8 bytes of per-motor inputs"):
        stribeck.simulate_batch(table1, 0.1, motors=20, tau_ext=tau, record="metrics")
    with pytest.raises(MemoryError, match=r"40 rows x 1000 steps x 2 copies x 8 bytes of per-motor inputs and noise"):
        stribeck.simulate_batch(_noisy(table1), 0.1, motors=20, noise="independent", record="metrics")


def test_a_per_motor_input_alone_tells_the_number_of_motors(table1):
    amplitudes = (0.005, 0.01, 0.02)
    tau = np.stack([stribeck.scenarios.pulse(table1, 0.05, amplitude=a, start=0.01, width=0.01)
                    for a in amplitudes])
    batch = stribeck.simulate_batch(table1, 0.05, tau_ext=tau, signals=["tau_ext_hat"])
    assert batch.motors == len(amplitudes)
    for m in range(len(amplitudes)):
        one = stribeck.simulate(table1, 0.05, tau_ext=tau[m])
        np.testing.assert_array_equal(batch.tau_ext_hat[m], one.tau_ext_hat)
    with pytest.raises(ValueError, match="give motors="):
        stribeck.simulate_batch(table1, 0.05, tau_ext=tau, omega_ref=np.zeros((2, tau.shape[1])))
