"""Spline interpolation: exactness on the polynomials each scheme must reproduce,
end holding, batching, slerp, and argument errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from primpc_drake.planning.spline import (
    Interpolation,
    interpolate,
    interpolation_weights,
    knot_times,
    slerp_knots,
)

# Non-uniform knots, so exactness does not rely on equal spacing.
KNOTS_T = np.array([0.0, 0.07, 0.2, 0.26, 0.41, 0.5])
QUERY_T = np.linspace(0.0, 0.5, 51)

coefficients = st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4)


def poly(coef, t):
    return sum(c * t**i for i, c in enumerate(coef))


def test_knot_times_span_horizon_inclusive():
    np.testing.assert_allclose(knot_times(0.5, 6), [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_array_equal(knot_times(0.5, 1), [0.0])
    with pytest.raises(ValueError, match="horizon_s"):
        knot_times(0.0, 6)
    with pytest.raises(ValueError, match="num_knots"):
        knot_times(0.5, 0)


@pytest.mark.parametrize("kind", list(Interpolation))
def test_constants_are_reproduced_by_every_scheme(kind):
    knots = np.full((6, 2), [0.3, -1.2])
    np.testing.assert_allclose(interpolate(knots, KNOTS_T, QUERY_T, kind), np.tile([0.3, -1.2], (51, 1)))


def test_zero_order_holds_the_last_knot_at_or_before_t():
    values = np.arange(6.0)[:, None]
    out = interpolate(values, KNOTS_T, np.array([0.0, 0.069, 0.07, 0.3, 0.5]), "zero")
    np.testing.assert_array_equal(out[:, 0], [0.0, 0.0, 1.0, 3.0, 5.0])


@settings(max_examples=25, deadline=None)
@given(coef=coefficients)
def test_linear_reproduces_lines(coef):
    line = coef[:2]
    knots = poly(line, KNOTS_T)[:, None]
    np.testing.assert_allclose(interpolate(knots, KNOTS_T, QUERY_T, "linear")[:, 0], poly(line, QUERY_T), atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(coef=coefficients)
def test_cubic_not_a_knot_reproduces_cubics(coef):
    knots = poly(coef, KNOTS_T)[:, None]
    np.testing.assert_allclose(interpolate(knots, KNOTS_T, QUERY_T, "cubic")[:, 0], poly(coef, QUERY_T), atol=1e-10)


@pytest.mark.parametrize("kind", list(Interpolation))
def test_queries_outside_the_span_hold_the_end_values(kind):
    knots = np.array([[1.0], [4.0], [-2.0], [0.5], [3.0], [7.0]])
    out = interpolate(knots, KNOTS_T, np.array([-1.0, -1e-9, 0.5 + 1e-9, 2.0]), kind)
    np.testing.assert_allclose(out[:, 0], [1.0, 1.0, 7.0, 7.0])


@pytest.mark.parametrize("kind", list(Interpolation))
def test_weights_partition_unity_and_batch_matches_single(kind):
    weights = interpolation_weights(KNOTS_T, QUERY_T, kind)
    assert weights.shape == (51, 6)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    knots = np.random.default_rng(0).normal(size=(5, 6, 3))
    batched = interpolate(knots, KNOTS_T, QUERY_T, kind)
    assert batched.shape == (5, 51, 3)
    np.testing.assert_allclose(batched[2], interpolate(knots[2], KNOTS_T, QUERY_T, kind))


def test_few_knots_degrade_gracefully():
    # K = 2: the cubic is the line; K = 3: the parabola through the points.
    np.testing.assert_allclose(interpolate(np.array([[0.0], [2.0]]), [0.0, 1.0], [0.25], "cubic")[:, 0], [0.5])
    t = np.array([0.0, 1.0, 3.0])
    np.testing.assert_allclose(interpolate((t**2)[:, None], t, [2.0], "cubic")[:, 0], [4.0])


def test_interpolation_errors_name_the_argument():
    with pytest.raises(ValueError, match="strictly increasing"):
        interpolate(np.zeros((3, 1)), [0.0, 0.2, 0.1], [0.0], "linear")
    with pytest.raises(ValueError, match="knots must have shape"):
        interpolate(np.zeros((4, 1)), [0.0, 0.1, 0.2], [0.0], "linear")
    with pytest.raises(ValueError, match="query_times_s must be finite"):
        interpolate(np.zeros((3, 1)), [0.0, 0.1, 0.2], [np.nan], "linear")
    with pytest.raises(ValueError):
        interpolate(np.zeros((3, 1)), [0.0, 0.1, 0.2], [0.0], "quintic")


def _axis_angle_quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate(([np.cos(angle / 2)], np.sin(angle / 2) * axis))


def test_slerp_passes_through_knots_with_unit_norm():
    rng = np.random.default_rng(1)
    quats = rng.normal(size=(4, 3, 4))
    times = np.array([0.0, 0.2, 0.5])
    out = slerp_knots(quats, times, np.linspace(-0.1, 0.6, 40))
    np.testing.assert_allclose(np.linalg.norm(out, axis=-1), 1.0)
    at_knots = slerp_knots(quats, times, times)
    unit = quats / np.linalg.norm(quats, axis=-1, keepdims=True)
    # Equal as rotations: q and -q are the same rotation.
    np.testing.assert_allclose(np.abs(np.sum(at_knots * unit, axis=-1)), 1.0)


def test_slerp_takes_the_shortest_path_and_constant_rate():
    start = _axis_angle_quat([0, 0, 1], 0.0)
    end = -_axis_angle_quat([0, 0, 1], 0.6)  # the same 0.6 rad rotation, far hemisphere
    out = slerp_knots(np.stack([start, end]), [0.0, 1.0], [0.25, 0.5])
    angles = 2 * np.arccos(np.clip(np.abs(out[:, 0]), 0, 1))
    np.testing.assert_allclose(angles, [0.15, 0.3], atol=1e-12)  # not the 2 pi - 0.6 way
    np.testing.assert_allclose(out[1], _axis_angle_quat([0, 0, 1], 0.3), atol=1e-12)


def test_slerp_rejects_zero_quaternions():
    with pytest.raises(ValueError, match="nonzero"):
        slerp_knots(np.zeros((2, 4)), [0.0, 1.0], [0.5])
