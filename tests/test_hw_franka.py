"""Franka adapter against a fake backend: validation, clamps, step limits, faults."""

import math

import numpy as np
import pytest

from primpc_drake.hardware.allegro.driver_status import DriverState
from primpc_drake.hardware.franka.adapter import PANDA_LOWER_RAD, PANDA_UPPER_RAD, FrankaAdapter, FrankaConfig
from primpc_drake.hardware.franka.arm_backend import FakeArmBackend


def _adapter(mode: str) -> tuple[FrankaAdapter, FakeArmBackend]:
    backend = FakeArmBackend()
    adapter = FrankaAdapter(FrankaConfig(mode=mode), backend=backend)
    adapter.start()
    return adapter, backend


def test_joint_targets_are_forwarded_and_clamped():
    adapter, backend = _adapter("joint")
    assert adapter.status().state is DriverState.HOLDING and backend.connected
    q = backend.q_rad + 0.1
    assert adapter.set_joint_targets(q, 0.0)
    np.testing.assert_allclose(backend.joint_targets[-1], q)
    assert adapter.status().state is DriverState.OK
    backend.q_rad = np.array(PANDA_UPPER_RAD) - 0.06
    assert adapter.set_joint_targets(np.array(PANDA_UPPER_RAD) + 0.01, 0.1)
    np.testing.assert_allclose(backend.joint_targets[-1], np.array(PANDA_UPPER_RAD) - 0.05)
    assert adapter.targets_clamped == 1
    adapter.stop()
    assert backend.stopped and not backend.connected


def test_bad_joint_targets_are_rejected():
    adapter, backend = _adapter("joint")
    q = backend.q_rad.copy()
    for bad_q, t in ((np.full(7, np.nan), 0.0), (q, float("inf")), (q + 0.5, 0.0)):
        assert not adapter.set_joint_targets(bad_q, t)
    assert adapter.set_joint_targets(q, 1.0)
    assert not adapter.set_joint_targets(q, 0.5)  # out of order
    assert adapter.targets_rejected == 4 and len(backend.joint_targets) == 1
    with pytest.raises(ValueError):
        adapter.set_joint_targets(np.zeros(6), 2.0)
    with pytest.raises(ValueError):
        adapter.set_ee_target(np.zeros(3), np.array([1.0, 0, 0, 0]), 2.0)  # wrong mode


def test_ee_targets_normalised_clamped_and_step_limited():
    adapter, backend = _adapter("ee")
    pos = backend.ee_pos_m + np.array([0.02, 0.0, 0.0])
    assert adapter.set_ee_target(pos, 2.0 * backend.ee_quat_wxyz, 0.0)
    sent_pos, sent_quat = backend.ee_targets[-1]
    np.testing.assert_allclose(sent_pos, pos)
    np.testing.assert_allclose(np.linalg.norm(sent_quat), 1.0)
    assert not adapter.set_ee_target(pos + np.array([0.5, 0, 0]), backend.ee_quat_wxyz, 0.1)  # 0.5 m jump
    half_turn = np.array([math.cos(0.5), 0.0, 0.0, math.sin(0.5)])  # 1 rad about z
    assert not adapter.set_ee_target(pos, half_turn, 0.2)
    backend.ee_pos_m = np.array([0.5, 0.0, 0.06])
    assert adapter.set_ee_target(np.array([0.5, 0.0, 0.0]), backend.ee_quat_wxyz, 0.3)  # below the table
    np.testing.assert_allclose(backend.ee_targets[-1][0], [0.5, 0.0, 0.05])
    assert not adapter.set_ee_target(pos, np.zeros(4), 0.4)
    pose = adapter.latest_ee_pose()
    assert pose is not None and pose[0].shape == (3,)


def test_backend_error_faults_and_stops():
    adapter, backend = _adapter("joint")
    backend.fail_with = RuntimeError("reflex: joint velocity limit")
    assert not adapter.set_joint_targets(backend.q_rad, 0.0)
    status = adapter.status()
    assert status.state is DriverState.FAULTED and "joint velocity limit" in status.message
    assert backend.stopped
    assert not adapter.set_joint_targets(backend.q_rad, 1.0)  # latched
    assert adapter.latest_joint_positions() is not None  # state still readable


def test_franky_is_optional():
    try:
        import franky  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r"primpc-drake\[franka\]"):
            FrankaAdapter(FrankaConfig())
    else:
        pytest.skip("franky installed; the optional-import error path is not reachable")


def test_config_validation():
    with pytest.raises(ValueError):
        FrankaConfig(mode="torque")
    with pytest.raises(ValueError):
        FrankaConfig(workspace_min_m=(1.0, 0.0, 0.0), workspace_max_m=(0.5, 1.0, 1.0))
    assert np.all(np.array(PANDA_LOWER_RAD) < np.array(PANDA_UPPER_RAD))
