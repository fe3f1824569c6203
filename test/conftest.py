"""Shared fixtures: one NAO model for the whole session (building it is cheap but not free), a
seeded generator, the still stance of the physics tests, and the short walk computed offline
(``wpg generate``'s pipeline) that the online and suite equivalence tests compare with.

Helpers that tests import are the package ``wpg_testing`` (test/wpg_testing/): test/ is on the
import path through pytest's ``pythonpath`` setting in pyproject.toml."""

import numpy as np
import pytest

from wpg_core.model import NaoModel


@pytest.fixture(scope="session")
def nao() -> NaoModel:
    return NaoModel()


@pytest.fixture(scope="session")
def params():
    """params/pattern.yaml (a frozen dataclass: shared)."""
    from wpg_core.config import load_pattern_params

    return load_pattern_params(None)


@pytest.fixture(scope="session")
def cfg():
    """params/planner.yaml (a frozen dataclass: shared)."""
    from wpg_core.planner.config import load_planner_config

    return load_planner_config()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20111)


@pytest.fixture(scope="session")
def stance_q(nao):
    """The still initial stance (CoM at 0.27 m): core/test_physics, ros/test_physics_hal."""
    from wpg_core.footsteps import initial_stance
    from wpg_core.ik import initial_configuration

    feet = {s: f.se3() for s, f in initial_stance().items()}
    return initial_configuration(nao, 0.27, feet)


@pytest.fixture(scope="session")
def offline(nao):
    """PatternGenerator.generate on wpg_testing.walks.SHORT: core/test_online_equivalence,
    suite/test_equivalence."""
    from wpg_core.config import load_pattern_params
    from wpg_core.pattern import PatternGenerator
    from wpg_testing.walks import SHORT, short_table

    gen = PatternGenerator(nao, load_pattern_params())
    return gen.generate(short_table(SHORT))
