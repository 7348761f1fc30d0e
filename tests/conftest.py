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


@pytest.fixture(scope="session")
def shared_report(tmp_path_factory):
    """One report for the report tests and the browser tests (tens of closed-loop runs and a fault study per
    design): a fixed gain, the H-infinity cascade (its loop-shape page), skyhook and a preview MPC (the widest
    tables), with the identification page.  Both modules are in the ``report`` xdist group, so one worker
    builds it once."""
    from hasctl.cli import main

    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--designs", "lqr,hinf-ls,skyhook,mpc-preview", "--params", "upgraded", "--out",
                 str(out)]) == 0
    return out


def pytest_collection_modifyitems(items):
    """The tests on the shared report run on one xdist worker (``--dist loadgroup``), which builds it once; they
    are collected first, so that the group (minutes of work for one worker) starts with the run and the other
    worker takes the rest, rather than the group starting last and running alone."""
    grouped = [it for it in items if "shared_report" in getattr(it, "fixturenames", ())]
    for item in grouped:
        item.add_marker(pytest.mark.xdist_group("report"))
    items[:] = grouped + [it for it in items if it not in grouped]
