"""Shared fixtures: plants are built once per session (each build solves an equilibrium)."""

import pytest

from hasctl import HydraulicSuspension, IdealForceSuspension, PassiveSuspension
from hasctl.model.parameters import thesis


@pytest.fixture(scope="session")
def params():
    return thesis()


@pytest.fixture(scope="session")
def hydraulic(params):
    return HydraulicSuspension(params)


@pytest.fixture(scope="session")
def passive(params):
    return PassiveSuspension(params)


@pytest.fixture(scope="session")
def ideal(params):
    return IdealForceSuspension(params)
