"""The traversal kernel (render.traverse) against the numpy DDA oracle (render.dda): every hit of
every encoded format equals the DDA's (voxel and normal exactly, t to float rounding)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from render.dda import dda, prepare_rays
from render.traverse import TILE, prepare, prepare_ray, trace, trace_count
from tsvdag import Bricks, build_dag, build_svdag, voxelize_mesh
from tsvdag.encoding import encode
from tsvdag.scenes import gyroid, primitives


@pytest.fixture(autouse=True)
def _strict_jax():
    """The kernel must not rely on implicit dtype or rank promotion."""
    with jax.numpy_dtype_promotion("strict"), jax.numpy_rank_promotion("raise"):
        yield


def _rays(res: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A mix of ray families (float32 (n, 3) each): camera rays from outside, oblique rays from
    inside and outside, axis-aligned rays (exact zero components) from integer, half-integer and
    random origins, rays lying in face planes, rays through edges and corners, and misses."""
    rng = np.random.default_rng(seed)
    k = n // 8
    parts = []
    # 1. a pinhole camera outside the grid looking at the centre
    eye = np.array([1.7, -0.6, 1.3]) * res
    fwd = res / 2 - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    u, v = rng.uniform(-0.45, 0.45, (2, k))
    parts.append((np.broadcast_to(eye, (k, 3)), fwd + u[:, None] * right + v[:, None] * up))
    # 2. oblique rays from outside towards random points, and from inside in random directions
    o = rng.uniform(-0.3 * res, 1.3 * res, (k, 3))
    parts.append((o, rng.uniform(0, res, (k, 3)) - o))
    parts.append((rng.uniform(0, res, (k, 3)), rng.standard_normal((k, 3))))
    # 3. axis-aligned rays: exactly one non-zero component, origins random / integer / half-integer
    axis = rng.integers(0, 3, k)
    d = np.zeros((k, 3))
    d[np.arange(k), axis] = rng.choice([-1.0, 1.0, 0.37, -3.0], k)
    o = rng.uniform(-0.2 * res, 1.2 * res, (k, 3))
    o[: k // 3] = np.round(o[: k // 3])
    o[k // 3 : 2 * k // 3] = np.floor(o[k // 3 : 2 * k // 3]) + 0.5
    parts.append((o, d))
    # 4. rays lying in a face plane (integer coordinate, zero direction component there)
    o = rng.uniform(0, res, (k, 3))
    d = rng.standard_normal((k, 3))
    a = rng.integers(0, 3, k)
    o[np.arange(k), a] = rng.integers(0, res + 1, k)
    d[np.arange(k), a] = 0
    parts.append((o, d))
    # 5. through edges and corners: integer origins, directions of small integers (ties of times)
    o = rng.integers(-4, res + 4, (k, 3)).astype(float)
    d = rng.choice([-2.0, -1.0, 0.0, 1.0, 2.0], (k, 3))
    d[np.all(d == 0, axis=1)] = [1, 1, 1]
    parts.append((o, d))
    # 6. grazing: origins just off a face of the grid, nearly parallel directions; then misses
    o = rng.uniform(0, res, (k, 3))
    o[:, 2] = res + rng.choice([0.0, 1e-3, -1e-3], k)
    d = rng.standard_normal((k, 3))
    d[:, 2] = rng.choice([0.0, -1e-4, 1e-6], k)
    parts.append((o, d))
    m = n - 7 * k
    o = rng.uniform(-res, 2 * res, (m, 3))
    d = rng.standard_normal((m, 3))
    d[: m // 4] = 0  # zero directions miss
    d[m // 4 : m // 2] = o[m // 4 : m // 2] - 3 * res  # pointing away from the grid
    parts.append((o, d))
    origin = np.concatenate([p[0] for p in parts]).astype(np.float32)
    direction = np.concatenate([p[1] for p in parts]).astype(np.float32)
    return origin, direction


def _check(enc, grid, origin, direction, label):
    t_ref, v_ref, n_ref = dda(grid, origin, direction)
    t, v, nrm = trace(prepare(enc), origin, direction)
    bad = np.flatnonzero(np.any(v != v_ref, axis=1) | np.any(nrm != n_ref, axis=1))
    assert bad.size == 0, (label, bad[:5], origin[bad[:5]], direction[bad[:5]], v[bad[:5]], v_ref[bad[:5]])
    np.testing.assert_allclose(t, t_ref, rtol=2e-6, atol=1e-6, err_msg=label)
    return v_ref


def _random_grid(res: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    grid = np.zeros((res,) * 3, bool)
    v = rng.integers(0, res, (res**3 // 40, 3))
    grid[v[:, 0], v[:, 1], v[:, 2]] = True
    grid[res // 8 : res // 4, res // 2 : res // 2 + 5, 3 : res - 3] = True  # a slab with flat faces
    grid[-1, -1, -1] = grid[0, 0, 0] = True  # corners of the grid
    return grid


def _mesh_grid(mesh, res: int) -> tuple[Bricks, np.ndarray]:
    v, f = mesh
    bricks = voxelize_mesh(v, f, res)
    return bricks, bricks.to_dense()


# (scene, resolution, [(method, config)]): every format at 64³, a spread at 128³ and 256³
CASES = [
    (
        "random",
        64,
        [
            ("svdag", "svdag32"),
            ("svdag", "tables"),
            ("S", "ssvdag"),
            ("S", "tables+huffman"),
            ("A", "base"),
            ("SA", "base"),
            ("SA", "tables+huffman"),
            ("all", "tables+huffman"),
            ("SA+T", "base"),
            ("SA+T", "tables+huffman"),
        ],
    ),
    ("gyroid", 128, [("svdag", "base"), ("ssvdag", "ssvdag"), ("SA", "tables"), ("SA+T", "tables")]),
    ("primitives", 256, [("svdag", "svdag32"), ("S", "base"), ("SA", "tables+huffman"), ("SA+T", "tables+huffman")]),
]


@pytest.mark.parametrize("scene,res,formats", CASES, ids=[f"{c[0]}{c[1]}" for c in CASES])
def test_every_format_matches_the_dda(scene, res, formats):
    if scene == "random":
        grid = _random_grid(res, 1)
        bricks = Bricks.from_dense(grid)
    else:
        bricks, grid = _mesh_grid(gyroid(64) if scene == "gyroid" else primitives(), res)
    origin, direction = _rays(res, 3 * TILE, seed=res)
    svdag = build_svdag(bricks)
    for method, config in formats:
        built = svdag if method == "svdag" else build_dag(svdag, method)
        v_ref = _check(encode(built, config), grid, origin, direction, f"{scene}{res} {method} {config}")
    hits = v_ref[:, 0] >= 0
    assert 0.15 < hits.mean() < 0.9  # the rays test something: both hits and misses
    # every ray family hits something (camera, oblique, axis-aligned, in-plane, edges, grazing)
    assert all(hits[i * (len(hits) // 8) : (i + 1) * (len(hits) // 8)].any() for i in range(7))


def _shifted_copies_grid(res: int, seed: int) -> np.ndarray:
    """Random blobs of 11³, 5³ and 2³ voxels, each stamped at many unaligned places: items at
    levels 2, 3 and 4 that are translated copies of each other."""
    rng = np.random.default_rng(seed)
    grid = np.zeros((res,) * 3, bool)
    for size, count in ((11, 10), (5, 16), (2, 20)):
        blob = rng.random((size,) * 3) < 0.4
        for x, y, z in rng.integers(0, res - size, (count, 3)):
            grid[x : x + size, y : y + size, z : z + size] |= blob
    return grid


@pytest.mark.parametrize(
    "level,configs", [(2, ["tables+huffman"]), (3, ["base"]), (4, ["base", "tables", "tables+huffman"])]
)
def test_translations_at_every_level_match_the_dda(level, configs):
    """S+A+T with translations searched up to ``level``: shifted children (nested shifts included)
    are clipped to their untranslated cells, in every encoding."""
    grid = _shifted_copies_grid(64, 11)
    dag = build_dag(Bricks.from_dense(grid), "SA+T", translation_level=level)
    # children at every level 2..level are shifted somewhere (translation[i]: children at level i + 2)
    assert all(np.any(dag.translation[i] != 0) for i in range(level - 1))
    origin, direction = _rays(64, TILE, seed=level)
    for config in configs:
        _check(encode(dag, config), grid, origin, direction, f"SA+T{level} {config}")


def test_ray_preparation_is_the_same_in_numpy_and_jax():
    origin, direction = _rays(64, 2048, seed=5)
    direction[:8] = [[1e-39, 1, 0], [1e-30, -1e-38, 0], [3e38, 1, -2], [np.inf, 0, 0], [np.nan, 1, 1]] + [[0, 0, 0]] * 3
    origin[:4] = [[1e-40, 5, 5], [-0.0, 3, 3], [1e30, 2, 2], [-1e-20, 64, 64]]
    ref = prepare_rays(origin, direction, 64)
    got = jax.jit(jax.vmap(lambda o, d: prepare_ray(o, d, 64)))(jnp.asarray(origin), jnp.asarray(direction))
    valid = ref["valid"]
    assert np.array_equal(np.asarray(got.valid), valid)
    for name in ("o", "inv", "neg"):
        assert np.array_equal(np.stack(getattr(got, name), axis=1)[valid], ref[name][valid]), name


@pytest.mark.parametrize("res", [4, 64])
def test_empty_and_degenerate_grids(res):
    origin, direction = _rays(res, TILE, seed=res + 1)
    for fill in ("empty", "one", "full"):
        grid = np.zeros((res,) * 3, bool) if fill != "full" else np.ones((res,) * 3, bool)
        if fill == "one":
            grid[res // 2, 0, res - 1] = True
        bricks = Bricks.from_dense(grid)
        for method, config in (("svdag", "svdag32"), ("SA", "tables+huffman")):
            enc = encode(build_dag(bricks, method), config)
            if fill == "empty":
                t, v, nrm = trace(prepare(enc), origin, direction)
                assert np.all(t == -1) and np.all(v == -1) and np.all(nrm == 0)
            else:
                _check(enc, grid, origin, direction, f"{fill}{res} {method} {config}")


def test_inside_an_occupied_voxel_and_misses():
    grid = np.zeros((8,) * 3, bool)
    grid[2:6, 2:6, 2:6] = True
    enc = encode(build_dag(Bricks.from_dense(grid), "SA"), "base")
    origin = np.array([[3.5, 3.2, 4.1], [3.5, 3.5, 3.5], [4.0, 3.5, 3.5], [-1, -1, -1], [7.5, 7.5, 0.5]], np.float32)
    direction = np.array([[0.1, -2, 0.5], [1, 1, 1], [-1, 0, 0], [-1, 0, 0], [0, 0, 1]], np.float32)
    t, v, nrm = trace(prepare(enc), origin, direction)
    assert t[:3].tolist() == [0, 0, 0]
    assert v[:3].tolist() == [[3, 3, 4], [3, 3, 3], [3, 3, 3]]
    # strictly inside: -sign(d) on the dominant axis (ties: lowest); on a face: that face's normal
    assert nrm[:3].tolist() == [[0, 1, 0], [-1, 0, 0], [1, 0, 0]]
    assert t[3:].tolist() == [-1, -1] and v[3:].tolist() == [[-1] * 3] * 2 and not nrm[3:].any()


def test_trace_compiles_once_per_shape():
    """Different rays, cameras and two scenes of one format and shapes reuse one compiled kernel."""
    grid = _random_grid(64, 7)
    mirrored = grid[::-1, :, ::-1].transpose(1, 0, 2)  # same SA structure, another root transform
    scenes = [prepare(encode(build_dag(Bricks.from_dense(g), "SA"), "base")) for g in (grid, mirrored)]
    assert scenes[0].words.shape == scenes[1].words.shape
    trace(scenes[0], *_rays(64, TILE, seed=1))
    before = trace_count()
    for seed in range(3):
        for scene, g in zip(scenes, (grid, mirrored), strict=True):
            origin, direction = _rays(64, TILE - 17 * seed, seed=seed + 10)
            t, v, _ = trace(scene, origin, direction)
            assert np.array_equal(v, dda(g, origin, direction)[1])
    assert trace_count() == before


_TWO_DEVICES = """
import numpy as np
from render.traverse import configure_cpu
assert configure_cpu(2)
import test_render_traverse as t
from render.traverse import devices_for_trace, prepare, trace
from tsvdag import Bricks, build_dag
from tsvdag.encoding import encode
assert devices_for_trace() == 2
grid = t._random_grid(64, 3)
origin, direction = t._rays(64, 3 * t.TILE + 5, seed=4)
t._check(encode(build_dag(Bricks.from_dense(grid), "SA"), "tables+huffman"), grid, origin, direction, "2 devices")
print("ok")
"""


def test_trace_on_two_devices_matches_the_dda():
    """trace() shards the rays over every CPU device (here 2, in a fresh process)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(here), str(here.parent), os.environ.get("PYTHONPATH", "")]))
    env.pop("XLA_FLAGS", None)
    r = subprocess.run([sys.executable, "-c", _TWO_DEVICES], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr[-3000:]
