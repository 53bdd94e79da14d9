"""SymVox's ``.svdag`` files (svbuilder's output) as input: their DAG as our SVDAG.

Layout (SymVox ``EncodedSVDAG``, little endian, no padding)::

    f32[3] box min    f32[3] box max    f32 root side
    u32 levels L      u32 nodes         u32 first leaf word      u32 words
    u32[words] data

The nodes are stored level by level from the root at word 0: a node above depth L-1 is a word
whose low 8 bits are its child mask (bit c: child c = 4·x + 2·y + z, 1 = the upper half) and one absolute word
index per child, children 7 down to 0 (child c at ``i + popcount(mask >> c)``); a node at depth
L-1 is one word whose bit c (of the low 8) is voxel c of its 2³ cell. (The header's node count
and first-leaf word are not needed; svbuilder writes the word count as the latter.) Their 2³ cells become our 4³ leaves
(depth L-2), the child order ours (x | y<<1 | z<<2, DESIGN §2); node order follows the file
(depth by depth, by word index), as an ``.svo`` file's does. The authors' tools read the same
files (their ``importSVDAG``).

Every count and word index is checked against the file before use; the work is bounded by
the file's size (the DAG is converted, never expanded), so a corrupt or hostile file raises
one :class:`TsvdagInputError`, never an allocation sized by a count it claims.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from search.distinct_rows import sorted_distinct
from tsvdag.bricks import check_resolution
from tsvdag.dag import EMPTY, SVDAG
from tsvdag.errors import TsvdagInputError
from tsvdag.svo_io import read_file_bytes

HEADER_BYTES = 44
_OURS = np.array([(c >> 2) | ((c >> 1) & 1) << 1 | (c & 1) << 2 for c in range(8)], np.int64)  # slot of child c
# a 2³ cell's voxel bits in our order: bit c of SymVox's word -> bit _OURS[c]
_CELL = np.array([sum(1 << int(_OURS[c]) for c in range(8) if w >> c & 1) for w in range(256)], np.uint64)


def read_symvox_svdag(path: str | Path) -> SVDAG:
    """The SVDAG of a SymVox ``.svdag`` file (module docstring)."""
    path = Path(path)
    raw = read_file_bytes(path)

    def bad(why: str) -> TsvdagInputError:
        return TsvdagInputError(f"{path}: not a SymVox .svdag file: {why}")

    if len(raw) < HEADER_BYTES:
        raise bad(f"{len(raw)} bytes, shorter than its {HEADER_BYTES}-byte header")
    levels, _, _, words = (int(x) for x in np.frombuffer(raw, "<u4", 4, 28))  # (nodes, first leaf word: unused)
    if len(raw) != HEADER_BYTES + 4 * words:
        raise bad(f"header says {words} data words, the file holds {(len(raw) - HEADER_BYTES) / 4:g}")
    if not 2 <= levels <= 16:
        raise bad(f"{levels} levels (2..16: grids of 4³ to 65536³)")
    if words == 0:
        raise bad("no data words")
    data = np.frombuffer(raw, "<u4", words, HEADER_BYTES).astype(np.int64)
    resolution = check_resolution(1 << levels)

    offsets = [np.zeros(1, np.int64)]  # word index of every node, per depth 0..L-1
    rows = []  # per depth 0..L-2: child word indices in our slot order, -1 where empty
    for depth in range(levels - 1):
        at = offsets[-1]
        mask = data[at] & 0xFF
        if (mask == 0).any():
            raise bad(f"a depth-{depth} node has no children")
        bits = (mask[:, None] >> np.arange(8)) & 1
        above = np.cumsum(bits[:, ::-1], axis=1)[:, ::-1]  # popcount(mask >> c)
        word = np.where(bits == 1, at[:, None] + above, -1)
        if (word >= words).any():
            raise bad(f"a depth-{depth} node's pointers run past the data")
        child = np.where(bits == 1, data[np.clip(word, 0, words - 1)], -1)
        used = child[bits == 1]
        if ((used <= 0) | (used >= words)).any():
            raise bad(f"a depth-{depth} node points outside the data")
        ours = np.full_like(child, -1)
        ours[:, _OURS] = child
        rows.append(ours)
        offsets.append(sorted_distinct(used))

    leaf_words = data[offsets[-1]] & 0xFF
    if (leaf_words == 0).any():
        raise bad("a voxel word holds no voxel")
    # depth L-2 cells -> our 4³ leaves: eight 2³ cells of 8 bits each
    cells = rows[-1]
    pos = np.searchsorted(offsets[-1], np.where(cells < 0, offsets[-1][0], cells))
    part = np.where(cells < 0, np.uint64(0), _CELL[leaf_words[pos]])
    leaves = np.bitwise_or.reduce(part << (np.uint64(8) * np.arange(8, dtype=np.uint64)), axis=1)
    nodes = []
    for depth in range(levels - 3, -1, -1):  # our levels 3..L, bottom-up
        below = offsets[depth + 1]
        r = rows[depth]
        idx = np.searchsorted(below, np.where(r < 0, below[0], r))
        nodes.append(np.where(r < 0, EMPTY, idx).astype(np.int32))
    return SVDAG(resolution, leaves.astype(np.uint64), tuple(nodes))
