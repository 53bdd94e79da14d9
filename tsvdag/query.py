"""Random access: occupancy of voxels straight from the encoded words, a jitted JAX kernel.

For one voxel the kernel walks from the root: at a node covering (2^L)³ it takes the child
octant of the voxel in world space, maps it to the stored slot through the inverse of the
accumulated transform, finds the child's words with two popcounts on the header (Algorithm 1 of
the paper), decodes the pointer (table entry, Huffman code or plain bits), and composes the
child's transform into the accumulated one. At the leaf the voxel's bit is mapped the same way.
A child offset t (S+A+T, §4.2; child = translate(T(item), t) in the parent's slot frame) moves
the voxel by minus the accumulated transform's linear map of t; a voxel that leaves the child's
cell is empty (DESIGN §7).
The kernel is written for one voxel and ``vmap``ped; it runs unchanged on CPU and GPU.

JAX runs in 32 bits here (the library never enables x64), so 48-bit pointer values are carried
as (low 32 bits, high 16 bits) and 64-bit leaves and table entries as two uint32 halves.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from tsvdag.decoding import CUBE_AXES as _CUBE_AXES
from tsvdag.decoding import CUBE_SIGNS as _CUBE_SIGNS
from tsvdag.encoding import Encoded

_U32 = jnp.uint32


@dataclass(frozen=True)
class DeviceEncoding:
    """The arrays of an :class:`Encoded` structure laid out for the kernel (all jnp arrays):
    words uint32 (W,), level_base int32 (levels,) start of each node level (top first);
    table_lo/hi uint32 (E,), table_base int32 (levels,); leaf_lo/hi uint32 (S,);
    huff_symbol/length int32 (H,), huff_base int32 (levels,), huff_bits int32 (levels,)."""

    words: jax.Array
    level_base: jax.Array
    table_lo: jax.Array
    table_hi: jax.Array
    table_base: jax.Array
    leaf_lo: jax.Array
    leaf_hi: jax.Array
    huff_symbol: jax.Array
    huff_length: jax.Array
    huff_base: jax.Array
    huff_bits: jax.Array
    perms: jax.Array
    inverse: jax.Array
    compose: jax.Array


def _bucket(*arrays: np.ndarray) -> int:
    """One power-of-two length for all the variable-size arrays of a scene, so that one compiled
    kernel per (depth, format, bucket) serves every scene size (and a cold process finds it on disk)."""
    return max(1024, 1 << max(max(a.shape[0] for a in arrays) - 1, 0).bit_length())


def _padded(a: np.ndarray, size: int) -> np.ndarray:
    return np.concatenate([a, np.zeros(size - a.shape[0], a.dtype)])


def to_device(enc: Encoded) -> DeviceEncoding:
    """Concatenate the levels (top level first), split 64-bit values into halves, and pad every
    variable-size array to one power-of-two length (:func:`_bucket`)."""
    from groups import named_group
    from tsvdag.huffman import canonical_codes, decode_table

    levels = list(reversed(enc.levels))
    sizes = [lv.words.shape[0] for lv in levels]
    level_base = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32) if levels else np.zeros(0, np.int32)
    words = np.concatenate([lv.words for lv in levels] + [np.zeros(4, np.uint16)]).astype(np.uint32)
    tables = [lv.table for lv in levels]
    t_sizes = [t.shape[0] for t in tables]
    table_base = np.concatenate([[0], np.cumsum(t_sizes)[:-1]]).astype(np.int32) if levels else np.zeros(0, np.int32)
    table = np.concatenate(tables + [np.zeros(1, np.uint64)]).astype(np.uint64)
    symbols, lengths, h_base, h_bits = [], [], [], []
    total = 0
    for lv in levels:
        bits = int(lv.code_lengths.max()) if lv.code_lengths.size else 0
        if enc.config == "tables+huffman" and bits > 0:
            sym, ln = decode_table(lv.code_lengths, canonical_codes(lv.code_lengths))
        else:
            sym, ln = np.zeros(1, np.int32), np.zeros(1, np.int32)
        symbols.append(sym.astype(np.int32))
        lengths.append(ln.astype(np.int32))
        h_base.append(total)
        h_bits.append(bits if enc.config == "tables+huffman" else 0)
        total += sym.shape[0]
    cube = named_group("all" if enc.perm8 else "SA")
    compose = cube.table if cube.table is not None else np.zeros((1, 1), np.int32)  # 8!: composed in-kernel
    leaves = np.append(enc.leaves.astype(np.uint64), np.uint64(0))  # a zero leaf pads empty grids
    huff_symbol = np.concatenate(symbols + [np.zeros(1, np.int32)])
    huff_length = np.concatenate(lengths + [np.zeros(1, np.int32)])
    size = _bucket(words, table, leaves, huff_symbol)
    words, table, leaves = _padded(words, size), _padded(table, size), _padded(leaves, size)
    return DeviceEncoding(
        words=jnp.asarray(words),
        level_base=jnp.asarray(level_base),
        table_lo=jnp.asarray((table & np.uint64(0xFFFFFFFF)).astype(np.uint32)),
        table_hi=jnp.asarray((table >> np.uint64(32)).astype(np.uint32)),
        table_base=jnp.asarray(table_base),
        leaf_lo=jnp.asarray((leaves & np.uint64(0xFFFFFFFF)).astype(np.uint32)),
        leaf_hi=jnp.asarray((leaves >> np.uint64(32)).astype(np.uint32)),
        huff_symbol=jnp.asarray(_padded(huff_symbol, size)),
        huff_length=jnp.asarray(_padded(huff_length, size)),
        huff_base=jnp.asarray(np.array(h_base, np.int32)),
        huff_bits=jnp.asarray(np.array(h_bits, np.int32)),
        perms=jnp.asarray(cube.perms.astype(np.int32)),
        inverse=jnp.asarray(cube.inverse.astype(np.int32)),
        compose=jnp.asarray(compose.astype(np.int32)),
    )


def _shr(lo, hi, k):
    """(lo, hi) >> k for 0 <= k < 32 (k traced, uint32)."""
    k = k.astype(_U32)
    carry = jnp.where(k == 0, _U32(0), hi << ((_U32(32) - k) & _U32(31)))
    return (lo >> k) | carry, hi >> k


def _popcount16(x):
    return jax.lax.population_count(x.astype(_U32)).astype(jnp.int32)


_FACT = (5040, 720, 120, 24, 6, 2, 1, 1)


def _compose(d: DeviceEncoding, a, b, perm8: bool):
    """Index of a∘b: a table lookup for cube transforms, else the Lehmer rank of perms[a][perms[b]]."""
    if not perm8:
        return d.compose[a, b]
    c = d.perms[a][d.perms[b]]
    rank = jnp.int32(0)
    for i in range(7):
        rank += jnp.sum(c[i + 1 :] < c[i]).astype(jnp.int32) * _FACT[i]
    return rank


def _split_translated(d: DeviceEncoding, depth, lo, hi, n, config: str, symmetry: bool, axis: bool, perm8: bool, lt):
    """Pointer value -> (index uint32, cube transform id int32, offset int32 (3,)) at node level
    ``depth`` (traced); ``lt`` (traced int32): the child level when this level's pointers carry
    offsets, else 0, or None (static) for formats without translations (bit layout:
    :func:`tsvdag.decoding._split_translated`, DESIGN §5)."""
    off = jnp.zeros(3, jnp.int32)
    if config == "svdag32":
        return lo, jnp.int32(0), off
    if config == "ssvdag":
        return _shr(lo, hi, jnp.uint32(3))[0], (lo & 7).astype(jnp.int32), off
    if config != "base":
        in_table = (n == 1) | ((lo & 1) == 1)
        t_idx = jnp.where(n == 1, lo, _shr(lo, hi, jnp.uint32(1))[0]).astype(jnp.int32)
        t_idx = jnp.where(in_table, t_idx, 0) + d.table_base[depth]
        e_lo, e_hi = _shr(lo, hi, jnp.uint32(1))
        lo = jnp.where(in_table, d.table_lo[t_idx], e_lo)
        hi = jnp.where(in_table, d.table_hi[t_idx], e_hi)
    tid = jnp.int32(0)
    if perm8 and config != "tables+huffman":
        has = (lo & 1) == 1
        lo, hi = _shr(lo, hi, jnp.uint32(1))
        s_lo, s_hi = _shr(lo, hi, jnp.uint32(16))
        tid = jnp.where(has, (lo & 0xFFFF).astype(jnp.int32), 0)
        return jnp.where(has, s_lo, lo), tid, off
    shifted = jnp.bool_(False) if lt is None else lt > 0
    if lt is not None:  # offset fields of lt + 1 bits, biased by 2^lt
        lt_u = jnp.maximum(lt, 1).astype(_U32)
        bits, bias, field = lt_u + _U32(1), (_U32(1) << lt_u).astype(jnp.int32), (_U32(1) << (lt_u + _U32(1))) - _U32(1)
    if config == "tables+huffman":
        nbits = d.huff_bits[depth]
        mask = (_U32(1) << nbits.astype(_U32)) - _U32(1)
        slot = (lo & mask).astype(jnp.int32) + d.huff_base[depth]
        sym, length = d.huff_symbol[slot], d.huff_length[slot]
        lo, hi = _shr(lo, hi, length)
        if perm8:
            return lo, jnp.where(nbits > 0, sym, 0), off
        if lt is not None:  # at translation levels: the non-zero components, z in the lowest bits
            axes = jnp.where(shifted, sym & 7, 0)
            sym = jnp.where(shifted, sym >> 3, sym)
            comps = []
            for a in (2, 1, 0):
                nz = ((axes >> a) & 1) == 1
                comps.append(jnp.where(nz, (lo & field).astype(jnp.int32) - bias, 0))
                s_lo, s_hi = _shr(lo, hi, bits)
                lo, hi = jnp.where(nz, s_lo, lo), jnp.where(nz, s_hi, hi)
            off = jnp.stack(comps[::-1])
        if symmetry:
            tid = sym & 7
            sym = sym >> 3
        if axis:
            tid = tid | (sym << 3)
        return lo, jnp.where(nbits > 0, tid, 0), off
    if symmetry or axis or lt is not None:
        flagged = jnp.bool_(symmetry or axis) | shifted  # a has-transform bit leads the value
        has = flagged & ((lo & 1) == 1)
        s_lo, s_hi = _shr(lo, hi, jnp.uint32(1))
        lo, hi = jnp.where(flagged, s_lo, lo), jnp.where(flagged, s_hi, hi)
        if lt is not None:  # tx, ty, tz, x in the lowest bits
            moved = has & shifted
            comps = []
            for _ in range(3):
                comps.append(jnp.where(moved, (lo & field).astype(jnp.int32) - bias, 0))
                s_lo, s_hi = _shr(lo, hi, bits)
                lo, hi = jnp.where(moved, s_lo, lo), jnp.where(moved, s_hi, hi)
            off = jnp.stack(comps)
        if symmetry:
            tid = jnp.where(has, (lo & 7).astype(jnp.int32), 0)
            s_lo, s_hi = _shr(lo, hi, jnp.uint32(3))
            lo, hi = jnp.where(has, s_lo, lo), jnp.where(has, s_hi, hi)
        if axis:
            tid = tid | jnp.where(has, (lo & 7).astype(jnp.int32) << 3, 0)
            s_lo, s_hi = _shr(lo, hi, jnp.uint32(3))
            lo, hi = jnp.where(has, s_lo, lo), jnp.where(has, s_hi, hi)
    return lo, tid, off


class _Walk(NamedTuple):
    """State of one voxel's walk down the node levels."""

    p: jax.Array  # int32 (3,) the voxel in the current node's frame
    acc: jax.Array  # int32 () accumulated transform
    offset: jax.Array  # int32 () word offset of the current node in its level (leaf index at the end)
    alive: jax.Array  # bool () the path is still occupied


def _query_one(d: DeviceEncoding, xyz, root_tid, top, config: str, symmetry: bool, axis: bool, perm8: bool, t_level):
    """Occupancy of one voxel int32 (3,); ``top`` (traced int32) is log2 of the resolution, so one
    executable serves every resolution; ``t_level`` (static) the highest translated child level."""
    svdag32 = config == "svdag32"

    def level(depth, w: _Walk) -> _Walk:  # node level top - depth, children at level top - 1 - depth
        shift = top - 1 - depth
        x, y, z = w.p[0], w.p[1], w.p[2]
        world = ((x >> shift) & 1) | (((y >> shift) & 1) << 1) | (((z >> shift) & 1) << 2)
        stored = d.perms[d.inverse[w.acc], world]
        pos0 = d.level_base[depth] + w.offset
        header = d.words[pos0]
        if svdag32:
            code = jnp.where((header >> stored.astype(_U32)) & 1 == 1, 2, 0)
            before = 2 * _popcount16(header & ((_U32(1) << stored.astype(_U32)) - 1))
            pos = pos0 + 2 + before
        else:
            code = ((header >> (2 * stored).astype(_U32)) & 3).astype(jnp.int32)
            low = header & ((_U32(1) << (2 * stored).astype(_U32)) - 1)
            before = _popcount16(low & 0x5555) + 2 * _popcount16(low & 0xAAAA)
            pos = pos0 + 1 + before
        alive = w.alive & (code > 0)
        pos = jnp.where(alive, pos, 0)
        w0, w1, w2 = d.words[pos], d.words[pos + 1], d.words[pos + 2]
        lo = w0 | jnp.where(code >= 2, w1 << 16, _U32(0))
        hi = jnp.where(code >= 3, w2, _U32(0))
        lt = jnp.where(shift <= t_level, shift, 0) if t_level else None
        index, tid, off = _split_translated(d, depth, lo, hi, code, config, symmetry, axis, perm8, lt)
        p = w.p
        if t_level:  # child = translate(T(item), t) in the slot frame: t seen from the world is acc's linear map of t
            t_world = jnp.asarray(_CUBE_SIGNS, jnp.int32)[w.acc] * off[jnp.asarray(_CUBE_AXES, jnp.int32)[w.acc]]
            moved = p - t_world
            alive &= jnp.all((moved >> shift) == (p >> shift))  # shifted out of the child's cell: empty
            p = moved
        if svdag32:  # node offsets count 32-bit words, leaf indices count leaves
            index = jnp.where(depth < top - 3, index * 2, index)
        acc = _compose(d, w.acc, tid, perm8)
        return _Walk(p, acc, jnp.where(alive, index.astype(jnp.int32), 0), alive)

    start = _Walk(xyz.astype(jnp.int32), root_tid, jnp.int32(0), jnp.bool_(True))
    w = jax.lax.fori_loop(0, top - 2, level, start)
    x, y, z = w.p[0], w.p[1], w.p[2]
    q = d.perms[d.inverse[w.acc]]
    o_w = ((x >> 1) & 1) | (((y >> 1) & 1) << 1) | (((z >> 1) & 1) << 2)
    j_w = (x & 1) | ((y & 1) << 1) | ((z & 1) << 2)
    bit = (8 * q[o_w] + q[j_w]).astype(_U32)
    leaf = jnp.where(bit < 32, d.leaf_lo[w.offset], d.leaf_hi[w.offset])
    return w.alive & (((leaf >> (bit & 31)) & 1) == 1)


@partial(jax.jit, static_argnames=("config", "symmetry", "axis", "perm8", "t_level"))
def _query(d, xyz, root_tid, top, config, symmetry, axis, perm8, t_level=0):
    return jax.vmap(_query_one, in_axes=(None, 0, None, None, None, None, None, None, None))(
        d, xyz, root_tid, top, config, symmetry, axis, perm8, t_level
    )


jax.tree_util.register_dataclass(DeviceEncoding, data_fields=list(DeviceEncoding.__dataclass_fields__), meta_fields=[])


MAX_NODE_LEVELS = 14  # levels 3..16: resolutions up to 65536


def _levels_padded(d: DeviceEncoding) -> DeviceEncoding:
    """The per-level arrays padded to :data:`MAX_NODE_LEVELS`, so the shapes (and the compiled
    kernel) do not depend on the resolution."""
    fields = ("level_base", "table_base", "huff_base", "huff_bits")
    if d.level_base.shape[0] == MAX_NODE_LEVELS:
        return d
    return dataclasses.replace(
        d, **{f: jnp.pad(getattr(d, f), (0, MAX_NODE_LEVELS - getattr(d, f).shape[0])) for f in fields}
    )


def query(enc: Encoded, voxels: np.ndarray, device: DeviceEncoding | None = None, batch: int = 1 << 16) -> np.ndarray:
    """Occupancy of voxels (int (k, 3) in [0, R)) from the encoded words: bool (k,).

    Batches are padded to ``batch`` so that one compiled kernel serves any query count."""
    d = _levels_padded(device if device is not None else to_device(enc))
    top = jnp.int32(enc.resolution.bit_length() - 1)
    v = np.asarray(voxels, np.int32).reshape(-1, 3)
    out = np.zeros(v.shape[0], bool)
    for start in range(0, v.shape[0], batch):
        chunk = v[start : start + batch]
        padded = np.zeros((batch, 3), np.int32)
        padded[: chunk.shape[0]] = chunk
        res = _query(
            d,
            jnp.asarray(padded),
            jnp.int32(enc.root_tid),
            top,
            enc.config,
            enc.symmetry,
            enc.axis,
            enc.perm8,
            enc.translation_level,
        )
        out[start : start + chunk.shape[0]] = np.asarray(res)[: chunk.shape[0]]
    return out
