"""``primpc bench twin`` / ``closed-loop``: the ``--twin NAME=field:value,...`` syntax, and
one closed-loop bench row per twin."""

from __future__ import annotations

import pytest

from primpc_drake.cli.bench import parse_twin
from primpc_drake.config.simulation import TwinConfig


def test_a_twin_is_the_defaults_with_the_named_fields_replaced_and_typed():
    name, twin = parse_twin("cheap=impratio:2,collisions:object,ls_iterations:7", TwinConfig())
    assert name == "cheap"
    assert twin.impratio == 2.0 and isinstance(twin.impratio, float)
    assert twin.collisions == "object" and twin.ls_iterations == 7 and isinstance(twin.ls_iterations, int)
    assert twin.timestep_s == TwinConfig().timestep_s  # the rest stays the default


def test_bad_twins_are_refused_naming_the_problem():
    with pytest.raises(ValueError, match="expects NAME=field:value"):
        parse_twin("impratio:2", TwinConfig())
    with pytest.raises(ValueError, match="unknown TwinConfig field 'impratoi'"):
        parse_twin("x=impratoi:2", TwinConfig())
    with pytest.raises(ValueError, match="TwinConfig.cone must be one of"):
        parse_twin("x=cone:round", TwinConfig())


@pytest.mark.slow
def test_closed_loop_bench_prints_one_row_per_twin_with_its_turn(capsys):
    from primpc_drake.cli import main

    argv = ["--seconds", "0.1", "--samples", "8", "--threads", "1", "--twin", "imp3=impratio:3"]
    assert main(["bench", "closed-loop", *argv]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")][1:]
    assert [row.split(" | ")[0] for row in rows] == ["| baseline", "| default", "| imp3"]
    assert rows[0].split(" | ")[5] == "1.00"  # the first twin is the reference
