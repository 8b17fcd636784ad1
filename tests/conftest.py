import dataclasses

import pytest

import stribeck


@pytest.fixture
def table1() -> stribeck.Config:
    """The paper's Table I motor in torque mode with DOB+RTOB compensation."""
    return stribeck.paper_table1()


def replace(obj, **changes):
    return dataclasses.replace(obj, **changes)
