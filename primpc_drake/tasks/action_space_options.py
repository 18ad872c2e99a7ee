"""The action-space options every hand task shares (rotation, grasp, arm-hand).

``action_space``: ``primitive`` (primitive + residual, the paper's "Ours"),
``no_residual`` (primitive only) or ``joint`` ("No primitive"); ``primitive_file``;
residual (or joint) std floors in rad; primitive floors as multiples of each
coefficient's range in the extraction data (paper: 1.0 / 0.1 rad and 1.0 / 0.3);
``absorb_clamp`` (``PrimitiveResidualSpace.project``): whether the residual absorbs the
command clamp, so that the CEM mean never rests past a joint limit.

``absorb_clamp`` is on for rotation and off for grasping and arm-hand, by experiment.
Rotation (60 s, N = 350, seed 0): off, the commands of 7 of 16 joints sat at a limit for
over half of 15-50 s and the prism rocked at 220-265 deg until a drop at 52.5 s; on, no
joint sits at a limit more than 3 % of the time and it turns 785 deg, two revolutions,
without a drop. Grasping (4 s, w_height 100, seeds 0 / 1 / 2): off, 3 / 3 lift (the
quick campaign); on, 1 / 3 -- in two runs the fingers never touch the prism. Off, a
closure pushed past the flexion limits stays closed under sampling noise (a latch), and
the mean's free drift in the clamped directions is what first brings the fingers onto
the prism; the arm-hand's reach-and-grasp got the same (seed 0, 6 s: off, lifted at
0.67 s; on, never touched).
"""

from __future__ import annotations

import math
import pathlib

ACTION_SPACES = ("primitive", "no_residual", "joint")


def check_space_options(owner: str, options: object) -> None:
    """Validate those fields on ``options``; ValueError naming ``owner.field``."""
    if options.action_space not in ACTION_SPACES:
        raise ValueError(f"{owner}.action_space must be one of {ACTION_SPACES}, got {options.action_space!r}")
    if not isinstance(options.primitive_file, str):
        raise ValueError(f"{owner}.primitive_file must be a path string, got {options.primitive_file!r}")
    for name in ("residual_explore_rad", "residual_refine_rad", "coef_explore_scale", "coef_refine_scale"):
        value = getattr(options, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name} must be a finite number > 0, got {value!r}")
    if not options.residual_explore_rad > options.residual_refine_rad:
        raise ValueError(f"{owner}.residual_explore_rad must exceed residual_refine_rad")
    if not isinstance(options.absorb_clamp, bool):
        raise ValueError(f"{owner}.absorb_clamp must be true or false, got {options.absorb_clamp!r}")
    if not options.coef_explore_scale > options.coef_refine_scale:
        raise ValueError(f"{owner}.coef_explore_scale must exceed coef_refine_scale")


def check_primitive_file(options: object, default: str | pathlib.Path = "", needs_cycle: bool = False) -> None:
    """Load the primitive file ``options`` would use (``primitive_file`` or ``default``)
    unless the action space is ``joint``; ValueError naming the file. ``needs_cycle``:
    the file must hold a gait cycle (the gait-phase space decodes about it)."""
    if options.action_space == "joint":
        return
    path = options.primitive_file or default
    if not path:
        return
    from primpc_drake.primitives.io import load_primitive

    primitive = load_primitive(path)
    if needs_cycle and primitive.cycle is None:
        raise ValueError(f"primitive file {path} holds no gait cycle; "
                         "set gait_phase=false or make one with scripts/make_rotation_primitive.py --cycle")
