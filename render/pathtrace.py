"""Progressive path tracer over any ray-voxel ``intersect`` kernel (paper §6.4, Fig. 10; DESIGN §7).

The paper's render-time measurement: 1080p, diffuse (Lambertian) surfaces, up to B random
bounces, a constant environment light and no next-event estimation. A path starts at the camera
(jittered within the pixel), and at each hit continues in a cosine-weighted direction around the
face normal; with albedo a and cosine sampling the BRDF·cos/pdf weight is exactly a, so a path
that escapes after k hits carries ``env · a^k`` and one still inside the scene after B bounces
(B + 1 intersections) carries 0. One sample of a pixel is therefore always one of those values,
which the tests check exactly. (For figures only, :class:`Shading` can tilt the environment into a
sky brighter above; the default is the paper's constant one.)

The kernel is anything with the signature of ``render.traverse.intersect``::

    intersect(scene, origin f32 (N, 3), direction f32 (N, 3)) -> t f32 (N,), voxel i32 (N, 3), normal f32 (N, 3)

(t along the normalised direction, -1 / -1 / 0 on a miss; the grid spans [0, R]³). It is a static
argument of the one frame function here, the scene a pytree argument, so one (kernel, width,
height, tile, scene shapes) compiles once (``render.traverse.compile_unsplit``) and every camera,
seed, sample index, bounce count and :class:`Shading` reuses it; the primary pass (depth,
normals, hits) is the same function without jitter and bounces.

The frame's pixels are dealt to every local device in blocks of ``render.traverse.DEAL``,
round robin (``shard_map``, the scene replicated); each device makes the primary rays of its own
pixels (made for the whole frame outside, every device would compute all of them). Each device
runs its share in chunks of up to CHUNK_TILES tiles under ``lax.map``, so memory is bounded by
the chunk (about 70 bytes a ray; the frame's ray arrays themselves are H·W·3 floats). Within a
chunk, the primary segment runs tile by tile in place, and each bounce gathers the paths still
alive, in pixel order, and traces only them, in tiles of ``tile`` rays: after the primary
segment most paths of a frame have ended in the sky, and tracing them parked would cost almost
as much as the live ones (bunny 2048³, 1080p, 4 bounces, 2 CPU devices: 1.29 s a frame before,
0.79 s after). A ray's random numbers (the pixel jitter included) are keyed by its pixel index
and segment alone, so an image is bit for bit the same for any device count, tile and chunk.

Bounce origins: the hit face lies on the integer plane voxel[k] + (n_k > 0) of the normal's axis
k; the next ray starts exactly ε in front of it (ε = R·2⁻¹⁸, 32 float32 ulps at the grid's far
side, so the kernel's own rounding cannot put it back inside its voxel), its other coordinates
clamped into the face's square inset by ε. Finished paths that share a tile with live ones are
parked outside the grid pointing away, so the kernel rejects them at once.
"""

from __future__ import annotations

import time
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, PartitionSpec

from render._lanes import live_first
from render.camera import Camera, pixel_rays
from render.traverse import DEAL, compiled, devices_for_trace

DEFAULT_BOUNCES = 4
DEFAULT_ALBEDO = 0.8
DEFAULT_ENV = 1.0
MAX_TILE = 1 << 16
CHUNK_TILES = 16  # a device runs its share in chunks of up to 16 tiles (memory ~70 bytes per ray of a chunk)
OFFSET_SCALE = 2.0**-18  # ε = R · OFFSET_SCALE
_PARK_ORIGIN = -1.0  # (-1, -1, -1) + direction (-1, -1, -1): outside [0, R]³, moving away


def default_tile(num_rays: int) -> int:
    """Rays per tile: the ray count rounded up to a power of two, at most MAX_TILE. Tiles must be
    much wider than the kernel's lanes in flight (``render.traverse.LANES``), which refill from
    the tile's rays as their rays finish: at 2048 rays per tile a frame ran 7x slower on CPU than
    at 16k-64k (bunny 512³, 480x270)."""
    return int(min(MAX_TILE, 1 << max(0, int(num_rays - 1).bit_length())))


def surface_offset(resolution) -> jax.Array:
    """ε of the bounce origins, float32 (): tied to the grid scale (see the module docstring)."""
    return jnp.asarray(resolution, jnp.float32) * jnp.float32(OFFSET_SCALE)


def onb(n: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Tangent t and bitangent b, float32 (..., 3) each, completing unit normals n (..., 3) to an
    orthonormal basis (Duff et al. 2017, branch-free, valid for every n)."""
    sign = jnp.where(n[..., 2] >= 0, jnp.float32(1), jnp.float32(-1))
    a = -1 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    t = jnp.stack([1 + sign * n[..., 0] ** 2 * a, sign * b, -sign * n[..., 0]], axis=-1)
    bt = jnp.stack([b, sign + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return t, bt


def cosine_sample(n: jax.Array, u: jax.Array) -> jax.Array:
    """Cosine-weighted unit directions float32 (..., 3) in the hemisphere of unit normals n
    (..., 3), from uniforms u float32 (..., 2) in [0, 1): pdf = cos θ / π (Malley's method)."""
    r = jnp.sqrt(u[..., 0])
    phi = 2 * jnp.pi * u[..., 1]
    z = jnp.sqrt(jnp.maximum(0, 1 - u[..., 0]))
    t, b = onb(n)
    return (r * jnp.cos(phi))[..., None] * t + (r * jnp.sin(phi))[..., None] * b + z[..., None] * n


def bounce_origin(voxel: jax.Array, normal: jax.Array, point: jax.Array, eps: jax.Array) -> jax.Array:
    """Start points float32 (N, 3) of the next rays, ε in front of the hit face of voxel int32
    (N, 3) with axis-aligned outward normal float32 (N, 3), near the hit point float32 (N, 3)."""
    v = voxel.astype(jnp.float32)
    on_axis = jnp.abs(normal) > 0.5
    face = v + (normal > 0).astype(jnp.float32)
    inside = jnp.clip(point, v + eps, v + 1 - eps)
    return jnp.where(on_axis, face + normal * eps, inside)


class Hits(NamedTuple):
    """Primary rays and their first hits: origin, direction float32 (H, W, 3) (unit); t float32
    (H, W) (-1 = miss); voxel int32 (H, W, 3) (-1 on a miss); normal float32 (H, W, 3) (0 on a miss)."""

    origin: jax.Array
    direction: jax.Array
    t: jax.Array
    voxel: jax.Array
    normal: jax.Array


class Shading(NamedTuple):
    """Light and material, float32 arrays (traced, so changing them never recompiles): albedo
    (3,); env (3,) environment radiance; background (3,) what primary misses see; sky (4,) =
    (up x, y, z, g): the environment is env · ((1 - g) + g · (1 + d·up) / 2) in direction d,
    constant for g = 0 (the paper's setup); resolution () R of the grid, which scales ε."""

    albedo: np.ndarray
    env: np.ndarray
    background: np.ndarray
    sky: np.ndarray
    resolution: np.ndarray


def shading(albedo=DEFAULT_ALBEDO, env=DEFAULT_ENV, background=None, sky_up=(0, 1, 0), gradient=0.0, *, resolution):
    """:class:`Shading` from floats or RGB triples: albedo float or (3,); env the environment
    radiance, float or (3,); background what primary rays that miss see (None: the environment;
    a darker one only sets the model off in figures); sky_up and gradient: 0 for the constant
    environment (the paper's), up to 1 for a sky brighter towards sky_up; resolution R of the grid
    [0, R]³ (it scales ε)."""

    def rgb(x):
        return np.broadcast_to(np.asarray(x, np.float32), (3,)).copy()

    up = np.asarray(sky_up, np.float64)
    sky = np.append(up / np.linalg.norm(up), gradient).astype(np.float32)
    back = rgb(env) if background is None else rgb(background)
    return Shading(rgb(albedo), rgb(env), back, sky, np.asarray(resolution, np.float32))


def ray_uniforms(key: jax.Array, k: jax.Array, index: jax.Array) -> jax.Array:
    """Two uniforms float32 (T, 2) in [0, 1) per ray, keyed by (key, segment k, the ray's pixel
    index int32 (T,)) alone, so an image does not depend on tiles, devices or their count."""
    kk = jax.random.fold_in(key, k)
    return jax.vmap(lambda i: jax.random.uniform(jax.random.fold_in(kk, i), (2,), jnp.float32))(index)


def _trace_paths(intersect, scene, origin, direction, index, alive, key, bounces, sh: Shading, *, tile: int):
    """One path per ray of a chunk (origin, unit direction f32 (C, 3), pixel index i32 (C,),
    alive bool (C,), False for padding) with at most ``bounces`` (int32 ()) bounces: radiance
    float32 (C, 3) and the primary hits (t, voxel, normal).

    Segment 0 (the primary rays) traces the chunk's tiles of ``tile`` rays (C is a multiple of
    it) in place, by slices: the kernel resolves the padding and the rays that miss the scene's
    box without a lane. Each bounce traces only the paths still alive, gathered in their order
    into tiles and scattered back: paths that ended (most of a frame's) cost nothing, where a
    parked ray would still take a lane of the kernel for a step or two (measured: a pass of 2M
    parked rays cost 0.125 s, about the time of the live rays' bounce after a 1080p primary
    pass of the bunny, 11 % hits). The two ways of moving data are the branches of one ``cond``
    around one kernel call, so the kernel is traced and compiled once. Every live path of
    segment k carries the same throughput albedo^k (cosine sampling), one (3,) value rather than
    a path's, and a bounce moves only what changes: XLA:CPU scatters are slow (a 1080p primary
    pass through gather / scatter cost as much as its tracing)."""
    eps = surface_offset(sh.resolution)
    park_o = jnp.full((tile, 3), _PARK_ORIGIN, jnp.float32)
    park_d = jnp.full((tile, 3), -(3**-0.5), jnp.float32)
    g = sh.sky[3]

    def segment(k, weight, o, d, idx, live):  # one tile: light gathered, the next rays, hits
        t, voxel, normal = intersect(scene, o, d)
        hit = live & (t >= 0)
        escaped = live & (t < 0)
        up = d[:, 0] * sh.sky[0] + d[:, 1] * sh.sky[1] + d[:, 2] * sh.sky[2]  # no (T, 3) @ (3,): slow on CPU
        sky = (1 - g) + g * (1 + up) / 2  # exactly 1 for g = 0
        light = jnp.where(k == 0, sh.background, sh.env * sky[:, None])  # primary misses may see a backdrop
        gained = jnp.where(escaped[:, None], weight * light, 0)

        def scatter():
            point = o + jnp.maximum(t, 0)[:, None] * d
            u = ray_uniforms(key, k, idx)
            o2 = jnp.where(hit[:, None], bounce_origin(voxel, normal, point, eps), park_o)
            return o2, jnp.where(hit[:, None], cosine_sample(normal, u), park_d)

        # the last segment's rays are never traced: skip their sampling (all of it in a primary pass)
        o2, d2 = jax.lax.cond(k < bounces, scatter, lambda: (park_o, park_d))
        return gained, o2, d2, hit, (t, voxel, normal)

    n = origin.shape[0]
    ones = jnp.ones(3, jnp.float32)

    def step(k, weight, order, j, carry):  # tile j of segment k
        paths, first = carry
        at = j * tile
        ids = jax.lax.dynamic_slice(order, (at,), (tile,))
        # segment 0 reads and writes its tile in place (order is the identity); the bounces
        # gather their live paths and scatter the results back (past count: ended paths)
        radiance, o, d, live, idx = jax.lax.cond(
            k == 0,
            lambda: tuple(jax.lax.dynamic_slice_in_dim(x, at, tile) for x in paths + (index,)),
            lambda: tuple(x[ids] for x in paths + (index,)),
        )
        gained, o2, d2, hit, hits = segment(k, weight, o, d, idx, live)
        new = (radiance + gained, o2, d2, hit)

        def in_place():
            pairs = zip(paths + first, new + hits, strict=True)
            return tuple(jax.lax.dynamic_update_slice_in_dim(x, y, at, 0) for x, y in pairs)

        def scattered():
            return tuple(x.at[ids].set(y, unique_indices=True) for x, y in zip(paths, new, strict=True)) + first

        out = jax.lax.cond(k == 0, in_place, scattered)
        return out[:4], out[4:]

    def bounce(k, carry):  # segment k of every live path, a tile at a time
        paths, first, weight = carry
        weight = jnp.where(k == 0, ones, weight * sh.albedo)  # albedo^k: the old per-path product
        order, count = jax.lax.cond(
            k == 0, lambda: (jnp.arange(n, dtype=jnp.int32), jnp.int32(n)), lambda: live_first(paths[3])
        )
        paths, first = jax.lax.fori_loop(0, (count + tile - 1) // tile, partial(step, k, weight, order), (paths, first))
        return paths, first, weight

    zeros3 = jnp.zeros((n, 3), jnp.float32)
    paths = (zeros3, origin, direction, alive)  # radiance, next origin, direction, alive
    first = (jnp.full((n,), -1, jnp.float32), jnp.full((n, 3), -1, jnp.int32), zeros3)
    paths, first, _ = jax.lax.fori_loop(0, bounces + 1, bounce, (paths, first, ones))
    return paths[0], first


def _camera_arg(camera: Camera) -> Camera:
    """Fixed dtypes, so Python floats never change the compiled signature."""
    return Camera(*(np.asarray(x, np.float32) for x in (camera.eye, camera.target, camera.up, camera.fov)))


TRACE_COUNT = {"frame": 0}


def _frame(intersect, scene, camera, key, jitter, bounces, sh: Shading, *, width, height, tile, devices):
    """(radiance float32 (H, W, 3), Hits) of one sample; key int32 (2,) (:func:`sample_key`);
    jitter float32 () > 0: random offsets within the pixels, else pixel centres; bounces int32 ().

    The H·W rays (padded to tiles x devices) are dealt to ``devices`` devices in blocks of DEAL
    rays, round robin, as ``render.traverse.trace`` does, so that every device gets a similar mix
    of sky and surface; each runs ``lax.map`` over chunks of up to CHUNK_TILES tiles of its share
    (the scene is replicated), a chunk's paths segment by segment (:func:`_trace_paths`)."""
    TRACE_COUNT["frame"] += 1
    key = jax.random.fold_in(jax.random.key(key[0]), key[1])
    kj, kp = jax.random.split(key)
    n = width * height
    tiles = -(-n // (tile * devices))  # per device
    chunks = -(-tiles // CHUNK_TILES)
    total = tile * devices * chunks * -(-tiles // chunks)
    deal = min(DEAL, tile)
    # block b of deal pixels goes to device b % devices; indices >= n are padding, never traced
    index = jnp.arange(total, dtype=jnp.int32).reshape(-1, devices, deal)

    def share(scene, camera, index, key, jitter, bounces, sh):  # this device's blocks, (blocks, 1, deal)
        flat = index.reshape(-1)
        # this device's rays only (computed outside, every device would build the whole frame's)
        offsets = jax.lax.cond(  # random offsets keyed by pixel (device-independent), or centres
            jitter > 0, lambda: ray_uniforms(kj, 0, flat), lambda: jnp.full((flat.shape[0], 2), 0.5, jnp.float32)
        )
        o, d = pixel_rays(camera, width, height, flat // width, flat % width, offsets[:, 0], offsets[:, 1])
        live = flat < n
        d = jnp.where(live[:, None], d, 0.0)  # padding: a zero direction misses at once
        parts = tuple(x.reshape(chunks, -1, *x.shape[1:]) for x in (o, d, flat, live))
        out = jax.lax.map(lambda a: _trace_paths(intersect, scene, *a, key, bounces, sh, tile=tile), parts)
        out = jax.tree_util.tree_map(lambda x: x.reshape(-1, *x.shape[2:]), out)
        return jax.tree_util.tree_map(lambda x: x.reshape(*index.shape, *x.shape[1:]), (o, d, out))

    mesh = Mesh(np.array(jax.local_devices()[:devices]), ("d",))
    spread, rep = PartitionSpec(None, "d"), PartitionSpec()
    origin, direction, (radiance, (t, voxel, normal)) = jax.shard_map(
        share,
        mesh=mesh,
        in_specs=(rep, rep, spread, rep, rep, rep, rep),
        out_specs=spread,
        check_vma=False,  # the kernel's loop carry starts replicated (zeros) and becomes per-device
    )(scene, camera, index, kp, jitter, bounces, sh)

    def crop(x, *shape):
        return x.reshape(-1, *shape)[:n].reshape(height, width, *shape)

    return crop(radiance, 3), Hits(crop(origin, 3), crop(direction, 3), crop(t), crop(voxel, 3), crop(normal, 3))


def _executable(intersect, args: tuple, width: int, height: int, tile: int):
    """(the compiled frame for ``intersect``, these argument shapes, width, height and tile on
    every local device, seconds spent here): compiled once per process with
    ``render.traverse.compile_unsplit``, then reused."""
    t0 = time.perf_counter()
    devices = devices_for_trace()
    exe, _ = compiled(
        lambda: partial(_frame, intersect, width=width, height=height, tile=tile, devices=devices),
        args,
        ("frame", intersect, width, height, tile, devices),
    )
    return exe, time.perf_counter() - t0


def _frame_args(scene, camera, key, jitter: bool, bounces: int, sh: Shading) -> tuple:
    return (scene, _camera_arg(camera), np.asarray(key, np.int32), np.float32(jitter), np.int32(bounces), sh)


def sample_frame(
    intersect,
    scene,
    camera: Camera,
    key: np.ndarray,
    width: int,
    height: int,
    bounces: int = DEFAULT_BOUNCES,
    *,
    shading: Shading,
    tile: int | None = None,
) -> jax.Array:
    """One path-traced sample of every pixel: linear radiance float32 (H, W, 3).

    key: one per sample, :func:`sample_key` (seed, index); shading: light and material,
    ``shading(resolution=R)`` for the paper's setup on a grid [0, R]³. Compiled once per
    (intersect, width, height, tile), scene shapes and device count: cameras, keys, bounces and
    shading are array arguments.
    """
    tile = tile or default_tile(width * height)
    args = _frame_args(scene, camera, key, True, bounces, shading)
    return _executable(intersect, args, width, height, tile)[0](*args)[0]


_NO_SHADING = shading(0, 0, resolution=1)  # the primary pass shades nothing


def primary_hits(intersect, scene, camera: Camera, width: int, height: int, tile: int | None = None) -> Hits:
    """:class:`Hits` of the rays through the pixel centres (the same compiled frame with no
    jitter and no bounce)."""
    tile = tile or default_tile(width * height)
    args = _frame_args(scene, camera, sample_key(0, 0), False, 0, _NO_SHADING)
    return _executable(intersect, args, width, height, tile)[0](*args)[1]


def sample_key(seed: int, index: int) -> np.ndarray:
    """The key of sample ``index`` of a progressive render with ``seed``: (seed, index) int32 (2,),
    from which the frame derives ``jax.random.fold_in(jax.random.key(seed), index)``. Kept on
    the host, so that no small key-making kernel is compiled (and loaded) for a render."""
    return np.array([seed, index], np.int32)


class FrameRenderer:
    """One (intersect, scene, width, height, tile) compiled ahead of time on first use, so that
    compile time (``compile_time_s``) is measured apart and frame times hold running time only.
    The same executable serves path-traced samples and the primary pass, and is shared by every
    renderer (and :func:`sample_frame`) of the same kernel, sizes and scene shapes. shading:
    :class:`Shading`, e.g. ``shading(resolution=R)``, the paper's constant environment."""

    def __init__(
        self,
        intersect,
        scene,
        width: int,
        height: int,
        bounces: int = DEFAULT_BOUNCES,
        *,
        shading: Shading,
        tile: int | None = None,
    ):
        self.intersect, self.scene = intersect, scene
        self.width, self.height, self.bounces = width, height, bounces
        self.tile = tile or default_tile(width * height)
        self.shading = shading
        self.compile_time_s: float | None = None
        self._compiled = None

    def _args(self, camera: Camera, key: np.ndarray, jitter: bool, bounces: int) -> tuple:
        return _frame_args(self.scene, camera, key, jitter, bounces, self.shading)

    def _executable(self, args: tuple):
        if self._compiled is None:
            self._compiled, self.compile_time_s = _executable(self.intersect, args, self.width, self.height, self.tile)
        return self._compiled

    def _run(self, camera: Camera, key: np.ndarray, jitter: bool, bounces: int):
        args = self._args(camera, key, jitter, bounces)
        return self._executable(args)(*args)

    def compile(self, camera: Camera) -> float:
        """Compile now (running nothing); seconds (close to 0 when another renderer compiled it)."""
        self._executable(self._args(camera, sample_key(0, 0), True, self.bounces))
        return self.compile_time_s

    def sample(self, camera: Camera, key: np.ndarray) -> jax.Array:
        """Linear radiance float32 (H, W, 3) of one sample (see :func:`sample_frame`)."""
        return self._run(camera, key, True, self.bounces)[0]

    def primary(self, camera: Camera) -> Hits:
        """:class:`Hits` of the rays through the pixel centres."""
        return self._run(camera, sample_key(0, 0), False, 0)[1]

    def render(self, camera: Camera, spp: int = 1, seed: int = 0, progress=None) -> tuple[np.ndarray, list[float]]:
        """Progressive render: the mean of ``spp`` samples, linear float32 (H, W, 3), and the
        running seconds of each sample frame. ``progress`` wraps the range of sample indices."""
        self.compile(camera)
        accum = np.zeros((self.height, self.width, 3), np.float32)  # on the host: no small kernels to compile
        seconds = []
        for i in range(spp) if progress is None else progress(range(spp)):
            t0 = time.perf_counter()
            accum += np.asarray(self.sample(camera, sample_key(seed, i)))
            seconds.append(time.perf_counter() - t0)
        return accum / np.float32(spp), seconds


def to_srgb(linear: np.ndarray) -> np.ndarray:
    """sRGB-encoded uint8 image (..., 3) of linear radiance float (..., 3), clipped to [0, 1]."""
    x = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    s = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(s * 255).astype(np.uint8)
