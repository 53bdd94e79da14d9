"""The port of libstdc++'s std::sort (tsvdag._stdsort): a descending sort whose ties land exactly
where ``std::sort`` leaves them, checked against the C++ standard library itself where a C++
compiler is installed, and against properties that hold without one."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from tsvdag.std_sort import std_sort_desc

CPP = r"""
#include <algorithm>
#include <cstdio>
#include <numeric>
#include <vector>
// "s n k_0 .. k_n-1": the permutation std::sort(iota(n), keys[a] > keys[b]) gives.
// "k n": McIlroy's adversary ("A killer adversary for quicksort", 1999) against std::sort itself:
// values that drive introsort's partitions to the worst case, past its depth limit into heap sort.
static std::vector<long> val;
static long gas, solid, candidate;
static bool adversary(long x, long y) {
    if (val[x] == gas && val[y] == gas) val[x == candidate ? x : y] = solid++;
    if (val[x] == gas) candidate = x; else if (val[y] == gas) candidate = y;
    return val[x] < val[y];
}
int main() {
    char mode;
    long n;
    while (std::scanf(" %c %ld", &mode, &n) == 2) {
        std::vector<long> k(n), a(n);
        std::iota(a.begin(), a.end(), 0L);
        if (mode == 'k') {
            val.assign(n, n), gas = n, solid = 0, candidate = 0;
            std::sort(a.begin(), a.end(), adversary);
            k = val;
        } else {
            for (long i = 0; i < n; ++i) std::scanf("%ld", &k[i]);
            std::sort(a.begin(), a.end(), [&](long x, long y) { return k[x] > k[y]; });
            k = a;
        }
        for (long i = 0; i < n; ++i) std::printf("%ld ", k[i]);
        std::printf("\n");
    }
}
"""


def _cases() -> list[np.ndarray]:
    """Key arrays with many ties, of lengths around the 16-element insertion-sort threshold and
    well past it, in orders that steer the pivots differently."""
    rng = np.random.default_rng(0)
    out = [np.zeros(0, np.int64), np.array([5]), np.array([1, 1]), np.array([2, 9, 2, 9, 2])]
    for n in (15, 16, 17, 33, 100, 1000, 4000):
        out += [rng.integers(0, 4, n), rng.integers(0, n, n), rng.zipf(1.5, n) % 50]
    n = 2000
    out += [
        np.zeros(n, np.int64),
        np.arange(n) // 3,
        (np.arange(n) // 3)[::-1],
        np.minimum(np.arange(n), n - np.arange(n)),
    ]
    return [np.asarray(c, np.int64) for c in out]


@pytest.fixture(scope="module")
def std_sort(tmp_path_factory):
    """The permutation libstdc++'s std::sort gives each key array (compiled with g++ here)."""
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.skip("no C++ compiler: std::sort itself is not available")
    exe = tmp_path_factory.mktemp("stdsort") / "stdsort"
    src = exe.with_suffix(".cpp")
    src.write_text(CPP)
    subprocess.run([cxx, "-O1", "-std=c++14", "-o", str(exe), str(src)], check=True, capture_output=True, timeout=120)

    def run(lines: list[str]) -> list[list[int]]:
        out = subprocess.run([str(exe)], input="".join(lines), capture_output=True, text=True, check=True, timeout=60)
        return [list(map(int, line.split())) for line in out.stdout.split("\n")[: len(lines)]]

    return run


def _sorted_by_std_sort(run, cases: list[np.ndarray]) -> list[list[int]]:
    return run([f"s {len(c)} {' '.join(map(str, c.tolist()))}\n" for c in cases])


def test_ties_land_where_std_sort_puts_them(std_sort):
    cases = _cases()
    for keys, want in zip(cases, _sorted_by_std_sort(std_sort, cases), strict=True):
        got = std_sort_desc(keys)
        assert got.dtype == np.int64
        assert got.tolist() == want, (len(keys), keys[:20])


def test_the_heap_sort_fallback_against_std_sort(std_sort):
    """Inputs that defeat the median-of-three pivot (made by an adversary against std::sort
    itself) reach the depth limit, where introsort finishes a range by heap sort; coarsened to
    ties by // 2 and // 3 they still do (each case below was checked to enter the port's heap sort)."""
    cases = []
    for n, divs in ((200, (1, 2)), (1000, (1, 2, 3))):
        (adversarial,) = std_sort([f"k {n}\n"])
        cases += [-(np.array(adversarial, np.int64) // d) for d in divs]  # comparator ">" on -v: "<" on v
    for keys, want in zip(cases, _sorted_by_std_sort(std_sort, cases), strict=True):
        assert std_sort_desc(keys).tolist() == want, len(keys)


def test_a_descending_permutation():
    for keys in _cases():
        got = std_sort_desc(keys)
        assert sorted(got.tolist()) == list(range(len(keys)))
        assert np.all(np.diff(keys[got]) <= 0)


def test_short_runs_are_stable_and_distinct_keys_have_one_order():
    """Up to 16 elements it is an insertion sort (stable); distinct keys leave no choice."""
    rng = np.random.default_rng(1)
    for n in range(17):
        keys = rng.integers(0, 3, n)
        assert std_sort_desc(keys).tolist() == np.argsort(-keys, kind="stable").tolist()
    keys = rng.permutation(5000)
    assert std_sort_desc(keys).tolist() == np.argsort(-keys).tolist()
