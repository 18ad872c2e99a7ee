"""``primpc driver franka``'s loop (``hardware.franka.lcm_driver``) on the fake arm backend:
position commands of drake-franka-driver's ``lcmt_panda_command`` move the arm within the
adapter's rules, other modes are refused, ``lcmt_panda_status`` streams back."""

import itertools
import threading
import time

import numpy as np
import pytest
from drake import lcmt_panda_command, lcmt_panda_status

from primpc_drake.hardware.franka.arm_backend import FakeArmBackend
from primpc_drake.hardware.franka.lcm_driver import FrankaLcmDriver, FrankaLcmDriverConfig
from primpc_drake.hardware.transport.lcm_udp import LcmUdp

_PORTS = itertools.count(7900)


def _command(q, utime, mode=1):
    msg = lcmt_panda_command()
    msg.utime, msg.control_mode_expected = utime, mode
    msg.num_joint_position, msg.joint_position = len(q), [float(v) for v in q]
    msg.num_joint_velocity, msg.joint_velocity, msg.num_joint_torque, msg.joint_torque = 0, [], 0, []
    return msg.encode()


@pytest.mark.timeout(30)
def test_position_commands_reach_the_arm_and_status_streams_back():
    url = f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"
    backend = FakeArmBackend()
    q0 = backend.q_rad.copy()
    driver = FrankaLcmDriver(FrankaLcmDriverConfig(backend="fake", lcm_url=url, duration_s=1.0), backend)
    report, status = {}, []
    thread = threading.Thread(target=lambda: report.update(driver.run()))
    with LcmUdp(url) as lcm:
        lcm.subscribe("PANDA_STATUS", lambda ch, data: status.append(lcmt_panda_status.decode(data)))
        thread.start()
        time.sleep(0.1)
        target = q0 + 0.05
        for i in range(20):
            lcm.publish("PANDA_COMMAND", _command(target, 1000 + i))
            lcm.handle(0.01)
        lcm.publish("PANDA_COMMAND", _command(target, 2000, mode=4))  # torque mode: refused
        lcm.publish("PANDA_COMMAND", _command(q0 + 1.0, 3000))  # a 1 rad jump: the adapter refuses
        while thread.is_alive():
            lcm.handle(0.01)
        thread.join()
    assert report["outcome"] == "stopped" and report["commands_accepted"] == 20
    assert report["refusals"] == {"not_position_mode_7_joints": 1, "adapter": 1}
    assert np.allclose(backend.joint_targets[-1], target) and not backend.connected
    last = status[-1]
    assert len(status) > 20 and last.num_joints == 7 and last.control_mode == 1 and last.robot_mode == 2
    assert np.allclose(last.joint_position, target) and np.allclose(last.joint_position_desired, target)
    assert last.control_command_success_rate == pytest.approx(20 / 22)


def test_config_errors_name_the_field():
    for field, value in (("backend", "ros"), ("lcm_url", "x"), ("status_period_s", 0.0)):
        with pytest.raises(ValueError, match=f"FrankaLcmDriverConfig.{field}"):
            FrankaLcmDriverConfig(**{field: value})
