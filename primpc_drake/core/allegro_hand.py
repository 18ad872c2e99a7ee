"""The Allegro Hand v4 (right) as every layer names it: fingers, joints, joint limits, fingertips.

One copy, free of Drake, MuJoCo and the hardware stack, so the primitives, the scenes and
the drivers agree on it. The order everywhere is the menagerie ``wonik_allegro/right_hand.xml``
actuator order, which is also the CAN bus's finger order (index, middle, ring, thumb):
joint ``j`` of finger ``f`` is entry ``4 f + j``. The limits are that model's position
``ctrlrange`` classes (base, proximal, medial, distal, thumb_*), copied so that a driver
needs neither MuJoCo nor the model files; the tests check them against the built scene.
"""

from __future__ import annotations

import types

FINGERS = ("ff", "mf", "rf", "th")  # index, middle, ring, thumb
JOINTS_PER_FINGER = 4
NUM_JOINTS = len(FINGERS) * JOINTS_PER_FINGER

# The scenes attach the menagerie hand under this prefix; primitive files name joints with it.
HAND_PREFIX = "hand/"
JOINT_NAMES = tuple(f"{finger}a{j}" for finger in FINGERS for j in range(JOINTS_PER_FINGER))
ACTUATORS = tuple(f"{HAND_PREFIX}{name}" for name in JOINT_NAMES)

# (lower, upper) rad of each joint of a finger (ff, mf, rf alike) and of the thumb.
_FINGER_LIMITS_RAD = ((-0.47, 0.47), (-0.196, 1.61), (-0.174, 1.709), (-0.227, 1.618))
_THUMB_LIMITS_RAD = ((0.263, 1.396), (-0.105, 1.163), (-0.189, 1.644), (-0.162, 1.719))
JOINT_LIMITS_RAD = _FINGER_LIMITS_RAD * 3 + _THUMB_LIMITS_RAD
JOINT_LOWER_RAD = tuple(low for low, _ in JOINT_LIMITS_RAD)
JOINT_UPPER_RAD = tuple(high for _, high in JOINT_LIMITS_RAD)
ACTUATOR_LIMITS_RAD = types.MappingProxyType(dict(zip(ACTUATORS, JOINT_LIMITS_RAD, strict=True)))

# Fingertip collision capsules (menagerie classes): radius, and the centre along each tip body's z.
TIP_RADIUS_M = 0.012
TIP_OFFSETS_M = types.MappingProxyType({"ff": 0.019, "mf": 0.019, "rf": 0.019, "th": 0.035})
