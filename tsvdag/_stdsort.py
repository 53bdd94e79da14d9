"""libstdc++'s ``std::sort`` (introsort), ported so that ties land where the authors' tools put them.

The authors order every level by reference count with ``std::sort``, which is not stable:
equal counts end up in an order that depends on the input order and on introsort's exact
steps (median-of-three pivot, unguarded Hoare partition, heap sort past the depth limit,
insertion sort of 16-element runs). Those ties move word offsets across 16-bit boundaries and so
change encoded sizes by up to ~1 %. Replaying the same algorithm on the same input order gives
the same permutation, and their sizes byte for byte.

This module is the kernel's source (numba); :func:`tsvdag.std_sort.std_sort_desc` calls it as
:mod:`tsvdag.kernels` hands it out (compiled ahead of time at install, else numba's JIT).
A sequential algorithm: about 2 s for the 22 M nodes of the largest level
of a 65536³ scene, 8 bytes per element. Introsort's recursion on the right part is an explicit
stack of ranges; the ranges are disjoint and each is sorted by its own contents, so the order
in which they are finished does not change the permutation.
"""

from __future__ import annotations

from numba import njit

_THRESHOLD = 16


@njit(cache=True, nogil=True, inline="always")
def _comp(k, x, y):
    return k[x] > k[y]


@njit(cache=True, nogil=True)
def _adjust_heap(a, k, first, hole, length, value):
    top = child = hole
    while child < (length - 1) // 2:
        child = 2 * (child + 1)
        if _comp(k, a[first + child], a[first + child - 1]):
            child -= 1
        a[first + hole] = a[first + child]
        hole = child
    if length % 2 == 0 and child == (length - 2) // 2:
        child = 2 * (child + 1)
        a[first + hole] = a[first + child - 1]
        hole = child - 1
    parent = (hole - 1) // 2
    while hole > top and _comp(k, a[first + parent], value):
        a[first + hole] = a[first + parent]
        hole = parent
        parent = (hole - 1) // 2
    a[first + hole] = value


@njit(cache=True, nogil=True)
def _heap_sort(a, k, first, last):  # std::partial_sort(first, last, last)
    length = last - first
    if length >= 2:
        for parent in range((length - 2) // 2, -1, -1):
            _adjust_heap(a, k, first, parent, length, a[first + parent])
    while last - first > 1:
        last -= 1
        value = a[last]
        a[last] = a[first]
        _adjust_heap(a, k, first, 0, last - first, value)


@njit(cache=True, nogil=True)
def _median_to_first(a, k, result, x, y, z):
    if _comp(k, a[x], a[y]):
        if _comp(k, a[y], a[z]):
            pick = y
        elif _comp(k, a[x], a[z]):
            pick = z
        else:
            pick = x
    elif _comp(k, a[x], a[z]):
        pick = x
    elif _comp(k, a[y], a[z]):
        pick = z
    else:
        pick = y
    a[result], a[pick] = a[pick], a[result]


@njit(cache=True, nogil=True)
def _partition(a, k, first, last, pivot):
    while True:
        while _comp(k, a[first], a[pivot]):
            first += 1
        last -= 1
        while _comp(k, a[pivot], a[last]):
            last -= 1
        if not first < last:
            return first
        a[first], a[last] = a[last], a[first]
        first += 1


@njit(cache=True, nogil=True)
def _introsort(a, k, depth_limit):
    stack = [(0, a.shape[0], depth_limit)]
    while stack:
        first, last, depth = stack.pop()
        while last - first > _THRESHOLD:
            if depth == 0:
                _heap_sort(a, k, first, last)
                break
            depth -= 1
            _median_to_first(a, k, first, first + 1, first + (last - first) // 2, last - 1)
            cut = _partition(a, k, first + 1, last, first)
            stack.append((cut, last, depth))
            last = cut


@njit(cache=True, nogil=True)
def _linear_insert(a, k, last):
    val = a[last]
    nxt = last - 1
    while _comp(k, val, a[nxt]):
        a[last] = a[nxt]
        last = nxt
        nxt -= 1
    a[last] = val


@njit(cache=True, nogil=True)
def _final_insertion_sort(a, k):
    n = a.shape[0]
    for i in range(1, min(n, _THRESHOLD)):
        if _comp(k, a[i], a[0]):
            val = a[i]
            for j in range(i, 0, -1):
                a[j] = a[j - 1]
            a[0] = val
        else:
            _linear_insert(a, k, i)
    for i in range(_THRESHOLD, n):
        _linear_insert(a, k, i)


@njit(cache=True, nogil=True)
def std_sort(a, k, depth_limit):
    """Sort ``a`` (int64 (n,), indices into ``k``) in place as ``std::sort`` with ``k[x] > k[y]``;
    ``depth_limit`` = 2·floor(log2 n). The kernel :mod:`tsvdag.kernels` compiles ahead of time."""
    _introsort(a, k, depth_limit)
    _final_insertion_sort(a, k)
