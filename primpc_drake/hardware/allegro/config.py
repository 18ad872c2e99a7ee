"""Typed, frozen configuration of the Allegro driver. Units are in the field names.

Defaults are the protocol's and the public drivers' values (see ``allegro.protocol`` and
``allegro.limits``); the CAN backend is any python-can interface chosen by name
(``socketcan``, ``pcan``, ``kvaser``, ``virtual`` for the emulator, ...).
"""

import dataclasses
import math

import can
import numpy as np

from primpc_drake.core.config_checks import Config
from primpc_drake.hardware.allegro import limits as limits
from primpc_drake.hardware.allegro.limits import (
    DEFAULT_KD_NMS_PER_RAD,
    DEFAULT_KP_NM_PER_RAD,
    JOINT_LOWER_RAD,
    JOINT_UPPER_RAD,
    TORQUE_LIMIT_NM,
)
from primpc_drake.hardware.allegro.protocol import BITRATE_BPS, MAX_HAND_ID, NUM_JOINTS
from primpc_drake.hardware.transport.addresses import check_multicast_group, check_port


def _finite_positive(owner: str, name: str, value: float, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ValueError(f"{owner}.{name} must be finite and {'>= 0' if allow_zero else '> 0'}, got {value!r}")


def _within(owner: str, name: str, value: float, low: float, high: float, why: str, zero_off: bool = False) -> None:
    """``low <= value <= high`` (or exactly 0 with ``zero_off``); the bound's reason in the error."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if number and ((zero_off and value == 0) or low <= value <= high):
        return
    span = f"0 (off) or in [{low:g}, {high:g}]" if zero_off else f"in [{low:g}, {high:g}]"
    raise ValueError(f"{owner}.{name} must be {span} ({why}), got {value!r}")


def _vector16(owner: str, name: str, value: tuple) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (NUM_JOINTS,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{owner}.{name} must be {NUM_JOINTS} finite numbers, got {value!r}")
    return array


@dataclasses.dataclass
class CanBusConfig(Config):
    """Which CAN adapter to open, e.g. ``CanBusConfig("pcan", "PCAN_USBBUS1")``,
    ``CanBusConfig("socketcan", "can0")`` or ``CanBusConfig("virtual", "sim")``.

    ``extra_kwargs`` go straight to ``can.Bus``. SocketCAN takes its bitrate from the
    OS (``ip link set can0 type can bitrate 1000000``); other interfaces get
    ``bitrate=bitrate_bps``.
    """

    interface: str = "socketcan"
    channel: str = "can0"
    bitrate_bps: int = BITRATE_BPS  # the hand runs at 1 Mbit/s only (pcan.cpp CAN_BAUD_1M)
    hand_id: int = 0  # low two bits of every wire id
    extra_kwargs: dict[str, str | int | float | bool] = dataclasses.field(default_factory=dict)

    def check(self) -> None:
        if not self.interface or not isinstance(self.interface, str):
            raise ValueError(f"CanBusConfig.interface must name a python-can interface, got {self.interface!r}")
        if not 0 <= self.hand_id <= MAX_HAND_ID:
            raise ValueError(f"CanBusConfig.hand_id must be 0..{MAX_HAND_ID}, got {self.hand_id}")
        if self.interface == "udp_multicast":  # the emulated cross-process bus (emulator_process)
            check_multicast_group(self.channel, "CanBusConfig.channel", ipv6=True)
            if "port" in self.extra_kwargs:
                check_port(self.extra_kwargs["port"], "CanBusConfig.extra_kwargs.port")
        if self.bitrate_bps != BITRATE_BPS:
            raise ValueError(
                f"CanBusConfig.bitrate_bps: the Allegro v4 bus runs at {BITRATE_BPS}, got {self.bitrate_bps}"
            )

    def open(self) -> can.BusABC:
        """Open the bus. Standard ids only; the hand never uses extended frames."""
        kwargs = dict(self.extra_kwargs)
        if self.interface != "virtual":
            kwargs.setdefault("bitrate", self.bitrate_bps)
        bus = can.Bus(interface=self.interface, channel=self.channel, **kwargs)
        if self.interface == "udp_multicast":  # it hands a node its own frames back
            from primpc_drake.hardware.transport.can_buses import OwnFrameFilteringBus

            return OwnFrameFilteringBus(bus)
        return bus


@dataclasses.dataclass
class PdGainsConfig(Config):
    """Host-side PD gains and torque clamps, per joint in driver order."""

    kp_nm_per_rad: list[float] = dataclasses.field(default_factory=lambda: list(DEFAULT_KP_NM_PER_RAD))
    kd_nms_per_rad: list[float] = dataclasses.field(default_factory=lambda: list(DEFAULT_KD_NMS_PER_RAD))
    torque_limit_nm: list[float] = dataclasses.field(default_factory=lambda: [float(t) for t in TORQUE_LIMIT_NM])
    velocity_cutoff_hz: float = 30.0  # v4_spec.hpp LOWPASS_FILTER_CUTOFF_FREQ

    def check(self) -> None:
        kp = _vector16("PdGainsConfig", "kp_nm_per_rad", self.kp_nm_per_rad)
        kd = _vector16("PdGainsConfig", "kd_nms_per_rad", self.kd_nms_per_rad)
        limit = _vector16("PdGainsConfig", "torque_limit_nm", self.torque_limit_nm)
        if np.any(kp < 0) or np.any(kd < 0):
            raise ValueError("PdGainsConfig gains must be >= 0 (a negative gain pushes away from the target)")
        for name, gains, high in (
            ("kp_nm_per_rad", kp, limits.KP_MAX_NM_PER_RAD),
            ("kd_nms_per_rad", kd, limits.KD_MAX_NMS_PER_RAD),
        ):
            if np.any(gains > high):
                raise ValueError(
                    f"PdGainsConfig.{name} must be <= {high:.4g} per joint (ten times the SimLab driver's "
                    f"gains_pd.yaml, allegro.limits), got max {float(gains.max()):.4g}"
                )
        if np.any(limit <= 0) or np.any(limit > TORQUE_LIMIT_NM + 1e-12):
            raise ValueError(
                "PdGainsConfig.torque_limit_nm must be in (0, hardware limit] per joint "
                f"(hardware: {np.round(TORQUE_LIMIT_NM, 4).tolist()}), got {list(self.torque_limit_nm)}"
            )
        _finite_positive("PdGainsConfig", "velocity_cutoff_hz", self.velocity_cutoff_hz)
        nyquist_hz = limits.VELOCITY_CUTOFF_MAX_PERIOD_FRACTION / limits.CONTROL_PERIOD_S
        _within(
            "PdGainsConfig", "velocity_cutoff_hz", self.velocity_cutoff_hz, 0.0, nyquist_hz,
            "the filter runs at 333 Hz: a cutoff above Nyquist filters nothing",
        )  # fmt: skip


@dataclasses.dataclass
class SafetyConfig(Config):
    """Watchdogs and target clamps. Defaults are the safety rules of ``docs/hardware.md``.

    On a loaded host a 10 ms position watchdog is tight for Python threads; tests that
    run real threads loosen it, the rule tests drive the core with a simulated clock.
    """

    control_period_s: float = 0.003  # the hand's position period (3 ms, 333 Hz)
    command_timeout_periods: float = 2.0  # no fresh target for longer -> hold position
    position_timeout_s: float = 0.010  # any finger silent for longer -> fault
    startup_timeout_s: float = 0.5  # no complete position set this long after start -> fault
    # HAND_INFO polling, to see fault bits while running: a fault bit stops torque within
    # this + one answer + one period (6 + 3 + 3 = 12 ms <= the 20 ms rule, docs/hardware.md).
    info_request_period_s: float = 0.006
    info_timeout_s: float = 0.05  # no HAND_INFO answer for longer -> fault (fault bits unseen); 0: off
    # Frozen encoders: a finger's position frames bit-identical this long, and its torque
    # >= frozen_torque_min_nm now -> fault (a live encoder dithers by >= 1 count); 0: off.
    frozen_encoder_s: float = 0.05
    frozen_torque_min_nm: float = 0.005
    send_retry_s: float = 0.001  # a failed send is retried this long (TX buffer full); then fault
    require_hand_version: int | None = 4  # 1200 PWM/N m only holds for v4; None skips the check
    joint_lower_rad: list[float] = dataclasses.field(default_factory=lambda: [float(v) for v in JOINT_LOWER_RAD])
    joint_upper_rad: list[float] = dataclasses.field(default_factory=lambda: [float(v) for v in JOINT_UPPER_RAD])

    def check(self) -> None:
        for name in (
            "control_period_s",
            "command_timeout_periods",
            "position_timeout_s",
            "startup_timeout_s",
            "info_request_period_s",
        ):
            _finite_positive("SafetyConfig", name, getattr(self, name))
        for name in ("info_timeout_s", "frozen_encoder_s", "frozen_torque_min_nm", "send_retry_s"):
            _finite_positive("SafetyConfig", name, getattr(self, name), allow_zero=True)
        period = self.control_period_s
        # The hand's SET_PERIOD takes whole ms, 1..100 (AllegroDriverConfig.position_period_ms).
        _within("SafetyConfig", "control_period_s", period, 0.001, 0.1, "the hand's SET_PERIOD range, 1..100 ms")
        watchdog = limits.WATCHDOG_MAX_S
        _within(
            "SafetyConfig", "position_timeout_s", self.position_timeout_s,
            limits.POSITION_TIMEOUT_MIN_PERIODS * period, watchdog,
            f"{limits.POSITION_TIMEOUT_MIN_PERIODS:g} control periods of {period:g} s: one late set is jitter; "
            f"at most {watchdog:g} s: torque must not run blind longer",
        )  # fmt: skip
        _within(
            "SafetyConfig", "command_timeout_periods", self.command_timeout_periods,
            limits.COMMAND_TIMEOUT_MIN_PERIODS, watchdog / period,
            f"a target older than one period is stale on arrival; at most {watchdog:g} s of control periods",
        )  # fmt: skip
        _within(
            "SafetyConfig", "startup_timeout_s", self.startup_timeout_s,
            limits.POSITION_TIMEOUT_MIN_PERIODS * period, limits.STARTUP_TIMEOUT_MAX_S,
            "the hand streams within a few periods of SET_PERIOD; longer than a minute is hung",
        )  # fmt: skip
        _within(
            "SafetyConfig", "info_request_period_s", self.info_request_period_s,
            period, limits.INFO_REQUEST_PERIOD_MAX_S, "HAND_INFO at most once per control period",
        )  # fmt: skip
        if 0 < self.info_timeout_s <= self.info_request_period_s:
            raise ValueError(
                f"SafetyConfig.info_timeout_s must be 0 (off) or > info_request_period_s "
                f"({self.info_request_period_s} s), got {self.info_timeout_s!r}"
            )
        _within(
            "SafetyConfig", "info_timeout_s", self.info_timeout_s, 0.0, watchdog,
            f"fault bits unseen for longer than {watchdog:g} s", zero_off=True,
        )  # fmt: skip
        _within(
            "SafetyConfig", "frozen_encoder_s", self.frozen_encoder_s,
            limits.POSITION_TIMEOUT_MIN_PERIODS * period, watchdog,
            "a frozen finger must be seen over two position sets and caught within the watchdog bound",
            zero_off=True,
        )  # fmt: skip
        _within(
            "SafetyConfig", "frozen_torque_min_nm", self.frozen_torque_min_nm, 0.0, float(TORQUE_LIMIT_NM.max()),
            "a torque the hand can apply (allegro.limits.TORQUE_LIMIT_NM)",
        )  # fmt: skip
        _within(
            "SafetyConfig", "send_retry_s", self.send_retry_s, 0.0, limits.SEND_RETRY_MAX_PERIODS * period,
            "a retry longer than one control period delays the next torque batch",
        )  # fmt: skip
        lower = _vector16("SafetyConfig", "joint_lower_rad", self.joint_lower_rad)
        upper = _vector16("SafetyConfig", "joint_upper_rad", self.joint_upper_rad)
        if np.any(lower >= upper):
            raise ValueError("SafetyConfig joint limits need lower < upper for every joint")
        for name, outside in (
            ("joint_lower_rad", np.flatnonzero(lower < JOINT_LOWER_RAD - 1e-9)),
            ("joint_upper_rad", np.flatnonzero(upper > JOINT_UPPER_RAD + 1e-9)),
        ):
            if outside.size:
                j = int(outside[0])
                raise ValueError(
                    f"SafetyConfig.{name} must lie within the hand's mechanical range (allegro.limits, menagerie "
                    f"right_hand.xml): joint {j} has [{lower[j]:g}, {upper[j]:g}] rad, the hand "
                    f"[{JOINT_LOWER_RAD[j]:g}, {JOINT_UPPER_RAD[j]:g}]"
                )

    @property
    def command_timeout_s(self) -> float:
        return self.command_timeout_periods * self.control_period_s


@dataclasses.dataclass
class AllegroDriverConfig(Config):
    """Everything the driver needs."""

    bus: CanBusConfig = dataclasses.field(default_factory=CanBusConfig)
    gains: PdGainsConfig = dataclasses.field(default_factory=PdGainsConfig)
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)
    position_period_ms: int = 3  # sent in SET_PERIOD {3, 0, 0} at startup
    startup_gap_s: float = 0.0001  # pause between startup frames (usleep(100) in the source)
    recv_poll_s: float = 0.0005  # longest blocking recv in the loop, bounds watchdog latency
    jitter_window: int = 4096  # periods kept for jitter percentiles

    def check(self) -> None:
        if not (isinstance(self.position_period_ms, int) and 1 <= self.position_period_ms <= 100):
            raise ValueError(f"AllegroDriverConfig.position_period_ms must be 1..100, got {self.position_period_ms!r}")
        _within(
            "AllegroDriverConfig", "startup_gap_s", self.startup_gap_s, 0.0, limits.STARTUP_GAP_MAX_S,
            "a pause between startup frames, the source's usleep(100) times 100",
        )  # fmt: skip
        _finite_positive("AllegroDriverConfig", "recv_poll_s", self.recv_poll_s)
        period = self.safety.control_period_s
        _within(
            "AllegroDriverConfig", "recv_poll_s", self.recv_poll_s, 0.0, limits.RECV_POLL_MAX_PERIODS * period,
            "a longer blocking receive delays the watchdogs past a control period",
        )  # fmt: skip
        if not (isinstance(self.jitter_window, int) and 2 <= self.jitter_window <= limits.JITTER_WINDOW_MAX):
            raise ValueError(
                f"AllegroDriverConfig.jitter_window must be 2..{limits.JITTER_WINDOW_MAX}, got {self.jitter_window!r}"
            )
        if abs(self.position_period_ms / 1000.0 - self.safety.control_period_s) > 1e-9:
            raise ValueError(
                "AllegroDriverConfig.position_period_ms must equal SafetyConfig.control_period_s "
                f"({self.position_period_ms} ms vs {self.safety.control_period_s} s)"
            )
