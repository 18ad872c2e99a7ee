"""``hardware.transport.lcm_udp``: LCM's udpm wire format in plain Python, interoperable with
Drake's ``DrakeLcm`` both ways (each test on its own port)."""

import itertools
import time

import pytest
from drake import lcmt_allegro_command, lcmt_allegro_status

from primpc_drake.hardware.transport.lcm_udp import LcmUdp, parse_lcm_url

_PORTS = itertools.count(7810)


def _url() -> str:
    return f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"


def _status(utime: int) -> lcmt_allegro_status:
    msg = lcmt_allegro_status()
    msg.utime, msg.num_joints = utime, 16
    msg.joint_position_measured = [0.1 * i for i in range(16)]
    msg.joint_velocity_estimated = [0.0] * 16
    msg.joint_position_commanded = [0.0] * 16
    msg.joint_torque_commanded = [0.0] * 16
    return msg


def test_url_parts_and_one_line_errors():
    url = parse_lcm_url("udpm://239.255.76.67:7667?ttl=0")
    assert (url.group, url.port, url.ttl) == ("239.255.76.67", 7667, 0)
    for bad in ("tcp://1.2.3.4:5", "udpm://10.0.0.1:7667", "udpm://239.255.76.67", "udpm://239.1.1.1:7667?ttl=x"):
        with pytest.raises(ValueError, match="LCM URL"):
            parse_lcm_url(bad)


def test_publish_reaches_a_subscriber_on_the_same_url_in_order():
    url = _url()
    got = []
    with LcmUdp(url) as rx, LcmUdp(url) as tx:
        rx.subscribe("ALLEGRO_STATUS", lambda channel, data: got.append(lcmt_allegro_status.decode(data).utime))
        rx.subscribe("OTHER", lambda channel, data: got.append("other"))
        for utime in (1, 2, 3):
            tx.publish("ALLEGRO_STATUS", _status(utime).encode())
        deadline = time.monotonic() + 2.0
        while len(got) < 3 and time.monotonic() < deadline:
            rx.handle(0.05)
    assert got == [1, 2, 3]


def test_interoperates_with_drake_lcm_both_ways():
    from pydrake.lcm import DrakeLcm

    url = _url()
    drake_lcm = DrakeLcm(url)
    from_us, from_drake = [], []
    drake_lcm.Subscribe("ALLEGRO_STATUS", lambda data: from_us.append(lcmt_allegro_status.decode(data)))
    with LcmUdp(url) as ours:
        ours.subscribe("ALLEGRO_COMMAND", lambda channel, data: from_drake.append(lcmt_allegro_command.decode(data)))
        ours.publish("ALLEGRO_STATUS", _status(42).encode())
        command = lcmt_allegro_command()
        command.utime, command.num_joints, command.joint_position = 7, 16, [0.25] * 16
        deadline = time.monotonic() + 2.0
        while (not from_us or not from_drake) and time.monotonic() < deadline:
            drake_lcm.HandleSubscriptions(10)
            drake_lcm.Publish("ALLEGRO_COMMAND", command.encode())
            ours.handle(0.01)
    assert from_us[0].utime == 42 and list(from_us[0].joint_position_measured) == pytest.approx(
        [0.1 * i for i in range(16)]
    )
    assert from_drake[0].utime == 7 and list(from_drake[0].joint_position) == [0.25] * 16


def test_a_message_too_big_for_one_datagram_is_refused():
    with LcmUdp(_url()) as lcm, pytest.raises(ValueError, match="too big"):
        lcm.publish("BIG", bytes(70_000))


@pytest.mark.parametrize(
    ("check", "good", "bad"),
    [
        ("check_port", [1, 7667, 65535], [0, 65536, -1, "7667", True, 7.5]),
        ("check_multicast_group", ["239.255.76.67", "224.0.0.1"], ["10.0.0.1", "239.1", "ff02::1", "", None]),
        ("check_bind_address", ["0.0.0.0", "127.0.0.1"], ["239.1.1.1", "my-laptop", "1.2.3.4.5"]),
        ("check_host", ["172.16.0.2"], ["0.0.0.0", "239.1.1.1", "255.255.255.255", "panda", "999.1.1.1"]),
    ],
)
def test_each_address_kind_has_one_check_naming_the_flag(check, good, bad):
    from primpc_drake.hardware.transport import addresses

    for value in good:
        getattr(addresses, check)(value, "--flag")
    for value in bad:
        with pytest.raises(ValueError, match="^--flag"):
            getattr(addresses, check)(value, "--flag")


def test_lcm_urls_are_refused_naming_the_flag_for_every_part():
    for bad, part in [
        ("udpm://239.255.76.67:99999", "port"),
        ("udpm://239.255.76.67:7667?ttl=256", "ttl"),
        ("udpm://239.255.76.67:7667?ttl=0&ttl=1", "ttl"),
        ("udpm://239.255.76.67:7667?tll=0", "tll"),
        ("udpm://239.255.76.67:7667/x", "udpm://"),
        ("udpm://lcm.lab:7667", "group"),
    ]:
        with pytest.raises(ValueError, match=f"^--lcm-url.*{part}"):
            parse_lcm_url(bad, "--lcm-url")
    assert parse_lcm_url("udpm://239.255.76.67:7667?ttl=1&recv_buf_size=2097152").ttl == 1
