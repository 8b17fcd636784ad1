from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stribeck
from stribeck import scenarios


def test_pulse_carries_its_exact_impulse(table1):
    p = scenarios.pulse(table1, 1.0, amplitude=0.01, start=0.1, width=0.1)
    assert p.shape == (table1.steps(1.0),)
    assert np.sum(p) * table1.ts == pytest.approx(0.001, rel=1e-12)
    assert p[int(round(0.1 / table1.ts)) - 1] == 0.0 and p[int(round(0.1 / table1.ts))] == 0.01


@settings(max_examples=40, deadline=None)
@given(count=st.integers(1, 5), period=st.floats(0.2, 1.0), width=st.floats(0.001, 0.2))
def test_alternating_train_has_zero_net_impulse(count, period, width):
    cfg = stribeck.paper_table1()
    width = min(width, period)
    p = scenarios.pulse_train(cfg, 6.0, amplitude=0.01, start=0.1, width=width, period=period, count=count)
    expected = 0.0 if count % 2 == 0 else 0.01 * round(width / cfg.ts) * cfg.ts
    assert np.sum(p) * cfg.ts == pytest.approx(expected, abs=1e-12)


def test_step_ramp_sine(table1):
    cfg = replace(table1, ts=1e-3)
    s = scenarios.step(cfg, 1.0, amplitude=2.0, start=0.5)
    assert s[499] == 0.0 and s[500] == 2.0
    r = scenarios.ramp(cfg, 1.0, slope=3.0, start=0.2, stop=0.6)
    assert r[200] == 0.0 and r[400] == pytest.approx(0.6) and r[-1] == pytest.approx(1.2)
    w = scenarios.sine(cfg, 1.0, amplitude=1.5, frequency=2.0)
    np.testing.assert_allclose(w, 1.5 * np.sin(2 * np.pi * 2.0 * np.arange(1000) * 1e-3))
    with pytest.raises(ValueError, match=r"frequency = 600(\.0)? .*Nyquist"):
        scenarios.sine(cfg, 1.0, frequency=600.0)
    with pytest.raises(ValueError, match=r"width = 0(\.0)? .*> 0"):
        scenarios.pulse(cfg, 1.0, width=0.0)
