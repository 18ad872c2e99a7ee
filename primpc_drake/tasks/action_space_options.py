"""The action-space options every hand task shares (rotation, grasp, arm-hand): one
dataclass, :class:`HandSpaceOptions`, that each task's options extend (keys stay flat,
``--option action_space=joint``), and one factory, :func:`make_hand_space`.

``action_space``: ``primitive`` (primitive + residual, the paper's "Ours"),
``no_residual`` (primitive only) or ``joint`` ("No primitive"); ``primitive_file``;
residual (or joint) std floors in rad; primitive floors as multiples of each
coefficient's range in the extraction data (the paper's 1.0 / 0.1 rad and 1.0 / 0.3);
``absorb_clamp`` (``PrimitiveResidualSpace.project``): whether the residual absorbs the
command clamp, so that the CEM mean never rests past a joint limit.

``absorb_clamp`` is on for rotation, where fingers left resting past their limits freeze
and the prism rocks until it drops, and off for grasping and arm-hand, where a closure
pushed past the flexion limits is what latches the grasp.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Callable, Mapping

import numpy as np

from primpc_drake.core.config_checks import increasing, one_of, positive
from primpc_drake.planning.action_spaces import ActionSpace, GaitPhaseSpace, JointSpace, PrimitiveResidualSpace
from primpc_drake.primitives.primitive import Primitive
from primpc_drake.tasks.task_entry import TaskOptions

ACTION_SPACES = ("primitive", "no_residual", "joint")


@dataclasses.dataclass(frozen=True)
class HandSpaceOptions(TaskOptions):
    """What decides a hand task's action space; a task's options class extends it and
    may change a default (e.g. ``absorb_clamp``)."""

    action_space: str = "primitive"
    primitive_file: str = ""
    residual_explore_rad: float = 1.0
    residual_refine_rad: float = 0.1
    coef_explore_scale: float = 1.0
    coef_refine_scale: float = 0.3
    absorb_clamp: bool = False

    def check(self) -> None:
        super().check()
        one_of(self, "action_space", ACTION_SPACES)
        positive(self, "residual_explore_rad", "residual_refine_rad", "coef_explore_scale", "coef_refine_scale")
        increasing(self, "residual_refine_rad", "residual_explore_rad")
        increasing(self, "coef_refine_scale", "coef_explore_scale")


def check_primitive_file(options: object, default: str | pathlib.Path = "", needs_cycle: bool = False) -> None:
    """Load the primitive file ``options`` would use (``primitive_file`` or ``default``)
    unless the action space is ``joint``; ValueError naming the file. ``needs_cycle``:
    the file must hold a gait cycle (the gait-phase space decodes about it)."""
    if options.action_space == "joint" and not options.primitive_file:
        return  # joint space loads no primitive; one named is still checked, it is a typo otherwise
    path = options.primitive_file or default
    if not path:
        return
    from primpc_drake.primitives.io import load_primitive

    primitive = load_primitive(path)
    if needs_cycle and options.action_space != "joint" and primitive.cycle is None:
        raise ValueError(
            f"primitive file {path} holds no gait cycle; "
            "set gait_phase=false or make one with tools/make_rotation_primitive.py --cycle"
        )


def make_hand_space(
    options: object,
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    primitive: Callable[[], Primitive],
    gait: Mapping[str, object] | None = None,
) -> ActionSpace:
    """The one factory behind every hand task's ``action_space`` option: joint space, or
    the primitive ``primitive()`` returns (loaded only then) with or without the
    residual -- about its gait cycle when ``gait`` gives ``GaitPhaseSpace``'s phase
    arguments, about its mean posture otherwise."""
    floors = (options.residual_explore_rad, options.residual_refine_rad)
    if options.action_space == "joint":
        return JointSpace(ctrl_low, ctrl_high, sigma_explore=floors[0], sigma_refine=floors[1])
    common = {
        "residual": options.action_space == "primitive",
        "residual_floors": floors,
        "coef_floor_scale": (options.coef_explore_scale, options.coef_refine_scale),
        "absorb_clamp": options.absorb_clamp,
    }
    if gait is not None:
        return GaitPhaseSpace(primitive(), ctrl_low, ctrl_high, **common, **gait)
    return PrimitiveResidualSpace(primitive(), ctrl_low, ctrl_high, **common)
