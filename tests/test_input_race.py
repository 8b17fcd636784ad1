"""Inputs are owned for the run (issue 11, finding 8).

The loops run with the GIL released, so another Python thread can write
into an input array meanwhile. Before, the arrays were read in place: a NaN
written after the finite check reached ``r.omega``. Now every input series
(and every per-motor parameter array) is copied before the GIL is released,
so the result equals a clean run bit for bit.
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

import stribeck


def raced(run, array: np.ndarray, attempts: int = 5):
    """``run()`` while another thread writes NaN over ``array`` once the run is under way.

    The writer waits 50 ms, far less than the run (about half a second of work), and far
    more than the copy at its start; a write that lands before the finite check
    raises ValueError instead, and the attempt is repeated with a fresh array.
    """
    clean = array.copy()
    for _ in range(attempts):
        array[:] = clean
        writer = threading.Timer(0.05, lambda: array.fill(np.nan))
        writer.start()
        try:
            return run()
        except ValueError as e:
            assert "must be finite" in str(e)
        finally:
            writer.join()
    pytest.fail("the writer always came before the run started")


@pytest.fixture
def slow(table1):
    """Table I with a current lag and 10000 plant substeps per period, which the lag's plant
    takes one by one: 0.25 s of simulated time is about half a second of work."""
    return replace(table1, substeps=10_000, motor=replace(table1.motor, electrical="lag"))


def test_a_thread_writing_nan_into_tau_ext_cannot_change_simulate(slow):
    push = stribeck.scenarios.pulse(slow, 0.25, amplitude=0.01, start=0.01, width=0.1)
    clean = stribeck.simulate(slow, 0.25, tau_ext=push.copy())
    r = raced(lambda: stribeck.simulate(slow, 0.25, tau_ext=push), push)
    assert np.isnan(push).all()  # the writer did write
    assert np.isfinite(r.omega).all()
    for name in ("omega", "theta", "tau_ext", "tau_ext_hat"):
        assert np.array_equal(getattr(r, name), getattr(clean, name)), name


def test_a_thread_writing_nan_into_inputs_and_params_cannot_change_a_batch(slow):
    inertia = slow.motor.inertia * np.linspace(0.9, 1.1, 4)
    reference = np.linspace(0.0, 5.0, slow.steps(0.05))
    # the lane kernel takes the lag's plant, 10000 substeps a period
    cfg = replace(slow, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05))
    signals = ["omega", "i_ref", "omega_ref"]
    clean = stribeck.simulate_batch(cfg, 0.05, params={"motor.inertia": inertia.copy()},
                                    omega_ref=reference.copy(), signals=signals, threads=1)
    assert np.abs(clean.omega[:, -1]).min() > 1.0  # the rotors move
    r = raced(lambda: stribeck.simulate_batch(cfg, 0.05, params={"motor.inertia": inertia},
                                              omega_ref=reference, signals=signals, threads=1), reference)
    assert np.isnan(reference).all()
    for name in signals:
        assert np.array_equal(r.traces[name], clean.traces[name]), name
