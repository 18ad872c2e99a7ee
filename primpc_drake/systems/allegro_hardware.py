"""The real (or emulated) Allegro hand + motion capture as a Drake system: the hardware
stand-in for ``MujocoPlant``, with the same ports the controller subdiagram connects to.

Ports
  input  ``joint_command`` (16): position targets, rad, driver (= menagerie actuator)
         order ff 0-3, mf 0-3, rf 0-3, th 0-3.
  output ``joint_positions`` (1 + 16): ``[capture_time_s, q...]``, the newest complete
         position set the driver received; capture time NaN before the first.
  output ``object_pose`` (1 + 7): ``[capture_time_s, x, y, z, qw, qx, qy, qz]``, the
         newest pose from the pose source; capture time NaN before the first.
  output ``hardware_status`` (:data:`HARDWARE_STATUS_FIELDS`): driver state code
         (:data:`DRIVER_STATE_CODES`), fault flag, sample ages, real-time lag, counters.
  output ``sent_command`` (16): the target last handed to the driver (after the
         start-up ramp), for tracking-error logs.

Each periodic update (every ``command_period_s`` = 3 ms, at ``offset_s``) hands the
command on the input to ``driver.set_position_targets(q, t + offset)`` (Drake time on
the host clock, see below: it only increases, also across re-initializations, as the
driver requires), then latches the driver's newest positions, the pose source's newest
pose and the driver's status into the Context. As with ``MujocoPlant``, the command on
the input at tick ``t_k`` is the one the trajectory source emitted at the previous tick
(zero-order hold), and the estimator reads the samples latched at ``t_k`` from its own
offset on.

Clocks. The driver and the pose source stamp samples with the host's monotonic clock.
At initialization the system fixes ``offset = clock() - context time`` and reports a
sample stamped ``s`` (host clock) with capture time ``s - offset`` (Drake time). Under a
``Simulator`` with target real-time rate 1 the two clocks advance together, so capture
times keep their true spacing (the estimator's velocities stay right) and the ages the
estimator checks are true ages. When Drake falls behind the wall clock (a loaded
host), samples look younger than they are by ``realtime_lag_s`` (reported in
``hardware_status``): the lag acts as extra latency. Without a real-time rate Drake
time runs ahead of the hardware and the estimate goes invalid (samples look old): run
this system only at real-time rate 1.

Start-up. The initialization event starts the driver and the pose source (unless
``start()`` was called already), waits up to ``startup_wait_s`` for a complete position
set (raising :class:`AllegroHandFault` with the driver's message if none comes) and
records that measured posture ``q0``. For ``command_ramp_s`` after initialization the
target sent is ``q0 + s (command - q0)``, ``s`` rising linearly from 0 to 1, so the
first command (the task keyframe's posture) is approached gently, not stepped to.
Non-finite command entries keep that joint's previous target.

Driver faults (the chosen behaviour). A fault of the driver (position watchdog, bus
error, fault bit from the hand, ...; the driver has already sent zero torque and
SYSTEM_OFF) is latched into the Context at the first update that sees it:
``hardware_status`` shows ``faulted = 1`` and state code 3, :meth:`status_message`
returns the driver's message, the sensor outputs freeze (so the estimate goes invalid)
and no more targets are sent. That update returns
``EventStatus.ReachedTermination`` with the message, so ``Simulator.AdvanceTo`` returns
early at the fault time with a ``SimulatorStatus`` naming it (the Context, loggers
included, stays readable). Any later update of a faulted Context raises
``AllegroHandFault`` with the driver's message, so a caller that ignores the returned
status still stops with the error. ``diagrams.hardware.HardwareDiagram.advance_to``
turns the early return into that exception at once. (Drake's ``EventStatus.Failed``
would be the textbook choice, but returning it from Python crashes pydrake 1.51.)

Lifecycle: the system owns nothing it did not start; :meth:`close` stops the pose
source and the driver (zero torque, SYSTEM_OFF, stop streaming). The driver and pose
source are plain objects (``hardware/``, Drake-free), passed in.
"""

import collections
import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.hardware.driver_status import AllegroHandFault, DriverState
from primpc_drake.hardware.pose_sources import pose7

NUM_JOINTS = 16

# Layout of the ``hardware_status`` vector port.
HARDWARE_STATUS_FIELDS = (
    "driver_state",  # DRIVER_STATE_CODES
    "faulted",  # 1.0 once the driver faulted (latched)
    "fault_time_s",  # Drake time of the update that saw the fault (NaN: none)
    "encoder_age_s",  # Drake time - capture time of the newest position set (NaN: none yet)
    "mocap_age_s",  # same for the object pose
    "realtime_lag_s",  # host clock - offset - Drake time: how far Drake runs behind the wall clock
    "ramp_fraction",  # s of the start-up ramp, 0..1
    "targets_sent",  # targets the driver accepted (this Context)
    "targets_rejected",  # targets it refused (non-finite, out of order, faulted)
    "holding_updates",  # updates that found the driver HOLDING (stale targets, or none yet)
)
DRIVER_STATE_CODES = {DriverState.STOPPED: 0.0, DriverState.OK: 1.0, DriverState.HOLDING: 2.0, DriverState.FAULTED: 3.0}
_STATUS = {name: i for i, name in enumerate(HARDWARE_STATUS_FIELDS)}
_UPDATE_LOG_LENGTH = 2_000_000


@dataclasses.dataclass
class AllegroHardwareConfig(checks.Config):
    """Timing of the hardware interface. Periods and durations in s.

    ``command_period_s``: update period (3 ms = the hand's 333 Hz); ``offset_s``: its
    phase; ``startup_wait_s``: how long initialization waits for the first position set;
    ``command_ramp_s``: blend from the measured start posture to the commands (0: none).
    """

    command_period_s: float = 0.003
    offset_s: float = 0.0
    startup_wait_s: float = 2.0
    command_ramp_s: float = 0.5

    def check(self) -> None:
        checks.positive(self, "command_period_s", "startup_wait_s")
        checks.non_negative(self, "offset_s", "command_ramp_s")


# -- the system ---------------------------------------------------------------------------


class AllegroHardwareInterface(LeafSystem):
    """Allegro driver + pose source behind ``MujocoPlant``'s ports (module docstring).

    Args:
      driver: an ``AllegroHandDriver`` (or anything with its ``start`` / ``stop`` /
        ``set_position_targets`` / ``latest_positions`` / ``status`` /
        ``wait_for_positions``), not started yet or already started.
      pose_source: ``latest_pose() -> (pos (3,), quat wxyz (4,), stamp_s) | None`` with
        ``start()`` / ``stop()``: a ``MocapSource``, ``hardware.pose_sources.ConstantPoseSource`` or
        ``StreamedPoseSource``.
      config: timing, start-up wait and ramp.
      initial_command: (16,) what ``sent_command`` holds before the first update.
      initial_pose: (7,) the pose on ``object_pose`` before the first sample (capture
        time NaN, so the estimator ignores it).
      clock: the host clock the driver and pose source stamp with (monotonic).
    """

    def __init__(
        self,
        driver,
        pose_source,
        config: AllegroHardwareConfig = AllegroHardwareConfig(),
        initial_command: np.ndarray | None = None,
        initial_pose: np.ndarray | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__()
        self._driver = driver
        self._pose_source = pose_source
        self._config = config
        self._clock = clock
        self._running = False
        self._offset_s = math.nan  # host clock - Drake time, fixed at initialization
        command0 = np.zeros(NUM_JOINTS) if initial_command is None else np.asarray(initial_command, float)
        pose0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) if initial_pose is None else pose7(initial_pose)
        if command0.shape != (NUM_JOINTS,):
            raise ValueError(f"initial_command must have {NUM_JOINTS} entries, got shape {command0.shape}")
        self.update_count = 0  # diagnostics (not Context state): updates run
        # Host-clock time of each update (jitter diagnostics; the newest ~1.5 h at 333 Hz).
        self.update_wall_s: collections.deque[float] = collections.deque(maxlen=_UPDATE_LOG_LENGTH)

        self._command = self.DeclareVectorInputPort("joint_command", NUM_JOINTS)
        self._enc = self.DeclareDiscreteState(BasicVector(np.concatenate(([math.nan], command0))))
        self._moc = self.DeclareDiscreteState(BasicVector(np.concatenate(([math.nan], pose0))))
        status0 = np.zeros(len(HARDWARE_STATUS_FIELDS))
        status0[_STATUS["encoder_age_s"]] = status0[_STATUS["mocap_age_s"]] = math.nan
        status0[_STATUS["fault_time_s"]] = math.nan
        self._status = self.DeclareDiscreteState(BasicVector(status0))
        self._sent = self.DeclareDiscreteState(BasicVector(command0.copy()))
        # [ramp start time, q0 (16)]: where the start-up ramp begins.
        self._ramp = self.DeclareDiscreteState(BasicVector(np.concatenate(([0.0], command0))))
        self._message = self.DeclareAbstractState(AbstractValue.Make("not started"))

        self.DeclareStateOutputPort("joint_positions", self._enc)
        self.DeclareStateOutputPort("object_pose", self._moc)
        self.DeclareStateOutputPort("hardware_status", self._status)
        self.DeclareStateOutputPort("sent_command", self._sent)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.command_period_s, config.offset_s, self._update)

    # -- lifecycle -------------------------------------------------------------------------
    @property
    def config(self) -> AllegroHardwareConfig:
        return self._config

    @property
    def driver(self):
        return self._driver

    @property
    def pose_source(self):
        return self._pose_source

    @property
    def clock_offset_s(self) -> float:
        """Host clock minus Drake time, fixed at the last initialization (NaN before)."""
        return self._offset_s

    def sync_clock(self, context) -> None:
        """Re-fix ``offset = clock() - Drake time`` now (``context``: this system's), shifting
        the capture times already latched. Call it right after ``Simulator.Initialize``
        and together with ``Simulator.ResetStatistics`` (Drake's real-time pacing starts
        counting *before* the initialization events, which here start the hardware and
        take a while; ``HardwareDiagram.initialize`` does both). Without it Drake runs
        ahead of the mapping by the initialization's duration (``realtime_lag_s < 0``)
        and samples look that much older."""
        old = self._offset_s
        self._offset_s = self._clock() - context.get_time()
        if math.isfinite(old):
            for group in (self._enc, self._moc):
                vector = context.get_mutable_discrete_state(group)
                vector.SetAtIndex(0, vector.GetAtIndex(0) + old - self._offset_s)

    def start(self) -> None:
        """Start the pose source and the driver and wait for the first position set.

        Raises ``AllegroHandFault`` (with the driver's message) if the hand does not
        stream within ``startup_wait_s``. Idempotent; a driver the caller already started
        is used as it is."""
        if self._running:
            return
        bus = getattr(getattr(self._driver, "config", None), "bus", None)
        where = f" on CAN {bus.interface}:{bus.channel}" if bus is not None else ""
        for what, start in (
            ("the object-pose source", self._pose_source.start),
            (f"the Allegro driver{where}", self._start_driver),
        ):
            try:
                start()
            except AllegroHandFault:
                self._shutdown()
                raise
            except Exception as exc:  # noqa: BLE001 -- no adapter, port in use, ...: say what did not start
                self._shutdown()
                raise AllegroHandFault(f"could not start {what}: {type(exc).__name__}: {exc}") from exc
        try:
            if not self._driver.wait_for_positions(self._config.startup_wait_s):
                status = self._driver.status()
                raise AllegroHandFault(
                    f"Allegro hand did not stream positions within {self._config.startup_wait_s:g} s of start "
                    f"(driver {status.state.value}: {status.message})"
                )
        except BaseException:
            self._shutdown()
            raise
        self._running = True

    def _start_driver(self) -> None:
        if self._driver.status().state is DriverState.STOPPED:  # else: started by the caller
            self._driver.start()

    def close(self) -> None:
        """Stop the pose source and the driver (zero torque, SYSTEM_OFF). Idempotent."""
        self._running = False
        self._shutdown()

    def _shutdown(self) -> None:
        try:
            self._pose_source.stop()
        finally:
            self._driver.stop()

    # -- Context accessors -------------------------------------------------------------------
    def status_message(self, context) -> str:
        """The driver's status message latched at the last update (the fault reason once faulted)."""
        return context.get_abstract_state(int(self._message)).get_value()

    def status_vector(self, context) -> dict[str, float]:
        values = context.get_discrete_state(self._status).get_value()
        return dict(zip(HARDWARE_STATUS_FIELDS, (float(v) for v in values)))

    def faulted(self, context) -> bool:
        return bool(context.get_discrete_state(self._status).get_value()[_STATUS["faulted"]] > 0.5)

    # -- events ----------------------------------------------------------------------------
    def _initialize(self, context, state) -> None:
        self.start()
        now = context.get_time()
        self._offset_s = self._clock() - now
        self.update_count = 0
        self.update_wall_s.clear()
        q, stamp = self._driver.latest_positions()
        discrete = state.get_mutable_discrete_state()
        enc = discrete.get_mutable_vector(self._enc).get_mutable_value()
        if math.isfinite(stamp):
            enc[0] = stamp - self._offset_s
            enc[1:] = q
        ramp = discrete.get_mutable_vector(self._ramp).get_mutable_value()
        ramp[0] = now
        if math.isfinite(stamp):
            ramp[1:] = q
            discrete.get_mutable_vector(self._sent).SetFromVector(q)
        status = discrete.get_mutable_vector(self._status).get_mutable_value()
        status[:] = 0.0
        status[_STATUS["encoder_age_s"]] = now - enc[0]
        status[_STATUS["mocap_age_s"]] = status[_STATUS["fault_time_s"]] = math.nan
        driver_status = self._driver.status()
        status[_STATUS["driver_state"]] = DRIVER_STATE_CODES[driver_status.state]
        state.get_mutable_abstract_state(int(self._message)).set_value(driver_status.message)

    def _update(self, context, state):
        now = context.get_time()
        host_now = self._clock()
        self.update_count += 1
        self.update_wall_s.append(host_now)
        discrete = state.get_mutable_discrete_state()
        status = discrete.get_mutable_vector(self._status).get_mutable_value()
        if status[_STATUS["faulted"]] > 0.5:
            raise AllegroHandFault(
                f"Allegro hand faulted (at t = {status[_STATUS['fault_time_s']]:.3f} s): {self.status_message(context)}"
            )
        if not self._running:  # a Context initialised elsewhere, or after close()
            raise AllegroHandFault(
                "AllegroHardwareInterface is not running (initialize the Simulator first, "
                "and do not advance after close())"
            )
        offset = self._offset_s

        driver_status = self._driver.status()
        if not driver_status.faulted:
            command = self._command.Eval(context)
            sent = discrete.get_mutable_vector(self._sent).get_mutable_value()
            ramp = discrete.get_mutable_vector(self._ramp).get_value()
            duration = self._config.command_ramp_s
            s = 1.0 if duration <= 0.0 else min(1.0, max(0.0, (now - ramp[0]) / duration))
            target = command if s >= 1.0 else ramp[1:] + s * (command - ramp[1:])
            if not math.isfinite(target.sum()):
                target = np.where(np.isfinite(target), target, sent)
            if self._driver.set_position_targets(target, now + offset):
                status[_STATUS["targets_sent"]] += 1
                sent[:] = target
            else:
                status[_STATUS["targets_rejected"]] += 1
            status[_STATUS["ramp_fraction"]] = s
            driver_status = self._driver.status()  # a fault may have latched meanwhile

        if not driver_status.faulted:  # frozen sensor outputs after a fault
            q, stamp = self._driver.latest_positions()
            enc = discrete.get_mutable_vector(self._enc).get_mutable_value()
            if math.isfinite(stamp) and stamp - offset != enc[0]:
                enc[0] = stamp - offset
                enc[1:] = q
            pose = self._pose_source.latest_pose()
            if pose is not None:
                moc = discrete.get_mutable_vector(self._moc).get_mutable_value()
                pos, quat, pose_stamp = pose
                if pose_stamp - offset != moc[0]:
                    moc[0] = pose_stamp - offset
                    moc[1:4] = pos
                    moc[4:8] = quat

        status[_STATUS["encoder_age_s"]] = now - discrete.get_vector(self._enc).GetAtIndex(0)
        status[_STATUS["mocap_age_s"]] = now - discrete.get_vector(self._moc).GetAtIndex(0)
        status[_STATUS["realtime_lag_s"]] = host_now - offset - now
        status[_STATUS["driver_state"]] = DRIVER_STATE_CODES[driver_status.state]
        if driver_status.state is DriverState.HOLDING:
            status[_STATUS["holding_updates"]] += 1
        state.get_mutable_abstract_state(int(self._message)).set_value(driver_status.message)
        if driver_status.faulted:
            status[_STATUS["faulted"]] = 1.0
            status[_STATUS["fault_time_s"]] = now
            return EventStatus.ReachedTermination(self, f"Allegro hand faulted: {driver_status.message}")
        return EventStatus.Succeeded()
