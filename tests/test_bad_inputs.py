"""A catalogue of bad inputs through the real ``primpc`` entry point, in-process.

Each case must give a non-zero exit, exactly one line on stderr that names the field,
option or file at fault, no traceback, and leave the working folder exactly as it was
(no run folder, no half-written output). The cases run in a fresh folder holding the bad
files they refer to; ``{d}`` in an argument is that folder.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from primpc_drake.cli import main

ROTATION_PRIMITIVE_NO_CYCLE = str(
    pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "rotation_primitive_40mm.npz"
)
TINY_BASE = {
    "controller": {"planner": {"num_samples": 8, "optimizer": {"num_elites": 2}}},
    "logging": {"plots": False, "replay": False},
}


def campaign(conditions, **extra) -> str:
    return yaml.safe_dump(
        {"name": "bad", "trials": 1, "duration_s": 0.1, "base": TINY_BASE, "conditions": conditions, **extra}
    )


def _npy_bytes(array) -> bytes:
    import io

    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


GOOD_TRAJECTORY = np.zeros((5, 16))
# name -> contents (bytes or text) of the bad files every case can use.
FILES = {
    "random.npy": bytes(range(256)) * 4,
    "truncated.npy": _npy_bytes(np.ones((50, 16)))[:300],
    "strings.npy": _npy_bytes(np.array([["a"] * 16] * 3)),
    "objects.npy": _npy_bytes(np.array([[object()] * 16] * 2, dtype=object)),
    "nan.npy": _npy_bytes(np.full((4, 16), np.nan)),
    "narrow.npy": _npy_bytes(np.zeros((4, 15))),
    "empty.npy": _npy_bytes(np.zeros((0, 16))),
    "latin1.csv": ("é," * 15 + "é\n").encode("latin-1"),
    "ragged.csv": "\n".join([",".join(["0.1"] * 16), ",".join(["0.1"] * 15), ",".join(["0.1"] * 16)]) + "\n",
    "letters.csv": "\n".join([",".join(["0.1"] * 16), ",".join(["x"] * 16)]) + "\n",
    "empty.csv": "",
    "traj.txt": "0.1\n",
    "binary.yaml": bytes(range(256)) * 8,
    "broken.yaml": "duration_s: [1, 2\n",
    "list.yaml": "- 1\n- 2\n",
    "scalar.yaml": "17\n",
    "unknown_task.yaml": "task: juggle\n",
    "bad_option.yaml": "task_options: {w_pos: abc}\n",
    "nan_option.yaml": "task_options: {w_pos: .nan}\n",
    "maybe_option.yaml": "task_options: {drop_constraint: maybe}\n",
    "options_not_mapping.yaml": "task_options: 5\n",
    "option_list.yaml": "task_options: {w_pos: [1, 2]}\n",
    "unknown_field.yaml": "duratoin_s: 3\n",
    "negative_duration.yaml": "duration_s: -1\n",
    "zero_timestep.yaml": "plant: {timestep_s: 0}\n",
    "elites.yaml": "controller: {planner: {num_samples: 8, optimizer: !CemConfig {num_elites: 0}}}\n",
    "bad_timing.yaml": "controller: {mpc: {timing: sometimes}}\n",
    "hw_simulated.yaml": "controller: {mpc: {timing: simulated}}\n",
    "hw_bad_option.yaml": "task: rotation\ntask_options: {direction: 2}\n",
    "not_a_primitive.npz": "this is text, not a zip archive\n",
    "truncated.npz": b"PK\x03\x04" + bytes(40),
    "campaign_unknown_task.yaml": campaign([{"name": "a", "task": "juggle"}]),
    "campaign_unknown_option.yaml": campaign([{"name": "a", "task_options": {"w_spin": 1}}]),
    "campaign_bad_option.yaml": campaign([{"name": "a", "task_options": {"w_pos": "abc"}}]),
    "campaign_nan_option.yaml": campaign([{"name": "a", "task_options": {"w_pos": float("nan")}}]),
    "campaign_maybe.yaml": campaign([{"name": "a", "task_options": {"drop_constraint": "maybe"}}]),
    "campaign_missing_primitive.yaml": campaign([{"name": "a", "task_options": {"primitive_file": "nope.npz"}}]),
    "campaign_no_cycle.yaml": campaign(
        [{"name": "a", "task_options": {"primitive_file": ROTATION_PRIMITIVE_NO_CYCLE}}]
    ),
    "campaign_base_option.yaml": yaml.safe_dump(
        {"name": "bad", "base": {"task_options": {"w_pos": -5.0}}, "conditions": [{"name": "a"}]}
    ),
    "campaign_bad_name.yaml": campaign([{"name": "a/b"}]),
    "campaign_no_conditions.yaml": campaign([]),
    "campaign_unknown_condition.yaml": campaign(
        [{"name": "a"}], experiments=[{"name": "e", "kind": "rotation_ablation", "conditions": ["a", "zz"]}]
    ),
    "campaign_bad_kind.yaml": campaign(
        [{"name": "a"}], experiments=[{"name": "e", "kind": "rotation_tables", "conditions": ["a"]}]
    ),
    "campaign_list.yaml": "- name: a\n",
    "calibration.json": '{"gain_deg": [1, 2]}',
    "a_file": "not a folder\n",
    "opt_list.yaml": "controller: {planner: {optimizer: [1, 2]}}\n",
    "offset_text.yaml": "scene: {object_offset_m: [a, b, c]}\n",
    "tagged_plant.yaml": "plant: !Foo {timestep_s: 0.002}\n",
    "tagged_value.yaml": "duration_s: !Foo 0.05\n",
    "huge_knots.yaml": "controller: {planner: {num_knots: 100000000000}}\n",
    "huge_prism.yaml": "scene: {object_af_m: 1.0e+10}\n",
    "far_prism.yaml": "scene: {object_offset_m: [1.0e+30, 0, 0]}\n",
    "duplicate.yaml": "duration_s: 1\nduration_s: 2\n",
    "complex.npy": _npy_bytes(np.zeros((4, 16), dtype=complex)),
    "cal_str.json": json.dumps({"gain_deg": ["a"] * 22, "offset_deg": [0] * 22}),
    "campaign_report_name.yaml": campaign([{"name": "report"}]),
    "campaign_huge_trials.yaml": campaign([{"name": "a"}], trials=100000000),
    "campaign_duplicate.yaml": "name: bad\nconditions:\n  - {name: a, task: hold, task: rotation}\n",
    "campaign_huge_n.yaml": campaign([{"name": "a", "num_samples": 1000000000000}]),
    "campaign_huge_prism.yaml": campaign([{"name": "a", "object_af_m": 10.0}]),
    "solver_iterations.yaml": "plant: {solver_iterations: 1000000000}\n",
    "twin_ls_iterations.yaml": "twin: {ls_iterations: 1000000000}\n",
    "twin_impratio.yaml": "twin: {impratio: 1.0e+12}\n",
    "plant_friction_huge.yaml": "plant: {friction_scale: 1.0e+9}\n",
    "twin_mass_tiny.yaml": "twin: {mass_scale: 1.0e-9}\n",
    "ensemble_range_huge.yaml": "twin: {ensemble: {num_twins: 2, friction_scale_range: [0.5, 1.0e+9]}}\n",
}


@dataclasses.dataclass(frozen=True)
class Bad:
    """``primpc ARGV`` must fail with one stderr line containing every string of ``says``."""

    id: str
    argv: tuple[str, ...]
    says: tuple[str, ...]


def bad(id: str, argv: str, *says: str) -> Bad:
    return Bad(id, tuple(argv.split()), says)


CATALOGUE = [
    # -- primpc sim: arguments ------------------------------------------------------------
    bad("sim-unknown-task", "sim juggle", "juggle", "invalid choice"),
    bad("sim-samples-text", "sim rotation --samples many", "--samples", "many"),
    bad("sim-samples-one", "sim rotation --samples 1", "num_samples", "1"),
    bad("sim-samples-zero", "sim rotation --samples 0", "num_samples"),
    bad("sim-seconds-zero", "sim rotation --seconds 0", "duration_s"),
    bad("sim-seconds-negative", "sim rotation --seconds -2", "duration_s"),
    bad("sim-seconds-nan", "sim rotation --seconds nan", "duration_s"),
    bad("sim-seconds-inf", "sim rotation --seconds inf", "duration_s"),
    bad("sim-seed-negative", "sim rotation --seed -1", "seed"),
    bad("sim-threads-negative", "sim hold --threads -3", "nthread"),
    bad("sim-timing-choice", "sim hold --timing sometimes", "--timing", "sometimes"),
    bad("sim-unknown-flag", "sim hold --sampels 3", "--sampels"),
    # -- primpc sim --option --------------------------------------------------------------
    bad("option-text-for-float", "sim rotation --option w_pos=abc", "w_pos", "abc"),
    bad("option-nan", "sim rotation --option w_pos=nan", "w_pos", "nan"),
    bad("option-yaml-nan", "sim rotation --option w_pos=.nan", "w_pos", "finite"),
    bad("option-inf", "sim rotation --option w_par=.inf", "w_par", "inf"),
    bad("option-empty-value", "sim rotation --option w_pos=", "w_pos", "None"),
    bad("option-negative-weight", "sim hold --option w_pos=-1", "w_pos", "-1"),
    bad("option-maybe-bool", "sim rotation --option drop_constraint=maybe", "drop_constraint", "maybe"),
    bad("option-number-for-bool", "sim rotation --option gait_phase=1", "gait_phase", "true or false"),
    bad("option-fractional-int", "sim rotation --option direction=1.5", "direction", "1.5"),
    bad("option-direction-range", "sim rotation --option direction=2", "direction", "2"),
    bad("option-unknown-key", "sim rotation --option w_spin=3", "w_spin", "unknown task option"),
    bad("option-no-equals", "sim rotation --option w_pos", "--option", "KEY=VALUE"),
    bad("option-no-key", "sim rotation --option =3", "--option", "KEY=VALUE"),
    bad("option-action-space", "sim rotation --option action_space=pca", "action_space", "pca"),
    bad("option-floors-order", "sim rotation --option residual_explore_rad=0.01", "residual_explore_rad"),
    bad("option-missing-primitive", "sim rotation --option primitive_file={d}/nope.npz", "nope.npz", "does not exist"),
    bad(
        "option-text-primitive",
        "sim rotation --option primitive_file={d}/not_a_primitive.npz",
        "not_a_primitive.npz",
        "not a .npz",
    ),
    bad("option-truncated-primitive", "sim grasp --option primitive_file={d}/truncated.npz", "truncated.npz"),
    bad(
        "option-primitive-without-cycle",
        f"sim rotation --option primitive_file={ROTATION_PRIMITIVE_NO_CYCLE}",
        "rotation_primitive_40mm.npz",
        "no gait cycle",
    ),
    bad("option-grasp-weight-text", "sim grasp --option w_height=high", "w_height", "high"),
    bad("option-reorientation-cycles", "sim reorientation --option cycles=0", "cycles"),
    bad("option-arm-hand-workspace", "sim arm-hand --option workspace_x_min_m=2", "workspace_x"),
    bad("option-string-for-str-field", "sim rotation --option action_space=3", "action_space", "3"),
    # -- primpc sim --config --------------------------------------------------------------
    bad("config-missing", "sim hold --config {d}/missing.yaml", "missing.yaml", "does not exist"),
    bad("config-folder", "sim hold --config {d}", "is a directory"),
    bad("config-binary", "sim hold --config {d}/binary.yaml", "binary.yaml", "UTF-8"),
    bad("config-broken-yaml", "sim hold --config {d}/broken.yaml", "broken.yaml", "YAML"),
    bad("config-a-list", "sim hold --config {d}/list.yaml", "list.yaml"),
    bad("config-a-scalar", "sim hold --config {d}/scalar.yaml", "scalar.yaml"),
    bad("config-unknown-task", "sim hold --config {d}/unknown_task.yaml", "unknown_task.yaml", "juggle"),
    bad("config-option-text", "sim rotation --config {d}/bad_option.yaml", "w_pos", "abc"),
    bad("config-option-nan", "sim rotation --config {d}/nan_option.yaml", "w_pos", "finite"),
    bad("config-option-maybe", "sim rotation --config {d}/maybe_option.yaml", "drop_constraint", "maybe"),
    bad("config-options-not-mapping", "sim rotation --config {d}/options_not_mapping.yaml", "task_options"),
    bad("config-option-list", "sim rotation --config {d}/option_list.yaml", "task_options.w_pos"),
    bad("config-unknown-field", "sim hold --config {d}/unknown_field.yaml", "duratoin_s"),
    bad("config-negative-duration", "sim hold --config {d}/negative_duration.yaml", "duration_s"),
    bad("config-zero-timestep", "sim hold --config {d}/zero_timestep.yaml", "timestep_s"),
    bad("config-elites", "sim hold --config {d}/elites.yaml", "num_elites", "0"),
    bad("config-timing", "sim hold --config {d}/bad_timing.yaml", "timing", "sometimes"),
    # -- primpc sim --out -----------------------------------------------------------------
    bad("out-proc", "sim hold --seconds 0.01 --out /proc/primpc-run", "--out", "/proc/primpc-run"),
    bad("out-is-a-file", "sim hold --seconds 0.01 --out {d}/a_file", "--out", "a_file", "not a folder"),
    bad("out-under-a-file", "sim hold --seconds 0.01 --out {d}/a_file/run", "--out", "a_file"),
    # -- primpc diagram -------------------------------------------------------------------
    bad("diagram-out-proc", "diagram --out /proc/primpc.svg", "--out", "/proc/primpc.svg"),
    bad("diagram-out-folder", "diagram --out {d}", "--out", "is a directory"),
    bad("diagram-unknown-task", "diagram --out {d}/x.dot --task juggle", "juggle"),
    bad("diagram-config-missing", "diagram --out {d}/x.dot --config {d}/missing.yaml", "missing.yaml"),
    # -- primpc hardware (nothing here may start the emulator or a driver) ----------------
    bad("hw-json-proc", "hardware --emulate --seconds 0.5 --json /proc/primpc.json", "--json", "/proc/primpc.json"),
    bad("hw-json-folder", "hardware --emulate --seconds 0.5 --json {d}", "--json", "is a directory"),
    bad("hw-option-text", "hardware --emulate --task rotation --option w_pos=abc", "w_pos", "abc"),
    bad("hw-option-maybe", "hardware --emulate --option drop_constraint=maybe", "drop_constraint", "maybe"),
    bad("hw-option-unknown", "hardware --emulate --option w_spin=1", "w_spin"),
    bad("hw-unknown-task", "hardware --emulate --task juggle", "juggle"),
    bad("hw-timing-choice", "hardware --emulate --timing simulated", "--timing", "simulated"),
    bad("hw-timeout-negative", "hardware --emulate --position-timeout-ms -5", "position_timeout_s"),
    bad("hw-timeout-nan", "hardware --emulate --position-timeout-ms nan", "position_timeout_s"),
    bad("hw-seconds-zero", "hardware --emulate --seconds 0", "duration_s"),
    bad("hw-config-missing", "hardware --emulate --config {d}/missing.yaml", "missing.yaml"),
    bad("hw-config-simulated-timing", "hardware --emulate --config {d}/hw_simulated.yaml", "timing"),
    bad("hw-config-option-range", "hardware --emulate --config {d}/hw_bad_option.yaml", "direction"),
    bad("hw-config-binary", "hardware --emulate --config {d}/binary.yaml", "binary.yaml"),
    # -- primpc primitives extract --------------------------------------------------------
    bad("extract-no-input", "primitives extract --out {d}/p.npz", "trajectory files"),
    bad("extract-missing-file", "primitives extract {d}/nope.npy --out {d}/p.npz", "nope.npy", "does not exist"),
    bad("extract-random-npy", "primitives extract {d}/random.npy --out {d}/p.npz", "random.npy", "not a .npy"),
    bad("extract-truncated-npy", "primitives extract {d}/truncated.npy --out {d}/p.npz", "truncated.npy"),
    bad("extract-string-npy", "primitives extract {d}/strings.npy --out {d}/p.npz", "strings.npy", "numbers"),
    bad("extract-object-npy", "primitives extract {d}/objects.npy --out {d}/p.npz", "objects.npy"),
    bad("extract-nan-npy", "primitives extract {d}/nan.npy --out {d}/p.npz", "nan.npy", "NaN"),
    bad("extract-narrow-npy", "primitives extract {d}/narrow.npy --out {d}/p.npz", "narrow.npy", "(T, 16)"),
    bad("extract-empty-npy", "primitives extract {d}/empty.npy --out {d}/p.npz", "empty.npy", "(T, 16)"),
    bad("extract-latin1-csv", "primitives extract {d}/latin1.csv --out {d}/p.npz", "latin1.csv", "UTF-8"),
    bad("extract-ragged-csv", "primitives extract {d}/ragged.csv --out {d}/p.npz", "ragged.csv"),
    bad("extract-letters-csv", "primitives extract {d}/letters.csv --out {d}/p.npz", "letters.csv"),
    bad("extract-empty-csv", "primitives extract {d}/empty.csv --out {d}/p.npz", "empty.csv"),
    bad("extract-txt", "primitives extract {d}/traj.txt --out {d}/p.npz", "traj.txt", ".csv"),
    bad("extract-folder-as-file", "primitives extract {d} --out {d}/p.npz", "is not a file"),
    bad("extract-out-proc", "primitives extract {d}/random.npy --out /proc/p.npz", "--out", "/proc/p.npz"),
    bad("extract-out-under-file", "primitives extract --gait --out {d}/a_file/p.npz", "--out", "a_file"),
    bad("extract-gamma-nan", "primitives extract --gait --gamma nan --out {d}/p.npz", "gamma"),
    bad("extract-gamma-big", "primitives extract --gait --gamma 2 --out {d}/p.npz", "gamma"),
    bad("extract-components-negative", "primitives extract --gait --components -1 --out {d}/p.npz", "--components"),
    bad("extract-components-zero", "primitives extract {d}/random.npy --components 0 --out {d}/p.npz", "--components"),
    bad("extract-two-sources", "primitives extract {d}/random.npy --gait --out {d}/p.npz", "not several"),
    bad("ninapro-missing-dir", "primitives extract --ninapro {d}/nope --out {d}/p.npz", "nope"),
    bad("ninapro-empty-dir", "primitives extract --ninapro {d} --out {d}/p.npz", "no NinaPro files"),
    bad(
        "ninapro-bad-list",
        "primitives extract --ninapro {d} --ninapro-movements 1-x --out {d}/p.npz",
        "--ninapro-movements",
    ),
    bad(
        "ninapro-calibration-missing",
        "primitives extract --ninapro {d} --ninapro-calibration {d}/nope.json --out {d}/p.npz",
        "--ninapro-calibration",
    ),
    bad(
        "ninapro-calibration-short",
        "primitives extract --ninapro {d} --ninapro-calibration {d}/calibration.json --out {d}/p.npz",
        "--ninapro-calibration",
    ),
    # -- primpc primitives show -----------------------------------------------------------
    bad("show-missing", "primitives show {d}/nope.npz", "nope.npz", "does not exist"),
    bad("show-text", "primitives show {d}/not_a_primitive.npz", "not_a_primitive.npz"),
    bad("show-truncated", "primitives show {d}/truncated.npz", "truncated.npz"),
    bad("show-png-proc", f"primitives show {ROTATION_PRIMITIVE_NO_CYCLE} --png /proc/p.png", "--png", "/proc/p.png"),
    # -- primpc campaign ------------------------------------------------------------------
    bad("campaign-missing", "campaign run {d}/missing.yaml", "missing.yaml", "does not exist"),
    bad("campaign-folder", "campaign run {d}", "is a directory"),
    bad("campaign-binary", "campaign run {d}/binary.yaml", "binary.yaml", "UTF-8"),
    bad("campaign-broken-yaml", "campaign run {d}/broken.yaml", "broken.yaml", "YAML"),
    bad("campaign-a-list", "campaign run {d}/campaign_list.yaml", "campaign_list.yaml", "mapping"),
    bad("campaign-unknown-task", "campaign run {d}/campaign_unknown_task.yaml", "conditions", "juggle"),
    bad("campaign-unknown-task-dry", "campaign run {d}/campaign_unknown_task.yaml --dry-run", "juggle"),
    bad("campaign-unknown-option", "campaign run {d}/campaign_unknown_option.yaml --dry-run", "[a]", "w_spin"),
    bad("campaign-option-text", "campaign run {d}/campaign_bad_option.yaml", "[a]", "w_pos", "abc"),
    bad("campaign-option-nan", "campaign run {d}/campaign_nan_option.yaml --dry-run", "w_pos"),
    bad("campaign-option-maybe", "campaign run {d}/campaign_maybe.yaml", "drop_constraint", "maybe"),
    bad("campaign-missing-primitive", "campaign run {d}/campaign_missing_primitive.yaml", "nope.npz"),
    bad("campaign-primitive-no-cycle", "campaign run {d}/campaign_no_cycle.yaml", "no gait cycle"),
    bad("campaign-base-option", "campaign run {d}/campaign_base_option.yaml", "w_pos", "-5"),
    bad("campaign-bad-name", "campaign run {d}/campaign_bad_name.yaml", "name", "a/b"),
    bad("campaign-no-conditions", "campaign run {d}/campaign_no_conditions.yaml", "conditions"),
    bad("campaign-unknown-condition", "campaign run {d}/campaign_unknown_condition.yaml", "zz"),
    bad("campaign-bad-kind", "campaign run {d}/campaign_bad_kind.yaml", "kind", "rotation_tables"),
    bad("campaign-workers-zero", "campaign run {d}/campaign.yaml --workers 0", "--workers", "0"),
    bad("campaign-out-proc", "campaign run {d}/campaign.yaml --out /proc/primpc-campaign", "--out", "/proc"),
    bad("campaign-out-file", "campaign run {d}/campaign.yaml --out {d}/a_file", "--out", "a_file"),
    bad("campaign-report-missing", "campaign report {d}/nope", "nope"),
    bad("campaign-report-not-a-campaign", "campaign report {d}/empty_folder", "empty_folder", "campaign.yaml"),
    # -- primpc scene / bench -------------------------------------------------------------
    bad("scene-size-zero", "scene show --size-mm 0", "object_af_m"),
    bad("scene-size-nan", "scene show --size-mm nan", "object_af_m"),
    bad("scene-timestep-negative", "scene show --timestep-ms -1", "timestep"),
    bad("scene-unknown", "scene show --scene octopus", "--scene", "octopus"),
    bad("bench-unknown", "bench octopus", "octopus"),
    bad("bench-bad-flag", "bench scene --sampels 3", "--sampels"),
    bad("bench-samples-text", "bench planner --samples many", "--samples"),
    bad("no-command", "", "COMMAND"),
    # -- found by an adversarial review: each a mechanism, not a case ------------------
    bad(
        "ninapro-list-overflow",
        "primitives extract --ninapro {d} --ninapro-movements 1-99999999999999999999 --out {d}/p.npz",
        "--ninapro-movements",
    ),
    bad("ninapro-rate-huge", "primitives extract --ninapro {d} --ninapro-rate-hz 1e12 --out {d}/p.npz", "rate"),
    bad("ninapro-pad-huge", "primitives extract --ninapro {d} --ninapro-pad-s 1e300 --out {d}/p.npz", "pad_s"),
    bad(
        "ninapro-calibration-text",
        "primitives extract --ninapro {d} --ninapro-units raw --ninapro-calibration {d}/cal_str.json --out {d}/p.npz",
        "raw_gain_deg",
    ),
    bad("config-optimizer-list", "sim hold --config {d}/opt_list.yaml", "optimizer", "mapping"),
    bad("config-huge-knots", "sim hold --config {d}/huge_knots.yaml", "num_knots"),
    bad("config-offset-text", "sim hold --config {d}/offset_text.yaml", "object_offset_m[0]", "'a'"),
    bad("config-tagged-plant", "sim hold --config {d}/tagged_plant.yaml", "plant", "!Foo"),
    bad("config-tagged-value", "sim hold --config {d}/tagged_value.yaml", "!Foo", "line 1"),
    bad(
        "ninapro-pad-names-flag",
        "primitives extract --ninapro {d} --ninapro-pad-s 100 --out {d}/p.npz",
        "--ninapro-pad-s",
    ),
    bad("config-huge-prism", "sim rotation --config {d}/huge_prism.yaml", "object_af_m"),
    bad("config-far-prism", "sim rotation --config {d}/far_prism.yaml", "object_offset_m"),
    bad("config-duplicate-key", "sim hold --config {d}/duplicate.yaml", "duration_s", "twice"),
    bad("config-dev-zero", "sim hold --config /dev/zero", "/dev/zero", "regular file"),
    bad("sim-samples-huge", "sim hold --samples 1000000000000", "num_samples"),
    bad("sim-threads-huge", "sim hold --threads 100000", "nthread"),
    bad("sim-seconds-tiny", "sim hold --seconds 1e-300", "duration_s"),
    bad("sim-out-other-folder", "sim hold --seconds 0.01 --out {d}/other_stuff", "--out", "holds other things"),
    bad("sim-out-empty", "sim hold --seconds 0.01 --out", "--out"),
    bad("option-huge-weight", "sim hold --option w_rot=1e308", "w_rot"),
    bad("option-tiny-duration", "sim reorientation --option sweep_s=1e-320", "sweep_s"),
    bad("option-null", "sim rotation --option coef_explore_scale=null", "coef_explore_scale"),
    bad(
        "option-joint-missing-primitive",
        "sim grasp --option action_space=joint --option primitive_file={d}/nope.npz",
        "nope.npz",
    ),
    bad("scene-size-huge", "scene show --size-mm 1e12", "object_af_m"),
    bad("extract-complex-npy", "primitives extract {d}/complex.npy --out {d}/p.npz", "complex.npy"),
    bad("extract-out-dev-null", "primitives extract --gait --out /dev/null", "--out", "regular file"),
    bad("show-png-dev-null", f"primitives show {ROTATION_PRIMITIVE_NO_CYCLE} --png /dev/null", "--png", "regular file"),
    bad("diagram-out-dev-null", "diagram --out /dev/null", "--out", "regular file"),
    bad("diagram-depth-huge", "diagram --out {d}/x.dot --depth 1000000000000000000000", "--depth"),
    bad("diagram-depth-negative", "diagram --out {d}/x.dot --depth -1", "--depth"),
    bad("hw-timeout-tiny", "hardware --emulate --position-timeout-ms 1e-300", "position_timeout_s"),
    bad("hw-task-empty", "hardware --emulate --task", "--task"),
    bad("bench-scene-zero", "bench scene --samples 0", "--samples"),
    bad("bench-scene-threads", "bench scene --threads -1", "--threads"),
    bad("campaign-ray-bogus", "campaign run {d}/campaign.yaml --ray bogus://x", "--ray"),
    bad("campaign-ray-bogus-dry", "campaign run {d}/campaign.yaml --ray bogus://x --dry-run", "--ray"),
    bad("campaign-reserved-name", "campaign run {d}/campaign_report_name.yaml --dry-run", "report", "reserved"),
    bad("campaign-huge-trials", "campaign run {d}/campaign_huge_trials.yaml --dry-run", "trials"),
    bad("campaign-duplicate-key", "campaign run {d}/campaign_duplicate.yaml --dry-run", "task", "twice"),
    bad("campaign-huge-n", "campaign run {d}/campaign_huge_n.yaml --dry-run", "num_samples"),
    bad("campaign-huge-prism", "campaign run {d}/campaign_huge_prism.yaml --dry-run", "object_af_m"),
    bad("campaign-dev-zero", "campaign run /dev/zero --dry-run", "/dev/zero"),
    bad(
        "campaign-out-other-folder",
        "campaign run {d}/campaign.yaml --out {d}/other_stuff --dry-run",
        "--out",
        "holds other",
    ),
    # -- solver settings and mismatch factors: bounded where every other number is ------
    bad("config-solver-iterations-huge", "sim hold --config {d}/solver_iterations.yaml", "solver_iterations"),
    bad("config-twin-ls-iterations-huge", "sim hold --config {d}/twin_ls_iterations.yaml", "ls_iterations"),
    bad("config-twin-impratio-huge", "sim hold --config {d}/twin_impratio.yaml", "impratio"),
    bad("config-plant-friction-huge", "sim hold --config {d}/plant_friction_huge.yaml", "friction_scale"),
    bad("config-twin-mass-tiny", "sim hold --config {d}/twin_mass_tiny.yaml", "mass_scale"),
    bad("config-ensemble-range-huge", "sim hold --config {d}/ensemble_range_huge.yaml", "friction_scale_range"),
]


@pytest.fixture
def bad_files(tmp_path, monkeypatch):
    for name, contents in FILES.items():
        path = tmp_path / name
        path.write_bytes(contents if isinstance(contents, bytes) else contents.encode())
    (tmp_path / "campaign.yaml").write_text(campaign([{"name": "a"}]))
    (tmp_path / "empty_folder").mkdir()
    (tmp_path / "other_stuff").mkdir()
    (tmp_path / "other_stuff" / "thesis.tex").write_text("not a run\n")
    monkeypatch.chdir(tmp_path)  # default outputs (runs/...) would land here
    return tmp_path


def tree(folder: pathlib.Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_size for p in sorted(folder.rglob("*"))}


def run_bad(argv: list[str], capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:  # the entry point must not exit by itself on bad input
        pytest.fail(f"main() raised SystemExit({exc.code!r}) instead of returning")
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_clean_failure(code: int, out: str, err: str, says) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert code != 0, f"accepted (exit 0); stdout: {out!r}"
    assert "Traceback" not in err and "Traceback" not in out, err
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    assert "internal error" not in lines[0], lines[0]
    for word in says:
        assert word in lines[0], f"{word!r} not in: {lines[0]}"


@pytest.mark.parametrize("case", CATALOGUE, ids=lambda c: c.id)
def test_bad_input_fails_cleanly_and_leaves_nothing(case: Bad, bad_files, capsys):
    argv = [a.replace("{d}", str(bad_files)) for a in case.argv]
    before = tree(bad_files)
    code, out, err = run_bad(argv, capsys)
    assert_clean_failure(code, out, err, [w.replace("{d}", str(bad_files)) for w in case.says])
    assert tree(bad_files) == before, "the failed command created or changed files"
    assert not pathlib.Path("/proc/primpc-run").exists()


def whole_catalogue() -> list[Bad]:
    """This file's cases and those of each area's catalogue file (``test_bad_inputs_*.py``:
    ownership of folders, hardware settings, stopping and readers, scenes), each area
    with the fixture that writes its bad files."""
    from test_bad_inputs_hardware import CATALOGUE_HARDWARE
    from test_bad_inputs_ownership import CATALOGUE_OWNERSHIP
    from test_bad_inputs_scenes import CATALOGUE_SCENES
    from test_bad_inputs_stopping import CATALOGUE_STOPPING

    return CATALOGUE + CATALOGUE_OWNERSHIP + CATALOGUE_HARDWARE + CATALOGUE_STOPPING + CATALOGUE_SCENES


def test_the_catalogue_covers_every_command_and_is_large():
    cases = whole_catalogue()
    commands = {c.argv[0] for c in cases if c.argv}
    assert commands == {"sim", "diagram", "hardware", "driver", "primitives", "campaign", "scene", "bench"}
    assert len(CATALOGUE) >= 180 and len(cases) >= 370
    assert len({c.id for c in cases}) == len(cases), "a case id is used twice across the catalogue files"


def test_a_campaign_with_failed_trials_exits_nonzero_and_says_how_many(bad_files, capsys, monkeypatch):
    import primpc_drake.run.simulation_run as sim_run

    def broken(*args, **kwargs):
        raise RuntimeError("the diagram cannot drive this task yet")

    monkeypatch.setattr(sim_run, "run_simulation", broken)  # --workers 1 runs trials in this process
    code, out, err = run_bad(
        ["campaign", "run", "campaign.yaml", "--workers", "1", "--quiet", "--no-report", "--out", "c"], capsys
    )
    assert code == 1
    assert "primpc: error: 1 of 1 trials did not complete (0 failed, 1 error(s), 0 not run, 0 failed earlier)" in err
    # A rerun finds nothing left to run but the error trial, which reruns and fails again.
    code, out, err = run_bad(
        ["campaign", "run", "campaign.yaml", "--workers", "1", "--quiet", "--no-report", "--out", "c"], capsys
    )
    assert code == 1 and "1 of 1 trials did not complete" in err


def test_a_rejected_sim_leaves_no_run_folder_even_when_the_task_factory_rejects(bad_files, capsys, monkeypatch):
    """A config that passes the options check but that the task's factory refuses (here
    a custom task registered without an options class) is refused before the run folder
    exists."""
    from primpc_drake.tasks import registry

    hold = registry.get_task("hold")

    def refusing(model, options):
        raise ValueError("task 'picky': option 'style' is not to its taste")

    registry.register_task(dataclasses.replace(hold, name="picky", factory=refusing, options=None))
    try:
        code, out, err = run_bad(["sim", "picky", "--seconds", "0.01", "--out", "run", "--option", "style=odd"], capsys)
    finally:
        registry.TASKS.pop("picky")
    assert_clean_failure(code, out, err, ["picky", "style"])
    assert not (bad_files / "run").exists()


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), True, "0.5"])
def test_a_task_entry_refuses_a_twin_friction_that_is_not_a_positive_number(scale):
    from primpc_drake.tasks import registry

    with pytest.raises(ValueError, match="'hold': twin_friction_scale must be a finite number > 0"):
        dataclasses.replace(registry.get_task("hold"), twin_friction_scale=scale)


@pytest.mark.parametrize(
    "text", ["twin: {friction_scale: 0}", "twin: {friction_scale: -0.5}", "twin: {friction_scale: .nan}"]
)
def test_a_twin_friction_that_is_not_positive_is_refused_naming_the_field(text):
    from primpc_drake.config.simulation import config_from_yaml

    with pytest.raises(ValueError, match="TwinConfig.friction_scale"):
        config_from_yaml(data=text)


# -- spaces of values -----------------------------------------------------------------------

FLOAT_OPTION, BOOL_OPTION, INT_OPTION = "w_pos", "drop_constraint", "direction"


def _accepted_float(text: str) -> bool:
    try:
        value = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        value = text
    if isinstance(value, bool) or value is None:
        return False
    try:
        number = float(value)
    except (TypeError, ValueError):
        return False
    # task options are numbers a task can use: 0, or 1e-9..1e9 in magnitude (weights are >= 0)
    return math.isfinite(number) and (number == 0 or 1e-9 <= number <= 1e9)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    text=st.one_of(
        st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12),
        st.sampled_from(
            [
                "nan",
                ".nan",
                ".inf",
                "-.inf",
                "1e400",
                "-0",
                "1_0",
                "0x10",
                "true",
                "~",
                "[1]",
                "{a: 1}",
                "'3'",
                "1e3",
                "3.",
                "-1",
            ]
        ),
    )
)
def test_any_option_text_is_parsed_to_the_typed_option_or_refused_by_name(text):
    """Whatever text follows ``w_pos=``, the command line either configures a finite
    weight >= 0 or refuses naming ``w_pos``; never a traceback, never a non-number."""
    from primpc_drake.cli.arguments import OneLineArgumentParser
    from primpc_drake.cli.sim import _config_from_args, add_sim_parser
    from primpc_drake.tasks.registry import check_task_options

    parser = OneLineArgumentParser(prog="primpc")
    add_sim_parser(parser.add_subparsers())
    try:
        args = parser.parse_args(["sim", "rotation", "--option", f"{FLOAT_OPTION}={text}"])
    except SystemExit:
        return  # argparse refused it (e.g. a value starting with '-'), one line, as tested above
    try:
        config = _config_from_args(args)
    except ValueError as exc:
        assert FLOAT_OPTION in str(exc) or "--option" in str(exc)
        assert "\n" not in " ".join(str(exc).split())
        return
    value = check_task_options("rotation", config.task_options).w_pos
    assert isinstance(value, float) and math.isfinite(value) and value >= 0
    assert _accepted_float(text), f"{text!r} was accepted as {value!r}"


@settings(max_examples=100, deadline=None)
@given(
    value=st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-10, 10),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=8),
        st.lists(st.integers(), max_size=2),
    )
)
def test_any_yaml_scalar_for_a_typed_option_is_taken_by_its_type_or_refused(value):
    """A campaign condition's option value of any YAML type: a bool option takes only a
    bool, an int option only an integer +-1, a float option only a finite number >= 0."""
    from primpc_drake.config.campaign import campaign_from_mapping

    for option, ok in (
        (BOOL_OPTION, isinstance(value, bool)),
        (INT_OPTION, not isinstance(value, bool) and isinstance(value, int | float) and value in (1, -1)),
        # a float option also takes a numeric string: YAML 1.1 reads 1e-3 as one
        (FLOAT_OPTION, isinstance(value, int | float | str) and _accepted_float(yaml.safe_dump(value))),
    ):
        document = {"name": "c", "conditions": [{"name": "a", "task_options": {option: value}}]}
        try:
            loaded = campaign_from_mapping(yaml.safe_load(yaml.safe_dump(document)))
        except ValueError as exc:
            assert not ok, f"{option}={value!r} refused: {exc}"
            assert option in str(exc) and "conditions[" in str(exc)
            continue
        assert ok, f"{option}={value!r} was accepted"
        stored = loaded.conditions[0].task_options[option]
        assert stored == (float(value) if isinstance(value, str) else value)  # a numeric string is read as its number


@pytest.mark.parametrize(
    ("name", "text", "says"),
    [
        ("task.yaml", "TASK = 1\n", "must be a Python file"),
        ("interrupts.py", "raise KeyboardInterrupt\n", "KeyboardInterrupt"),
        ("exits.py", "raise SystemExit(3)\n", "SystemExit"),
        ("no_task.py", "x = 1\n", "defines no TASK"),
        (
            "shadow.py",
            "import dataclasses\nfrom primpc_drake.tasks import hold\nTASK = dataclasses.replace(hold.TASK)\n",
            "'hold' is built in",
        ),
        (
            "bad_name.py",
            "import dataclasses\nfrom primpc_drake.tasks import hold\n"
            "TASK = dataclasses.replace(hold.TASK, name='a b/c')\n",
            "task name 'a b/c'",
        ),
    ],
)
def test_a_bad_task_file_is_refused_naming_it_and_changes_nothing(tmp_path, name, text, says):
    from primpc_drake.tasks import registry

    path = tmp_path / name
    path.write_text(text)
    before = dict(registry.TASKS)
    with pytest.raises(ValueError, match=says):
        registry.load_task_file(path)
    assert registry.TASKS == before


def test_a_campaign_base_takes_the_tagged_optimizer_of_config_files(tmp_path):
    """The documented ``optimizer: !MppiConfig`` works in a campaign's base as in --config,
    and survives the campaign folder's copy (what ``campaign report`` reads)."""
    from pydrake.common.yaml import yaml_dump

    from primpc_drake.campaigns.runner import campaign_to_dict
    from primpc_drake.campaigns.trials import trial_config
    from primpc_drake.config.campaign import campaign_from_text
    from primpc_drake.planning.optimizers import MppiConfig

    text = (
        "name: tagged\nbase:\n  controller:\n    planner: {num_samples: 8, optimizer: !MppiConfig {temperature: 0.3}}\n"
        "conditions:\n  - {name: a}\n"
    )
    campaign = campaign_from_text(text, "tagged.yaml")
    assert trial_config(campaign, campaign.conditions[0], 0).controller.planner.optimizer == MppiConfig(0.3)
    again = campaign_from_text(yaml_dump(campaign_to_dict(campaign)), "campaign.yaml")
    assert again.base == campaign.base
