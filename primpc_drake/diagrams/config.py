"""Typed configuration of the closed loop, loadable from YAML.

All configs are frozen dataclasses with units in the field names, validated in
``__post_init__`` (errors name ``Class.field``). :func:`load_simulation_config` reads
YAML with ``pydrake.common.yaml.yaml_load_typed``; because that loader assigns fields
one by one (impossible on frozen dataclasses) and reads string annotations literally,
it loads into an automatically derived *mutable mirror* of the schema (same field
names, resolved types, tuples as lists) and the result is converted back, which runs
every ``__post_init__``. Before loading, the document is checked against the schema so
that unknown keys and ill-typed values fail with their dotted path
(``controller.mpc.latency_s: ...``). Keys left out keep their defaults.

Example (``primpc sim hold --config my.yaml``)::

    duration_s: 3.0
    plant:
      friction_scale: 0.5          # model mismatch: the plant's object is slipperier
      sensors: {mocap_latency_s: 0.005, mocap_dropout_probability: 0.05}
    controller:
      planner: {num_samples: 128}
      mpc: {timing: simulated, latency_s: 0.038}
"""

import copy
import dataclasses
import math
import os
import types
import typing
from collections.abc import Mapping

from primpc_drake.core import config_checks as checks
from primpc_drake.core.paths import read_text_file
from primpc_drake.core.yaml_text import check_yaml_text
from primpc_drake.models.cartesian_impedance import CartesianImpedanceConfig
from primpc_drake.models.perturb import COLLISION_FILTERS, CONES, INTEGRATORS
from primpc_drake.planning.ensemble import check_risk
from primpc_drake.planning.optimizers import OPTIMIZERS, CemConfig, OptimizerConfig
from primpc_drake.planning.planner import PlannerConfig
from primpc_drake.planning.spline import Interpolation
from primpc_drake.systems.mujoco_plant import PlantSensorsConfig
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySourceConfig
from primpc_drake.systems.state_estimator import StateEstimatorConfig
from primpc_drake.tasks.scenes import SceneConfig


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
        checks.positive(self, "timestep_s", "friction_scale", "mass_scale")
        checks.integer(self, "solver_iterations", 0)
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
            if not 0.0 < low <= high:
                raise ValueError(
                    f"TwinEnsembleConfig.{name} must be [low, high] with 0 < low <= high, got {[low, high]}"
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
    scene's), and its own physics settings (``models.perturb.with_twin_settings``: which
    geom pairs collide, friction cone, impratio, line-search and CCD iterations, solver
    tolerance, 0: the scene's; the integrator), chosen by ``primpc bench twin``
    (docs/twin_performance.md). ``models.perturb.BASELINE_TWIN_SETTINGS``: the scene's own."""

    timestep_s: float = 0.01
    friction_scale: float = 1.0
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
        checks.positive(self, "timestep_s", "friction_scale", "mass_scale", "impratio")
        checks.integer(self, "solver_iterations", 0)
        checks.one_of(self, "collisions", COLLISION_FILTERS)
        checks.one_of(self, "cone", tuple(CONES))
        checks.integer(self, "ls_iterations", 0)
        checks.integer(self, "ccd_iterations", 0)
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
        # Upper bounds: beyond them an update would not fit in memory or in a lifetime.
        checks.integer(self, "num_knots", 1, 100)
        checks.integer(self, "num_samples", 2, 100_000)
        checks.integer(self, "iterations", 1, 100)
        checks.integer(self, "nthread", 0, 256)
        checks.integer(self, "chunk_steps", 0)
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
        checks.positive(self, "period_s", "replay_fps")


@dataclasses.dataclass
class RunConfig(checks.Config):
    """What every closed-loop run has, simulated or on the hand: the task and its options
    (``task_options`` go to the task's factory, see ``tasks.registry``), the scene the
    twin is built from, the twin, the controller subdiagram, the seed (planner and sensor
    noise) and the duration. ``SimulationConfig`` and ``diagrams.hardware.HardwareConfig``
    add what only they have."""

    task: str = "hold"
    duration_s: float = 2.0
    seed: int = 0
    scene: SceneConfig = dataclasses.field(default_factory=SceneConfig)
    task_options: dict[str, float | bool | str] = dataclasses.field(default_factory=dict)
    twin: TwinConfig = dataclasses.field(default_factory=TwinConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)

    def check(self) -> None:
        checks.positive(self, "duration_s")
        checks.integer(self, "seed", 0)
        check_task_name(self, "task")
        check_task_options_values(self)
        if self.duration_s < MIN_DURATION_S:
            raise ValueError(f"{type(self).__name__}.duration_s must be >= {MIN_DURATION_S} s, got {self.duration_s!r}")


@dataclasses.dataclass
class SimulationConfig(RunConfig):
    """One closed-loop simulation: a :class:`RunConfig` plus the simulated robot (``plant``:
    its timestep, mismatch factors and sensors) and what the run folder gets (``logging``)."""

    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    logging: LoggingConfig = dataclasses.field(default_factory=LoggingConfig)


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


# -- YAML ------------------------------------------------------------------------------

_SCALARS = (bool, int, float, str)


def _field_types(cls: type) -> dict[str, object]:
    return {f.name: f.type for f in dataclasses.fields(cls) if f.init}


def _union_members(tp: object) -> dict[str, type]:
    """Class name -> class of the dataclasses in a Union annotation (empty otherwise)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return {}
    return {a.__name__: a for a in typing.get_args(tp) if dataclasses.is_dataclass(a)}


# Fields that moved: the error says where they went.
_MOVED = {("PlannerSettings", "num_elites"): "controller.planner.optimizer: !CemConfig {num_elites: N}"}


def _scalar_ok(value: object, tp: object) -> bool:
    """What Drake's loader would take for ``tp`` (YAML 1.1 reads ``1e-3`` as text)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return any(_scalar_ok(value, a) for a in typing.get_args(tp) if a is not type(None))
    if isinstance(value, bool):
        return tp is bool
    if tp is float:
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                return False
            return True
        return isinstance(value, int | float)
    if tp is int:
        if isinstance(value, str):
            try:
                int(value)
            except ValueError:
                return False
            return True
        return isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    if tp is str:
        return isinstance(value, str)
    return tp is not bool


def _check_value(value: object, tp: object, here: str) -> None:
    members = _union_members(tp)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if value is None and type(None) in args:
        return
    if dataclasses.is_dataclass(tp):
        _check_document(value, tp, here)
    elif members:
        if not isinstance(value, Mapping):
            raise ValueError(
                f"{here}: expected a mapping, tagged with one of {['!' + m for m in members]}, got {value!r}"
            )
        tag = str(value.get("_tag", "!" + next(iter(members))))[1:]
        if tag not in members:
            raise ValueError(f"{here}: unknown tag !{tag}; one of {['!' + m for m in members]}")
        _check_document(value, members[tag], here, union_member=True)
    elif origin is list:
        if not isinstance(value, list):
            raise ValueError(f"{here}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check_value(item, args[0], f"{here}[{i}]")
    elif origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{here}: expected a mapping, got {value!r}")
        for key, item in value.items():
            if not isinstance(item, _SCALARS) or not _scalar_ok(item, args[1]):
                raise ValueError(f"{here}.{key}: expected a number, bool or string, got {item!r}")
    elif not isinstance(value, _SCALARS) or not _scalar_ok(value, tp):
        name = getattr(tp, "__name__", None) or " or ".join(a.__name__ for a in args if a is not type(None))
        raise ValueError(f"{here}: expected {name}, got {value!r}")


def _check_document(document: object, cls: type, path: str = "", union_member: bool = False) -> None:
    """Unknown keys, missing required keys and wrongly typed values, each named by its
    dotted path -- Drake's loader would refuse them too, without the path."""
    where = path or "the top level"
    if not isinstance(document, Mapping):
        raise ValueError(f"{where}: expected a mapping of {cls.__name__} fields, got {document!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    if "_tag" in document and not union_member:
        raise ValueError(
            f"{where}: a tag ({document['_tag']}) belongs only on a choice of types "
            f"(controller.planner.optimizer), not on a {cls.__name__}"
        )
    unknown = sorted(set(document) - set(fields) - {"_tag"})
    if unknown:
        moved = [f"{name} is now {_MOVED[cls.__name__, name]}" for name in unknown if (cls.__name__, name) in _MOVED]
        raise ValueError(
            f"{where}: unknown field(s) {unknown} for {cls.__name__}; known: {sorted(fields)}"
            + (f" ({'; '.join(moved)})" if moved else "")
        )
    for name, field in fields.items():
        here = f"{path}.{name}" if path else name
        if name in document:
            _check_value(document[name], field.type, here)
        elif field.metadata.get("required"):
            raise ValueError(f"{here}: required field of {cls.__name__} is missing")


def config_from_yaml(
    data: str | None = None,
    filename: str | os.PathLike | None = None,
    schema: type = None,
    defaults: object = None,
    source: str | None = None,
) -> object:
    """``schema`` (a config dataclass) from YAML text or a file, by Drake's
    ``yaml_load_typed``; keys left out keep ``defaults`` (else the schema's own). The
    document is checked first (dotted paths), the loaded tree once after (``check_all``)."""
    from pydrake.common.yaml import yaml_load, yaml_load_typed

    if (data is None) == (filename is None):
        raise ValueError("give exactly one of data= and filename=")
    if schema is None:
        schema = type(defaults) if defaults is not None else SimulationConfig
    source = source or ("config" if filename is None else str(filename))
    if filename is not None:
        data = read_text_file(filename, "config file")  # missing, a folder, binary: say so
    check_yaml_text(data, source)
    try:
        document = yaml_load(data=data)
    except Exception as exc:  # noqa: BLE001 -- yaml syntax errors of any kind
        raise ValueError(f"{source}: not valid YAML: {exc}") from None
    try:
        _check_document({} if document is None else document, schema)
        with checks.deferred():
            start = copy.deepcopy(defaults) if defaults is not None else schema()
            loaded = yaml_load_typed(schema=schema, data=data, defaults=start) if document else start
        checks.check_all(loaded)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ValueError(f"{source}: {exc}") from None
    return loaded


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
