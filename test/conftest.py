"""Shared fixtures: the default robot, seeded random samples, and ros_harness's ROS fixtures
(``ros_domain``, ``processes``) for every test module."""

from __future__ import annotations

import numpy as np
import pytest
from ros_harness import processes, ros_domain  # noqa: F401  (fixtures for every module)

from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq

#: The default start configuration of the shipped scenarios.
Q_START = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])


@pytest.fixture(scope="session")
def model() -> WholeBody:
    return WholeBody.from_yaml()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


def random_pose(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """A random unit dual quaternion, translation within ``scale`` m."""
    r = rng.normal(size=4)
    r /= np.linalg.norm(r)
    return dq.dual_quaternion_from_translation_rotation(rng.uniform(-scale, scale, 3), r)


def random_pure(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=8)
    v[0] = v[4] = 0.0
    return v


def pytest_sessionstart(session):
    """Compile the numba kernels (or load them from the cache) before the first test: a node a
    test starts then finds them cached, as on a robot after its first start, instead of
    compiling for half a minute inside the test's time limits (a fresh clone's first run)."""
    from whole_body_control.tools.precompile import precompile

    precompile()


def pytest_collection_modifyitems(items):
    """Mark every test that uses a ROS fixture ``ros``, so ``make test-fast`` can leave them
    out (``-m "not ros and not slow"``); ``make test`` runs everything."""
    for item in items:
        if {"ros_domain", "processes"} & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.ros)
