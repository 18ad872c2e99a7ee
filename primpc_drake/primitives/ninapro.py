"""NinaPro CyberGlove recordings -> Allegro flexion-joint trajectories -> a grasp primitive.

The paper's grasp primitive (Sec. III-C) comes from NinaPro glove data: 25 right-handed
subjects performing 20 grasps, human flexion angles mapped straight onto the Allegro
flexion joints of index, middle, ring and thumb (no kinematic retargeting), the little
finger discarded, the abduction/adduction joints left out of the basis (zero rows of
Phi, driven by the residual alone), then PCA with gamma = 0.9 (5 components).

NinaPro needs registration, so the files are not shipped; a user points
``extract_ninapro_primitive`` (``primpc primitives extract --ninapro DIR``) at them.

Files. One ``.mat`` per subject and exercise: DB1 names ``S{n}_A1_E{k}.mat``, DB2 names
``S{n}_E{k}_A1.mat``; both are accepted in any directory. Variables used: ``glove``
(T, 22) CyberGlove II sensors, ``restimulus`` (T, 1) the movement label re-aligned to the
actual motion (0 = rest), ``rerepetition`` (T, 1) its repetition index, ``subject`` and
``exercise`` (checked against the file name). Optional ``frequency`` gives the sampling
rate; otherwise DB1's 100 Hz or DB2's 2 kHz is assumed (``NinaproConfig.source_rate_hz``
overrides). MATLAB v7.3 (HDF5) files are not readable by scipy and are refused by name.

Grasp movements. The paper's "20 different grasp motions" are movements 1-20 of
NinaPro exercise C ("grasping and functional movements": large diameter ... power disk);
21-23 (open a bottle, turn a screw, cut) are functional, not grasps. Exercise C is
DB1's exercise 3 with labels 1-23, and DB2's exercise 2 with labels 18-40 (DB2 numbers
movements across exercises), hence the per-database defaults below.

Handedness. The .mat files do not record it; list left-handed subjects in
``left_handed_subjects`` (from the database's subject table) and they are skipped.

Channel map (``GloveJoint``; 0-based columns of ``glove``). NinaPro's glove columns are
the CyberGlove II sensors in the manufacturer's order (``CYBERGLOVE_SENSORS``). The
default map takes the three flexion sensors of index, middle and ring (inner = MCP,
middle = PIP, outer = DIP) onto Allegro joints 1, 2, 3 of ff, mf, rf, and the thumb's
inner/outer flexion onto ``tha2``/``tha3``, the two thumb joints that flex about the same
axis as the fingers' flexion joints. Excluded, so zero rows of Phi: the abduction joints
``ffa0``/``mfa0``/``rfa0`` (the glove's abduction sensors measure the spread *between*
neighbouring fingers, not one finger's angle) and the thumb base ``tha0`` (opposition
rotation) and ``tha1`` (twist about the thumb's axis), which have no flexion
counterpart; the little finger (sensors 15-18), palm arch and wrist (19-21) are
discarded. Pass your own ``mapping`` to change any of it.

Units and calibration (``units``):

* ``"deg"`` / ``"rad"``: already-calibrated joint angles; ``q = sign * angle`` (rad).
* ``"raw"`` (DB1/DB2 ``glove`` holds *uncalibrated* sensor readings, roughly
  proportional to the joint angles): ``raw_calibration = "linear"`` applies
  per-sensor ``deg = gain * raw + offset`` (``raw_gain_deg``, ``raw_offset_deg``, 22
  each, e.g. from a CyberGlove calibration), then as ``"deg"``; ``"range"`` (default)
  calibrates each file from its own data: the ``range_percentiles`` (1st, 99th) of a
  sensor over the whole recording (rests included, so the low end is the relaxed open
  hand) map linearly onto ``[0, rom_deg]`` of that joint, a typical human active range
  (``GloveJoint.rom_deg``).

All results are clipped to the Allegro joint limits.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
from collections.abc import Sequence

import numpy as np

from primpc_drake.core.allegro_hand import ACTUATOR_LIMITS_RAD, ACTUATORS, HAND_PREFIX
from primpc_drake.core.config_checks import Config, integer, one_of, positive, within
from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.io import save_primitive
from primpc_drake.primitives.primitive import Primitive

CYBERGLOVE_SENSORS = (
    "thumb_rotation",
    "thumb_inner",
    "thumb_outer",
    "thumb_index_abduction",
    "index_inner",
    "index_middle",
    "index_outer",
    "middle_inner",
    "middle_middle",
    "middle_outer",
    "middle_index_abduction",
    "ring_inner",
    "ring_middle",
    "ring_outer",
    "ring_middle_abduction",
    "little_inner",
    "little_middle",
    "little_outer",
    "little_ring_abduction",
    "palm_arch",
    "wrist_pitch",
    "wrist_yaw",
)
NUM_SENSORS = len(CYBERGLOVE_SENSORS)
MAX_RATE_HZ = 10_000.0


@dataclasses.dataclass(frozen=True)
class GloveJoint(Config):
    """One Allegro joint driven by one glove sensor.

    ``channel``: 0-based column of ``glove``; ``sign``: +1 or -1 (flexion positive);
    ``rom_deg``: the human active range the ``"range"`` calibration maps a sensor onto.
    """

    actuator: str
    channel: int
    sign: float = 1.0
    rom_deg: float = 90.0

    def check(self) -> None:
        one_of(self, "actuator", ACTUATORS)
        integer(self, "channel", 0, NUM_SENSORS - 1)
        one_of(self, "sign", (1, -1))
        positive(self, "rom_deg")


def _finger(prefix: str, inner: int) -> tuple[GloveJoint, ...]:
    # MCP, PIP, DIP active ranges ~90, 100, 80 deg (typical adult values).
    return (
        GloveJoint(f"{HAND_PREFIX}{prefix}a1", inner, rom_deg=90.0),
        GloveJoint(f"{HAND_PREFIX}{prefix}a2", inner + 1, rom_deg=100.0),
        GloveJoint(f"{HAND_PREFIX}{prefix}a3", inner + 2, rom_deg=80.0),
    )


DEFAULT_MAPPING: tuple[GloveJoint, ...] = (
    *_finger("ff", 4),
    *_finger("mf", 7),
    *_finger("rf", 11),
    GloveJoint(f"{HAND_PREFIX}tha2", 1, rom_deg=60.0),  # thumb MCP
    GloveJoint(f"{HAND_PREFIX}tha3", 2, rom_deg=80.0),  # thumb IP
)
# The joints the glove primitive spans, actuator order; every other one gets a zero row.
FLEXION_ACTUATORS = tuple(a for a in ACTUATORS if a in {j.actuator for j in DEFAULT_MAPPING})

# database -> (grasp exercise, its 20 grasp labels in restimulus, glove rate Hz)
DATABASES = {"db1": (3, tuple(range(1, 21)), 100.0), "db2": (2, tuple(range(18, 38)), 2000.0)}
_NAME_PATTERNS = (
    re.compile(r"^S(\d+)_A1_E(\d+)\.mat$", re.IGNORECASE),  # DB1
    re.compile(r"^S(\d+)_E(\d+)_A1\.mat$", re.IGNORECASE),
)  # DB2 and later


@dataclasses.dataclass(frozen=True)
class NinaproConfig(Config):
    """Which recordings to use and how glove readings become joint angles (rad).

    Rates in Hz, durations in s; see the module docstring for every choice.
    """

    database: str = "db1"
    exercise: int | None = None  # default: the database's grasp exercise (C)
    movements: tuple[int, ...] | None = None  # restimulus labels; default: the 20 grasps
    subjects: tuple[int, ...] | None = None  # None: every subject found
    left_handed_subjects: tuple[int, ...] = ()
    units: str = "raw"  # "raw" | "deg" | "rad"
    raw_calibration: str = "range"  # "range" | "linear" (units = "raw" only)
    raw_gain_deg: tuple[float, ...] | None = None  # (22,) deg per raw unit, "linear"
    raw_offset_deg: tuple[float, ...] | None = None  # (22,) deg, "linear"
    range_percentiles: tuple[float, float] = (1.0, 99.0)
    source_rate_hz: float | None = None  # None: the file's `frequency`, else the database's rate
    rate_hz: float = 100.0  # output rate of the trajectories
    pad_s: float = 0.0  # rest context kept before and after each movement
    min_segment_s: float = 0.2  # shorter movement segments are skipped (label glitches)
    mapping: tuple[GloveJoint, ...] = DEFAULT_MAPPING

    def check(self) -> None:
        one_of(self, "database", tuple(sorted(DATABASES)))
        if self.exercise is not None:
            integer(self, "exercise", minimum=1)
        for name in ("movements", "subjects", "left_handed_subjects"):
            value = getattr(self, name)
            if value is None:
                continue
            if not all(int(v) == v and v >= 1 for v in value) or (name != "left_handed_subjects" and not value):
                raise ValueError(f"NinaproConfig.{name} must hold integers >= 1, got {value!r}")
        one_of(self, "units", ("raw", "deg", "rad"))
        one_of(self, "raw_calibration", ("range", "linear"))
        if self.units == "raw" and self.raw_calibration == "linear":
            for name in ("raw_gain_deg", "raw_offset_deg"):
                value = getattr(self, name)
                if (
                    value is None
                    or len(value) != NUM_SENSORS
                    or not all(
                        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and abs(v) <= 1e4
                        for v in value
                    )
                ):
                    raise ValueError(
                        f"NinaproConfig.{name} must be {NUM_SENSORS} numbers within +-1e4 deg for linear calibration"
                    )
        low, high = self.range_percentiles
        if not 0.0 <= low < high <= 100.0:
            raise ValueError(
                f"NinaproConfig.range_percentiles must satisfy 0 <= low < high <= 100, got {self.range_percentiles!r}"
            )
        # Glove rates: CyberGlove II streams at up to ~150 Hz, DB2 resampled it to 2 kHz.
        for name in ("source_rate_hz", "rate_hz"):
            if getattr(self, name) is not None:
                positive(self, name)
                within(self, name, 0.0, MAX_RATE_HZ, "Hz")
        for name in ("pad_s", "min_segment_s"):
            within(self, name, 0.0, 60.0, "s")
        actuators = [j.actuator for j in self.mapping]
        if not actuators or len(set(actuators)) != len(actuators):
            raise ValueError(f"NinaproConfig.mapping must map each actuator once, got {actuators}")

    @property
    def grasp_exercise(self) -> int:
        return self.exercise if self.exercise is not None else DATABASES[self.database][0]

    @property
    def grasp_movements(self) -> tuple[int, ...]:
        return tuple(self.movements) if self.movements is not None else DATABASES[self.database][1]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The mapped actuators in actuator order (the primitive's joints)."""
        mapped = {j.actuator for j in self.mapping}
        return tuple(a for a in ACTUATORS if a in mapped)


@dataclasses.dataclass(frozen=True, eq=False)
class NinaproRecording:
    """One file's glove data resampled to ``rate_hz``: glove (T, 22), labels (T,) ints."""

    path: pathlib.Path
    subject: int
    exercise: int
    rate_hz: float
    glove: np.ndarray
    restimulus: np.ndarray
    rerepetition: np.ndarray


def parse_file_name(path: str | pathlib.Path) -> tuple[int, int] | None:
    """(subject, exercise) from a DB1 (``S1_A1_E3.mat``) or DB2 (``S1_E2_A1.mat``) name."""
    name = pathlib.Path(path).name
    for pattern in _NAME_PATTERNS:
        match = pattern.match(name)
        if match:
            return int(match.group(1)), int(match.group(2))
    return None


def find_ninapro_files(directory: str | pathlib.Path) -> list[tuple[pathlib.Path, int, int]]:
    """(path, subject, exercise) of every NinaPro-named .mat file under ``directory``, sorted."""
    root = pathlib.Path(directory)
    if not root.is_dir():
        raise ValueError(f"NinaPro directory {root} does not exist")
    found = []
    for path in sorted(root.rglob("*")):
        parsed = parse_file_name(path) if path.is_file() else None
        if parsed is not None:
            found.append((path, *parsed))
    return found


def _scalar(path: pathlib.Path, contents: dict, name: str) -> int:
    value = np.asarray(contents[name])
    if value.size != 1 or not np.issubdtype(value.dtype, np.number):
        raise ValueError(f"NinaPro file {path}: variable {name!r} must be one number, got shape {value.shape}")
    number = float(value.ravel()[0])
    if not (math.isfinite(number) and number == int(number)):
        raise ValueError(f"NinaPro file {path}: variable {name!r} must be an integer, got {number!r}")
    return int(number)


def _labels(path: pathlib.Path, contents: dict, name: str, length: int) -> np.ndarray:
    value = np.asarray(contents[name])
    if value.ndim not in (1, 2) or (value.ndim == 2 and 1 not in value.shape) or value.size != length:
        raise ValueError(
            f"NinaPro file {path}: {name!r} must be a ({length}, 1) column like glove, got shape {value.shape}"
        )
    value = value.astype(float).ravel()
    if not np.all(np.isfinite(value)) or np.any(value != np.round(value)) or np.any(value < 0):
        raise ValueError(f"NinaPro file {path}: {name!r} must hold non-negative integers")
    return value.astype(int)


def load_ninapro_file(path: str | pathlib.Path, config: NinaproConfig = NinaproConfig()) -> NinaproRecording:
    """Read and validate one file and resample it to ``config.rate_hz``.

    ValueError naming the file (and variable) for: unreadable or v7.3 files, missing
    variables, a ``glove`` that is not (T, 22) finite numbers, labels of another length,
    and a ``subject``/``exercise`` that contradicts the file name.
    """
    import scipy.io

    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"NinaPro file {path} does not exist")
    try:
        contents = scipy.io.loadmat(path)
    except NotImplementedError:
        raise ValueError(
            f"NinaPro file {path} is a MATLAB v7.3 (HDF5) file, which scipy cannot read; "
            "re-save it with MATLAB's save -v7"
        ) from None
    except Exception as exc:  # noqa: BLE001 -- scipy raises several types for garbage input
        raise ValueError(f"NinaPro file {path} is not a readable .mat file ({type(exc).__name__}: {exc})") from None
    missing = [name for name in ("glove", "restimulus", "rerepetition", "subject", "exercise") if name not in contents]
    if missing:
        raise ValueError(f"NinaPro file {path} lacks variable(s) {missing}")
    glove = np.asarray(contents["glove"])
    if (
        glove.ndim != 2
        or glove.shape[1] != NUM_SENSORS
        or glove.shape[0] < 2
        or not np.issubdtype(glove.dtype, np.number)
        or np.issubdtype(glove.dtype, np.complexfloating)
    ):
        raise ValueError(
            f"NinaPro file {path}: 'glove' must be (T, {NUM_SENSORS}) real numbers (CyberGlove II), "
            f"got {glove.dtype} of shape {glove.shape}"
        )
    glove = glove.astype(float)
    if not np.all(np.isfinite(glove)):
        raise ValueError(f"NinaPro file {path}: 'glove' contains NaN or inf")
    restimulus = _labels(path, contents, "restimulus", glove.shape[0])
    rerepetition = _labels(path, contents, "rerepetition", glove.shape[0])
    subject, exercise = _scalar(path, contents, "subject"), _scalar(path, contents, "exercise")
    named = parse_file_name(path)
    if named is not None and named != (subject, exercise):
        raise ValueError(
            f"NinaPro file {path}: its variables say subject {subject}, exercise {exercise}, "
            f"its name says subject {named[0]}, exercise {named[1]}"
        )
    rate = config.source_rate_hz
    if rate is None:
        rate = float(_scalar(path, contents, "frequency")) if "frequency" in contents else DATABASES[config.database][2]
    if not 0 < rate <= MAX_RATE_HZ:
        raise ValueError(f"NinaPro file {path}: sampling rate must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate!r}")
    glove, restimulus, rerepetition = _resample(glove, restimulus, rerepetition, rate, config.rate_hz)
    return NinaproRecording(path, subject, exercise, config.rate_hz, glove, restimulus, rerepetition)


def _resample(
    glove: np.ndarray, labels: np.ndarray, reps: np.ndarray, source_hz: float, target_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Glove linearly interpolated at the target times after a boxcar of one output period
    (anti-aliasing when decimating, e.g. DB2's 2 kHz -> 100 Hz); labels: the sample at or
    before each target time (labels must stay integers)."""
    if abs(source_hz - target_hz) < 1e-9 * target_hz:
        return glove, labels, reps
    width = int(round(source_hz / target_hz))
    if width > 1:
        kernel = np.ones(width) / width
        padded = np.pad(glove, ((width // 2, width - 1 - width // 2), (0, 0)), mode="edge")
        glove = np.stack([np.convolve(padded[:, c], kernel, mode="valid") for c in range(glove.shape[1])], axis=1)
    t_src = np.arange(labels.size) / source_hz
    t_out = np.arange(0.0, t_src[-1] + 0.5 / source_hz, 1.0 / target_hz)
    out = np.stack([np.interp(t_out, t_src, glove[:, c]) for c in range(glove.shape[1])], axis=1)
    index = np.clip(np.floor(t_out * source_hz + 1e-9).astype(int), 0, labels.size - 1)
    return out, labels[index], reps[index]


def movement_segments(
    recording: NinaproRecording, movements: Sequence[int], pad_s: float = 0.0, min_segment_s: float = 0.0
) -> list[tuple[int, int, slice]]:
    """(label, repetition, sample slice) of each contiguous run of a selected movement
    (``restimulus`` in ``movements``, ``rerepetition`` >= 1), padded by ``pad_s`` of the
    surrounding rest and clipped to the recording."""
    labels, reps = recording.restimulus, recording.rerepetition
    selected = np.isin(labels, list(movements)) & (reps >= 1)
    key = np.where(selected, labels * 100000 + reps, -1)
    change = np.flatnonzero(np.diff(key) != 0) + 1
    starts = np.concatenate(([0], change))
    stops = np.concatenate((change, [key.size]))
    pad = int(round(pad_s * recording.rate_hz))
    minimum = max(2, int(math.ceil(min_segment_s * recording.rate_hz - 1e-9)))
    segments = []
    for start, stop in zip(starts, stops):
        if key[start] < 0 or stop - start < minimum:
            continue
        segments.append((int(labels[start]), int(reps[start]), slice(max(0, start - pad), min(key.size, stop + pad))))
    return segments


def glove_to_joints(glove: np.ndarray, config: NinaproConfig = NinaproConfig()) -> np.ndarray:
    """(T, 22) glove readings -> (T, n) joint angles (rad) over ``config.joint_names``.

    For ``"range"`` calibration the percentiles come from ``glove`` itself: pass the
    whole recording, not one segment.
    """
    glove = np.asarray(glove, dtype=float)
    if glove.ndim != 2 or glove.shape[1] != NUM_SENSORS:
        raise ValueError(f"glove must be (T, {NUM_SENSORS}), got {glove.shape}")
    by_actuator = {j.actuator: j for j in config.mapping}
    joints = [by_actuator[name] for name in config.joint_names]
    channels = np.array([j.channel for j in joints])
    signs = np.array([j.sign for j in joints], dtype=float)
    values = glove[:, channels]
    if config.units == "rad":
        angles = signs * values
    elif config.units == "deg":
        angles = signs * np.deg2rad(values)
    elif config.raw_calibration == "linear":
        gain = np.asarray(config.raw_gain_deg, dtype=float)[channels]
        offset = np.asarray(config.raw_offset_deg, dtype=float)[channels]
        angles = signs * np.deg2rad(gain * values + offset)
    else:
        low, high = np.percentile(values, config.range_percentiles, axis=0)
        span = np.where(high - low > 0, high - low, np.inf)  # a dead sensor maps to 0 (extended)
        # Readings beyond the percentiles saturate at the ends of the range.
        fraction = np.clip((values - low) / span, 0.0, 1.0)
        # The sign picks which end of the sensor range is flexion.
        fraction = np.where(signs > 0, fraction, 1.0 - fraction)
        angles = fraction * np.deg2rad([j.rom_deg for j in joints])
    limits = np.array([ACTUATOR_LIMITS_RAD[name] for name in config.joint_names])
    return np.clip(angles, limits[:, 0], limits[:, 1])


@dataclasses.dataclass(frozen=True)
class NinaproTrajectories:
    """Joint trajectories (each (T_i, n) rad over ``joint_names``) and what went in."""

    trajectories: tuple[np.ndarray, ...]
    joint_names: tuple[str, ...]
    files: tuple[str, ...]
    subjects: tuple[int, ...]
    segments_per_movement: dict[int, int]
    skipped: tuple[str, ...]  # files not used, with the reason


def ninapro_trajectories(directory: str | pathlib.Path, config: NinaproConfig = NinaproConfig()) -> NinaproTrajectories:
    """Every selected movement segment of every selected file under ``directory``."""
    files = find_ninapro_files(directory)
    if not files:
        raise ValueError(
            f"no NinaPro files in {directory} (expected names like S1_A1_E3.mat (DB1) or S1_E2_A1.mat (DB2))"
        )
    trajectories, used, subjects, skipped = [], [], set(), []
    counts: dict[int, int] = {}
    movements = config.grasp_movements
    for path, subject, exercise in files:
        if exercise != config.grasp_exercise:
            skipped.append(f"{path.name}: exercise {exercise}, not {config.grasp_exercise}")
            continue
        if config.subjects is not None and subject not in config.subjects:
            skipped.append(f"{path.name}: subject {subject} not selected")
            continue
        if subject in config.left_handed_subjects:
            skipped.append(f"{path.name}: subject {subject} is left-handed")
            continue
        recording = load_ninapro_file(path, config)
        segments = movement_segments(recording, movements, config.pad_s, config.min_segment_s)
        if not segments:
            skipped.append(f"{path.name}: none of movements {list(movements)}")
            continue
        joints = glove_to_joints(recording.glove, config)
        for label, _, where in segments:
            trajectories.append(joints[where])
            counts[label] = counts.get(label, 0) + 1
        used.append(str(path))
        subjects.add(subject)
    if not trajectories:
        raise ValueError(f"no selected movement found in {directory}: " + "; ".join(skipped))
    return NinaproTrajectories(
        tuple(trajectories),
        config.joint_names,
        tuple(used),
        tuple(sorted(subjects)),
        dict(sorted(counts.items())),
        tuple(skipped),
    )


def extract_ninapro_primitive(
    directory: str | pathlib.Path,
    out: str | pathlib.Path | None,
    config: NinaproConfig = NinaproConfig(),
    extraction: ExtractionConfig = ExtractionConfig(gamma=0.9),
    name: str = "grasp-ninapro",
) -> Primitive:
    """The human grasp primitive over ``config.joint_names`` (write it to ``out`` unless None).

    Tasks embed it over all 16 actuators (``Primitive.embedded``), which gives the
    excluded joints their zero rows.
    """
    data = ninapro_trajectories(directory, config)
    primitive = extract_primitive(
        data.trajectories,
        data.joint_names,
        extraction,
        metadata={
            "name": name,
            "source": "NinaPro CyberGlove recordings (human grasps)",
            "how": (
                f"{config.database} exercise {config.grasp_exercise} movements {list(config.grasp_movements)}, "
                f"glove -> Allegro flexion joints, units {config.units}"
                + (f" ({config.raw_calibration} calibration)" if config.units == "raw" else "")
                + f", {config.rate_hz:g} Hz, PCA"
            ),
            "ninapro_directory": str(directory),
            "ninapro_files": list(data.files),
            "subjects": list(data.subjects),
            "left_handed_excluded": list(config.left_handed_subjects),
            "segments_per_movement": {str(k): v for k, v in data.segments_per_movement.items()},
            "mapping": [dataclasses.asdict(j) for j in config.mapping],
            "excluded_actuators": [a for a in ACTUATORS if a not in data.joint_names],
        },
    )
    if out is not None:
        save_primitive(primitive, out)
    return primitive
