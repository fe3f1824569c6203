"""The zmp_estimator's measured ZMP: FSR readings + measured joints + base pose ->
eqs. 2.112-2.115."""

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.ik import initial_configuration
from wpg_core.zmp_streams import MeasuredZmp

FEET = {"right": pin.SE3(np.eye(3), np.zeros(3)), "left": pin.SE3(np.eye(3), np.array([0, 0.1, 0]))}


@pytest.fixture(scope="module")
def stance(nao):
    return initial_configuration(nao, 0.25, FEET)


def test_waits_for_all_three_parts_of_a_stamp(nao, stance):
    m = MeasuredZmp(nao, 0.0)
    assert m.add(10, fsr=np.ones(8)) is None
    assert m.add(10, joints=stance[7:]) is None
    assert m.add(20, base=stance[:7]) is None  # another stamp: still incomplete
    assert m.add(10, base=stance[:7]) is not None


def test_equal_right_foot_forces_give_the_centroid_of_its_sensors(nao, stance):
    # Only the right foot loaded, 5 N on each FSR: the ZMP is the mean of the 4 right FSR
    # positions, moved into world by the right sole pose (here the identity, to ~1e-4 m):
    # x = (0.07025 + 0.07025 - 0.03025 - 0.02965) / 4 = 0.020150,
    # y = (0.0231 - 0.0299 + 0.0191 - 0.0299) / 4 = -0.004400.
    m = MeasuredZmp(nao, 0.0)
    fsr = np.array([0, 0, 0, 0, 5.0, 5.0, 5.0, 5.0])
    m.add(0, fsr=fsr, joints=stance[7:])
    zmp, load = m.add(0, base=stance[:7])
    assert load == pytest.approx(20.0)
    np.testing.assert_allclose(zmp, [0.020150, -0.004400], atol=2e-4)


def test_weight_split_between_the_feet(nao, stance):
    # 3/4 of the load on the left foot's front sensors, 1/4 on the right's rear ones:
    # left front pair centroid (0.07025, 0.1 + (0.0299 - 0.0231) / 2 = 0.1034),
    # right rear pair centroid:
    # ((-0.03025 - 0.02965) / 2 = -0.02995, (0.0191 - 0.0299) / 2 = -0.0054)
    # ZMP = 0.75 * left + 0.25 * right (eqs. 2.114-2.115).
    m = MeasuredZmp(nao, 0.0)
    fsr = np.array([7.5, 7.5, 0, 0, 0, 0, 2.5, 2.5])
    zmp, load = m.add(5, fsr=fsr, joints=stance[7:], base=stance[:7])
    expected = 0.75 * np.array([0.07025, 0.1034]) + 0.25 * np.array([-0.02995, -0.0054])
    np.testing.assert_allclose(zmp, expected, atol=2e-4)
    assert load == pytest.approx(20.0)


def test_no_load_is_an_error(nao, stance):
    m = MeasuredZmp(nao, 0.0)
    m.add(1, fsr=np.zeros(8), joints=stance[7:])
    with pytest.raises(ValueError):
        m.add(1, base=stance[:7])
