"""Action spaces: how a latent spline knot becomes the command vector a rollout applies.

The planner optimises K latent knots ``eta_k`` (paper eq. 3); an :class:`ActionSpace`
says how many latent dimensions there are, how they are interpolated over time, how a
latent vector decodes into the ``mujoco.rollout`` control vector (always clamped to the
actuator ranges) and which CEM std floors each dimension gets.

* :class:`JointSpace` -- the latent *is* the joint command ("No primitive" baseline).
* :class:`PrimitiveResidualSpace` -- ``eta = [z (d), dq (n)]``, ``u = q_bar + Phi z + dq``
  (paper eq. 5). ``residual=False`` is the "No residual" ablation: dq is fixed to 0 and
  is not part of the latent at all (dim = d), so no samples are wasted on it.
* :class:`ArmHandSpace` -- a hand space plus a desired end-effector pose (paper eq. 7).

End-effector pose -> Franka: in the MuJoCo twin the hand mount is welded (equality
``weld``) to a *mocap body*, so the desired EE pose is simply the mocap body's pose and
the arm's own controller is not simulated. ``mujoco.rollout`` accepts mocap poses as
controls through ``control_spec``; ``mj_setState`` lays a control vector out in
increasing mjtState bit order, ``CTRL (64) < MOCAP_POS (1024) < MOCAP_QUAT (2048)``, so
the arm-hand control vector is ``[ctrl (nu), mocap_pos (3), mocap_quat (4, w x y z)]``
and the scene must have exactly one mocap body (the planner checks
``mj_stateSize(model, control_spec) == ncontrol``). On hardware, the same pose goes to
the Franka's Cartesian impedance controller.

Orientation in the latent: a rotation vector ``r`` (rad, world frame) perturbing a fixed
nominal orientation, ``q = exp(r) * q_nom``. Gaussian sampling, elite averaging and std
floors all happen in this 3-D tangent space, which is accurate while the perturbations
stay well below pi -- choose ``q_nom`` near the task's working orientation. Between
knots the orientation is slerped along the shortest path (``zero`` interpolation holds
it); positions use the hand's scheme.

Latent boxes and :meth:`ActionSpace.project`: the planner projects every sample before
it is rolled out, so the CEM mean cannot drift into a region where every sample decodes
to the same clamped command, from which it would have no gradient to recover. For the
joint space that is a clip to the box. With a residual the box alone is not enough:
``q_bar + Phi z + dq`` can leave the actuator range by up to a range width while the box
holds, and it did -- in a 60 s rotation run the commands of 7 of the 16 joints sat at a
limit for over half of 15-50 s (the thumb's tha2 all of it), each frozen there because a
sample has to undo the whole excess before the command moves at all. So the residual
absorbs the clamp: ``dq`` is replaced by the one that decodes, unclamped, to the same
(clamped) command. The rollout is unchanged, and the elites' mean -- a convex combination
of in-range commands through an affine decode -- stays in range.

Units: joint commands in rad, positions in m, rotations in rad.
"""

from __future__ import annotations

import abc
import dataclasses

import mujoco
import numpy as np

from primpc_drake.core.quaternions import (
    quat_conj,
    quat_from_rotvec,
    quat_mul,
    rotvec_from_quat,
)
from primpc_drake.planning.spline import Interpolation, interpolate, slerp_knots
from primpc_drake.planning.validation import as_float_array, frozen_copy
from primpc_drake.primitives.primitive import Primitive

CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
MOCAP_POSE = int(mujoco.mjtState.mjSTATE_MOCAP_POS) | int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)


class ActionSpace(abc.ABC):
    """Latent knot -> actuator command map.

    Implementations also hold (as attributes) the (ncontrol,) arrays ``ctrl_low`` and
    ``ctrl_high`` every decoded command lies within, and the (dim,) latent box
    ``latent_low``/``latent_high``.
    """

    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    latent_low: np.ndarray
    latent_high: np.ndarray

    @property
    @abc.abstractmethod
    def dim(self) -> int:
        """Latent dimension per knot."""

    @property
    @abc.abstractmethod
    def ncontrol(self) -> int:
        """Length of the decoded control vector (``mj_stateSize(model, control_spec)``)."""

    @property
    def control_spec(self) -> int:
        """mjtState bits the control vector sets in ``mujoco.rollout``."""
        return CTRL

    @abc.abstractmethod
    def decode(self, latent: np.ndarray) -> np.ndarray:
        """(..., dim) latent -> (..., ncontrol) command, clamped to the actuator ranges."""

    @abc.abstractmethod
    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        """(explore (dim,), refine (dim,)) CEM std floors, explore > refine."""

    @abc.abstractmethod
    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        """(dim,) latent that decodes to ``control`` (ncontrol,) -- or, when the space
        cannot express it (e.g. no residual), the nearest one it can."""

    def project(self, latent: np.ndarray) -> np.ndarray:
        """(..., dim) latents the planner keeps in place of ``latent``: inside the latent
        box (the default: the clip to it); a space that can also moves them to where its
        decode does not clamp, leaving the decoded command unchanged."""
        return np.clip(self._check_latent("latent", latent), self.latent_low, self.latent_high)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        """(T, dim): how a plan that ends at ``latent`` (dim,) goes on ``elapsed_s`` (T,)
        seconds later when the planner extends it (warm start, first plan). By default it
        holds; a rhythmic space (``GaitPhaseSpace``) keeps its phase moving."""
        end = self._check_latent("latent", latent)
        return np.tile(end, (np.asarray(elapsed_s).size, 1))

    def interpolate(
        self,
        knots: np.ndarray,
        knot_times_s: np.ndarray,
        query_times_s: np.ndarray,
        kind: Interpolation | str,
    ) -> np.ndarray:
        """Latent spline: (N, K, dim) or (K, dim) knots -> (N, T, dim) or (T, dim)."""
        return interpolate(self._check_latent("knots", knots), knot_times_s, query_times_s, kind)

    def _check_latent(self, name: str, latent: np.ndarray) -> np.ndarray:
        values = np.asarray(latent, dtype=np.float64)
        if values.ndim < 1 or values.shape[-1] != self.dim:
            raise ValueError(f"{name} must have shape (..., {self.dim}) for this action space, got {values.shape}")
        return values


def absorbed_residual(base: np.ndarray, dq: np.ndarray, space: ActionSpace, start: int) -> np.ndarray:
    """The residual that makes ``base + dq`` the clamped command it decodes to (module
    docstring), kept in ``space``'s latent box from index ``start`` on."""
    absorbed = np.clip(base + dq, space.ctrl_low, space.ctrl_high) - base
    return np.clip(absorbed, space.latent_low[start:], space.latent_high[start:])


def checked_primitive_space(owner: str, space: object, num_actuators: int) -> tuple[np.ndarray, np.ndarray]:
    """The checks every primitive-based space shares -- ``space.primitive`` a Primitive over
    the ``num_actuators`` actuators, its bool switches, its (explore, refine) pairs -- and
    its coefficient floors ``coef_floor_scale * coef_range`` (explore (d,), refine (d,))."""
    prim = space.primitive
    if not isinstance(prim, Primitive):
        raise ValueError(f"{owner}.primitive must be a Primitive, got {type(prim).__name__}")
    if prim.num_joints != num_actuators:
        raise ValueError(
            f"{owner}: primitive spans {prim.num_joints} joints but there are {num_actuators} actuators; "
            "use Primitive.embedded(actuator_joint_names, q_fill) to cover all of them"
        )
    for name in ("residual", "absorb_clamp"):
        if not isinstance(getattr(space, name), bool):
            raise ValueError(f"{owner}.{name} must be a bool, got {getattr(space, name)!r}")
    for name in ("coef_floor_scale", "residual_floors", "phase_floors_rad"):
        if hasattr(space, name) and len(getattr(space, name)) != 2:
            raise ValueError(f"{owner}.{name} must be an (explore, refine) pair")
    return _checked_floors(f"{owner} coefficient", space.coef_floor_scale[0] * prim.coef_range,
                           space.coef_floor_scale[1] * prim.coef_range, prim.dim)


def _checked_range(owner: str, low: object, high: object, size: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    low_a = as_float_array(f"{owner}.ctrl_low", low, (size,))
    high_a = as_float_array(f"{owner}.ctrl_high", high, (low_a.size,))
    if low_a.size == 0 or not np.all(low_a <= high_a):
        raise ValueError(f"{owner}: need non-empty ctrl_low <= ctrl_high, got {low_a} .. {high_a}")
    return frozen_copy(low_a), frozen_copy(high_a)


def _checked_floors(owner: str, explore: object, refine: object, size: int) -> tuple[np.ndarray, np.ndarray]:
    explore_a = np.broadcast_to(as_float_array(f"{owner} explore floor", explore, np.shape(explore)), (size,))
    refine_a = np.broadcast_to(as_float_array(f"{owner} refine floor", refine, np.shape(refine)), (size,))
    if not np.all(refine_a > 0.0) or not np.all(explore_a > refine_a):
        raise ValueError(f"{owner}: std floors need explore > refine > 0, got {explore_a} / {refine_a}")
    return frozen_copy(explore_a), frozen_copy(refine_a)


@dataclasses.dataclass(frozen=True, eq=False)
class JointSpace(ActionSpace):
    """Latent = joint command (rad), one dimension per actuator.

    ``sigma_explore``/``sigma_refine`` (rad): scalar or per-actuator std floors; the
    paper's No-primitive sweep uses 0.5/1.0/1.5 rad with refine = 0.1 explore.
    """

    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    sigma_explore: float | np.ndarray = 1.0
    sigma_refine: float | np.ndarray = 0.1
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        low, high = _checked_range("JointSpace", self.ctrl_low, self.ctrl_high)
        explore, refine = _checked_floors("JointSpace", self.sigma_explore, self.sigma_refine, low.size)
        for name, value in (("ctrl_low", low), ("ctrl_high", high), ("sigma_explore", explore),
                            ("sigma_refine", refine), ("latent_low", low), ("latent_high", high)):
            object.__setattr__(self, name, value)

    @property
    def dim(self) -> int:
        return self.ctrl_low.size

    @property
    def ncontrol(self) -> int:
        return self.ctrl_low.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        return np.clip(self._check_latent("latent", latent), self.ctrl_low, self.ctrl_high)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self.sigma_explore, self.sigma_refine

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = as_float_array("control", control, (self.ncontrol,))
        return np.clip(u, self.ctrl_low, self.ctrl_high)


@dataclasses.dataclass(frozen=True, eq=False)
class PrimitiveResidualSpace(ActionSpace):
    """Latent ``[z (d), dq (n)]`` -> ``u = q_bar + Phi z + dq`` (paper eq. 4-5).

    Floors (paper Sec. III-A): residual ``residual_floors`` = (1.0, 0.1) rad; coefficient
    j ``coef_floor_scale * range_j`` = (1.0, 0.3) x (p_max_j - p_min_j). The primitive
    must span exactly the actuators, in actuator order (see ``Primitive.embedded``).
    ``absorb_clamp``: :meth:`project` lets the residual absorb the command clamp (module
    docstring); off, it only clips to the latent box, so the mean may rest past a limit
    -- which latches a closed grasp (see ``tasks.action_space_options``).
    """

    primitive: Primitive
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    residual: bool = True
    residual_floors: tuple[float, float] = (1.0, 0.1)
    coef_floor_scale: tuple[float, float] = (1.0, 0.3)
    absorb_clamp: bool = True
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)
    _explore: np.ndarray = dataclasses.field(init=False, repr=False)
    _refine: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        owner = "PrimitiveResidualSpace"
        prim = self.primitive
        low, high = _checked_range(owner, self.ctrl_low, self.ctrl_high)
        coef_explore, coef_refine = checked_primitive_space(owner, self, low.size)
        # One explore floor beyond the data range each way: exploration reaches past the
        # demonstrated postures, but the mean cannot wander off indefinitely.
        z_low = prim.coef_min - coef_explore
        z_high = prim.coef_max + coef_explore
        explore, refine, lat_low, lat_high = [coef_explore], [coef_refine], [z_low], [z_high]
        if self.residual:
            dq_explore, dq_refine = _checked_floors(f"{owner} residual", *self.residual_floors, low.size)
            width = high - low
            # A residual of one range width reaches every command from a primitive point
            # inside the range; larger residuals could only push further into the clamp.
            explore.append(dq_explore)
            refine.append(dq_refine)
            lat_low.append(-width)
            lat_high.append(width)
        for name, value in (("ctrl_low", low), ("ctrl_high", high),
                            ("_explore", np.concatenate(explore)), ("_refine", np.concatenate(refine)),
                            ("latent_low", np.concatenate(lat_low)), ("latent_high", np.concatenate(lat_high))):
            object.__setattr__(self, name, frozen_copy(value))

    @property
    def dim(self) -> int:
        return self.primitive.dim + (self.ncontrol if self.residual else 0)

    @property
    def ncontrol(self) -> int:
        return self.ctrl_low.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        d = self.primitive.dim
        command = self.primitive.q_bar + eta[..., :d] @ self.primitive.basis.T
        if self.residual:
            command = command + eta[..., d:]
        return np.clip(command, self.ctrl_low, self.ctrl_high)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self._explore, self._refine

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = np.clip(as_float_array("control", control, (self.ncontrol,)), self.ctrl_low, self.ctrl_high)
        d = self.primitive.dim
        # Phi has orthonormal columns, so Phi^T is the least-squares projection onto it;
        # the residual then carries exactly what the primitive cannot express.
        z = np.clip(self.primitive.basis.T @ (u - self.primitive.q_bar), self.latent_low[:d], self.latent_high[:d])
        if not self.residual:
            return z
        dq = u - self.primitive.q_bar - self.primitive.basis @ z
        return np.concatenate((z, np.clip(dq, self.latent_low[d:], self.latent_high[d:])))

    def project(self, latent: np.ndarray) -> np.ndarray:
        """Clip to the box; with a residual, ``dq`` then absorbs the command clamp (module
        docstring), so ``q_bar + Phi z + dq`` lies in the actuator range."""
        eta = super().project(latent)
        if not (self.residual and self.absorb_clamp):
            return eta
        d = self.primitive.dim
        base = self.primitive.q_bar + eta[..., :d] @ self.primitive.basis.T
        eta[..., d:] = absorbed_residual(base, eta[..., d:], self, d)
        return eta


@dataclasses.dataclass(frozen=True, eq=False)
class ArmHandSpace(ActionSpace):
    """Latent ``[hand latent, p_EE (3, m), r_EE (3, rad)]`` -> ``[ctrl, mocap_pos, mocap_quat]``.

    ``p_EE`` is the desired world position of the mocap body, clamped to the workspace
    box ``pos_low_m``..``pos_high_m``; ``r_EE`` the rotation vector of the desired
    orientation relative to ``nominal_quat_wxyz`` (see the module docstring). Floors:
    ``pos_floors_m`` and ``rot_floors_rad`` (explore, refine) -- our choice, the paper
    does not list them.
    """

    hand: ActionSpace
    pos_low_m: np.ndarray
    pos_high_m: np.ndarray
    nominal_quat_wxyz: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    pos_floors_m: tuple[float, float] = (0.05, 0.005)
    rot_floors_rad: tuple[float, float] = (0.3, 0.03)
    ctrl_low: np.ndarray = dataclasses.field(init=False)
    ctrl_high: np.ndarray = dataclasses.field(init=False)
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)
    _explore: np.ndarray = dataclasses.field(init=False, repr=False)
    _refine: np.ndarray = dataclasses.field(init=False, repr=False)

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
        pos_explore, pos_refine = _checked_floors(f"{owner} position", *self.pos_floors_m, 3)
        rot_explore, rot_refine = _checked_floors(f"{owner} rotation", *self.rot_floors_rad, 3)
        hand_explore, hand_refine = self.hand.floors()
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
        }
        for name, value in fields.items():
            object.__setattr__(self, name, frozen_copy(value))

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
        pos = np.clip(eta[..., h:h + 3], self.pos_low_m, self.pos_high_m)
        quat = quat_mul(quat_from_rotvec(eta[..., h + 3:]), self.nominal_quat_wxyz)
        quat = np.where(quat[..., :1] < 0.0, -quat, quat)  # one canonical sign, w >= 0
        return np.concatenate((hand, pos, quat / np.linalg.norm(quat, axis=-1, keepdims=True)), axis=-1)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self._explore, self._refine

    def project(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        h = self.hand.dim
        return np.concatenate((self.hand.project(eta[..., :h]),
                               np.clip(eta[..., h:], self.latent_low[h:], self.latent_high[h:])), axis=-1)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        """The hand space continues its part (a gait goes on); the pose holds."""
        eta = self._check_latent("latent", latent)
        h = self.hand.dim
        return np.concatenate((self.hand.continue_latent(eta[:h], elapsed_s),
                               super().continue_latent(eta, elapsed_s)[:, h:]), axis=-1)

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = as_float_array("control", control, (self.ncontrol,))
        nh = self.hand.ncontrol
        quat = u[nh + 3:]
        if np.linalg.norm(quat) < 1e-9:
            raise ValueError("control's mocap quaternion (last 4 entries) must be nonzero")
        rot = rotvec_from_quat(quat_mul(quat / np.linalg.norm(quat), quat_conj(self.nominal_quat_wxyz)))
        return np.concatenate((
            self.hand.latent_from_control(u[:nh]),
            np.clip(u[nh:nh + 3], self.pos_low_m, self.pos_high_m),
            rot,
        ))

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
        pos = interpolate(eta[..., h:h + 3], knot_times_s, query_times_s, kind)
        if Interpolation(kind) is Interpolation.ZERO:
            rot = interpolate(eta[..., h + 3:], knot_times_s, query_times_s, kind)
        else:
            # Slerp the knot orientations, then express the result in the nominal
            # tangent space again so that decode() stays one formula.
            quats = quat_mul(quat_from_rotvec(eta[..., h + 3:]), self.nominal_quat_wxyz)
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
            raise ValueError(f"{owner}: ctrl_low, ctrl_high, fill must be (nu,) alike, got {low.shape}, {high.shape}, {fill.shape}")
        indices = tuple(int(i) for i in self.indices)
        if len(indices) != self.inner.ncontrol or len(set(indices)) != len(indices) or not all(0 <= i < low.size for i in indices):
            raise ValueError(f"{owner}.indices must be {self.inner.ncontrol} distinct actuator indices < {low.size}, got {indices}")
        if not np.all((low <= fill) & (fill <= high)):
            raise ValueError(f"{owner}.fill must lie within ctrl_low..ctrl_high")
        for name, value in (("indices", indices), ("fill", frozen_copy(fill)), ("ctrl_low", frozen_copy(low)),
                            ("ctrl_high", frozen_copy(high)), ("latent_low", self.inner.latent_low),
                            ("latent_high", self.inner.latent_high)):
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

    def project(self, latent: np.ndarray) -> np.ndarray:
        return self.inner.project(latent)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        return self.inner.continue_latent(latent, elapsed_s)

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = np.asarray(control, dtype=float)
        if u.shape != (self.ncontrol,):
            raise ValueError(f"control must have shape ({self.ncontrol},), got {u.shape}")
        return self.inner.latent_from_control(u[list(self.indices)])

    def interpolate(self, knots: np.ndarray, knot_times_s: np.ndarray, query_times_s: np.ndarray,
                    kind: Interpolation | str) -> np.ndarray:
        return self.inner.interpolate(knots, knot_times_s, query_times_s, kind)
