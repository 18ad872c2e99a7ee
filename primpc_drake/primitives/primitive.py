"""A manipulation primitive: a PCA coordination basis of hand joint commands.

Paper Sec. II-C/D: from example joint trajectories, ``q_bar`` is the mean posture and
the columns of ``basis`` (Phi) are the leading principal directions of the centred
data, so a hand command is ``u = q_bar + Phi z + dq``. ``coef_min``/``coef_max`` are the
range ``[p_min_j, p_max_j]`` of each coefficient ``z_j = phi_j . (q - q_bar)`` over the
extraction data; the CEM sampling floors are derived from ``coef_max - coef_min``.

Units: joint commands (q_bar, basis directions applied to z) in rad; z in rad along a
unit-norm direction. A primitive may also carry a gait ``cycle``
(``primitives.gait_cycle``): the order in which the coordinated joints move, as a
periodic function of one phase. This module only holds and validates the data;
extraction and file IO live elsewhere.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from primpc_drake.core.array_checks import as_float_array, frozen_copy
from primpc_drake.primitives.gait_cycle import GaitCycle

# Orthonormality tolerance on Phi^T Phi - I: PCA output written to text files with
# ~8 significant digits must still pass, an unnormalised basis must not.
_ORTHONORMAL_ATOL = 1e-6


@dataclasses.dataclass(frozen=True, eq=False)
class Primitive:
    """Coordination basis over named hand joints (equality is identity: holds arrays).

    Attributes:
      joint_names: the n joints (actuators) the rows of ``q_bar`` and ``basis`` refer to.
      q_bar: (n,) mean joint command, rad.
      basis: (n, d) orthonormal columns phi_j, ordered by decreasing variance.
      coef_min, coef_max: (d,) range of each coefficient in the extraction data, rad.
      explained_variance: (d,) fraction of the data variance along each column, in
        [0, 1], summing to <= 1.
      metadata: free-form provenance (data source, gamma, object size, ...).
      cycle: optional gait cycle over the same joints (``GaitCycle``), or None.
    """

    joint_names: tuple[str, ...]
    q_bar: np.ndarray
    basis: np.ndarray
    coef_min: np.ndarray
    coef_max: np.ndarray
    explained_variance: np.ndarray
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    cycle: GaitCycle | None = None

    def __post_init__(self) -> None:
        names = tuple(self.joint_names)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise ValueError(f"Primitive.joint_names must be non-empty strings, got {self.joint_names!r}")
        if len(set(names)) != len(names):
            raise ValueError(f"Primitive.joint_names must be unique, got {names}")
        n = len(names)
        basis = as_float_array("Primitive.basis", self.basis, (n, None))
        d = basis.shape[1]
        if not 1 <= d <= n:
            raise ValueError(f"Primitive.basis must have 1..{n} columns (d <= n joints), got {d}")
        gram_error = np.abs(basis.T @ basis - np.eye(d)).max()
        if gram_error > _ORTHONORMAL_ATOL:
            raise ValueError(
                f"Primitive.basis columns must be orthonormal (|Phi^T Phi - I| <= {_ORTHONORMAL_ATOL}), "
                f"max deviation {gram_error:.3g}"
            )
        q_bar = as_float_array("Primitive.q_bar", self.q_bar, (n,))
        coef_min = as_float_array("Primitive.coef_min", self.coef_min, (d,))
        coef_max = as_float_array("Primitive.coef_max", self.coef_max, (d,))
        if not np.all(coef_max > coef_min):
            # The sampling floors are multiples of this range: a zero range would stop
            # that coefficient from ever being explored.
            raise ValueError(f"Primitive.coef_max must exceed coef_min elementwise, got {coef_min} .. {coef_max}")
        variance = as_float_array("Primitive.explained_variance", self.explained_variance, (d,))
        if np.any(variance < 0.0) or np.any(variance > 1.0) or variance.sum() > 1.0 + 1e-9:
            raise ValueError(
                f"Primitive.explained_variance must be fractions in [0, 1] summing to <= 1, got {variance}"
            )
        if self.cycle is not None and (not isinstance(self.cycle, GaitCycle) or self.cycle.num_joints != n):
            raise ValueError(f"Primitive.cycle must be None or a GaitCycle over the {n} joints, got {self.cycle!r}")
        set_field = object.__setattr__  # frozen: normalise the fields once, here
        set_field(self, "joint_names", names)
        set_field(self, "q_bar", frozen_copy(q_bar))
        set_field(self, "basis", frozen_copy(basis))
        set_field(self, "coef_min", frozen_copy(coef_min))
        set_field(self, "coef_max", frozen_copy(coef_max))
        set_field(self, "explained_variance", frozen_copy(variance))
        set_field(self, "metadata", dict(self.metadata))

    @property
    def num_joints(self) -> int:
        """n, the number of joints the primitive spans."""
        return len(self.joint_names)

    @property
    def dim(self) -> int:
        """d, the number of coordination directions."""
        return self.basis.shape[1]

    @property
    def coef_range(self) -> np.ndarray:
        """(d,) ``coef_max - coef_min``, rad: the scale of the paper's sampling floors."""
        return self.coef_max - self.coef_min

    def embedded(self, joint_names: Sequence[str], q_fill: Mapping[str, float] | np.ndarray) -> Primitive:
        """The same primitive over a superset of joints, in the order of ``joint_names``.

        Joints the primitive does not cover get a zero basis row (the primitive never
        moves them; e.g. Allegro abduction joints under a glove-data primitive are then
        driven by the residual alone) and a mean command from ``q_fill``: a mapping
        name -> rad, or an array over ``joint_names``. Zero rows keep Phi orthonormal.
        """
        names = tuple(joint_names)
        missing = [n for n in self.joint_names if n not in names]
        if missing:
            raise ValueError(f"joint_names must include every primitive joint; missing {missing}")
        if isinstance(q_fill, Mapping):
            extra = [n for n in names if n not in self.joint_names and n not in q_fill]
            if extra:
                raise ValueError(f"q_fill has no mean command for joints {extra}")
            fill = np.array([float(q_fill.get(n, 0.0)) for n in names])
        else:
            fill = as_float_array("q_fill", q_fill, (len(names),))
        rows = [names.index(n) for n in self.joint_names]
        q_bar = np.array(fill, dtype=np.float64)
        q_bar[rows] = self.q_bar
        basis = np.zeros((len(names), self.dim))
        basis[rows] = self.basis
        return Primitive(
            joint_names=names,
            q_bar=q_bar,
            basis=basis,
            coef_min=self.coef_min,
            coef_max=self.coef_max,
            explained_variance=self.explained_variance,
            metadata={**self.metadata, "embedded_from": self.joint_names},
            cycle=None if self.cycle is None else self.cycle.embedded(rows, len(names), fill),
        )
