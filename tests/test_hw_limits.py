"""Driver limit tables against the menagerie model and the public Wonik values."""

import numpy as np
import pytest

from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD, PWM_LIMIT, TORQUE_LIMIT_NM
from primpc_drake.scenes.hand_scene import HAND_PREFIX, HandSceneConfig, build_hand_model


def test_joint_limits_match_the_menagerie_hand():
    model = build_hand_model(HandSceneConfig())
    names = [model.actuator(i).name for i in range(model.nu)]
    expected = [f"{HAND_PREFIX}{f}a{j}" for f in ("ff", "mf", "rf", "th") for j in range(4)]
    assert names[:16] == expected  # driver order = menagerie actuator order
    ctrlrange = model.actuator_ctrlrange[:16]
    np.testing.assert_allclose(ctrlrange[:, 0], JOINT_LOWER_RAD, atol=1e-9)
    np.testing.assert_allclose(ctrlrange[:, 1], JOINT_UPPER_RAD, atol=1e-9)


def test_torque_limits_equal_wonik_ros2_torque_limits_yaml():
    # v4/description/config/torque_limits.yaml: fingers 0.312 0.562 0.375 0.237, thumb 0.438 0.338 0.225 0.225
    finger = [0.312, 0.562, 0.375, 0.237]
    thumb = [0.438, 0.338, 0.225, 0.225]
    np.testing.assert_allclose(TORQUE_LIMIT_NM, finger * 3 + thumb, atol=6e-4)
    assert PWM_LIMIT.tolist() == [375, 675, 450, 285] * 3 + [525, 405, 270, 270]
    assert PWM_LIMIT.dtype == np.int16 and np.all(PWM_LIMIT <= 1200)


@pytest.mark.parametrize("joint", range(16))
def test_limits_are_ordered(joint):
    assert JOINT_LOWER_RAD[joint] < JOINT_UPPER_RAD[joint]
