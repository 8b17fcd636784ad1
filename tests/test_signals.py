"""The recorded-signal table (owned by the core) and recording a subset of it.

Oracle: a run recording every signal. A subset must hold exactly the asked
signals, each bit for bit the array of the full run, for every precision and
for simulate_batch (the lane-parallel kernel and the scalar group loop).
"""

import pickle
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stribeck
from stribeck import _native, batch, scenarios

SIGNALS = _native.SIGNALS
DURATION = 0.1037  # 1037 steps: not a whole number of the recorder's blocks


def _bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


def _loop(table1):
    """A velocity loop with noise and a pulse: every signal moves."""
    cfg = replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05, ki=0.5, kd=1e-4,
                                                                           derivative_filter=1e-3),
                  sensor=replace(table1.sensor, velocity_noise=0.01, current_noise=0.001, seed=3))
    inputs = dict(omega_ref=scenarios.step(cfg, DURATION, amplitude=20.0, start=0.01),
                  tau_ext=scenarios.pulse(cfg, DURATION, amplitude=0.005, start=0.05, width=0.02))
    return cfg, inputs


def test_the_table_is_the_cores_everywhere(table1):
    assert isinstance(SIGNALS, tuple) and all(isinstance(s, str) for s in SIGNALS)
    assert len(set(SIGNALS)) == len(SIGNALS) == 20
    assert SIGNALS[0] == "theta" and SIGNALS[-1] == "z"
    assert batch.SIGNALS == SIGNALS
    # the array attributes of SimulationResult, in order
    arrays = tuple(f.name for f in fields(stribeck.SimulationResult) if f.name not in
                   ("t", "config", "precision", "loop_seconds"))
    assert arrays == SIGNALS
    r = stribeck.simulate(table1, 0.01)
    assert r.signals == SIGNALS
    assert set(_native.simulate(table1, 10, 0.0, 0.0, 0.0, 0.0, 0.0)) == set(SIGNALS) | {"loop_seconds"}


@pytest.mark.parametrize("precision", ["f64", "f32", "q"])
def test_a_subset_is_bit_identical_to_the_same_signals_of_a_full_run(table1, precision):
    cfg, inputs = _loop(table1)
    full = stribeck.simulate(cfg, DURATION, precision=precision, **inputs)
    for subset in (["omega"], ["z", "theta", "tau_ext", "coulomb_hat"], list(reversed(SIGNALS)), ["i_ref", "p", "d"]):
        part = stribeck.simulate(cfg, DURATION, precision=precision, signals=subset, **inputs)
        assert part.signals == tuple(s for s in SIGNALS if s in subset)
        for name in subset:
            np.testing.assert_array_equal(_bits(getattr(part, name)), _bits(getattr(full, name)), err_msg=name)
        np.testing.assert_array_equal(part.t, full.t)
        assert len(part) == len(full) == 1037


def test_no_signal_records_only_the_time_grid(table1):
    r = stribeck.simulate(table1, 0.01, signals=[])
    assert r.signals == () and len(r) == 100 and r.precision == "f64"
    with pytest.raises(AttributeError, match=r"'omega' was not recorded.*signals=\[\.\.\., 'omega'\]"):
        r.omega
    assert "omega" not in repr(r) and "t=array" in repr(r)


def test_a_missing_signal_fails_clearly_and_others_as_usual(table1):
    r = stribeck.simulate(table1, 0.01, signals=("omega", "i_ref"))
    with pytest.raises(AttributeError, match=r"'theta' was not recorded: this run kept signals=\['omega', 'i_ref'\]"):
        r.theta
    assert not hasattr(r, "tau_ext_hat")
    with pytest.raises(AttributeError, match="has no attribute 'nonsense'"):
        r.nonsense
    # pickling keeps what was recorded, and only that
    back = pickle.loads(pickle.dumps(r))
    assert back.signals == r.signals
    np.testing.assert_array_equal(back.omega, r.omega)


def test_plots_that_need_a_missing_signal_fail_before_drawing(table1):
    from stribeck import plot

    r = stribeck.simulate(table1, 0.01, signals=["omega", "tau_ext"])
    fig, _ = plot.traces(r, ("omega", "tau_ext"))
    assert len(fig.axes) == 2
    with pytest.raises(AttributeError, match="'i_ref' was not recorded"):
        plot.traces({"a": r}, ("omega", "i_ref"))
    with pytest.raises(AttributeError, match="'tau_fric' was not recorded"):
        plot.observers(r)


@pytest.mark.parametrize("call", ["simulate", "simulate_batch"])
def test_bad_signals(table1, call):
    run = getattr(stribeck, call)
    kw = {"motors": 2} if call == "simulate_batch" else {}
    with pytest.raises(ValueError, match="unknown signal 'omgea': must be among theta, omega, .*, z"):
        run(table1, 0.01, signals=["omega", "omgea"], **kw)
    with pytest.raises(TypeError, match="sequence of signal names, got a str"):
        run(table1, 0.01, signals="omega", **kw)
    with pytest.raises(TypeError, match="signal names"):
        run(table1, 0.01, signals=["omega", 3], **kw)
    with pytest.raises(TypeError, match="sequence of signal names"):
        run(table1, 0.01, signals=5, **kw)


def test_repeated_names_record_once(table1):
    r = stribeck.simulate(table1, 0.01, signals=["omega", "omega", "theta"])
    assert r.signals == ("theta", "omega")


def test_the_native_call_checks_names_itself(table1):
    with pytest.raises(ValueError, match='signal "omgea" is not known: must be one of theta, omega'):
        _native.simulate(table1, 10, 0.0, 0.0, 0.0, 0.0, 0.0, "f64", ["omgea"])
    with pytest.raises(ValueError, match="twice"):
        _native.simulate(table1, 10, 0.0, 0.0, 0.0, 0.0, 0.0, "f64", ["omega", "omega"])
    out = _native.simulate(table1, 10, 0.0, 0.0, 0.0, 0.0, 0.0, "f64", ["z", "omega"])
    assert set(out) == {"z", "omega", "loop_seconds"}


def test_the_memory_check_counts_only_the_recorded_signals(table1, monkeypatch):
    # 1e5 steps: all 20 signals + the time grid are 16.8 MB; two signals and the grid 2.4 MB
    monkeypatch.setenv("STRIBECK_MEMORY_LIMIT", "4MB")
    with pytest.raises(MemoryError, match=r"100000 steps x 21 arrays x 8 bytes.*signals=\[\.\.\.\]"):
        stribeck.simulate(table1, 10.0)
    r = stribeck.simulate(table1, 10.0, signals=["omega", "i_ref"])
    assert r.signals == ("omega", "i_ref") and len(r) == 100_000


@pytest.mark.parametrize("precision, motors", [("f64", 19), ("f32", 19), ("q", 3)])
def test_batch_subsets_are_bit_identical_to_a_full_batch(table1, precision, motors):
    """f64 in the common case runs the lane-parallel kernel (19 motors: a full group and
    a part one); f32 and Q7.24 the scalar group loop."""
    cfg, inputs = _loop(table1)
    cfg = replace(cfg, sensor=replace(cfg.sensor, velocity_noise=0.0, current_noise=0.0))  # kernel: exact sensor
    params = {"motor.inertia": np.linspace(7e-5, 1.2e-4, motors)}
    full = stribeck.simulate_batch(cfg, DURATION, params=params, precision=precision, **inputs)
    subset = ["coulomb_hat", "tau_ext", "omega", "z", "theta_meas", "p", "omega_ref", "tau_fric"]
    part = stribeck.simulate_batch(cfg, DURATION, params=params, precision=precision, signals=subset, **inputs)
    assert set(part.traces) == set(subset)
    for name in subset:
        np.testing.assert_array_equal(_bits(part.traces[name]), _bits(full.traces[name]), err_msg=name)
    # and motor m's row is simulate() of its own config (the last motor of the part group)
    one = stribeck.simulate(replace(cfg, motor=replace(cfg.motor, inertia=float(params["motor.inertia"][-1]))),
                            DURATION, precision=precision, signals=subset, **inputs)
    for name in subset:
        np.testing.assert_array_equal(_bits(part.traces[name][-1]), _bits(getattr(one, name)), err_msg=name)


@settings(max_examples=25, deadline=None)
@given(subset=st.lists(st.sampled_from(SIGNALS), unique=True, max_size=len(SIGNALS)),
       precision=st.sampled_from(["f64", "f32", "q"]), steps=st.integers(1, 300))
def test_any_subset_records_exactly_those_signals(subset, precision, steps):
    cfg, inputs = _loop(stribeck.paper_table1())
    duration = steps * cfg.ts
    inputs = {k: v[:steps] for k, v in inputs.items()}
    full = stribeck.simulate(cfg, duration, precision=precision, **inputs)
    part = stribeck.simulate(cfg, duration, precision=precision, signals=subset, **inputs)
    assert set(part.signals) == set(subset)
    for name in subset:
        np.testing.assert_array_equal(_bits(getattr(part, name)), _bits(getattr(full, name)), err_msg=name)
    for name in set(SIGNALS) - set(subset):
        assert not hasattr(part, name)
