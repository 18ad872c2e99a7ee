"""A task has one options class, a ``TaskOptions``: the task reads that object itself (no
mirror config copied from it), and every field is checked by its type and range when it
is built, errors naming ``Class.field``."""

from __future__ import annotations

import dataclasses

import pytest

from primpc_drake.tasks import registry
from primpc_drake.tasks.hold import HoldOptions
from primpc_drake.tasks.scenes import SceneConfig
from primpc_drake.tasks.task_entry import TaskOptions


@pytest.mark.parametrize("name", sorted(registry.BUILT_IN))
def test_every_built_in_task_reads_its_one_options_object(name):
    entry = registry.get_task(name)
    assert issubclass(entry.options, TaskOptions)
    options = entry.typed_options({})
    task, _ = entry.factory(entry.build_scene(SceneConfig(), 0.01), options)
    assert task.config is options


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"drop_constraint": 1}, "HoldOptions.drop_constraint must be true or false"),
        ({"w_pos": float("nan")}, "HoldOptions.w_pos must be a finite number"),
        ({"w_pos": "200"}, "HoldOptions.w_pos must be a finite number"),
        ({"w_rot": -1.0}, "HoldOptions.w_rot must be >= 0"),
        ({"sigma_explore_rad": 0.01}, "HoldOptions.sigma_explore_rad must exceed sigma_refine_rad"),
    ],
)
def test_a_field_of_the_wrong_type_or_range_is_refused_by_name(kwargs, says):
    with pytest.raises(ValueError, match=says):
        HoldOptions(**kwargs)


def test_a_task_options_class_of_ones_own_states_its_ranges_in_check():
    @dataclasses.dataclass(frozen=True)
    class PokeOptions(TaskOptions):
        depth_m: float = 0.01
        times: int = 2
        style: str | None = None

        def check(self) -> None:
            super().check()
            if self.depth_m > 0.05:
                raise ValueError(f"PokeOptions.depth_m must be <= 0.05 m, got {self.depth_m!r}")

    assert PokeOptions(times=3.0).times == 3.0 and PokeOptions(style="soft").style == "soft"
    for kwargs, says in (
        ({"times": 2.5}, "PokeOptions.times must be an integer"),
        ({"style": 3}, "PokeOptions.style must be text"),
        ({"depth_m": 0.1}, "PokeOptions.depth_m must be <= 0.05"),
    ):
        with pytest.raises(ValueError, match=says):
            PokeOptions(**kwargs)
