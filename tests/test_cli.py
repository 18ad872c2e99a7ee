"""The primpc command: sub-commands listed, scene summary printed, errors clear."""

import pytest

from primpc_drake.cli import main


def test_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for command in ("scene", "bench"):
        assert command in out


def test_scene_show_prints_the_drop_pair(capsys):
    assert main(["scene", "show", "--size-mm", "45"]) == 0
    out = capsys.readouterr().out
    assert "45 mm across flats" in out
    assert "object_table_contact   object <-> table   [drop]" in out
    assert "actuators (16)" in out and "keyframes: grasp" in out


def test_scene_show_bad_size_is_a_clear_error(capsys):
    assert main(["scene", "show", "--size-mm", "0"]) == 2
    assert "HandSceneConfig.object_af_m must be in [0.01, 0.15], got 0.0" in capsys.readouterr().err
