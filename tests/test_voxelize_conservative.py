"""Conservative (26-separating) voxelization checked against an independent brute-force oracle.

``voxelize_triangles(..., separability=26)`` must set exactly the voxels whose closed unit box
touches the closed triangle. The oracle here decides that for every voxel of a small grid by
the separating axis theorem, in float64, with nothing shared with the library:

* 13 candidate axes: the 3 box normals, the triangle normal, and the 9 cross products of the
  triangle's edges with the box axes (zero-length axes are dropped);
* on each axis, the signed gap between the projected triangle and the projected box
  (``gap > 0``: separated on that axis; touching gives ``gap == 0``, i.e. overlap);
* the SAT *margin* of a voxel is the largest gap over the axes, normalised by the axis length.
  ``margin <= 0`` means the closed sets overlap; ``|margin|`` is how far the voxel is from the
  decision boundary (equivalently, minus the smallest overlap depth over the axes).

The library decides in float32 (to match the authors bit for bit), in tile-local coordinates,
so on random float geometry a voxel may only disagree with the oracle when ``|margin| < TOL``.
With dyadic vertices small enough that every float32 operation of the library is exact, no
disagreement at all is allowed, which pins down the closed-set (touching counts) semantics.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tsvdag.voxelize import voxelize_triangles

RESOLUTIONS = (8, 16, 32)
TOL = 1e-4  # |SAT margin| below which float32 rounding may flip a voxel
ONE_FACE = np.array([[0, 1, 2]])


# ----------------------------------------------------------------------------------------------
# Oracle
# ----------------------------------------------------------------------------------------------


@functools.cache
def _voxel_corners(resolution: int) -> np.ndarray:
    """Lower corners of all voxels, float64 (R³, 3), in C order of a [x, y, z] grid."""
    corners = np.indices((resolution,) * 3).reshape(3, -1).T.astype(np.float64)
    corners.setflags(write=False)
    return corners


def sat_margin(triangle: np.ndarray, resolution: int) -> np.ndarray:
    """SAT margin of one triangle against every voxel box [p, p+1]³ of the grid, float64 [x, y, z].

    ``margin <= 0`` iff the closed triangle and the closed box overlap. Vectorised over voxels;
    the 13 axes are handled as one (A, 3) matrix.
    """
    tri = np.asarray(triangle, dtype=np.float64).reshape(3, 3)
    edges = tri[[1, 2, 0]] - tri
    box_axes = np.eye(3)
    axes = np.concatenate(
        [
            box_axes,
            np.cross(edges[0], edges[1])[None, :],
            np.cross(edges[:, None, :], box_axes[None, :, :]).reshape(9, 3),
        ]
    )
    length = np.linalg.norm(axes, axis=1)
    axes, length = axes[length > 0], length[length > 0]
    tri_proj = tri @ axes.T  # (3, A)
    tri_lo, tri_hi = tri_proj.min(axis=0), tri_proj.max(axis=0)
    box_proj = _voxel_corners(resolution) @ axes.T  # (R³, A), projection of the lower corner
    box_lo = box_proj + np.minimum(axes, 0).sum(axis=1)
    box_hi = box_proj + np.maximum(axes, 0).sum(axis=1)
    gap = np.maximum(tri_lo - box_hi, box_lo - tri_hi) / length
    return gap.max(axis=1).reshape((resolution,) * 3)


def library_dense(vertices: np.ndarray, faces: np.ndarray, resolution: int, separability: int = 26) -> np.ndarray:
    """The library's voxelization of float32 grid-space triangles as a dense bool [x, y, z] grid."""
    bricks = voxelize_triangles(np.asarray(vertices, np.float32), faces, resolution, separability=separability)
    return bricks.to_dense()


def assert_agrees_with_oracle(vertices: np.ndarray, faces: np.ndarray, resolution: int, tol: float = TOL) -> None:
    """26-separating output equals the union of SAT overlaps, up to voxels within ``tol`` of a boundary.

    A voxel must be set if some triangle overlaps it by more than ``tol``, and must be clear if
    every triangle is separated from it by more than ``tol``; anything in between may go
    either way. With ``tol=0`` the output must equal the exact oracle.
    """
    vertices = np.asarray(vertices, np.float32)
    got = library_dense(vertices, faces, resolution)
    margins = np.stack([sat_margin(vertices[f].astype(np.float64), resolution) for f in faces])
    if tol == 0:
        must_set = np.any(margins <= 0, axis=0)
        must_clear = ~must_set
    else:
        must_set = np.any(margins < -tol, axis=0)
        must_clear = np.all(margins > tol, axis=0)
    missing = np.argwhere(must_set & ~got)
    extra = np.argwhere(must_clear & got)
    assert missing.size == 0 and extra.size == 0, (
        f"R={resolution}: {len(missing)} voxels missing (first {missing[:5].tolist()}), "
        f"{len(extra)} extra (first {extra[:5].tolist()}) for triangles {vertices[faces].tolist()[:3]}"
    )


# ----------------------------------------------------------------------------------------------
# Triangle families, vertices in grid coordinates (float32-representable)
# ----------------------------------------------------------------------------------------------


def _min_altitude(tri: np.ndarray) -> float:
    """Smallest altitude of a triangle (twice the area over the longest edge), float64."""
    tri = tri.astype(np.float64)
    e = tri[[1, 2, 0]] - tri
    longest = np.linalg.norm(e, axis=1).max()
    return float(np.linalg.norm(np.cross(e[0], e[1])) / longest) if longest > 0 else 0.0


def _general(rng, r):
    """Random vertices in [-R/4, 5R/4]³: many triangles cross the grid boundary."""
    return rng.uniform(-0.25 * r, 1.25 * r, (3, 3))


def _partly_outside(rng, r):
    """Two vertices inside the grid, one far outside (clipping of long edges)."""
    tri = rng.uniform(0, r, (3, 3))
    tri[rng.integers(3)] = rng.uniform(-3 * r, 4 * r, 3)
    return tri


def _enclosing(rng, r):
    """Huge triangles (vertices up to 3R outside) slicing through the whole grid."""
    return rng.uniform(-3 * r, 4 * r, (3, 3))


def _tiny(rng, r):
    """A small well-shaped triangle (size 0.02..0.3) anywhere, possibly straddling voxel faces."""
    while True:
        centre = rng.uniform(0, r, 3)
        size = rng.uniform(0.02, 0.3)
        tri = centre + rng.uniform(-size, size, (3, 3))
        if _min_altitude(tri) > 0.2 * size:
            return tri


def _axis_plane(rng, r):
    """Normal along a coordinate axis: all three vertices share one (non-integer) coordinate."""
    tri = rng.uniform(-0.25 * r, 1.25 * r, (3, 3))
    axis = rng.integers(3)
    tri[:, axis] = rng.uniform(0, r)
    return tri


def _axis_edge(rng, r):
    """One edge parallel to a coordinate axis (two vertices share two coordinates)."""
    tri = rng.uniform(-0.25 * r, 1.25 * r, (3, 3))
    axis = rng.integers(3)
    keep = [a for a in range(3) if a != axis]
    tri[1, keep] = tri[0, keep]
    return tri


def _sliver(rng, r):
    """Long thin triangle: length 2..R, width 0.01..0.3, apex in the middle (nearly parallel edges)."""
    p = rng.uniform(0, r, 3)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    q = rng.normal(size=3)
    q -= (q @ d) * d
    q /= np.linalg.norm(q)
    length = rng.uniform(2, r)
    return np.stack([p, p + 0.5 * length * d + rng.uniform(0.01, 0.3) * q, p + length * d])


def _near_lattice(rng, r):
    """Vertices within 1e-3 of lattice points: faces, edges and corners of voxels almost touched."""
    return rng.integers(0, r + 1, (3, 3)) + rng.uniform(-1e-3, 1e-3, (3, 3))


FAMILIES = {
    "general": _general,
    "partly_outside": _partly_outside,
    "enclosing": _enclosing,
    "tiny": _tiny,
    "axis_plane": _axis_plane,
    "axis_edge": _axis_edge,
    "sliver": _sliver,
    "near_lattice": _near_lattice,
}
TRIANGLES_PER_CASE = 12


def _triangles(family: str, resolution: int, count: int, seed: int) -> list[np.ndarray]:
    """``count`` float32 triangles (3, 3) of a family; near-degenerate ones (altitude < 0.01) are redrawn."""
    rng = np.random.default_rng([seed, resolution, sorted(FAMILIES).index(family)])
    out = []
    while len(out) < count:
        tri = FAMILIES[family](rng, resolution).astype(np.float32)
        min_alt = 1e-3 if family in ("tiny", "near_lattice") else 1e-2
        if _min_altitude(tri) >= min_alt:
            out.append(tri)
    return out


# ----------------------------------------------------------------------------------------------
# Tests
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("resolution", RESOLUTIONS)
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_single_triangles_match_sat_oracle(family, resolution):
    """Each random triangle of the family, voxelized alone, matches the float64 SAT oracle.

    Disagreements are allowed only for voxels within TOL of the overlap boundary.
    """
    for tri in _triangles(family, resolution, TRIANGLES_PER_CASE, seed=1):
        assert_agrees_with_oracle(tri, ONE_FACE, resolution)


@pytest.mark.parametrize("resolution", (4,) + RESOLUTIONS)
def test_mesh_with_shared_vertices_matches_union_of_oracles(resolution):
    """Many triangles in one call (shared vertex array, int32 faces) give the union of the oracles.

    Resolution 4 is included: its tiles (2³) are smaller than a 4³ brick, a separate merge path.
    """
    rng = np.random.default_rng([2, resolution])
    vertices = rng.uniform(-0.25 * resolution, 1.25 * resolution, (30, 3)).astype(np.float32)
    faces = np.array([rng.choice(30, 3, replace=False) for _ in range(50)], dtype=np.int32)
    faces = np.array([f for f in faces if _min_altitude(vertices[f]) >= 1e-2], dtype=np.int32)
    assert len(faces) > 40
    assert_agrees_with_oracle(vertices, faces, resolution)


@pytest.mark.parametrize("resolution", RESOLUTIONS)
def test_dyadic_triangles_match_oracle_exactly(resolution):
    """Vertices on a coarse dyadic lattice make every library float32 operation exact.

    Then no tolerance is needed: touching (gap exactly 0 on some axis) must count as overlap,
    including axis-aligned planes on voxel faces and vertices on voxel corners.
    Step 1/4 (R <= 16) or 1/2 (R = 32) with |coordinates| <= R + 2 keeps all products below 2^24.
    """
    step = 0.25 if resolution <= 16 else 0.5
    rng = np.random.default_rng([3, resolution])
    lo, hi = int(-2 / step), int((resolution + 2) / step)
    checked = 0
    for k in range(60):
        tri = rng.integers(lo, hi + 1, (3, 3)) * step
        if k % 3 == 0:
            tri = np.round(tri)  # integer vertices: lattice points
        if k % 4 == 1:
            tri[:, k % 3] = tri[0, k % 3]  # axis-aligned plane (often on a voxel face)
        if k % 5 == 2:
            others = [(k + 1) % 3, (k + 2) % 3]
            tri[1, others] = tri[0, others]  # axis-aligned edge
        tri = tri.astype(np.float32)
        if not np.any(np.cross(tri[1] - tri[0], tri[2] - tri[0])):
            continue  # degenerate: skipped by the library by design (see the test below)
        assert_agrees_with_oracle(tri, ONE_FACE, resolution, tol=0)
        checked += 1
    assert checked >= 40


def test_triangle_on_voxel_face_marks_both_layers():
    """A triangle lying exactly in the plane z = 4 touches the voxel layers z = 3 and z = 4 only."""
    tri = np.array([[1.0, 1.0, 4.0], [7.0, 2.0, 4.0], [3.0, 7.0, 4.0]], np.float32)
    got = library_dense(tri, ONE_FACE, 8)
    layers = np.flatnonzero(got.any(axis=(0, 1)))
    assert layers.tolist() == [3, 4]
    assert np.array_equal(got[:, :, 3], got[:, :, 4])


def test_vertex_on_lattice_point_marks_all_eight_voxels_around_it():
    """A vertex exactly at the lattice point (4, 4, 4) is contained in all 8 voxels sharing that corner."""
    tri = np.array([[4.0, 4.0, 4.0], [6.5, 5.25, 4.75], [5.5, 7.0, 6.0]], np.float32)
    got = library_dense(tri, ONE_FACE, 8)
    assert got[3:5, 3:5, 3:5].all()
    assert_agrees_with_oracle(tri, ONE_FACE, 8, tol=0)


@pytest.mark.parametrize("resolution", RESOLUTIONS)
def test_tiny_triangle_strictly_inside_a_voxel_marks_exactly_that_voxel(resolution):
    """A triangle of size <= 0.1 at least 0.15 away from every face of its voxel sets that voxel only."""
    rng = np.random.default_rng([4, resolution])
    for _ in range(10):
        voxel = rng.integers(0, resolution, 3)
        tri = (voxel + rng.uniform(0.25, 0.75, 3) + rng.uniform(-0.05, 0.05, (3, 3))).astype(np.float32)
        got = voxelize_triangles(tri, ONE_FACE, resolution, separability=26).to_voxels()
        assert got.tolist() == [voxel.tolist()]


def test_degenerate_triangles_contribute_nothing():
    """Zero-area triangles (collinear or repeated vertices) are skipped, as documented; others are kept."""
    vertices = np.array([[1, 1, 1], [6, 2, 3], [2, 6, 5], [0, 0, 0], [2, 2, 2], [7, 7, 7], [3, 5, 1]], np.float32)
    good = np.array([[0, 1, 2]])
    degenerate = np.array([[3, 4, 5], [6, 6, 1], [2, 2, 2]])  # collinear; repeated vertex; a point
    for separability in (6, 26):
        alone = library_dense(vertices, good, 8, separability)
        mixed = library_dense(vertices, np.concatenate([good, degenerate]), 8, separability)
        assert np.array_equal(alone, mixed)
        assert not library_dense(vertices, degenerate, 8, separability).any()


@pytest.mark.parametrize("resolution", RESOLUTIONS)
def test_six_separating_is_subset_of_conservative(resolution):
    """For the same triangles, the 6-separating set is contained in the 26-separating set.

    Checked per triangle over several families and for a whole batch at once; for large
    triangles well inside the grid both sets must be non-empty.
    """
    rng = np.random.default_rng([5, resolution])
    for family in ("general", "sliver", "axis_plane", "enclosing"):
        tris = _triangles(family, resolution, 6, seed=5)
        for tri in tris:
            thin = library_dense(tri, ONE_FACE, resolution, 6)
            cons = library_dense(tri, ONE_FACE, resolution, 26)
            assert not (thin & ~cons).any(), f"{family}: 6-separating voxel outside the conservative set"
        batch = np.concatenate(tris)
        faces = np.arange(len(batch)).reshape(-1, 3)
        thin = library_dense(batch, faces, resolution, 6)
        cons = library_dense(batch, faces, resolution, 26)
        assert not (thin & ~cons).any()
    inside = 0
    while inside < 8:
        tri = rng.uniform(1, resolution - 1, (3, 3)).astype(np.float32)
        # Smallest altitude >= 4 gives a projected inradius >= 4 / (3 sqrt 3) > sqrt(2) / 2 on the
        # dominant plane, so the projection contains a voxel centre and the thin set is non-empty.
        if _min_altitude(tri) < 4.0:
            continue
        inside += 1
        thin = library_dense(tri, ONE_FACE, resolution, 6)
        cons = library_dense(tri, ONE_FACE, resolution, 26)
        assert thin.any() and cons.any()
        assert not (thin & ~cons).any()
        assert cons.sum() > thin.sum()


def test_fixed_inside_triangle_both_modes_non_empty():
    """A plain triangle inside a 16³ grid: both modes set voxels, and 6 ⊂ 26 strictly."""
    tri = np.array([[2.3, 3.1, 4.7], [13.2, 5.9, 8.1], [6.4, 12.8, 11.6]], np.float32)
    thin = library_dense(tri, ONE_FACE, 16, 6)
    cons = library_dense(tri, ONE_FACE, 16, 26)
    assert thin.sum() > 0 and cons.sum() > thin.sum()
    assert not (thin & ~cons).any()
    assert_agrees_with_oracle(tri, ONE_FACE, 16)


_coord8 = st.floats(-2.0, 10.0, width=32, allow_nan=False, allow_infinity=False)


@settings(
    max_examples=40, deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much]
)
@given(st.lists(_coord8, min_size=9, max_size=9))
def test_hypothesis_triangles_match_sat_oracle(coords):
    """Hypothesis-chosen float32 triangles on an 8³ grid (often hitting integer and boundary values).

    Near-degenerate triangles (smallest altitude < 0.01 voxel) are excluded: the library
    computes in tile-local float32 coordinates, where a thinner triangle may collapse to zero
    area in some tiles and be skipped there by design.
    """
    tri = np.array(coords, np.float32).reshape(3, 3)
    assume(_min_altitude(tri) >= 1e-2)
    assert_agrees_with_oracle(tri, ONE_FACE, 8)
