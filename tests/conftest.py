"""Session fixtures: the compiled kernels are compiled (or loaded from numba's cache) once."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from cable_yaw import IntegratorConfig, Plant, PlantConfig

# Property tests draw the same examples on every run: a CI result is reproducible.
settings.register_profile("cable-yaw", derandomize=True, deadline=None)
settings.load_profile("cable-yaw")


@pytest.fixture(scope="session")
def plant() -> Plant:
    """The default plant (Table 3, Model A, RKMK4 at 500 Hz), its kernels compiled."""
    p = Plant()
    p.simulate(p.hover_state(), p.hover_rotor_thrusts(), t_end=0.004)
    return p


@pytest.fixture(scope="session")
def make_plant(plant):
    """Build a plant from PlantConfig/IntegratorConfig keyword changes, e.g.
    ``make_plant(plant={"model": "paper_rigid_coupled"}, integrator={"step": 1e-4})``."""

    def _make(plant: dict | None = None, integrator: dict | None = None) -> Plant:
        return Plant(PlantConfig(**(plant or {})), IntegratorConfig(**(integrator or {})))

    return _make


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)
