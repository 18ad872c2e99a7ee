"""One check per kind of network address the hardware processes take (no Drake here).

Ports, IPv4 hosts, bind addresses, multicast groups and LCM URLs are checked by these
functions wherever a flag or a config field takes one, before any process or socket
starts, so a bad value fails in one line naming the flag or ``Class.field`` (``what``)
rather than with the operating system's words after the processes started.
"""

from __future__ import annotations

import dataclasses
import ipaddress
import urllib.parse

# LCM's udpm provider (lcm_udpm.c) reads these query keys; anything else is a typo.
_LCM_QUERY_KEYS = ("ttl", "recv_buf_size")


def check_port(value: object, what: str, allow_zero: bool = False) -> int:
    """A UDP/TCP port 1..65535 (0 too with ``allow_zero``: the OS picks a free one)."""
    low = 0 if allow_zero else 1
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= 65535:
        raise ValueError(f"{what} must be a port {low}..65535, got {value!r}")
    return value


def _ipv4(value: object, what: str, kind: str) -> ipaddress.IPv4Address:
    try:
        if not isinstance(value, str):
            raise ValueError
        return ipaddress.IPv4Address(value)
    except ValueError:
        raise ValueError(f"{what} must be {kind} (dotted IPv4, e.g. 239.255.76.67), got {value!r}") from None


def check_host(value: object, what: str) -> str:
    """A unicast IPv4 address to connect to (a robot's FCI address, a mocap server)."""
    address = _ipv4(value, what, "a unicast IPv4 address")
    if address.is_multicast or address.is_unspecified or address == ipaddress.IPv4Address("255.255.255.255"):
        raise ValueError(f"{what} must be a unicast IPv4 address, got {value!r}")
    return str(address)


def check_bind_address(value: object, what: str) -> str:
    """An IPv4 address to bind a receiving socket to (``0.0.0.0``: every interface)."""
    address = _ipv4(value, what, "an IPv4 address to bind to")
    if address.is_multicast:
        raise ValueError(f"{what} must be a local interface address or 0.0.0.0, not a multicast group: {value!r}")
    return str(address)


def check_multicast_group(value: object, what: str, ipv6: bool = False) -> str:
    """An IPv4 multicast group (224.0.0.0/4); with ``ipv6`` an IPv6 one (ff00::/8) too."""
    if ipv6 and isinstance(value, str) and ":" in value:
        try:
            address6 = ipaddress.IPv6Address(value)
        except ValueError:
            address6 = None
        if address6 is None or not address6.is_multicast:
            raise ValueError(f"{what} must be a multicast group (224-239.x.x.x or ff..::), got {value!r}")
        return str(address6)
    address = _ipv4(value, what, "an IPv4 multicast group")
    if not address.is_multicast:
        raise ValueError(f"{what} must be an IPv4 multicast group (224-239.x.x.x), got {value!r}")
    return str(address)


@dataclasses.dataclass(frozen=True)
class LcmUrl:
    group: str
    port: int
    ttl: int


def parse_lcm_url(url: object, what: str = "LCM URL") -> LcmUrl:
    """``udpm://GROUP:PORT?ttl=N`` -> its parts; a one-line error naming ``what`` otherwise."""
    example = "udpm://239.255.76.67:7667?ttl=0"
    if not isinstance(url, str):
        raise ValueError(f"{what} must look like {example}, got {url!r}")
    try:
        parsed = urllib.parse.urlparse(url)
    except ValueError:
        raise ValueError(f"{what} must look like {example}, got {url!r}") from None
    try:
        port = parsed.port
    except ValueError:
        raise ValueError(f"{what} {url!r}: the port must be a number 1..65535") from None
    if parsed.scheme != "udpm" or not parsed.hostname or port is None or parsed.path not in ("", "/"):
        raise ValueError(f"{what} must look like {example}, got {url!r}")
    group = check_multicast_group(parsed.hostname, f"{what} {url!r}: the group")
    check_port(port, f"{what} {url!r}: the port")
    try:
        query = urllib.parse.parse_qs(parsed.query, strict_parsing=bool(parsed.query))
    except ValueError:
        raise ValueError(f"{what} {url!r}: the query must be key=value pairs such as ttl=0") from None
    unknown = sorted(set(query) - set(_LCM_QUERY_KEYS))
    if unknown:
        raise ValueError(
            f"{what} {url!r}: unknown option {unknown[0]!r} (LCM's udpm takes {', '.join(_LCM_QUERY_KEYS)})"
        )
    ttl_text = query.get("ttl", ["0"])
    try:
        ttl = int(ttl_text[-1])
    except ValueError:
        ttl = -1
    if len(ttl_text) != 1 or not 0 <= ttl <= 255:
        raise ValueError(f"{what} {url!r}: ttl must be one integer 0..255 (0: this host only)")
    for text in query.get("recv_buf_size", []):
        if not text.isdigit() or not 0 < int(text) <= 1 << 30:
            raise ValueError(f"{what} {url!r}: recv_buf_size must be a byte count 1..{1 << 30}")
    return LcmUrl(group, port, ttl)
