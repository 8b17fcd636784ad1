"""simulate_batch against stribeck.simulate (bit-identity), closed forms and bad input."""

import tracemalloc
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stribeck
from stribeck import batch, scenarios

KERNEL = stribeck._native.SIMD_KERNEL is not None


def _configure(config, values):
    """``config`` with dotted-path fields replaced, as dataclasses.replace does it."""
    groups = {}
    for path, value in values.items():
        group, _, name = path.rpartition(".")
        groups.setdefault(group, {})[name] = float(value)
    top = groups.pop("", {})
    parts = {}
    for group in sorted(groups):  # "friction" before "friction_model"
        base = getattr(config, group)
        if base is None and group == "friction_model":
            base = parts.get("friction", config.friction)  # the motor's own friction
        parts[group] = replace(base, **groups[group])
    return replace(config, **parts, **top)


def _assert_identical(config, duration, params, result, motors, **inputs):
    for m in motors:
        single = stribeck.simulate(_configure(config, {k: v[m] for k, v in params.items()}), duration,
                                   precision=result.precision, **inputs)
        for name in result.traces:
            np.testing.assert_array_equal(result.traces[name][m], getattr(single, name), err_msg=f"{name} motor {m}")
        assert result.metrics["final_omega"][m] == single.omega[-1]


@pytest.mark.parametrize("threads", [1, 2])
def test_free_inertia_motors_are_bit_identical_to_single_runs(table1, threads):
    duration = 0.4
    push = scenarios.pulse(table1, duration)
    rng = np.random.default_rng(5)
    params = {
        "motor.inertia": table1.motor.inertia * rng.uniform(0.7, 1.3, 9),   # Jn follows (None)
        "friction.coulomb": table1.friction.coulomb * rng.uniform(0.8, 1.2, 9),  # model follows
        "observer.cutoff": rng.uniform(100.0, 400.0, 9),
    }
    result = stribeck.simulate_batch(table1, duration, params=params, tau_ext=push, threads=threads)
    assert result.threads == threads and result.motors == 9 and result.traces["omega"].shape == (9, 4000)
    _assert_identical(table1, duration, params, result, range(9), tau_ext=push)
    # with a perfect model, dob_rtob turns the pulse into impulse/J (less the observer's lag)
    impulse = 0.01 * 0.1
    ratio = result.final_omega / (impulse / params["motor.inertia"])
    assert np.all((ratio > 0.95) & (ratio < 1.0))


def test_velocity_loop_and_model_parameters_are_bit_identical(table1):
    cfg = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05, ki=0.5),
                  friction_model=replace(table1.friction, coulomb=0.004))
    duration = 0.3
    ref = scenarios.step(cfg, duration, amplitude=10.0, start=0.05)
    params = {
        "velocity_pid.kp": np.array([0.02, 0.05, 0.08, 0.1, 0.03]),
        "friction_model.coulomb": np.array([0.0, 0.003, 0.004, 0.005, 0.0043119]),
        "motor.torque_constant": np.array([0.12, 0.13, 0.134, 0.14, 0.15]),  # Ktn follows
        "current_limit": np.array([0.5, 1.0, 2.0, np.inf, 0.2]),
    }
    for threads in (1, 2):
        result = stribeck.simulate_batch(cfg, duration, params=params, omega_ref=ref, threads=threads,
                                         signals=["omega", "i_ref", "tau_ext_hat", "p", "i"])
        assert set(result.traces) == {"omega", "i_ref", "tau_ext_hat", "p", "i"}
        _assert_identical(cfg, duration, params, result, range(5), omega_ref=ref)


def test_friction_and_model_replacements_combine(table1):
    """No friction_model: the model is each motor's own friction, with its friction_model.* fields."""
    push = scenarios.pulse(table1, 0.3)
    params = {
        "friction.viscous": np.array([1e-5, 3e-5, 0.0]),
        "friction.static": np.array([0.005, 0.006, 0.0043119]),  # a Stribeck bump on the plant
        "friction_model.coulomb": np.array([0.004, 0.0045, 0.0]),
    }
    result = stribeck.simulate_batch(table1, 0.3, params=params, tau_ext=push, threads=2)
    _assert_identical(table1, 0.3, params, result, range(3), tau_ext=push)


@pytest.mark.parametrize("precision", ["f32", "q"])
def test_other_precisions_are_bit_identical(table1, precision):
    push = scenarios.pulse(table1, 0.3)
    params = {"motor.inertia": np.array([8e-5, 9.1e-5, 1.1e-4]), "current_limit": np.array([1.0, 2.0, 3.0])}
    result = stribeck.simulate_batch(table1, 0.3, params=params, tau_ext=push, precision=precision, threads=2)
    _assert_identical(table1, 0.3, params, result, range(3), tau_ext=push)


def test_results_do_not_depend_on_chunks_or_record_mode(table1, capsys):
    push = scenarios.pulse(table1, 0.3)
    params = {"motor.inertia": np.linspace(7e-5, 1.2e-4, 37)}
    whole = stribeck.simulate_batch(table1, 0.3, params=params, tau_ext=push, threads=2, at=0.25)
    chunked = stribeck.simulate_batch(table1, 0.3, params=params, tau_ext=push, threads=1, at=0.25, progress=True)
    assert "simulate_batch" in capsys.readouterr().err
    metrics = stribeck.simulate_batch(table1, 0.3, params=params, tau_ext=push, record="metrics", at=0.25)
    assert metrics.traces == {} and metrics.record == "metrics"
    for name in batch.SIGNALS:
        np.testing.assert_array_equal(whole.traces[name], chunked.traces[name])
    for name in batch.METRICS:
        np.testing.assert_array_equal(whole.metrics[name], chunked.metrics[name])
        np.testing.assert_array_equal(whole.metrics[name], metrics.metrics[name])


def test_metrics_match_the_traces(table1):
    """Online metrics against the same definitions evaluated on the full traces."""
    cfg = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05, ki=0.5))
    duration = 0.6
    ref = scenarios.step(cfg, duration, amplitude=10.0, start=0.1)
    params = {"motor.inertia": np.linspace(6e-5, 1.4e-4, 6), "velocity_pid.ki": np.linspace(0.2, 2.0, 6)}
    push = scenarios.pulse(cfg, duration, amplitude=0.005, start=0.3, width=0.05)
    r = stribeck.simulate_batch(cfg, duration, params=params, omega_ref=ref, tau_ext=push, at=0.2)
    w, k0 = r.traces["omega"], int(round(0.1 / cfg.ts))
    np.testing.assert_array_equal(r.final_omega, w[:, -1])
    np.testing.assert_array_equal(r.final_theta, r.traces["theta"][:, -1])
    np.testing.assert_array_equal(r.peak_omega, np.abs(w).max(axis=1))
    np.testing.assert_array_equal(r.omega_at, w[:, 2000])
    np.testing.assert_array_equal(r.peak_current, np.abs(r.traces["i_ref"]).max(axis=1))
    e = r.traces["tau_ext_hat"] - r.traces["tau_ext"]
    np.testing.assert_array_equal(r.rtob_peak, np.abs(e).max(axis=1))
    np.testing.assert_allclose(r.rtob_rms, np.sqrt((e**2).mean(axis=1)), rtol=1e-12)
    np.testing.assert_allclose(r.overshoot, 100 * np.maximum(0, (w[:, k0:] - 10.0).max(axis=1)) / 10.0, rtol=1e-12)
    outside = np.abs(w[:, k0:] - 10.0) > 0.02 * 10.0
    last = np.array([np.flatnonzero(row)[-1] for row in outside])
    settled = last < outside.shape[1] - 1
    assert settled.any()
    np.testing.assert_allclose(r.settling_time[settled], (last[settled] + 1) * cfg.ts, rtol=1e-12)
    assert np.isnan(r.settling_time[~settled]).all()
    # torque mode, zero reference: no overshoot or settling to speak of
    z = stribeck.simulate_batch(table1, 0.1, motors=2, record="metrics")
    assert np.isnan(z.overshoot).all() and np.isnan(z.settling_time).all() and np.isnan(z.omega_at).all()


def test_result_accessors(table1):
    r = stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": [9e-5, 1e-4]})
    assert len(r) == 2 and r.t.shape == (100,) and r.t[1] == table1.ts
    one = r.motor(1)
    assert isinstance(one, stribeck.SimulationResult)
    np.testing.assert_array_equal(one.omega, r.omega[1])
    part = stribeck.simulate_batch(table1, 0.01, motors=3, signals=["omega"])
    with pytest.raises(AttributeError, match="not recorded"):
        part.theta
    with pytest.raises(ValueError, match="every signal"):
        part.motor(0)
    assert part.params == {}


def test_metrics_memory_does_not_grow_with_steps(table1):
    def peak(duration):
        tracemalloc.start()
        stribeck.simulate_batch(table1, duration, motors=400, record="metrics")
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    short, long = peak(0.05), peak(0.5)  # 500 and 5000 steps
    # only the shared (steps,) time grid grows, never anything of motors x steps
    assert long - short < 8 * 4500 * 4 < 400 * 4500 * 8


def test_bad_input_is_named(table1, monkeypatch):
    # the core's message (crates/stribeck-batch/src/params.rs), not a copy in Python
    with pytest.raises(ValueError, match=r'unknown parameter "motor\.mass".*motor\.inertia.*friction\.coulomb'):
        stribeck.simulate_batch(table1, 0.01, params={"motor.mass": [1.0]})
    with pytest.raises(ValueError, match=r'params\["motor.inertia"\] has 2 values: must have one per motor \(3\)'):
        stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": [1e-4, 2e-4]}, motors=3)
    with pytest.raises(ValueError, match="differ in length"):
        stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": [1e-4], "observer.cutoff": [1.0, 2.0]})
    with pytest.raises(ValueError, match="motors="):
        stribeck.simulate_batch(table1, 0.01)
    with pytest.raises(ValueError, match=r'params\["motor.inertia"\]\[1\] is NaN'):
        stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": [1e-4, np.nan]})
    with pytest.raises(TypeError, match="real numbers"):
        stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": ["a"]})
    with pytest.raises(ValueError, match=r"motor 2 of 3: motor\.inertia = -0\.0001 is out of range"):
        stribeck.simulate_batch(table1, 0.01, params={"motor.inertia": [1e-4, 1e-4, -1e-4]}, threads=2)
    with pytest.raises(ValueError, match="unknown signal 'speed'"):
        stribeck.simulate_batch(table1, 0.01, motors=1, signals=["speed"])
    with pytest.raises(ValueError, match="record"):
        stribeck.simulate_batch(table1, 0.01, motors=1, record="some")
    with pytest.raises(ValueError, match="threads"):
        stribeck.simulate_batch(table1, 0.01, motors=1, threads=0)
    with pytest.raises(ValueError, match="at = 1.0 is out of range"):
        stribeck.simulate_batch(table1, 0.01, motors=1, at=1.0)
    with pytest.raises(ValueError, match="tau_ext has 5 values"):
        stribeck.simulate_batch(table1, 0.01, motors=1, tau_ext=np.zeros(5))
    with pytest.raises(TypeError, match="config"):
        stribeck.simulate_batch("table1", 0.01, motors=1)
    monkeypatch.setattr(stribeck._simulate, "_available_memory", lambda: 10_000)
    with pytest.raises(MemoryError, match=rf"needs [0-9.]+ MiB \(20 motors x 1000 steps x {len(batch.SIGNALS)} signals x 8 bytes\).*9.8 KiB"):
        stribeck.simulate_batch(table1, 0.1, motors=20)
    stribeck.simulate_batch(table1, 0.1, motors=20, record="metrics")  # fits: a few bytes per motor


@settings(max_examples=25, deadline=None)
@given(
    controller=st.sampled_from(["none", "velocity", "position"]),
    compensation=st.sampled_from(["none", "model", "dob", "dob_rtob", "lugre"]),
    low_speed=st.sampled_from(["ramp", "ramp", "reference", "demand"]),
    method=st.sampled_from(["zoh", "bilinear", "backward_diff"]),
    own_rtob=st.booleans(),
    asymmetric=st.booleans(),
    noise=st.booleans(),
    limit=st.sampled_from([None, 0.02, 0.3]),
    encoder=st.sampled_from([0, 0, 1000, 16384]),
    velocity=st.sampled_from(["ideal", "difference"]),
    speed_filter=st.sampled_from([None, None, 800.0]),
    delay=st.booleans(),
    plant=st.sampled_from(["coulomb", "coulomb", "stribeck", "lag", "lugre"]),
    adapts=st.sampled_from([False, False, True]),
    seed=st.integers(0, 2**32 - 1),
)
def test_lane_kernel_is_bit_identical_on_random_configs(controller, compensation, low_speed, method, own_rtob,
                                                       asymmetric, noise, limit, encoder, velocity,
                                                       speed_filter, delay, plant, adapts, seed):
    """The lane-parallel kernel against stribeck.simulate, every trace bit for bit: stick, breakaway,
    reversals, saturation, noise, an encoder's counts and the speed from their difference, a
    computation delay; the plant an ideal current source with Coulomb + viscous friction (the
    whole-period step), a Stribeck bump or a current lag (the substeps) or LuGre friction; every
    compensation (the LuGre observer too) under every zero-speed rule (the low-speed extensions run in
    the kernel as well), adapting the friction model or not (the adapted estimates are traces too)."""
    table1 = stribeck.paper_table1()
    rng = np.random.default_rng(seed)
    friction = replace(table1.friction, coulomb_negative=table1.friction.coulomb * 1.3,
                       viscous_negative=3e-5) if asymmetric else table1.friction
    cfg = replace(
        table1, controller=controller, compensation=compensation, current_limit=limit, friction=friction,
        velocity_pid=stribeck.Pid(kp=0.03, ki=0.8), observer=replace(table1.observer, method=method,
                                                                     reaction_cutoff=350.0 if own_rtob else None),
        sensor=replace(table1.sensor, current_noise=0.004 if noise else 0.0, velocity_noise=0.02 if noise else 0.0,
                       seed=int(seed % 1000), counts_per_revolution=encoder, velocity=velocity,
                       velocity_filter_cutoff=speed_filter, computation_delay=delay),
    )
    if low_speed == "demand" and controller == "none":
        low_speed = "ramp"  # "demand" follows the velocity loop's demand
    cfg = replace(cfg, low_speed=low_speed, demand_band=None if seed % 3 else 0.02)
    if adapts:
        cfg = replace(cfg, adaptation=stribeck.Adaptation(memory=float(rng.uniform(0.02, 0.1)),
                                                          speed=float(rng.uniform(2.0, 15.0))))
    if compensation == "lugre":  # the observer's own bristles (a LuGre plant's are replaced below)
        cfg = replace(cfg, friction_model=replace(friction, model="lugre", bristle_stiffness=80.0,
                                                  bristle_damping=0.02))
    if plant == "lag":
        cfg = replace(cfg, motor=replace(cfg.motor, electrical="lag"))
    elif plant == "lugre":
        cfg = replace(cfg, friction=replace(cfg.friction, model="lugre", bristle_stiffness=50.0,
                                            bristle_damping=0.05))
    duration, motors = 0.25, 11
    steps = int(round(duration / cfg.ts))
    tau = np.zeros(steps)
    for start in rng.integers(0, steps - 100, 4):  # pulses both ways, around the breakaway torque
        tau[start:start + int(rng.integers(50, 400))] = rng.uniform(-0.015, 0.015)
    ref = scenarios.step(cfg, duration, amplitude=float(rng.uniform(-20, 20)), start=0.05)
    inputs = {"tau_ext": tau, "omega_ref": ref}
    if controller == "position":  # a speed feedforward and an angle step, the command limited or not
        cfg = replace(cfg, position_pid=stribeck.Pid(kp=float(rng.uniform(5, 40)), ki=float(rng.uniform(0, 10))),
                      speed_limit=None if seed % 2 else float(rng.uniform(5, 30)))
        inputs["theta_ref"] = scenarios.step(cfg, duration, amplitude=float(rng.uniform(-2, 2)), start=0.1)
    params = {
        "motor.inertia": table1.motor.inertia * rng.uniform(0.6, 1.5, motors),
        "friction.coulomb": table1.friction.coulomb * rng.uniform(0.3, 1.5, motors),
        "friction.viscous": rng.uniform(0.0, 4e-5, motors),
        "observer.cutoff": rng.uniform(80.0, 900.0, motors),
    }
    if plant == "stribeck":  # above every motor's Coulomb level, both directions
        params["friction.static"] = table1.friction.coulomb * rng.uniform(2.0, 3.0, motors)
    result = stribeck.simulate_batch(cfg, duration, params=params, threads=2, **inputs)
    # the kernel did run (else this would compare the scalar loop with itself)
    assert result.lane_parallel_motors == (motors if KERNEL else 0)
    _assert_identical(cfg, duration, params, result, range(motors), **inputs)


def test_lane_parallel_motors_counts_the_groups_the_kernel_took(table1):
    """Groups of GROUP_SIZE motors: the first without a Stribeck bump (kernel: the whole-period step),
    the second with one in every other motor (the two plants' steps in one group: scalar loop), the last
    partial one without; a Stribeck config (kernel: the substeps) and a LuGre plant (kernel: the LuGre
    substeps), the LuGre observer with the "demand" rule and adaptation run every motor in the kernel,
    f32 none."""
    size = stribeck._native.GROUP_SIZE
    motors = 2 * size + 3
    static = np.full(motors, table1.friction.coulomb)
    static[size:2 * size:2] *= 1.5
    params = {"friction.static": static}
    result = stribeck.simulate_batch(table1, 0.01, params=params, record="metrics")
    assert result.lane_parallel_motors == ((size + 3) if KERNEL else 0)
    assert stribeck.simulate_batch(table1, 0.01, motors=motors, precision="f32").lane_parallel_motors == 0
    bump = replace(table1, friction=replace(table1.friction, static=1.5 * table1.friction.coulomb))
    assert stribeck.simulate_batch(bump, 0.01, motors=motors).lane_parallel_motors == (motors if KERNEL else 0)
    lugre = replace(table1, friction=replace(table1.friction, model="lugre", bristle_stiffness=50.0,
                                             bristle_damping=0.05))
    assert stribeck.simulate_batch(lugre, 0.01, motors=motors).lane_parallel_motors == (motors if KERNEL else 0)
    observer = replace(lugre, controller="velocity", compensation="lugre", low_speed="demand")
    assert stribeck.simulate_batch(observer, 0.01, motors=motors).lane_parallel_motors == (motors if KERNEL else 0)
    adapting = replace(table1, controller="velocity", compensation="model",
                       adaptation=stribeck.Adaptation(memory=0.05, speed=5.0))
    assert stribeck.simulate_batch(adapting, 0.01, motors=motors).lane_parallel_motors == (motors if KERNEL else 0)


def test_every_simd_level_gives_the_same_bits(table1):
    """The kernel at each level this CPU has (AVX-512: two registers of eight motors; AVX2: four of
    four) and the scalar group loop: the same traces and metrics to the bit, on groups that take
    the whole-period step, the substeps (a Stribeck plant) and a low-speed extension, with a partial
    last group; BatchResult.simd tells the level that ran."""
    size = stribeck._native.GROUP_SIZE
    motors = 2 * size + 5
    rng = np.random.default_rng(7)
    params = {"motor.inertia": table1.motor.inertia * rng.uniform(0.6, 1.5, motors),
              "friction.coulomb": table1.friction.coulomb * rng.uniform(0.3, 1.5, motors)}
    bump = replace(table1, friction=replace(table1.friction, static=3.0 * table1.friction.coulomb))
    demand = replace(table1, controller="velocity", compensation="model", low_speed="demand")
    tau = scenarios.pulse(table1, 0.05, amplitude=0.01)
    for cfg in (table1, bump, demand):
        runs = {level: stribeck.simulate_batch(cfg, 0.05, params=params, tau_ext=tau, omega_ref=2.0,
                                               simd=level, signals=["omega", "i_ref", "tau_dis_hat"])
                for level in stribeck._native.SIMD_LEVELS}
        assert runs["scalar"].simd == "scalar" and runs["scalar"].lane_parallel_motors == 0
        for level, run in runs.items():
            if level != "scalar":
                assert run.simd == level and run.lane_parallel_motors == motors
            for name in ("omega", "i_ref", "tau_dis_hat"):
                np.testing.assert_array_equal(run.traces[name].view(np.uint64),
                                              runs["scalar"].traces[name].view(np.uint64))
            for name, values in run.metrics.items():
                np.testing.assert_array_equal(values.view(np.uint64), runs["scalar"].metrics[name].view(np.uint64))
    # "auto" is the widest level
    assert stribeck.simulate_batch(table1, 0.01, motors=motors).simd == stribeck._native.SIMD_LEVELS[-1]


def test_an_unknown_or_unavailable_simd_level_names_the_allowed_ones(table1):
    allowed = ", ".join(f"'{level}'" for level in ("auto",) + stribeck._native.SIMD_LEVELS)
    with pytest.raises(ValueError, match=f"simd = \"avx1024\" is not known: must be one of {allowed}"):
        stribeck.simulate_batch(table1, 0.01, motors=3, simd="avx1024")
    missing = [level for level in ("avx2", "avx512") if level not in stribeck._native.SIMD_LEVELS]
    for level in missing:
        with pytest.raises(ValueError, match=f"simd = \"{level}\" is not available on this CPU"):
            stribeck.simulate_batch(table1, 0.01, motors=3, simd=level)
