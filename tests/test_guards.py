"""Resource guards and clear errors (issue 11, findings 3 and 10).

One memory estimate, shared by simulate, simulate_batch and observe, raises
MemoryError before anything is allocated; step counts, thread counts and
integers too large for the extension get a ValueError that names them; the
stepped controller refuses what is not a real number.
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

import stribeck

PB = 2**50


def test_simulate_refuses_a_run_larger_than_any_memory(table1):
    # 1e9 s at ts = 1e-4: 1e13 periods x 21 arrays x 8 bytes = 1.5 PiB. Before
    # the guard, a smaller 1e5 s (156 GiB) was simply attempted and the OOM
    # killer ended the process; here the estimate names the duration.
    with pytest.raises(MemoryError, match=r"simulate needs 1\.5 PiB \(duration = 1000000000\.0 s is "
                                          r"10000000000000 steps x 21 arrays x 8 bytes\)"):
        stribeck.simulate(table1, 1e9)


@pytest.mark.parametrize("cap", ["10MiB", "1e7", "10 MB"])
def test_the_cap_comes_from_the_environment(table1, monkeypatch, cap):
    monkeypatch.setenv("STRIBECK_MEMORY_LIMIT", cap)
    # 3e5 periods x 21 arrays x 8 bytes = 50.4 MB > 10 MiB or 10 MB
    with pytest.raises(MemoryError, match=r"needs 48\.1 MiB .* is allowed \(STRIBECK_MEMORY_LIMIT\)"):
        stribeck.simulate(table1, 30.0)
    assert len(stribeck.simulate(table1, 0.1)) == 1000  # 168 kB fits
    with pytest.raises(MemoryError, match=r"observe needs .*signals of 300000 samples x 6 arrays"):
        stribeck.observe(table1, np.zeros(300_000), np.zeros(300_000))
    with pytest.raises(MemoryError, match=r"record='full' needs .*\(40 motors x 10000 steps x 20 signals"):
        stribeck.simulate_batch(table1, 1.0, motors=40)


def test_a_cap_that_is_not_a_size_is_named(table1, monkeypatch):
    monkeypatch.setenv("STRIBECK_MEMORY_LIMIT", "lots")
    with pytest.raises(ValueError, match=r"STRIBECK_MEMORY_LIMIT = 'lots' is not a size"):
        stribeck.simulate(table1, 0.01)


def test_metrics_batches_are_sized_per_motor(table1):
    with pytest.raises(MemoryError) as info:
        stribeck.simulate_batch(table1, 0.1, motors=2**64, record="metrics")
    message = str(info.value)
    assert "record='metrics'" in message and "record='full'" not in message
    assert f"motors = {2**64}: {2**64} motors x 9 values x 8 bytes" in message
    # 2**64 * 72 bytes
    assert re.search(r"needs 1152\.0 EiB", message)


@pytest.mark.parametrize(
    "changes, duration, match",
    [
        ({}, 1e300, r"duration = 1e\+300 s at ts = 0\.0001 s is out of range: 1e\+304 control periods.*2\*\*53"),
        ({"ts": 1e-300}, 1.0, r"duration = 1\.0 s at ts = 1e-300 s is out of range: 1e\+300 control periods"),
        ({"ts": 5e-324}, 1.0, r"ts = 5e-324 s is out of range: inf control periods"),
    ],
)
def test_step_counts_beyond_2_to_the_53_are_named(table1, changes, duration, match):
    cfg = replace(table1, **changes)
    for run in (lambda: stribeck.simulate(cfg, duration),
                lambda: stribeck.simulate_batch(cfg, duration, motors=2, record="metrics")):
        with pytest.raises(ValueError, match=match):
            run()


def test_thread_counts_are_bounded(table1):
    for threads in (2**64, 1025, 0):
        with pytest.raises(ValueError, match=rf"threads = {threads} is out of range: must be an integer in \[1, 1024\]"):
            stribeck.simulate_batch(table1, 0.01, motors=2, threads=threads)


@pytest.mark.parametrize(
    "where, field, value, match",
    [
        ("sensor", "counts_per_revolution", 2**32 + 5,
         r"sensor\.counts_per_revolution = 4294967301 is out of range: must be an integer in \[0, 4294967295\]"),
        ("", "substeps", 2**40, r"substeps = 1099511627776 is out of range: must be an integer in \[1, 10000\]"),
    ],
)
def test_integers_too_large_for_the_extension_are_named(table1, where, field, value, match):
    cfg = replace(table1, **{where: replace(getattr(table1, where), **{field: value})}) if where else \
        replace(table1, **{field: value})
    with pytest.raises(ValueError, match=match):
        stribeck.simulate(cfg, 0.01)
    with pytest.raises(ValueError, match=match):
        stribeck.validate(cfg)


@pytest.mark.parametrize(
    "value, error, match",
    [
        ("abc", TypeError, r"omega must be a real number, got str"),
        ("1", TypeError, r"omega must be a real number, got str"),
        (None, TypeError, r"omega must be a real number, got NoneType"),
        (True, TypeError, r"omega must be a real number, got bool"),
        (10**400, ValueError, r"omega \(an integer of 401 digits\) is out of range: must be within the float range"),
    ],
)
def test_controller_step_names_omega(table1, value, error, match):
    ctl = stribeck.Controller(replace(table1, controller="velocity"))
    with pytest.raises(error, match=match):
        ctl.step(value)
    with pytest.raises(error, match=match.replace("omega", "omega_ref", 1)):
        ctl.step(0.0, omega_ref=value)


def test_controller_step_takes_every_real_number_alike(table1):
    cfg = replace(table1, controller="velocity", compensation="none", velocity_pid=stribeck.Pid(kp=0.01))
    steps = []
    for omega in (3, 3.0, np.float32(3.0), np.int64(3), np.float64(3.0)):
        ctl = stribeck.Controller(cfg)
        steps.append(ctl.step(omega, omega_ref=10))
    assert all(s == steps[0] for s in steps)
    assert steps[0].current == pytest.approx(0.01 * (10 - 3))  # kp * (omega_ref - omega)
