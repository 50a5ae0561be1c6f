"""The sweep kernels (``armbox_gym.core.sweep``) against the closed forms of ``core.geometry``.

Property tests (hypothesis): chord clearances, proper crossings and the even-odd quadrilateral
test agree with the plain-NumPy functions; a bow tie (a link that flips over) is two triangles.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym.core.geometry import point_in_polygon, point_segment_distance, segment_distance
from armbox_gym.core.sweep import (
    chord_clearance_kernel,
    link_cross_kernel,
    point_in_quad,
    segment_distance_nb,
    swept_wall_end_kernel,
)

coord = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord).map(lambda p: np.array(p, dtype=np.float64))


# ------------------------------------------------------------------ kernels vs closed forms


@settings(max_examples=300, deadline=None)
@given(point, point, point, point)
def test_segment_distance_kernel_matches_geometry(a: np.ndarray, b: np.ndarray, c, d) -> None:
    got = segment_distance_nb(a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1])
    want = segment_distance(a, b, c, d)
    assert got == pytest.approx(want, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(point, point), min_size=1, max_size=4),
    st.lists(st.tuples(point, point), min_size=1, max_size=4),
    st.floats(0.0, 3.0),
    st.floats(0.5, 10.0),
)
def test_chord_kernel_matches_geometry(chords, walls, radius: float, d_abort: float) -> None:
    old = np.array([c[0] for c in chords])
    new = np.array([c[1] for c in chords])
    wa = np.array([w[0] for w in walls])
    wb = np.array([w[1] for w in walls])
    dist, wall = np.empty(len(old)), np.empty(len(old), dtype=np.int64)
    first = chord_clearance_kernel(old, new, wa, wb, radius, d_abort, dist, wall)
    want = np.array(
        [min(segment_distance(o, p, a, b) for a, b in walls) - radius for o, p in chords]
    )
    np.testing.assert_allclose(dist, want, atol=1e-9)
    if np.all(np.abs(want - d_abort) > 1e-9):  # no chord at the threshold
        crashing = np.flatnonzero(want < d_abort)
        assert first == (crashing[0] if crashing.size else -1)


@settings(max_examples=300, deadline=None)
@given(point, point, point, point)
def test_crossing_kernel_matches_geometry(a, b, c, d) -> None:
    """A proper crossing is a zero segment distance with every end off the other segment."""
    out = np.empty(1, dtype=np.int64)
    link_cross_kernel(np.array([a, b]), c[None, :], d[None, :], out)
    ends_off = min(
        float(point_segment_distance(a[0], a[1], c, d)),
        float(point_segment_distance(b[0], b[1], c, d)),
        float(point_segment_distance(c[0], c[1], a, b)),
        float(point_segment_distance(d[0], d[1], a, b)),
    )
    if ends_off < 1e-6:  # touching or nearly: either answer is fine
        return
    assert (out[0] >= 0) == (segment_distance(a, b, c, d) == 0.0)


@settings(max_examples=300, deadline=None)
@given(point, point, point, point, point)
def test_quad_kernel_matches_even_odd_polygon(q0, q1, q2, q3, p) -> None:
    """Even-odd, so a self-intersecting quadrilateral is its two triangles."""
    quad = np.array([q0, q1, q2, q3])
    want = bool(point_in_polygon(p[0], p[1], quad))
    got = point_in_quad(p[0], p[1], *quad.reshape(-1))
    assert got == want


def test_bow_tie_is_two_triangles() -> None:
    """A link that flips over sweeps a bow tie: inside its triangles, outside the notches."""
    # old link (0,0)-(1,0), new link (1,1)-(0,1) as (new_a, new_b) = ((1,1), (0,1))
    old = np.array([[0.0, 0.0], [1.0, 0.0]])
    new = np.array([[1.0, 1.0], [0.0, 1.0]])
    for wall_end, inside in [((0.5, 0.2), True), ((0.5, 0.8), True), ((0.1, 0.5), False)]:
        out = np.empty(1, dtype=np.int64)
        e = np.array([wall_end])
        swept_wall_end_kernel(old, new, e, e + 10.0, out)
        assert (out[0] == 0) == inside, wall_end
