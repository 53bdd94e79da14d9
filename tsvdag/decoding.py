"""Full decode of the 16-bit encoding (:mod:`tsvdag.encoding`) back to voxels, vectorised.

Top-down, one level at a time, over every instance of a node in the expanded tree: read the
header at the node's word offset, find each child's words with a running sum of the 2-bit
codes (Algorithm 1), turn each pointer back into (index, cube transform), and compose the
transforms along the path. Leaves are transformed at the end.
"""

from __future__ import annotations

import numpy as np

from tsvdag.bricks import Bricks
from tsvdag.encoding import Encoded, EncodedLevel


def _read_pointers(level: EncodedLevel, offsets: np.ndarray, svdag32: bool = False):
    """Children of the nodes at ``offsets``: (instance, slot, value, words), int64 each."""
    words = level.words.astype(np.int64)
    header = words[offsets]
    if svdag32:  # child mask, then two words per child
        codes = ((header[:, None] >> np.arange(8)) & 1) * 2
        start = offsets[:, None] + 2 + np.cumsum(codes, axis=1) - codes
    else:
        codes = (header[:, None] >> (2 * np.arange(8))) & 3  # (k, 8)
        start = offsets[:, None] + 1 + np.cumsum(codes, axis=1) - codes
    inst, slot = np.nonzero(codes)
    n = codes[inst, slot]
    pos = start[inst, slot]
    value = words[pos]
    for k in (1, 2):
        m = n > k
        value[m] |= words[pos[m] + k] << (16 * k)
    return inst, slot, value, n


def _split(enc: Encoded, level: EncodedLevel, value: np.ndarray, nwords: np.ndarray):
    """Pointer value -> (child index, cube transform id), int64 each."""
    e = value
    if enc.config == "svdag32":
        return e, np.zeros(e.shape, np.int64)
    if enc.config == "ssvdag":
        return e >> 3, e & 7
    if enc.config != "base":
        in_table = (nwords == 1) | ((value & 1) == 1)
        t_idx = np.where(nwords == 1, value, value >> 1)
        e = value >> 1
        e[in_table] = level.table[t_idx[in_table]].astype(np.int64)
    tid = np.zeros(e.shape, np.int64)
    if enc.perm8 and enc.config != "tables+huffman":
        has = (e & 1) == 1
        e = e >> 1
        return np.where(has, e >> 16, e), np.where(has, e & 0xFFFF, 0)
    if enc.config == "tables+huffman":
        from tsvdag.huffman import canonical_codes, decode_table

        lengths = level.code_lengths
        if lengths.size and lengths.max() > 0:
            symbol, length = decode_table(lengths, canonical_codes(lengths))
            low = e & ((1 << int(lengths.max())) - 1)
            sym, nbits = symbol[low].astype(np.int64), length[low].astype(np.int64)
            e = e >> nbits
            if enc.perm8:
                return e, sym
            if enc.symmetry:
                tid |= sym & 7
                sym = sym >> 3
            if enc.axis:
                tid |= sym << 3
        return e, tid
    if enc.symmetry or enc.axis:
        has = (e & 1) == 1
        e = e >> 1
        if enc.symmetry:
            tid = np.where(has, e & 7, 0)
            e = np.where(has, e >> 3, e)
        if enc.axis:
            tid = tid | np.where(has, (e & 7) << 3, 0)
            e = np.where(has, e >> 3, e)
    return e, tid


def decode_encoded(enc: Encoded) -> Bricks:
    """Voxel set of an encoded structure."""
    from groups import named_group
    from search.transform_ops import transform_leaves

    cube = named_group("all" if enc.perm8 else "SA")  # element index == transform id (cube id / rank)
    keys = np.zeros(1, np.uint64)
    offsets = np.zeros(1, np.int64)
    acc = np.array([enc.root_tid], np.int64)
    for depth, level in enumerate(reversed(enc.levels)):
        inst, slot, value, nwords = _read_pointers(level, offsets, enc.config == "svdag32")
        index, tid = _split(enc, level, value, nwords)
        if enc.config == "svdag32" and depth < len(enc.levels) - 1:
            index = index * 2  # uint32 offsets -> uint16 words
        a = acc[inst]
        keys = (keys[inst] << np.uint64(3)) | cube.perms[a, slot].astype(np.uint64)
        acc = cube.compose(a, tid).astype(np.int64)
        offsets = index
    if not enc.levels:
        masks = transform_leaves(cube, enc.leaves[:1], acc)
    else:
        masks = transform_leaves(cube, enc.leaves[offsets], acc)
    order = np.argsort(keys, kind="stable")
    keys, masks = keys[order], masks[order]
    keep = masks != 0
    return Bricks(enc.resolution, keys[keep], masks[keep])
