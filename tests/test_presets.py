"""The Python presets and their Rust twins (``stribeck_core::presets``) are the same numbers.

Each preset is written once per language; these tests compare them bit for bit, after the
Python defaults are resolved as a run resolves them.
"""

from dataclasses import replace

import stribeck
from stribeck import _native


def test_table1_is_the_same_in_python_and_rust():
    assert _native.table1_differences(stribeck.paper_table1()) == []


def test_a_changed_value_is_named():
    cfg = stribeck.paper_table1()
    out = _native.table1_differences(replace(cfg, motor=replace(cfg.motor, inertia=9.2e-5)))
    # the observer's nominal inertia follows the motor's (Observer.nominal_inertia=None)
    assert [line.split(":")[0] for line in out] == ["motor", "observer"]
    assert all("Python" in line and "9.2e-5" in line.split("Rust")[0] for line in out)
    out = _native.table1_differences(replace(cfg, observer=replace(cfg.observer, reaction_cutoff=100.0)))
    assert [line.split(":")[0] for line in out] == ["observer.reaction_cutoff"]
    out = _native.table1_differences(replace(cfg, ts=2e-4, controller="velocity"))
    assert [line.split(":")[0] for line in out] == ["ts", "controller"]
