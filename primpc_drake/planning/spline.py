"""Splines over K knots spread across the planning horizon, for all samples at once.

Every interpolation scheme here is *linear in the knot values*: for fixed knot times
and query times, the value at query ``t`` is ``sum_k W[t, k] * knot[k]``. So instead of
fitting N separate splines per update, :func:`interpolation_weights` builds the (T, K)
matrix ``W`` once (it is cached: in the planner the relative knot and query times never
change) and :func:`interpolate` is a single batched matmul ``(T, K) @ (N, K, dim)``.

Schemes (:class:`Interpolation`):

* ``zero``   -- zero-order hold: the value of the last knot at or before ``t``.
  Reproduces constants.
* ``linear`` -- piecewise linear. Reproduces straight lines.
* ``cubic``  -- C2 cubic spline with *not-a-knot* end conditions (the first two and
  the last two segments share one cubic). Unlike the natural spline, whose zero end
  curvature is wrong for most data, not-a-knot reproduces every cubic polynomial
  exactly for K >= 4 (K = 3: the interpolating parabola, K = 2: the line).

Queries outside ``[knot_times[0], knot_times[-1]]`` hold the end values, so a plan
evaluated past its horizon keeps commanding its last knot instead of extrapolating.

Times are in seconds; knot values in whatever latent units the action space uses.
"""

from __future__ import annotations

import enum
import functools

import numpy as np
from scipy.interpolate import CubicSpline

from primpc_drake.core.array_checks import as_finite_scalar, as_float_array, check_increasing


class Interpolation(enum.StrEnum):
    """How a latent trajectory is read between knots."""

    ZERO = "zero"
    LINEAR = "linear"
    CUBIC = "cubic"


def knot_times(horizon_s: float, num_knots: int) -> np.ndarray:
    """(K,) knot times in s, evenly spaced from 0 to ``horizon_s`` inclusive.

    With one knot the plan is a constant and its only knot sits at 0.
    """
    horizon_s = as_finite_scalar("horizon_s", horizon_s)
    if horizon_s <= 0.0:
        raise ValueError(f"horizon_s must be > 0, got {horizon_s}")
    if int(num_knots) != num_knots or num_knots < 1:
        raise ValueError(f"num_knots must be a positive integer, got {num_knots!r}")
    if num_knots == 1:
        return np.zeros(1)
    return np.linspace(0.0, horizon_s, int(num_knots))


def interpolation_weights(knot_times_s: np.ndarray, query_times_s: np.ndarray, kind: Interpolation | str) -> np.ndarray:
    """(T, K) read-only matrix W with ``value(t_i) = sum_k W[i, k] * knot_k``."""
    kind = Interpolation(kind)
    knots_t = as_float_array("knot_times_s", knot_times_s, (None,))
    query_t = as_float_array("query_times_s", query_times_s, (None,))
    if knots_t.size == 0:
        raise ValueError("knot_times_s must hold at least one knot")
    check_increasing("knot_times_s", knots_t)
    return _cached_weights(knots_t.tobytes(), query_t.tobytes(), kind)


@functools.lru_cache(maxsize=64)
def _cached_weights(knots_bytes: bytes, query_bytes: bytes, kind: Interpolation) -> np.ndarray:
    knots_t = np.frombuffer(knots_bytes, dtype=np.float64)
    # Clipping the queries into the knot span is what makes every scheme hold its end
    # values outside it (the cubic would otherwise extrapolate its end polynomials).
    query_t = np.clip(np.frombuffer(query_bytes, dtype=np.float64), knots_t[0], knots_t[-1])
    num_knots, num_query = knots_t.size, query_t.size
    weights = np.zeros((num_query, num_knots))
    rows = np.arange(num_query)
    if num_knots == 1:
        weights[:, 0] = 1.0
    elif kind is Interpolation.ZERO:
        index = np.searchsorted(knots_t, query_t, side="right") - 1
        weights[rows, np.clip(index, 0, num_knots - 1)] = 1.0
    elif kind is Interpolation.LINEAR:
        index = np.clip(np.searchsorted(knots_t, query_t, side="right") - 1, 0, num_knots - 2)
        alpha = (query_t - knots_t[index]) / (knots_t[index + 1] - knots_t[index])
        weights[rows, index] = 1.0 - alpha
        weights[rows, index + 1] = alpha
    else:
        # Interpolating the identity gives the cardinal spline of each knot: column k
        # is the spline through (t_k, 1) and (t_j, 0) for j != k.
        weights[:] = CubicSpline(knots_t, np.eye(num_knots), bc_type="not-a-knot")(query_t)
    weights.flags.writeable = False
    return weights


def interpolate(
    knots: np.ndarray,
    knot_times_s: np.ndarray,
    query_times_s: np.ndarray,
    kind: Interpolation | str,
) -> np.ndarray:
    """Evaluate splines through ``knots`` at ``query_times_s``.

    Args:
      knots: (N, K, dim) for N samples, or (K, dim) for one trajectory.
      knot_times_s: (K,) strictly increasing knot times in s.
      query_times_s: (T,) query times in s (any order; outside the span hold the ends).
      kind: interpolation scheme.

    Returns:
      (N, T, dim) or (T, dim) interpolated values.
    """
    knots_t = as_float_array("knot_times_s", knot_times_s, (None,))
    values = np.asarray(knots, dtype=np.float64)
    if values.ndim not in (2, 3) or values.shape[-2] != knots_t.size:
        raise ValueError(
            f"knots must have shape (N, {knots_t.size}, dim) or ({knots_t.size}, dim) "
            f"to match knot_times_s, got {values.shape}"
        )
    weights = interpolation_weights(knots_t, query_times_s, kind)
    # (T, K) @ (..., K, dim) broadcasts over the sample axis.
    return np.matmul(weights, values)


def slerp_knots(quats: np.ndarray, knot_times_s: np.ndarray, query_times_s: np.ndarray) -> np.ndarray:
    """Shortest-path spherical linear interpolation of unit quaternions between knots.

    Args:
      quats: (N, K, 4) or (K, 4) quaternions (MuJoCo order w, x, y, z); normalised here.
      knot_times_s: (K,) strictly increasing knot times in s.
      query_times_s: (T,) query times in s; outside the knot span the ends are held.

    Returns:
      (N, T, 4) or (T, 4) unit quaternions. q and -q are the same rotation; each
      segment uses the sign of its end quaternion nearer its start, so it turns by the
      smaller angle (<= pi) rather than the long way round.
    """
    knots_t = as_float_array("knot_times_s", knot_times_s, (None,))
    query_t = as_float_array("query_times_s", query_times_s, (None,))
    if knots_t.size == 0:
        raise ValueError("knot_times_s must hold at least one knot")
    check_increasing("knot_times_s", knots_t)
    q = np.asarray(quats, dtype=np.float64)
    if q.ndim not in (2, 3) or q.shape[-2:] != (knots_t.size, 4):
        raise ValueError(f"quats must have shape (N, {knots_t.size}, 4) or ({knots_t.size}, 4), got {q.shape}")
    norms = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(q)) or np.any(norms < 1e-12):
        raise ValueError("quats must be finite and nonzero")
    q = q / norms
    if knots_t.size == 1:
        return np.repeat(q, query_t.size, axis=-2)

    clipped = np.clip(query_t, knots_t[0], knots_t[-1])
    index = np.clip(np.searchsorted(knots_t, clipped, side="right") - 1, 0, knots_t.size - 2)
    alpha = (clipped - knots_t[index]) / (knots_t[index + 1] - knots_t[index])  # (T,)
    start = q[..., index, :]
    end = q[..., index + 1, :]
    dot = np.sum(start * end, axis=-1, keepdims=True)
    end = np.where(dot < 0.0, -end, end)  # q and -q are one rotation: take the near one
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    a = alpha[:, None]
    # Near-identical knots: sin(theta) -> 0, where the linear blend is exact to O(theta^2)
    # and, renormalised below, avoids dividing by ~0.
    small = sin_theta < 1e-9
    safe_sin = np.where(small, 1.0, sin_theta)
    w_start = np.where(small, 1.0 - a, np.sin((1.0 - a) * theta) / safe_sin)
    w_end = np.where(small, a, np.sin(a * theta) / safe_sin)
    out = w_start * start + w_end * end
    return out / np.linalg.norm(out, axis=-1, keepdims=True)
