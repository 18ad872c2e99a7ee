"""The motion-capture process (``primpc driver mocap``): poses out as ``lcmt_viewer_draw``
on ``OBJECT_POSE``, into the controller's ``object_pose`` port through
``ObjectPoseReceiver``; driver configs from YAML with flags over them."""

import argparse
import itertools
import os
import threading

import numpy as np
import pytest
from drake import lcmt_viewer_draw
from pydrake.systems.analysis import Simulator

from primpc_drake.cli import main
from primpc_drake.cli.driver import add_driver_parser, allegro_config_from_args, mocap_config_from_args
from primpc_drake.config.hardware import ObjectPoseConfig
from primpc_drake.core.config_yaml import load_config
from primpc_drake.diagrams.hardware import make_pose_source
from primpc_drake.hardware.mocap.lcm_driver import (
    MocapLcmDriverConfig,
    decode_pose_message,
    encode_pose_message,
    run_mocap_lcm_driver,
)
from primpc_drake.hardware.transport.lcm_udp import LcmUdp
from primpc_drake.systems.allegro_lcm import HostClockMap
from primpc_drake.systems.object_pose_lcm import ObjectPoseReceiver

_PORTS = itertools.count(45100 + 20 * (os.getpid() % 10), 1)
POSE = [0.01, -0.02, 0.12, 0.5, 0.5, -0.5, 0.5]


def test_a_pose_message_round_trips_to_float32_and_names_its_body():
    msg = lcmt_viewer_draw.decode(encode_pose_message("prism", POSE[:3], POSE[3:], 12.345678).encode())
    position, quat, stamp = decode_pose_message(msg, "prism")
    # lcmt_viewer_draw carries float32: 1e-9 m at 0.1 m, far below mocap noise
    assert position.tolist() == np.float32(POSE[:3]).tolist() and stamp == 12.345678
    assert quat.tolist() == pytest.approx(np.float32(POSE[3:]).tolist(), abs=1e-7)
    assert msg.timestamp == 12_345_678  # host monotonic us, the clock of ALLEGRO_STATUS utime
    assert decode_pose_message(msg, "object") is None
    assert decode_pose_message(encode_pose_message("prism", [0, 0, 0], [0, 0, 0, 0], 1.0), "prism") is None
    assert decode_pose_message(encode_pose_message("prism", [np.nan, 0, 0], [1, 0, 0, 0], 1.0), "prism") is None


def test_the_receiver_maps_the_stamp_to_drake_time_and_ignores_messages_without_the_body():
    clock_map = HostClockMap(clock=lambda: 100.0)
    receiver = ObjectPoseReceiver(clock_map, "prism", period_s=0.01, initial_pose=[0, 0, 0, 1, 0, 0, 0])
    simulator = Simulator(receiver)
    context = simulator.get_mutable_context()
    port = receiver.GetInputPort("lcmt_viewer_draw")
    simulator.Initialize()
    clock_map.sync(0.0)  # host 100 s = Drake 0 s
    assert np.isnan(receiver.GetOutputPort("object_pose").Eval(context)[0])  # nothing yet
    port.FixValue(context, encode_pose_message("prism", POSE[:3], POSE[3:], 100.25))
    simulator.AdvanceTo(0.3)
    pose = receiver.GetOutputPort("object_pose").Eval(context)
    assert pose[0] == pytest.approx(0.25, abs=1e-9) and pose[1:].tolist() == pytest.approx(POSE, abs=1e-12)
    port.FixValue(context, encode_pose_message("cube", [1, 1, 1], [1, 0, 0, 0], 100.5))
    simulator.AdvanceTo(0.6)
    assert receiver.GetOutputPort("object_pose").Eval(context)[0] == pytest.approx(0.25)  # kept
    assert receiver.counts(context) == {"poses": 1, "without_body": 1}


@pytest.mark.timeout(30)
def test_the_mocap_process_publishes_every_new_pose_of_the_fake_stream():
    url = f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"
    config = MocapLcmDriverConfig(lcm_url=url, fake_pose=POSE, fake_rate_hz=100.0, body_name="prism")
    received = []
    with LcmUdp(url) as lcm:
        lcm.subscribe("OBJECT_POSE", lambda _, data: received.append(lcmt_viewer_draw.decode(data)))
        stop, ready = threading.Event(), threading.Event()
        report = {}
        thread = threading.Thread(
            target=lambda: report.update(run_mocap_lcm_driver(config, stop, on_ready=lambda _: ready.set()))
        )
        thread.start()
        assert ready.wait(5.0)
        for _ in range(60):
            lcm.handle(0.01)
        stop.set()
        thread.join(5.0)
        while lcm.handle(0.0):
            pass
    assert report["published"] >= 40  # 0.6 s at 100 Hz, minus start-up
    assert len(received) >= 0.9 * report["published"] - 2
    poses = [decode_pose_message(m, "prism") for m in received]
    stamps = [p[2] for p in poses]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))  # each pose once, in order
    assert all(np.allclose(np.concatenate(p[:2]), POSE, atol=1e-6) for p in poses)
    assert report["mocap"]["malformed"] == 0


def _driver_args(argv):
    parser = argparse.ArgumentParser()
    add_driver_parser(parser.add_subparsers())
    return parser.parse_args(["driver", *argv])


def test_driver_yaml_gives_the_config_and_flags_given_replace_its_values(tmp_path):
    path = tmp_path / "allegro.yaml"
    path.write_text(
        "driver:\n  bus: {interface: pcan, channel: PCAN_USBBUS1}\n  safety: {position_timeout_s: 0.02}\n"
        "rt_priority: 40\nduration_s: 5\n"
    )
    config = allegro_config_from_args(_driver_args(["allegro", "--config", str(path)]))
    assert (config.driver.bus.interface, config.driver.bus.channel) == ("pcan", "PCAN_USBBUS1")
    assert config.driver.safety.position_timeout_s == 0.02 and config.rt_priority == 40 and config.duration_s == 5
    flagged = allegro_config_from_args(
        _driver_args(["allegro", "--config", str(path), "--position-timeout-ms", "10", "--rt-priority", "50"])
    )
    assert flagged.driver.safety.position_timeout_s == 0.01 and flagged.rt_priority == 50
    assert flagged.driver.bus.interface == "pcan"  # not given: the file's
    plain = allegro_config_from_args(_driver_args(["allegro"]))
    assert (plain.driver.bus.interface, plain.driver.bus.channel, plain.rt_priority) == ("socketcan", "can0", 0)

    mocap = tmp_path / "mocap.yaml"
    mocap.write_text("mocap: {protocol: natnet, rigid_body_id: 3}\nbody_name: prism\n")
    config = mocap_config_from_args(_driver_args(["mocap", "--config", str(mocap), "--multicast-group", ""]))
    assert config.mocap.rigid_body_id == 3 and config.body_name == "prism" and config.mocap.multicast_group is None


def test_bad_mocap_inputs_fail_in_one_line_naming_the_field(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("mocap: {rigid_body: 3}\n")
    for argv, words in [
        (["driver", "mocap", "--config", str(bad)], ["mocap", "rigid_body", "unknown"]),
        (["driver", "mocap", "--fake-pose", "1,2,3"], ["fake_pose"]),
        (["driver", "mocap", "--fake-pose", "a,b"], ["--fake-pose"]),
        (["driver", "mocap", "--channel", ""], ["channel"]),
        (["driver", "mocap", "--lcm-url", "tcp://x:1"], ["--lcm-url"]),
        (["driver", "allegro", "--config", str(tmp_path / "missing.yaml")], ["missing.yaml"]),
    ]:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and all(w in err[0] for w in words), (argv, err)
    with pytest.raises(ValueError, match="lcm_body_name"):
        load_config(ObjectPoseConfig, data="lcm_body_name: ''")
    with pytest.raises(ValueError, match="source 'lcm'.*subscribes to its channel itself"):
        make_pose_source(ObjectPoseConfig(source="lcm"), np.array(POSE))


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_emulate_with_poses_over_lcm_runs_four_processes(capsys, tmp_path):
    # Watchdogs with room for a loaded 2-core box (the rule values are `primpc driver soak`'s to measure).
    hw_yaml = tmp_path / "hw.yaml"
    hw_yaml.write_text("driver: {safety: {position_timeout_s: 0.2, info_timeout_s: 0.5}}\n")
    code = main(["hardware", "--emulate", "--object-pose", "lcm", "--seconds", "2", "--samples", "8",
                 "--threads", "1", "--config", str(hw_yaml)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "exit codes {'mocap': 0, 'driver': 0, 'emulator': 0}" in out
    assert "object pose over LCM" in out and "(0 without the body)" in out
