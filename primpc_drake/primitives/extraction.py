"""PCA extraction of a primitive from example joint trajectories (paper Sec. II-D).

The trajectories are temporally aligned (same joint order, same sampling period),
stacked, centred about their mean posture ``q_bar``; the eigenvectors of the covariance
of the centred data, by decreasing eigenvalue, are the candidate primitives. We keep the
fewest components whose cumulative explained variance reaches ``gamma`` (or exactly
``num_components`` when the user forces d), and record each coefficient's range over
the data, ``[p_min_j, p_max_j]``, which sets the CEM floors.
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from primpc_drake.primitives.primitive import Primitive


@dataclasses.dataclass(frozen=True)
class ExtractionConfig:
    """``gamma``: explained-variance threshold in (0, 1]; ``num_components`` forces d."""

    gamma: float = 0.9
    num_components: int | None = None

    def __post_init__(self) -> None:
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"ExtractionConfig.gamma must be in (0, 1], got {self.gamma!r}")
        if self.num_components is not None and (
            int(self.num_components) != self.num_components or self.num_components < 1
        ):
            raise ValueError(f"ExtractionConfig.num_components must be an integer >= 1, got {self.num_components!r}")


def stack_trajectories(trajectories: Sequence[np.ndarray], num_joints: int) -> np.ndarray:
    """Stack (T_i, n) trajectories into (sum T_i, n) after checking shape and finiteness."""
    if len(trajectories) == 0:
        raise ValueError("trajectories: need at least one trajectory")
    arrays = []
    for i, traj in enumerate(trajectories):
        a = np.asarray(traj, dtype=float)
        if a.ndim != 2 or a.shape[1] != num_joints:
            raise ValueError(f"trajectories[{i}] must have shape (T, {num_joints}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"trajectories[{i}] contains NaN or inf")
        arrays.append(a)
    data = np.vstack(arrays)
    if data.shape[0] < 2:
        raise ValueError("trajectories: need at least two samples in total")
    return data


def extract_primitive(
    trajectories: Sequence[np.ndarray],
    joint_names: Sequence[str],
    config: ExtractionConfig = ExtractionConfig(),
    metadata: Mapping[str, Any] | None = None,
) -> Primitive:
    """PCA primitive of ``trajectories`` (each (T_i, n) in rad over ``joint_names``)."""
    data = stack_trajectories(trajectories, len(joint_names))
    q_bar = data.mean(axis=0)
    centred = data - q_bar
    # SVD of the centred data: right singular vectors are the covariance eigenvectors,
    # squared singular values are proportional to its eigenvalues, and it is more
    # accurate than eigh on the covariance for nearly-degenerate directions.
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    eigenvalues = singular**2 / (data.shape[0] - 1)
    total = eigenvalues.sum()
    if total <= 0.0:
        raise ValueError("trajectories: the data have zero variance; nothing to extract")
    fraction = eigenvalues / total
    if config.num_components is not None:
        if config.num_components > len(fraction):
            raise ValueError(f"num_components={config.num_components} exceeds the data rank bound {len(fraction)}")
        d = int(config.num_components)
    else:
        # Round-off must not push an exact-threshold case to one more component.
        d = int(np.searchsorted(np.cumsum(fraction), config.gamma - 1e-12) + 1)
    basis = vt[:d].T.copy()
    # Sign convention: the largest-magnitude entry of each column is positive, so the
    # same data always gives the same file.
    signs = np.sign(basis[np.argmax(np.abs(basis), axis=0), np.arange(d)])
    basis *= signs
    coefficients = centred @ basis
    info = {
        "gamma": config.gamma,
        "num_components_forced": config.num_components,
        "num_samples": int(data.shape[0]),
        "num_trajectories": len(trajectories),
        "explained_variance_all": fraction.round(8).tolist(),
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    info.update(metadata or {})
    return Primitive(
        joint_names=tuple(joint_names),
        q_bar=q_bar,
        basis=basis,
        coef_min=coefficients.min(axis=0),
        coef_max=coefficients.max(axis=0),
        explained_variance=fraction[:d],
        metadata=info,
    )
