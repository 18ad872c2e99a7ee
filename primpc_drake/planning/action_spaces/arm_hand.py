"""Arm + hand: a hand space plus a desired end-effector pose (paper eq. 7), and the space
that drives a subset of a model's actuators.

End-effector pose -> Franka: in the MuJoCo twin the hand mount is welded (equality
``weld``) to a *mocap body*, so the desired EE pose is simply the mocap body's pose.
``mujoco.rollout`` accepts mocap poses as controls through ``control_spec``;
``mj_setState`` lays a control vector out in increasing mjtState bit order,
``CTRL (64) < MOCAP_POS (1024) < MOCAP_QUAT (2048)``, so the arm-hand control vector is
``[ctrl (nu), mocap_pos (3), mocap_quat (4, w x y z)]`` and the scene must have exactly one
mocap body (the planner checks ``mj_stateSize(model, control_spec) == ncontrol``). On
hardware, the same pose goes to the Franka's Cartesian impedance controller.

Orientation in the latent: a rotation vector ``r`` (rad, world frame) perturbing a fixed
nominal orientation, ``q = exp(r) * q_nom``. Gaussian sampling, elite averaging and std
floors all happen in this 3-D tangent space, which is accurate while the perturbations
stay well below pi -- choose ``q_nom`` near the task's working orientation. Between
knots the orientation is slerped along the shortest path (``zero`` interpolation holds
it); positions use the hand's scheme.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from primpc_drake.core.array_checks import as_float_array, frozen_copy
from primpc_drake.core.quaternions import quat_conj, quat_from_rotvec, quat_mul, rotvec_from_quat
from primpc_drake.planning.action_spaces.base import CTRL, MOCAP_POSE, ActionSpace, checked_floors, set_frozen_arrays
from primpc_drake.planning.spline import Interpolation, interpolate, slerp_knots


@dataclasses.dataclass(frozen=True, eq=False)
class ArmHandSpace(ActionSpace):
    """Latent ``[hand latent, p_EE (3, m), r_EE (3, rad)]`` -> ``[ctrl, mocap_pos, mocap_quat]``.

    ``p_EE`` is the desired world position of the mocap body, clamped to the workspace
    box ``pos_low_m``..``pos_high_m``; ``r_EE`` the rotation vector of the desired
    orientation relative to ``nominal_quat_wxyz`` (see the module docstring). Floors:
    ``pos_floors_m`` and ``rot_floors_rad`` (explore, refine) -- our choice, the paper
    does not list them. ``pose_knot_correlation`` in [0, 1): how much the pose's sampling
    noise carries from one knot to the next (0, the paper's: independent knots; the hand
    dimensions keep their own space's).
    """

    hand: ActionSpace
    pos_low_m: np.ndarray
    pos_high_m: np.ndarray
    nominal_quat_wxyz: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    pos_floors_m: tuple[float, float] = (0.05, 0.005)
    rot_floors_rad: tuple[float, float] = (0.3, 0.03)
    pose_knot_correlation: float = 0.0
    ctrl_low: np.ndarray = dataclasses.field(init=False)
    ctrl_high: np.ndarray = dataclasses.field(init=False)
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)
    _explore: np.ndarray = dataclasses.field(init=False, repr=False)
    _refine: np.ndarray = dataclasses.field(init=False, repr=False)
    _correlation: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        owner = "ArmHandSpace"
        if not isinstance(self.hand, ActionSpace) or self.hand.control_spec != CTRL:
            raise ValueError(f"{owner}.hand must be an ActionSpace over actuator ctrl only")
        pos_low = as_float_array(f"{owner}.pos_low_m", self.pos_low_m, (3,))
        pos_high = as_float_array(f"{owner}.pos_high_m", self.pos_high_m, (3,))
        if not np.all(pos_low < pos_high):
            raise ValueError(f"{owner}: need pos_low_m < pos_high_m, got {pos_low} .. {pos_high}")
        quat = as_float_array(f"{owner}.nominal_quat_wxyz", self.nominal_quat_wxyz, (4,))
        if np.linalg.norm(quat) < 1e-9:
            raise ValueError(f"{owner}.nominal_quat_wxyz must be nonzero")
        pos_explore, pos_refine = checked_floors(f"{owner} position", *self.pos_floors_m, 3)
        rot_explore, rot_refine = checked_floors(f"{owner} rotation", *self.rot_floors_rad, 3)
        hand_explore, hand_refine = self.hand.floors()
        rho = self.pose_knot_correlation
        if isinstance(rho, bool) or not isinstance(rho, int | float) or not 0.0 <= rho < 1.0:
            raise ValueError(f"{owner}.pose_knot_correlation must be a number in [0, 1), got {rho!r}")
        fields = {
            "pos_low_m": pos_low,
            "pos_high_m": pos_high,
            "nominal_quat_wxyz": quat / np.linalg.norm(quat),
            "ctrl_low": np.concatenate((self.hand.ctrl_low, pos_low, -np.ones(4))),
            "ctrl_high": np.concatenate((self.hand.ctrl_high, pos_high, np.ones(4))),
            "latent_low": np.concatenate((self.hand.latent_low, pos_low, np.full(3, -np.pi))),
            "latent_high": np.concatenate((self.hand.latent_high, pos_high, np.full(3, np.pi))),
            "_explore": np.concatenate((hand_explore, pos_explore, rot_explore)),
            "_refine": np.concatenate((hand_refine, pos_refine, rot_refine)),
            "_correlation": np.concatenate((self.hand.knot_correlation(), np.full(6, float(rho)))),
        }
        set_frozen_arrays(self, **fields)

    @property
    def dim(self) -> int:
        return self.hand.dim + 6

    @property
    def ncontrol(self) -> int:
        return self.hand.ncontrol + 7

    @property
    def control_spec(self) -> int:
        return CTRL | MOCAP_POSE

    def decode(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        h = self.hand.dim
        hand = self.hand.decode(eta[..., :h])
        pos = np.clip(eta[..., h : h + 3], self.pos_low_m, self.pos_high_m)
        quat = quat_mul(quat_from_rotvec(eta[..., h + 3 :]), self.nominal_quat_wxyz)
        quat = np.where(quat[..., :1] < 0.0, -quat, quat)  # one canonical sign, w >= 0
        return np.concatenate((hand, pos, quat / np.linalg.norm(quat, axis=-1, keepdims=True)), axis=-1)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self._explore, self._refine

    def knot_correlation(self) -> np.ndarray:
        return self._correlation

    def project(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        h = self.hand.dim
        return np.concatenate(
            (self.hand.project(eta[..., :h]), np.clip(eta[..., h:], self.latent_low[h:], self.latent_high[h:])), axis=-1
        )

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        """The hand space continues its part (a gait goes on); the pose holds."""
        eta = self._check_latent("latent", latent)
        h = self.hand.dim
        return np.concatenate(
            (self.hand.continue_latent(eta[:h], elapsed_s), super().continue_latent(eta, elapsed_s)[:, h:]), axis=-1
        )

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = as_float_array("control", control, (self.ncontrol,))
        nh = self.hand.ncontrol
        quat = u[nh + 3 :]
        if np.linalg.norm(quat) < 1e-9:
            raise ValueError("control's mocap quaternion (last 4 entries) must be nonzero")
        rot = rotvec_from_quat(quat_mul(quat / np.linalg.norm(quat), quat_conj(self.nominal_quat_wxyz)))
        return np.concatenate(
            (
                self.hand.latent_from_control(u[:nh]),
                np.clip(u[nh : nh + 3], self.pos_low_m, self.pos_high_m),
                rot,
            )
        )

    def interpolate(
        self,
        knots: np.ndarray,
        knot_times_s: np.ndarray,
        query_times_s: np.ndarray,
        kind: Interpolation | str,
    ) -> np.ndarray:
        eta = self._check_latent("knots", knots)
        h = self.hand.dim
        hand = self.hand.interpolate(eta[..., :h], knot_times_s, query_times_s, kind)
        pos = interpolate(eta[..., h : h + 3], knot_times_s, query_times_s, kind)
        if Interpolation(kind) is Interpolation.ZERO:
            rot = interpolate(eta[..., h + 3 :], knot_times_s, query_times_s, kind)
        else:
            # Slerp the knot orientations, then express the result in the nominal
            # tangent space again so that decode() stays one formula.
            quats = quat_mul(quat_from_rotvec(eta[..., h + 3 :]), self.nominal_quat_wxyz)
            path = slerp_knots(quats, knot_times_s, query_times_s)
            rot = rotvec_from_quat(quat_mul(path, quat_conj(self.nominal_quat_wxyz)))
        return np.concatenate((hand, pos, rot), axis=-1)


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorSubsetSpace(ActionSpace):
    """An inner ctrl-only space driving actuators ``indices`` of ``nu``; the others hold ``fill``.

    E.g. the hand space over the 16 Allegro actuators of the 23-actuator arm-hand model,
    the Panda's actuators held at their home values (``tasks.arm_hand``).
    """

    inner: ActionSpace
    indices: tuple[int, ...]
    fill: np.ndarray
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        owner = "ActuatorSubsetSpace"
        if not isinstance(self.inner, ActionSpace) or self.inner.control_spec != CTRL:
            raise ValueError(f"{owner}.inner must be an ActionSpace over actuator ctrl only")
        low, high = np.asarray(self.ctrl_low, dtype=float), np.asarray(self.ctrl_high, dtype=float)
        fill = np.asarray(self.fill, dtype=float)
        if low.ndim != 1 or low.shape != high.shape or fill.shape != low.shape:
            raise ValueError(
                f"{owner}: ctrl_low, ctrl_high, fill must be (nu,) alike, got {low.shape}, {high.shape}, {fill.shape}"
            )
        indices = tuple(int(i) for i in self.indices)
        if (
            len(indices) != self.inner.ncontrol
            or len(set(indices)) != len(indices)
            or not all(0 <= i < low.size for i in indices)
        ):
            raise ValueError(
                f"{owner}.indices must be {self.inner.ncontrol} distinct actuator indices < {low.size}, got {indices}"
            )
        if not np.all((low <= fill) & (fill <= high)):
            raise ValueError(f"{owner}.fill must lie within ctrl_low..ctrl_high")
        for name, value in (
            ("indices", indices),
            ("fill", frozen_copy(fill)),
            ("ctrl_low", frozen_copy(low)),
            ("ctrl_high", frozen_copy(high)),
            ("latent_low", self.inner.latent_low),
            ("latent_high", self.inner.latent_high),
        ):
            object.__setattr__(self, name, value)

    @property
    def dim(self) -> int:
        return self.inner.dim

    @property
    def ncontrol(self) -> int:
        return self.fill.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        inner = self.inner.decode(latent)
        out = np.broadcast_to(self.fill, inner.shape[:-1] + (self.fill.size,)).copy()
        out[..., list(self.indices)] = inner
        return out

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self.inner.floors()

    def knot_correlation(self) -> np.ndarray:
        return self.inner.knot_correlation()

    def project(self, latent: np.ndarray) -> np.ndarray:
        return self.inner.project(latent)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        return self.inner.continue_latent(latent, elapsed_s)

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = np.asarray(control, dtype=float)
        if u.shape != (self.ncontrol,):
            raise ValueError(f"control must have shape ({self.ncontrol},), got {u.shape}")
        return self.inner.latent_from_control(u[list(self.indices)])

    def interpolate(
        self, knots: np.ndarray, knot_times_s: np.ndarray, query_times_s: np.ndarray, kind: Interpolation | str
    ) -> np.ndarray:
        return self.inner.interpolate(knots, knot_times_s, query_times_s, kind)
