"""NinaPro loader, glove -> Allegro mapping and the human-primitive extraction, on small
synthetic files written in NinaPro's format with scipy.io.savemat."""

import argparse
import json

import numpy as np
import pytest
import scipy.io

from primpc_drake.cli.primitives import add_ninapro_arguments, ninapro_config_from_args
from primpc_drake.core.allegro_hand import ACTUATOR_LIMITS_RAD, ACTUATORS
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.ninapro import (
    DEFAULT_MAPPING,
    FLEXION_ACTUATORS,
    NUM_SENSORS,
    GloveJoint,
    NinaproConfig,
    extract_ninapro_primitive,
    find_ninapro_files,
    glove_to_joints,
    load_ninapro_file,
    movement_segments,
    ninapro_trajectories,
    parse_file_name,
)

EXCLUDED = ("hand/ffa0", "hand/mfa0", "hand/rfa0", "hand/tha0", "hand/tha1")


def blocks(labels, samples_per_block):
    """(restimulus, rerepetition) columns: each label held for one block; movement blocks
    numbered as repetitions 1, 2, ... per label."""
    restim, rerep, count = [], [], {}
    for label in labels:
        rep = 0
        if label:
            count[label] = count.get(label, 0) + 1
            rep = count[label]
        restim += [label] * samples_per_block
        rerep += [rep] * samples_per_block
    return np.array(restim)[:, None], np.array(rerep)[:, None]


def write_mat(path, glove, labels, subject, exercise, samples_per_block=None, **extra):
    samples_per_block = samples_per_block or glove.shape[0] // len(labels)
    restim, rerep = blocks(labels, samples_per_block)
    contents = {
        "glove": glove,
        "restimulus": restim,
        "rerepetition": rerep,
        "stimulus": restim,
        "repetition": rerep,
        "subject": np.array([[subject]]),
        "exercise": np.array([[exercise]]),
        "emg": np.zeros((glove.shape[0], 10)),
    }
    contents.update(extra)
    scipy.io.savemat(path, contents)
    return path


def smooth_glove(samples, seed=0, units_scale=40.0, offset=20.0):
    """(T, 22) slowly varying readings driven by three latent 'synergies' (the same three
    for every seed: subjects differ in timing and noise)."""
    rng = np.random.default_rng(seed)
    t = np.arange(samples) / 100.0 + seed
    latent = np.stack([np.sin(2 * np.pi * f * t + p) for f, p in ((0.3, 0.0), (0.7, 1.0), (1.3, 2.0))], axis=1)
    mixing = np.random.default_rng(1234).normal(size=(3, NUM_SENSORS))
    return offset + units_scale * (latent @ mixing) / 3 + rng.normal(scale=0.01, size=(samples, NUM_SENSORS))


# ----------------------------------------------------------------------------- files


def test_file_names_of_both_databases_are_found_and_others_ignored(tmp_path):
    assert parse_file_name("S12_A1_E3.mat") == (12, 3)  # DB1
    assert parse_file_name("S4_E2_A1.mat") == (4, 2)  # DB2
    assert parse_file_name("S4_E2.mat") is None and parse_file_name("notes.txt") is None
    glove = smooth_glove(400)
    write_mat(tmp_path / "S2_A1_E3.mat", glove, [0, 1, 0, 2], 2, 3)
    (tmp_path / "sub").mkdir()
    write_mat(tmp_path / "sub" / "S1_E2_A1.mat", glove, [0, 18, 0, 19], 1, 2)
    (tmp_path / "readme.txt").write_text("x")
    found = [(p.name, s, e) for p, s, e in find_ninapro_files(tmp_path)]
    assert sorted(found) == [("S1_E2_A1.mat", 1, 2), ("S2_A1_E3.mat", 2, 3)]


def test_grasp_movements_and_repetitions_are_selected_rest_and_functional_skipped(tmp_path):
    # DB1 exercise 3: labels 1-20 are grasps, 21-23 functional movements, 0 rest.
    labels = [0, 1, 0, 21, 0, 2, 0, 1, 0, 23, 0]
    path = write_mat(tmp_path / "S1_A1_E3.mat", smooth_glove(1100), labels, 1, 3)
    recording = load_ninapro_file(path)
    segments = movement_segments(recording, NinaproConfig().grasp_movements)
    assert [(label, rep) for label, rep, _ in segments] == [(1, 1), (2, 1), (1, 2)]
    assert [(s.start, s.stop) for *_, s in segments] == [(100, 200), (500, 600), (700, 800)]
    padded = movement_segments(recording, (1,), pad_s=0.2)
    assert [(s.start, s.stop) for *_, s in padded] == [(80, 220), (680, 820)]
    assert movement_segments(recording, (1,), min_segment_s=1.5) == []


def test_mapping_takes_the_documented_channels_and_discards_the_rest():
    assert FLEXION_ACTUATORS == tuple(a for a in ACTUATORS if a not in EXCLUDED)
    channels = {j.actuator: j.channel for j in DEFAULT_MAPPING}
    # index / middle / ring: MCP, PIP, DIP sensors; thumb: inner (MCP) and outer (IP).
    assert [channels[f"hand/ffa{i}"] for i in (1, 2, 3)] == [4, 5, 6]
    assert [channels[f"hand/mfa{i}"] for i in (1, 2, 3)] == [7, 8, 9]
    assert [channels[f"hand/rfa{i}"] for i in (1, 2, 3)] == [11, 12, 13]
    assert [channels["hand/tha2"], channels["hand/tha3"]] == [1, 2]
    glove = np.tile(np.arange(NUM_SENSORS, dtype=float), (5, 1))  # sensor c reads c degrees
    joints = glove_to_joints(glove, NinaproConfig(units="deg"))
    assert joints.shape == (5, 11)
    np.testing.assert_allclose(joints[0], np.deg2rad([4, 5, 6, 7, 8, 9, 11, 12, 13, 1, 2]))
    # Little finger, abduction, thumb rotation, palm arch and wrist sensors change nothing.
    ignored = [0, 3, 10, 14, 15, 16, 17, 18, 19, 20, 21]
    other = glove.copy()
    other[:, ignored] = 77.0
    np.testing.assert_array_equal(glove_to_joints(other, NinaproConfig(units="deg")), joints)


def test_units_and_calibration():
    glove = np.zeros((101, NUM_SENSORS))
    glove[:, 4] = np.linspace(100.0, 200.0, 101)  # index MCP sensor, raw units
    deg = glove_to_joints(np.full((2, NUM_SENSORS), 30.0), NinaproConfig(units="deg"))
    rad = glove_to_joints(np.full((2, NUM_SENSORS), np.deg2rad(30.0)), NinaproConfig(units="rad"))
    np.testing.assert_allclose(deg, rad)
    np.testing.assert_allclose(deg[0, 0], np.deg2rad(30.0))
    # Range calibration: the 1st..99th percentile of the recording -> 0..90 deg (MCP).
    joints = glove_to_joints(glove, NinaproConfig(units="raw"))
    low, high = np.percentile(glove[:, 4], [1, 99])
    expected = np.clip((glove[:, 4] - low) / (high - low), 0, 1) * np.deg2rad(90.0)
    np.testing.assert_allclose(joints[:, 0], expected)
    assert joints[0, 0] == 0.0 and joints[-1, 0] == pytest.approx(np.deg2rad(90.0))
    # A reversed sensor (sign -1): large readings are the extended end.
    reversed_map = tuple(
        GloveJoint(j.actuator, j.channel, -1.0 if j.channel == 4 else 1.0, j.rom_deg) for j in DEFAULT_MAPPING
    )
    flipped = glove_to_joints(glove, NinaproConfig(units="raw", mapping=reversed_map))
    np.testing.assert_allclose(flipped[:, 0], np.deg2rad(90.0) - expected, atol=1e-12)
    # Linear calibration: deg = gain * raw + offset, per sensor.
    gain, offset = [0.5] * NUM_SENSORS, [-60.0] * NUM_SENSORS
    linear = glove_to_joints(
        glove,
        NinaproConfig(units="raw", raw_calibration="linear", raw_gain_deg=tuple(gain), raw_offset_deg=tuple(offset)),
    )
    np.testing.assert_allclose(
        linear[:, 0], np.clip(np.deg2rad(0.5 * glove[:, 4] - 60.0), *ACTUATOR_LIMITS_RAD["hand/ffa1"])
    )


def test_joint_limits_match_the_allegro_model():
    from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_model

    model = build_hand_model(HandSceneConfig())
    names = tuple(model.actuator(i).name for i in range(model.nu))
    assert names == ACTUATORS
    np.testing.assert_allclose([ACTUATOR_LIMITS_RAD[n] for n in names], model.actuator_ctrlrange)


def test_left_handed_and_unselected_subjects_and_other_exercises_are_skipped(tmp_path):
    for subject in (1, 2, 3):
        write_mat(tmp_path / f"S{subject}_A1_E3.mat", smooth_glove(400, subject), [0, 1, 0, 5], subject, 3)
    write_mat(tmp_path / "S1_A1_E1.mat", smooth_glove(400), [0, 1, 0, 5], 1, 1)  # finger movements
    data = ninapro_trajectories(tmp_path, NinaproConfig(left_handed_subjects=(2,), units="deg"))
    assert data.subjects == (1, 3)
    assert data.segments_per_movement == {1: 2, 5: 2}
    assert all(t.shape == (100, 11) for t in data.trajectories)
    assert any("left-handed" in s for s in data.skipped) and any("exercise 1" in s for s in data.skipped)
    only = ninapro_trajectories(tmp_path, NinaproConfig(subjects=(3,), units="deg"))
    assert only.subjects == (3,)


def test_db2_style_file_at_2khz_is_resampled_to_100hz(tmp_path):
    # DB2 numbers exercise C's movements 18-40 and samples at 2 kHz.
    labels = [0, 18, 0, 37, 0, 38]
    glove = np.repeat(smooth_glove(300), 20, axis=0)  # 6000 samples = 3 s
    write_mat(tmp_path / "S5_E2_A1.mat", glove, labels, 5, 2)
    config = NinaproConfig(database="db2", units="deg")
    recording = load_ninapro_file(tmp_path / "S5_E2_A1.mat", config)
    assert recording.rate_hz == 100.0 and recording.glove.shape == (300, NUM_SENSORS)
    data = ninapro_trajectories(tmp_path, config)
    assert data.segments_per_movement == {18: 1, 37: 1}  # 38 is functional (DB1's 21)
    assert [t.shape[0] for t in data.trajectories] == [50, 50]
    # A `frequency` variable in the file wins over the database default.
    write_mat(tmp_path / "S6_E2_A1.mat", smooth_glove(300), labels, 6, 2, frequency=np.array([[100]]))
    assert load_ninapro_file(tmp_path / "S6_E2_A1.mat", config).glove.shape == (300, NUM_SENSORS)


def _bad(tmp_path, name="S1_A1_E3.mat", drop=(), **override):
    glove = smooth_glove(200)
    restim, rerep = blocks([0, 1], 100)
    contents = {
        "glove": glove,
        "restimulus": restim,
        "rerepetition": rerep,
        "subject": np.array([[1]]),
        "exercise": np.array([[3]]),
    }
    contents.update(override)
    for key in drop:
        contents.pop(key)
    scipy.io.savemat(tmp_path / name, contents)
    return tmp_path / name


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: (p / "S1_A1_E3.mat").write_bytes(b"not a mat file") and p / "S1_A1_E3.mat", "not a readable .mat"),
        (lambda p: _bad(p, drop=("glove",)), r"lacks variable\(s\) \['glove'\]"),
        (lambda p: _bad(p, drop=("restimulus", "subject")), r"lacks variable\(s\) \['restimulus', 'subject'\]"),
        (lambda p: _bad(p, glove=np.zeros((200, 18))), r"'glove' must be \(T, 22\)"),
        (lambda p: _bad(p, glove=np.full((200, 22), np.nan)), "'glove' contains NaN"),
        (lambda p: _bad(p, restimulus=np.zeros((150, 1))), "'restimulus' must be a \\(200, 1\\) column"),
        (lambda p: _bad(p, rerepetition=np.full((200, 1), 0.5)), "'rerepetition' must hold non-negative integers"),
        (lambda p: _bad(p, subject=np.array([[2]])), "variables say subject 2.*name says subject 1"),
        (lambda p: _bad(p, exercise=np.array([[1, 2]])), "'exercise' must be one number"),
    ],
)
def test_malformed_files_are_refused_naming_file_and_variable(tmp_path, make, match):
    path = make(tmp_path)
    with pytest.raises(ValueError, match=match) as info:
        load_ninapro_file(path)
    assert "S1_A1_E3.mat" in str(info.value)


def test_directory_errors(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        ninapro_trajectories(tmp_path / "missing")
    with pytest.raises(ValueError, match="no NinaPro files"):
        ninapro_trajectories(tmp_path)
    write_mat(tmp_path / "S1_A1_E3.mat", smooth_glove(200), [0, 22], 1, 3)  # a functional movement only
    with pytest.raises(ValueError, match="no selected movement.*none of movements"):
        ninapro_trajectories(tmp_path)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"database": "db9"}, "database"),
        ({"units": "grad"}, "units"),
        ({"raw_calibration": "linear"}, "raw_gain_deg"),
        ({"range_percentiles": (50.0, 10.0)}, "range_percentiles"),
        ({"movements": ()}, "movements"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"mapping": (DEFAULT_MAPPING[0], DEFAULT_MAPPING[0])}, "mapping"),
    ],
)
def test_bad_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        NinaproConfig(**kwargs)


def test_bad_glove_joint_names_the_field():
    with pytest.raises(ValueError, match="actuator"):
        GloveJoint("hand/lfa1", 15)
    with pytest.raises(ValueError, match="channel"):
        GloveJoint("hand/ffa1", 22)


def test_extraction_end_to_end_gives_a_primitive_with_zero_rows_for_excluded_joints(tmp_path):
    labels = [0, 1, 0, 2, 0, 3, 0, 4]
    for subject in (1, 2):
        write_mat(tmp_path / f"S{subject}_A1_E3.mat", smooth_glove(1600, subject), labels, subject, 3)
    out = tmp_path / "human.npz"
    primitive = extract_ninapro_primitive(tmp_path, out, NinaproConfig(units="deg"))
    loaded = load_primitive(out)
    assert loaded.joint_names == FLEXION_ACTUATORS
    assert 1 <= loaded.dim <= 3  # three latent synergies drive the synthetic glove
    assert loaded.explained_variance.sum() >= 0.9
    assert loaded.metadata["source"].startswith("NinaPro")
    assert loaded.metadata["subjects"] == [1, 2]
    assert loaded.metadata["excluded_actuators"] == list(EXCLUDED)
    np.testing.assert_allclose(loaded.basis, primitive.basis)
    embedded = loaded.embedded(ACTUATORS, np.zeros(16))
    rows = [ACTUATORS.index(a) for a in EXCLUDED]
    np.testing.assert_array_equal(embedded.basis[rows], 0.0)
    assert np.all(np.abs(embedded.basis).sum(axis=1)[[i for i in range(16) if i not in rows]] > 0)


def test_argparse_options_build_the_config(tmp_path):
    parser = argparse.ArgumentParser()
    parser.add_argument("--out")
    add_ninapro_arguments(parser)
    calibration = tmp_path / "cal.json"
    calibration.write_text(json.dumps({"gain_deg": [1.0] * 22, "offset_deg": [0.0] * 22}))
    args = parser.parse_args(
        [
            "--ninapro",
            str(tmp_path),
            "--out",
            "x.npz",
            "--ninapro-left-handed",
            "3,7",
            "--ninapro-movements",
            "1-3,5",
            "--ninapro-db",
            "db2",
            "--ninapro-calibration",
            str(calibration),
        ]
    )
    config = ninapro_config_from_args(args)
    assert args.ninapro == str(tmp_path)
    assert config.left_handed_subjects == (3, 7) and config.movements == (1, 2, 3, 5)
    assert config.database == "db2" and config.raw_calibration == "linear" and config.raw_gain_deg == (1.0,) * 22
    default = ninapro_config_from_args(parser.parse_args(["--ninapro", "d"]))
    assert default == NinaproConfig()
    bad = parser.parse_args(["--ninapro", "d", "--ninapro-calibration", str(tmp_path / "none.json")])
    with pytest.raises(ValueError, match="ninapro-calibration"):
        ninapro_config_from_args(bad)


def test_extract_from_cli_style_args(tmp_path):
    from primpc_drake.cli.primitives import extract_from_args

    write_mat(tmp_path / "S1_A1_E3.mat", smooth_glove(800), [0, 1, 0, 2], 1, 3)
    parser = argparse.ArgumentParser()
    for flag, kind, default in (
        ("--out", str, None),
        ("--gamma", float, 0.9),
        ("--components", int, None),
        ("--name", str, "custom"),
    ):
        parser.add_argument(flag, type=kind, default=default)
    add_ninapro_arguments(parser)
    out = tmp_path / "p.npz"
    primitive = extract_from_args(
        parser.parse_args(
            ["--ninapro", str(tmp_path), "--out", str(out), "--components", "2", "--ninapro-units", "deg"]
        )
    )
    assert primitive.dim == 2 and primitive.metadata["name"] == "grasp-ninapro"
    assert load_primitive(out).dim == 2


def test_primpc_primitives_extract_ninapro_end_to_end(tmp_path, capsys):
    """The real command on synthetic DB1 files: exit 0, the summary and the file it wrote."""
    from primpc_drake.cli import main

    data = tmp_path / "db1"
    data.mkdir()
    for subject in (1, 2):
        write_mat(data / f"S{subject}_A1_E3.mat", smooth_glove(1200, subject), [0, 1, 0, 2, 0, 3], subject, 3)
    out = tmp_path / "human.npz"
    assert main(["primitives", "extract", "--ninapro", str(data), "--ninapro-units", "deg", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    loaded = load_primitive(out)
    assert f"primitive: 11 joints, d = {loaded.dim} components (gamma = 0.9)" in printed
    assert "source: NinaPro CyberGlove recordings (human grasps)" in printed
    assert printed.strip().endswith(f"wrote {out}")
    assert loaded.joint_names == FLEXION_ACTUATORS and loaded.metadata["subjects"] == [1, 2]
