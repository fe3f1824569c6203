"""The short walk of the equivalence tests (core/test_online_equivalence, suite/test_equivalence):
the seed's forward table, first three steps (bags/footsteps_short.mcap walks these)."""

import numpy as np

from wpg_core.footsteps import FootstepTable

LANDMARK = np.array([1.0, 1.0, 0.5])
SHORT = np.array([[0.0, 0.1125, 0.0], [0.05, -0.1125, 0.0], [0.05, 0.1125, 0.0]])


def short_table(steps) -> FootstepTable:
    return FootstepTable(
        steps=np.asarray(steps, float), landmark=LANDMARK, overrides={}, source="test"
    )
