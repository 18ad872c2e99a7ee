"""Typed configuration of the closed loop, loadable from YAML.

Plain dataclasses deriving ``core.config_checks.Config``, units in the field names;
each states its rules in ``check()`` (errors name ``Class.field``), run at construction
and once on a loaded tree. :func:`load_simulation_config` / :func:`config_from_yaml`
read YAML with Drake's ``yaml_load_typed`` as it is (``core.config_yaml``: the document
is first checked against the schema so that unknown keys and ill-typed values fail with
their dotted path, ``controller.mpc.latency_s: ...``). Keys left out keep their defaults.

Example (``primpc sim hold --config my.yaml``)::

    duration_s: 3.0
    plant:
      friction_scale: 0.5          # model mismatch: the plant's object is slipperier
      sensors: {mocap_latency_s: 0.005, mocap_dropout_probability: 0.05}
    controller:
      planner: {num_samples: 128}
      mpc: {timing: simulated, latency_s: 0.038}
"""

import dataclasses
import functools
import math
import os
from collections.abc import Mapping

from primpc_drake.core import config_checks as checks
from primpc_drake.core.config_yaml import load_config
from primpc_drake.planning.ensemble import check_risk
from primpc_drake.planning.optimizers import OPTIMIZERS, CemConfig, OptimizerConfig
from primpc_drake.planning.planner import PlannerConfig
from primpc_drake.planning.spline import Interpolation
from primpc_drake.scenes.cartesian_impedance import CartesianImpedanceConfig
from primpc_drake.scenes.perturb import COLLISION_FILTERS, CONES, INTEGRATORS
from primpc_drake.systems.mujoco_plant import PlantSensorsConfig
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySourceConfig
from primpc_drake.systems.state_estimator import StateEstimatorConfig
from primpc_drake.tasks.scenes import SceneConfig

# MuJoCo's defaults are 100 (solver), 50 (line search) and 50 (CCD) iterations; a step
# that needs more than 1000 has not converged and only costs time.
MAX_SOLVER_ITERATIONS = 1000
MAX_IMPRATIO = 100.0
# An object factor (friction, mass) beyond x0.01..x100 is another object, not a mismatch;
# the scene checks refuse the scaled value itself (``scenes.scene_checks``).
MISMATCH_FACTOR_RANGE = (0.01, 100.0)


def check_mismatch_factors(owner: object, *names: str) -> None:
    """Each named field is an object factor within :data:`MISMATCH_FACTOR_RANGE`."""
    low, high = MISMATCH_FACTOR_RANGE
    for name in names:
        checks.positive(owner, name)
        value = getattr(owner, name)
        if not low <= value <= high:
            raise ValueError(f"{type(owner).__name__}.{name} must be in [{low:g}, {high:g}], got {value!r}")


@dataclasses.dataclass
class PlantConfig(checks.Config):
    """The simulated robot: its MuJoCo timestep (s), object mismatch factors, solver
    iterations (0: the scene's) and sensors."""

    timestep_s: float = 0.002
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    solver_iterations: int = 0
    sensors: PlantSensorsConfig = dataclasses.field(default_factory=PlantSensorsConfig)
    # Tasks with an arm (arm-hand): "impedance", joint-level Panda dynamics under the
    # Franka's Cartesian impedance law (the plant then steps at arm_impedance.period_s);
    # "mocap_weld", the twin's welded palm. Hand-only tasks ignore both.
    arm: str = "impedance"
    arm_impedance: CartesianImpedanceConfig = dataclasses.field(default_factory=CartesianImpedanceConfig)

    def check(self) -> None:
        checks.timestep(self, "timestep_s")
        check_mismatch_factors(self, "friction_scale", "mass_scale")
        checks.integer(self, "solver_iterations", 0, MAX_SOLVER_ITERATIONS)
        checks.one_of(self, "arm", ("impedance", "mocap_weld"))


@dataclasses.dataclass
class TwinEnsembleConfig(checks.Config):
    """Robust rollouts (``planning.ensemble``): ``num_twins`` twins in all (0 or 1: off) --
    the twin of :class:`TwinConfig` and ``num_twins - 1`` more whose object friction and
    mass factors are drawn uniformly from the ranges and whose prism size is the scene's
    +- up to ``object_af_spread_m``; the planner's N rollouts are spread over them and a
    candidate's costs reduced by ``risk`` (mean | worst | cvar, over the worst
    ``cvar_fraction`` of twins). ``seed``: the draw (the same twins every run)."""

    num_twins: int = 0
    friction_scale_range: list[float] = dataclasses.field(default_factory=lambda: [0.5, 1.5])
    mass_scale_range: list[float] = dataclasses.field(default_factory=lambda: [0.5, 1.5])
    object_af_spread_m: float = 0.0
    risk: str = "mean"
    cvar_fraction: float = 0.25
    seed: int = 0

    def check(self) -> None:
        checks.integer(self, "num_twins", 0, 64)
        for name in ("friction_scale_range", "mass_scale_range"):
            checks.length(self, name, 2)
            low, high = getattr(self, name)
            if not MISMATCH_FACTOR_RANGE[0] <= low <= high <= MISMATCH_FACTOR_RANGE[1]:
                raise ValueError(
                    f"TwinEnsembleConfig.{name} must be [low, high] with {MISMATCH_FACTOR_RANGE[0]:g} <= low <= high "
                    f"<= {MISMATCH_FACTOR_RANGE[1]:g}, got {[low, high]}"
                )
        if not (isinstance(self.object_af_spread_m, int | float) and 0.0 <= self.object_af_spread_m <= 0.005):
            raise ValueError(
                f"TwinEnsembleConfig.object_af_spread_m must be in [0, 0.005] m, got {self.object_af_spread_m!r}"
            )
        check_risk("TwinEnsembleConfig", self.risk, self.cvar_fraction)
        checks.integer(self, "seed", 0)


@dataclasses.dataclass
class TwinConfig(checks.Config):
    """The planner's MuJoCo twin: timestep (s), object factors, solver iterations (0: the
    scene's), and its own physics settings (``scenes.perturb.with_twin_settings``: which
    geom pairs collide, friction cone, impratio, line-search and CCD iterations, solver
    tolerance, 0: the scene's; the integrator), chosen by ``primpc bench twin``
    (docs/log/2026-12-18-twin-performance.md). ``scenes.perturb.BASELINE_TWIN_SETTINGS``: the scene's own.
    ``friction_scale`` null: the task's own belief (``TaskEntry.twin_friction_scale``)."""

    timestep_s: float = 0.01
    friction_scale: float | None = None
    mass_scale: float = 1.0
    solver_iterations: int = 0
    collisions: str = "all"
    cone: str = "elliptic"
    impratio: float = 5.0
    ls_iterations: int = 0
    ccd_iterations: int = 0
    solver_tolerance: float = 1e-3
    integrator: str = "euler"
    ensemble: TwinEnsembleConfig = dataclasses.field(default_factory=TwinEnsembleConfig)

    def check(self) -> None:
        checks.timestep(self, "timestep_s")
        check_mismatch_factors(self, "mass_scale", *(() if self.friction_scale is None else ("friction_scale",)))
        checks.positive(self, "impratio")
        if self.impratio > MAX_IMPRATIO:
            raise ValueError(
                f"TwinConfig.impratio must be <= {MAX_IMPRATIO:g} (MuJoCo's default is 1; a larger one "
                f"makes the solver stiff, not the contact truer), got {self.impratio!r}"
            )
        checks.integer(self, "solver_iterations", 0, MAX_SOLVER_ITERATIONS)
        checks.one_of(self, "collisions", COLLISION_FILTERS)
        checks.one_of(self, "cone", tuple(CONES))
        checks.integer(self, "ls_iterations", 0, MAX_SOLVER_ITERATIONS)
        checks.integer(self, "ccd_iterations", 0, MAX_SOLVER_ITERATIONS)
        checks.one_of(self, "integrator", tuple(INTEGRATORS))
        if not (isinstance(self.solver_tolerance, int | float) and 0.0 <= self.solver_tolerance < 1.0):
            raise ValueError(
                f"TwinConfig.solver_tolerance must be in [0, 1) (0: the scene's), got {self.solver_tolerance!r}"
            )


@dataclasses.dataclass
class PlannerSettings(checks.Config):
    """``PlannerConfig`` as YAML fields (seed: the run's seed). ``optimizer``: which one and
    its own knobs, a tagged union (``optimizer: !MppiConfig {temperature: 0.1}``; untagged:
    CEM). ``nthread`` 0: all cores; ``chunk_steps`` 0: the planner's default."""

    horizon_s: float = 0.5
    num_knots: int = 6
    interpolation: str = "cubic"
    num_samples: int = 350
    iterations: int = 1
    optimizer: OptimizerConfig = dataclasses.field(default_factory=CemConfig)
    failure_cost: float = 1.0e6
    nthread: int = 0
    chunk_steps: int = 0

    def check(self) -> None:
        checks.one_of(self, "interpolation", tuple(i.value for i in Interpolation))
        checks.positive(self, "horizon_s", "failure_cost")
        if self.horizon_s > MAX_HORIZON_S:
            raise ValueError(
                f"PlannerSettings.horizon_s must be <= {MAX_HORIZON_S:g} s (every rollout simulates it; "
                f"the tasks plan 0.5 s), got {self.horizon_s!r}"
            )
        # Upper bounds: beyond them an update would not fit in memory or in a lifetime.
        checks.integer(self, "num_knots", 1, 100)
        checks.integer(self, "num_samples", 2, 100_000)
        checks.integer(self, "iterations", 1, 100)
        checks.integer(self, "nthread", 0, 256)
        checks.integer(self, "chunk_steps", 0, 100_000)
        if type(self.optimizer) not in OPTIMIZERS:
            raise ValueError(
                f"PlannerSettings.optimizer must be one of {[c.__name__ for c in OPTIMIZERS]}, got {self.optimizer!r}"
            )

    def planner_config(self, seed: int) -> PlannerConfig:
        return PlannerConfig(
            horizon_s=self.horizon_s,
            num_knots=int(self.num_knots),
            interpolation=Interpolation(self.interpolation),
            num_samples=int(self.num_samples),
            iterations=int(self.iterations),
            optimizer=self.optimizer,
            failure_cost=self.failure_cost,
            nthread=int(self.nthread) or (os.cpu_count() or 1),
            chunk_steps=int(self.chunk_steps) or None,
            seed=int(seed),
        )


@dataclasses.dataclass
class ControllerConfig(checks.Config):
    """The controller subdiagram (the part shared by simulation and hardware)."""

    estimator: StateEstimatorConfig = dataclasses.field(default_factory=StateEstimatorConfig)
    mpc: SamplingMpcConfig = dataclasses.field(default_factory=SamplingMpcConfig)
    planner: PlannerSettings = dataclasses.field(default_factory=PlannerSettings)
    source: SplineTrajectorySourceConfig = dataclasses.field(default_factory=SplineTrajectorySourceConfig)


@dataclasses.dataclass
class LoggingConfig(checks.Config):
    """What a run writes: state log period (s), plots, the Meshcat replay (frames/s)."""

    period_s: float = 0.01
    plots: bool = True
    replay: bool = True
    replay_fps: float = 30.0

    def check(self) -> None:
        checks.period(self, "period_s")
        if not (isinstance(self.replay_fps, int | float) and 1.0 <= self.replay_fps <= MAX_REPLAY_FPS):
            raise ValueError(
                f"LoggingConfig.replay_fps must be in [1, {MAX_REPLAY_FPS:g}] frames/s (faster draws frames "
                f"no screen shows), got {self.replay_fps!r}"
            )


@dataclasses.dataclass
class RunConfig(checks.Config):
    """What every closed-loop run has, simulated or on the hand: the task and its options
    (``task_options`` go to the task's factory, see ``tasks.registry``), the scene the
    twin is built from, the twin, the controller subdiagram, the seed (planner and sensor
    noise) and the duration. ``SimulationConfig`` and ``config.hardware.HardwareConfig``
    add what only they have."""

    task: str = "hold"
    duration_s: float = 2.0
    seed: int = 0
    scene: SceneConfig = dataclasses.field(default_factory=SceneConfig)
    task_options: dict[str, float | bool | str] = dataclasses.field(default_factory=dict)
    twin: TwinConfig = dataclasses.field(default_factory=TwinConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)

    def check(self) -> None:
        checks.run_duration(self, "duration_s")
        checks.integer(self, "seed", 0)
        check_task_name(self, "task")
        check_task_options_values(self)
        if self.duration_s < MIN_DURATION_S:
            raise ValueError(f"{type(self).__name__}.duration_s must be >= {MIN_DURATION_S} s, got {self.duration_s!r}")
        checks.check_timing(self)  # every loop of the run, in this config's own parts and its subclass's


@dataclasses.dataclass
class SimulationConfig(RunConfig):
    """One closed-loop simulation: a :class:`RunConfig` plus the simulated robot (``plant``:
    its timestep, mismatch factors and sensors) and what the run folder gets (``logging``)."""

    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    logging: LoggingConfig = dataclasses.field(default_factory=LoggingConfig)

    def check(self) -> None:
        super().check()
        # Each logger keeps its rows in memory until the run ends: bound them.
        periods = {LOG_PERIOD_FIELDS[signal]: period_s for signal, period_s in log_periods(self).items()}
        for label, period_s in periods.items():
            if self.duration_s / period_s > checks.MAX_LOG_ROWS:
                raise ValueError(
                    f"SimulationConfig: {self.duration_s:g} s at a {label} of {period_s:g} s logs more than "
                    f"{checks.MAX_LOG_ROWS} rows (held in memory until the run ends); shorten the run or the rate"
                )


# The field that sets each logged signal's sample period (run folders' schema.json says it too).
LOG_PERIOD_FIELDS = {
    "true_state": "logging.period_s",
    "command": "controller.source.period_s",
    "source_status": "controller.source.period_s",
    "plan_info": "controller.source.period_s",
    "estimate": "controller.estimator.period_s",
    "mocap": "plant.sensors.mocap_period_s",
}


def log_periods(config: SimulationConfig) -> dict[str, float]:
    """The sample period (s) of each logged signal, read from the field that sets it."""
    return {signal: functools.reduce(getattr, path.split("."), config) for signal, path in LOG_PERIOD_FIELDS.items()}


MAX_HORIZON_S = 5.0  # 500 twin steps per rollout at the 10 ms twin, 10x the tasks' horizon
MAX_REPLAY_FPS = 1000.0  # beyond a screen's refresh (60-240 Hz) and the log's own 100 rows/s
MIN_DURATION_S = 0.001  # shorter runs hold no planner update, no log row: nothing to show


def check_task_options_values(owner: object) -> None:
    """``owner.task_options`` is a mapping of option name to a bool, number or text (what
    YAML and ``--option`` give; an option left at its default is left out, never null)."""
    options = owner.task_options
    label = f"{type(owner).__name__}.task_options"
    if not isinstance(options, Mapping):
        raise ValueError(f"{label} must be a mapping of option: value, got {options!r}")
    for key, value in options.items():
        if not isinstance(key, str) or not isinstance(value, bool | int | float | str):
            raise ValueError(
                f"{label}.{key}: expected true/false, a number or text, got {value!r} "
                "(leave an option out for its default)"
            )


def check_task_name(owner: object, name: str) -> None:
    """The field ``name`` of ``owner`` names a registered task. Only the name: the
    options are checked against the task that finally runs (:func:`check_task_selection`),
    since a file's ``task_options`` may be meant for the task a command line picks."""
    from primpc_drake.tasks.registry import task_names

    value = getattr(owner, name)
    known = task_names()
    if not isinstance(value, str) or value not in known:
        raise ValueError(f"{type(owner).__name__}.{name}: unknown task {value!r}; known tasks: {known}")


def check_task_selection(config: object) -> None:
    """``config.task_options`` are valid options of ``config.task`` (types, ranges, the
    primitive files they name); for a config about to run, before anything is built."""
    from primpc_drake.tasks.registry import check_task_options

    check_task_options(config.task, config.task_options)


# -- YAML (core.config_yaml) -----------------------------------------------------------


def config_from_yaml(
    data: str | None = None,
    filename: str | os.PathLike | None = None,
    schema: type = None,
    defaults: object = None,
    source: str | None = None,
) -> object:
    """:func:`core.config_yaml.load_config`; the schema defaults to ``type(defaults)``,
    else :class:`SimulationConfig`."""
    if schema is None:
        schema = type(defaults) if defaults is not None else SimulationConfig
    return load_config(schema, data=data, filename=filename, defaults=defaults, source=source)


def load_simulation_config(filename: str | os.PathLike, defaults: SimulationConfig | None = None) -> SimulationConfig:
    """:class:`SimulationConfig` from a YAML file; keys not given keep ``defaults``."""
    return config_from_yaml(filename=filename, schema=SimulationConfig, defaults=defaults)


def config_to_yaml(config: object) -> str:
    """YAML text of a config dataclass (round-trips through :func:`config_from_yaml`)."""
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(config)


def config_as_dict(config: object) -> dict:
    """Plain nested dict (JSON-safe) of a config dataclass."""

    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return str(value)
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [clean(v) for v in value]
        return value

    return clean(dataclasses.asdict(config))
