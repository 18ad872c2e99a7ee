"""Action spaces, one file each: what a latent spline knot is and how it becomes a command.

* ``joint.JointSpace`` -- joint commands ("No primitive");
* ``primitive_residual.PrimitiveResidualSpace`` -- ``u = q_bar + Phi z + dq`` (the paper's
  knot; ``residual=False``: "No residual");
* ``gait_phase.GaitPhaseSpace`` -- ``u = c(phi) + Phi z + dq`` about a primitive's gait
  cycle (the rotation default);
* ``arm_hand.ArmHandSpace`` -- a hand space plus an end-effector pose;
  ``arm_hand.ActuatorSubsetSpace`` -- a space over some of a model's actuators.

A new one subclasses ``base.ActionSpace`` in a file of its own and is listed here.
"""

from primpc_drake.planning.action_spaces.arm_hand import ActuatorSubsetSpace, ArmHandSpace
from primpc_drake.planning.action_spaces.base import CTRL, MOCAP_POSE, ActionSpace
from primpc_drake.planning.action_spaces.gait_phase import GaitPhaseSpace
from primpc_drake.planning.action_spaces.joint import JointSpace
from primpc_drake.planning.action_spaces.primitive_residual import PrimitiveResidualSpace

__all__ = [
    "CTRL",
    "MOCAP_POSE",
    "ActionSpace",
    "ActuatorSubsetSpace",
    "ArmHandSpace",
    "GaitPhaseSpace",
    "JointSpace",
    "PrimitiveResidualSpace",
]
