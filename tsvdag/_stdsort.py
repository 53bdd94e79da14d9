"""libstdc++'s ``std::sort`` (introsort), ported so that ties land where the authors' tools put them.

The authors order every level by reference count with ``std::sort``, which is not stable:
equal counts end up in an order that depends on the input order and on introsort's exact
steps (median-of-three pivot, unguarded Hoare partition, heap sort past the depth limit,
insertion sort of 16-element runs). Those ties move word offsets across 16-bit boundaries and so
change encoded sizes by up to ~1 %. Replaying the same algorithm on the same input order gives
the same permutation, and their sizes byte for byte.

This is a sequential algorithm (a Python loop over elements, ~1 s per 10^5 items), used only to
order levels before encoding.
"""

from __future__ import annotations

import numpy as np

_THRESHOLD = 16


def std_sort_desc(keys: np.ndarray) -> np.ndarray:
    """The permutation ``std::sort(iota(n), [&](a, b) { return keys[a] > keys[b]; })`` gives.

    keys: int (n,). Returns int64 (n,) indices."""
    k = [int(x) for x in np.asarray(keys)]
    a = list(range(len(k)))

    def comp(x: int, y: int) -> bool:
        return k[x] > k[y]

    def adjust_heap(first: int, hole: int, length: int, value: int) -> None:
        top = child = hole
        while child < (length - 1) // 2:
            child = 2 * (child + 1)
            if comp(a[first + child], a[first + child - 1]):
                child -= 1
            a[first + hole] = a[first + child]
            hole = child
        if length % 2 == 0 and child == (length - 2) // 2:
            child = 2 * (child + 1)
            a[first + hole] = a[first + child - 1]
            hole = child - 1
        parent = (hole - 1) // 2
        while hole > top and comp(a[first + parent], value):
            a[first + hole] = a[first + parent]
            hole = parent
            parent = (hole - 1) // 2
        a[first + hole] = value

    def heap_sort(first: int, last: int) -> None:  # std::partial_sort(first, last, last)
        length = last - first
        if length >= 2:
            for parent in range((length - 2) // 2, -1, -1):
                adjust_heap(first, parent, length, a[first + parent])
        while last - first > 1:
            last -= 1
            value = a[last]
            a[last] = a[first]
            adjust_heap(first, 0, last - first, value)

    def median_to_first(result: int, x: int, y: int, z: int) -> None:
        if comp(a[x], a[y]):
            pick = y if comp(a[y], a[z]) else (z if comp(a[x], a[z]) else x)
        elif comp(a[x], a[z]):
            pick = x
        elif comp(a[y], a[z]):
            pick = z
        else:
            pick = y
        a[result], a[pick] = a[pick], a[result]

    def partition(first: int, last: int, pivot: int) -> int:
        while True:
            while comp(a[first], a[pivot]):
                first += 1
            last -= 1
            while comp(a[pivot], a[last]):
                last -= 1
            if not first < last:
                return first
            a[first], a[last] = a[last], a[first]
            first += 1

    def introsort(first: int, last: int, depth: int) -> None:
        while last - first > _THRESHOLD:
            if depth == 0:
                heap_sort(first, last)
                return
            depth -= 1
            median_to_first(first, first + 1, first + (last - first) // 2, last - 1)
            cut = partition(first + 1, last, first)
            introsort(cut, last, depth)
            last = cut

    def linear_insert(last: int) -> None:
        val = a[last]
        nxt = last - 1
        while comp(val, a[nxt]):
            a[last] = a[nxt]
            last = nxt
            nxt -= 1
        a[last] = val

    def insertion_sort(first: int, last: int) -> None:
        for i in range(first + 1, last):
            if comp(a[i], a[first]):
                val = a[i]
                a[first + 1 : i + 1] = a[first:i]
                a[first] = val
            else:
                linear_insert(i)

    n = len(a)
    if n > 1:
        introsort(0, n, 2 * (n.bit_length() - 1))
        insertion_sort(0, min(n, _THRESHOLD))
        for i in range(_THRESHOLD, n):
            linear_insert(i)
    return np.array(a, np.int64)
