"""Fast numpy readers for PLY, OBJ and STL meshes that return exactly what trimesh returns.

``read_mesh(path)`` gives ``(vertices float64 (V, 3), faces int64 (F, 3))``, array for array equal
to the ``vertices`` and ``faces`` of ``trimesh.load(path, force="mesh", process=False)`` (trimesh
5.2), or None for a file it does not reproduce exactly; the caller then loads that one with
trimesh. Importing trimesh costs ~0.4 s (it pulls in scipy) and its ASCII PLY parser ~0.3 s
on a 3 MB file; these readers take tens of milliseconds. No Python loop runs over vertices,
faces or lines: the text is cut into whitespace-separated tokens with byte masks, the marks of
each number (sign, point, exponent) are located from their byte positions, and the digits are
summed eight at a time as integers (SWAR), a block of lines or tokens at a time.

What trimesh does, and so what these readers reproduce:

* Numbers: np.fromstring reads every decimal to the nearest float64; PLY then casts it to the
  declared type (float: float32) and Trimesh to float64. Here a decimal m * 10**p with
  m <= 2**53 and |p| <= 22 is one IEEE operation on two exact doubles, so correctly rounded
  like strtod; up to 19 digits and |p| <= 27 the same in x87 long double, rounded once more
  to float64, which is correct unless the first rounding lands exactly half way between two
  doubles (checked). Any other number is read by np.fromstring itself.
* Polygons (``triangulate_quads``): all triangles first, then the first half (0, 1, 2) of every
  quad, then their second halves (2, 3, 0), then fans (0, i, i+1) of larger polygons. OBJ
  face lines of unequal lengths are split line by line instead, a quad into (0, 1, 2), (2, 3, 0).
* PLY: vertices as stored, in file order. Binary: every face row has the list length of the
  first one. ASCII: each line is one row, and every line is read, also those after the last
  element (a bad one there makes trimesh fail).
* OBJ: only the vertices that faces use are kept (in file order), faces renumbered; 1-based
  indices, a negative one counts from the end of the file's vertex list (not from the current
  line), 0 means the first vertex. Faces with texture (``v/vt``) or normal (``v//vn``, when the
  file has ``vn`` lines) indices split a vertex into one per distinct (v, vt, vn) and sort them
  by vertex (``trimesh.visual.texture.unmerge_faces``, reproduced step by step, so that ties
  sort the same). Several ``o``/``g`` objects are one mesh; so are faces of one ``usemtl``.
* STL: three new vertices per facet, faces 0..3F-1; a file whose size is 84 + 50 * (its face
  count) is binary, whatever its first bytes say.

None (trimesh reads the file) for anything else, among others: OBJ faces of several materials
or before the first ``usemtl`` (trimesh makes one mesh per material), face tokens of mixed
forms, lines this module does not know (``l``, ``vp``, indented ones, ``\\`` continuations),
PLY elements other than vertex and face (tristrips, edges), texture coordinates, a lone
``\\r`` in ASCII PLY, polygons of fewer than 3 corners, ``nan``/``inf``, non-UTF-8 text,
several STL solids, and every file trimesh would refuse or read only in part.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

_EXACT_MANTISSA = 2**53  # a decimal whose digits are at most this is an exact double
_EXACT_POWER = 22  # 10**22 is the largest exact power of ten in float64
_POW10 = np.array([float(10**k) for k in range(_EXACT_POWER + 1)])  # float(int): exact
_POW10_INT = np.array([10**k for k in range(17)], np.uint64)
_DIGITS = 16  # digits summed exactly per number (10**16 < 2**64); longer ones go to np.fromstring
_CHUNK = 1 << 14  # tokens read at a time
_LINES = 1 << 12  # ASCII PLY lines read at a time
_MAX_TOKEN = 40  # longer tokens are not numbers a mesh file writes; trimesh reads those files
_NUMBER_BYTES = b"0123456789.eE+- \t\r\n"  # all a numeric section may hold
_MARKS = b".+-eE"
# Digits to their values; every other byte (whitespace, once the marks are deleted) to 9, which
# keeps whatever follows a number below one unit of its last digit (see _section_numbers).
_DIGIT_VALUES = bytes(c - 48 if 48 <= c <= 57 else 9 for c in range(256))


def _long_double_powers() -> tuple[int, np.ndarray]:
    """(bits of np.longdouble beyond float64's 53, exact powers of ten 10**0..10**27 in it); 0
    bits where np.longdouble cannot hold 19-digit integers and 10**27 exactly (e.g. where it
    is float64)."""
    info = np.finfo(np.longdouble)
    one, tiny = np.longdouble(1), np.longdouble(2.0**-63)
    big = np.array([2**64 - 1], np.uint64).astype(np.longdouble)[0]
    if info.nmant < 63 or one + tiny == one or big == np.longdouble(2.0**64):
        return 0, np.zeros(0, np.longdouble)  # arithmetic or conversions are not 64 bits wide here
    powers = [np.longdouble(1)]
    for _ in range(_LONG_POWER):
        powers.append(powers[-1] * np.longdouble(10))  # exact: 5**27 < 2**63
    return info.nmant + 1 - 53, np.array(powers, np.longdouble)


_LONG_POWER = 27
_LONG_MANTISSA = 19  # digits: below 2**64
_LONG_EXTRA, _POW10_LONG = _long_double_powers()


def _holds_only(data: bytes, allowed: bytes) -> bool:
    """True when every byte of data is in allowed (bytes.translate: C speed)."""
    return not data.translate(None, allowed)


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray] | None:
    """The mesh in a .ply, .obj or .stl file as trimesh would load it, or None.

    Returns (vertices float64 (V, 3), faces int64 (F, 3)), equal to trimesh's
    ``load(path, force="mesh", process=False)``; None for another suffix, an unreadable file or
    any content these readers do not reproduce exactly (trimesh decides those).
    """
    path = Path(path)
    reader = _READERS.get(path.suffix.lower())
    if reader is None:
        return None
    try:
        data = path.read_bytes()
    except OSError:
        return None
    try:
        with warnings.catch_warnings():
            # old numpy warns instead of raising when np.fromstring stops at a bad token
            warnings.simplefilter("error", DeprecationWarning)
            return reader(data)
    except (ValueError, IndexError, TypeError, OverflowError, UnicodeDecodeError, DeprecationWarning):
        return None  # malformed: trimesh reports it (or reads it its own way)


# ---------------------------------------------------------------------------------------------
# Tokens and numbers


def _token_spans(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) byte offsets, int64 (T,) each, of the runs of bytes > 32 in buf
    (uint8 (N,)); callers make sure the only bytes <= 32 are space, tab, \\r and \\n."""
    space = np.empty(len(buf) + 2, bool)
    space[0] = space[-1] = True
    np.less_equal(buf, 32, out=space[1:-1])
    edges = np.flatnonzero(space[1:] != space[:-1])  # space to token, token to space, ... alternately
    return edges[0::2], edges[1::2]


def _ranges(first: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """int64 (sum(counts),): first[0], first[0]+1, ..., first[0]+counts[0]-1, first[1], ...,
    i.e. the concatenated ranges (used to pick each line's tokens)."""
    counts = np.asarray(counts, np.int64)
    ends = np.cumsum(counts)
    total = int(ends[-1]) if len(ends) else 0
    return np.repeat(np.asarray(first, np.int64) - (ends - counts), counts) + np.arange(total)


def _windows(buf: np.ndarray, starts: np.ndarray, width: int, pad: int = 0) -> np.ndarray:
    """uint8 (T, width): the width bytes of buf from each start (pad past its end)."""
    padded = np.concatenate((buf, np.full(width, pad, np.uint8)))
    return np.lib.stride_tricks.sliding_window_view(padded, width)[starts]


def _gather(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(uint8 (T, W) token bytes, one token per row, spaces after it; its bytes + a space per row
    as one section, uint8 (T * (W + 1),)), or None for a token longer than _MAX_TOKEN."""
    lengths = ends - starts
    width = int(lengths.max())
    if width > _MAX_TOKEN:
        return None
    mat = _windows(buf, starts, width)
    mat = np.where(np.arange(width) < lengths[:, None], mat, np.uint8(32))
    return mat, np.concatenate((mat, np.full((len(mat), 1), 32, np.uint8)), axis=1).reshape(-1)


def _digit_value(values: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """uint64 (T,): the number spelled by the `width` (8 or 16) digit values (each <= 9) of
    values (uint8) from each start, first digit most significant.

    Eight bytes at a time as one little-endian uint64 (SWAR): adjacent lanes are combined
    2, 4 and 8 digits wide; no lane ever exceeds its bits (99, 9999, 99999999).
    """
    padded = np.concatenate((values, np.zeros(16, np.uint8)))
    words = np.ndarray((len(padded) - 7,), dtype="<u8", buffer=padded, strides=(1,))  # unaligned view
    out = np.zeros(len(starts), np.uint64)
    for half in range(width // 8):
        v = words[starts + 8 * half]
        v = (v * np.uint64(10) + (v >> np.uint64(8))) & np.uint64(0x00FF00FF00FF00FF)
        v = (v * np.uint64(100) + (v >> np.uint64(16))) & np.uint64(0x0000FFFF0000FFFF)
        v = (v * np.uint64(10_000) + (v >> np.uint64(32))) & np.uint64(0xFFFFFFFF)
        out = out * np.uint64(10**8) + v
    return out


class _Marks:
    """Where the non-digits of each number token are (no per-token loop): a sign first, one
    decimal point, one exponent letter (e or E) and a sign right after it. ok is False when a
    token holds two points or letters, or a sign elsewhere."""

    def __init__(self, section: bytes, buf: np.ndarray, starts: np.ndarray):
        count = len(starts)
        self.has_dot, self.dot_at, one_dot = self._single(section, buf, starts, b".")
        self.has_exp, self.exp_at, one_exp = self._single(section, buf, starts, b"eE")
        self.ok = one_dot and one_exp
        first = buf[starts]
        self.lead_sign, self.negative = (first == 43) | (first == 45), first == 45
        self.exp_sign, self.exp_negative = np.zeros(count, bool), np.zeros(count, bool)
        n_signs = section.count(b"-") + section.count(b"+")
        if self.has_exp.any():
            after = buf[np.minimum(self.exp_at + 1, len(buf) - 1)]
            self.exp_sign = self.has_exp & ((after == 43) | (after == 45))
            self.exp_negative = self.has_exp & (after == 45)
        # every sign is a leading or an exponent one ("1-2" and "--1" are not numbers)
        self.ok &= n_signs == np.count_nonzero(self.lead_sign) + np.count_nonzero(self.exp_sign)

    @staticmethod
    def _single(section: bytes, buf: np.ndarray, starts: np.ndarray, chars: bytes):
        """(bool (T,) whether a token holds one of chars, its position int64 (T,), -1 if not,
        whether no token holds two)."""
        count = len(starts)
        has, at = np.zeros(count, bool), np.full(count, -1, np.int64)
        if not any(bytes([c]) in section for c in chars):  # memchr: integers, most exponents
            return has, at, True
        pos = np.flatnonzero((buf | np.uint8(32)) == 101 if chars == b"eE" else buf == chars[0])
        token = np.searchsorted(starts, pos, side="right") - 1
        has[token], at[token] = True, pos
        return has, at, not (np.diff(token) == 0).any()


def _section_numbers(section, starts, ends, integers=None, chosen=None) -> np.ndarray | None:
    """float64 (n,): _chunk_numbers of the tokens (those of the bool (T,) chosen, if given),
    _CHUNK at a time, so that the many temporaries stay small enough for malloc to reuse them
    (whole-file ones cost more in page faults than in arithmetic). integers: bool (T,)."""
    out = []
    for i in range(0, len(starts), _CHUNK):
        pick = slice(i, i + _CHUNK)
        s, e = starts[pick], ends[pick]
        some = None if integers is None else integers[pick]
        if chosen is not None:
            sel = chosen[pick]
            s, e, some = s[sel], e[sel], None if some is None else some[sel]
            if len(s) == 0:
                continue
        a, b = int(s[0]), int(e[-1])
        values = _chunk_numbers(section[a:b], s - a, e - a, some)
        if values is None:
            return None
        out.append(values)
    return np.concatenate(out) if out else np.zeros(0)


def _chunk_numbers(section: bytes, starts: np.ndarray, ends: np.ndarray, integers=None) -> np.ndarray | None:
    """float64 (T,): the tokens section[starts[t]:ends[t]] read as np.fromstring reads them.

    section holds only digits, ``.+-eE`` and whitespace (the caller checks), starts/ends are
    all its tokens. Each must be ``[+-]digits[.digits][(e|E)[+-]digits]`` (either digit run
    before the exponent may be empty, not both), else None. The digits of a token, marks
    deleted, are one integer x (mantissa digits then exponent digits); a value is
    ``m * 10**p`` or ``m / 10**-p``, exact when m <= 2**53 and |p| <= 22 (then one IEEE
    operation on exact doubles: the correctly rounded result, as strtod's); others are read by
    np.fromstring itself. The tokens marked in the bool (T,) integers must be ``[+-]digits`` of
    at most 16 bytes (face indices: exact, and far beyond any vertex count).
    """
    if len(starts) == 0:
        return np.zeros(0)
    lengths = ends - starts
    if int(lengths.max()) > _MAX_TOKEN or (integers is not None and (integers & (lengths > 16)).any()):
        return None
    if not any(bytes([c]) in section for c in _MARKS):  # only integers (face lines)
        return _integers(section.translate(_DIGIT_VALUES), starts, ends, lengths)
    buf = np.frombuffer(section, np.uint8)
    k = _Marks(section, buf, starts)
    mantissa_end = np.where(k.has_exp, k.exp_at, ends)
    n_mantissa = mantissa_end - starts - k.lead_sign - k.has_dot
    n_exponent = np.where(k.has_exp, ends - k.exp_at - 1 - k.exp_sign, 0)
    if not k.ok or (n_mantissa < 1).any() or (k.has_exp & (n_exponent < 1)).any():
        return None
    if (k.has_dot & k.has_exp & (k.dot_at > k.exp_at)).any():
        return None
    if integers is not None and (integers & (k.has_dot | k.has_exp)).any():
        return None
    removed = k.lead_sign.astype(np.int64) + k.has_dot + k.has_exp + k.exp_sign
    digit_start = starts - (np.cumsum(removed) - removed)  # where each token's digits start
    values = section.translate(_DIGIT_VALUES, _MARKS)
    m, read = _mantissas(values, digit_start, n_mantissa)
    power = -np.where(k.has_dot, mantissa_end - k.dot_at - 1, 0)  # minus the digits after the point
    if k.has_exp.any():
        with_exp = np.flatnonzero(k.has_exp)
        at = digit_start[with_exp] + n_mantissa[with_exp]
        e, e_read = _left_aligned(values, at, n_exponent[with_exp])
        power[with_exp] += np.where(k.exp_negative[with_exp], -1, 1) * e.astype(np.int64)
        read[with_exp] &= e_read
    out, exact = _scaled(m, power, read)
    out = np.where(k.negative, -out, out)  # "-0" is -0.0, as strtod reads it
    if not exact.all():
        out[~exact] = _fromstring_tokens(buf, starts[~exact], ends[~exact])
    return out


def _mantissas(values: bytes, starts: np.ndarray, n_digits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(uint64 (T,) the integers of n_digits digit values from each start, bool (T,) whether
    read: at most 19 digits, below 2**64)."""
    m, _ = _left_aligned(values, starts, np.minimum(n_digits, _DIGITS))
    longer = np.flatnonzero((n_digits > _DIGITS) & (n_digits <= _LONG_MANTISSA))
    if len(longer):  # 17 to 19 digits (%.17g): the first 16, then the rest
        more = n_digits[longer] - _DIGITS
        low, _ = _left_aligned(values, starts[longer] + _DIGITS, more)
        m[longer] = m[longer] * _POW10_INT[more] + low
    return m, n_digits <= _LONG_MANTISSA


def _scaled(m: np.ndarray, power: np.ndarray, read: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(float64 (T,) correctly rounded m * 10**power, bool (T,) where it is): m uint64, power
    int64, read bool (m and power valid).

    m <= 2**53 and |power| <= 22: one IEEE operation on two exact doubles. Larger m (to 19
    digits) or |power| to 27: the same in np.longdouble (x87: 64 bits, where m and 10**27 are
    exact), then rounded to float64; the two roundings give the nearest double unless the first
    lands exactly half way between two doubles, which is checked (then: not exact).
    """
    size = np.abs(power)
    exact = read & ((m == 0) | ((m <= _EXACT_MANTISSA) & (size <= _EXACT_POWER)))
    scale = _POW10[np.minimum(size, _EXACT_POWER)]
    mf = m.astype(np.float64)
    out = np.where(power >= 0, mf * scale, mf / scale)
    longer = read & ~exact & (size <= _LONG_POWER)
    if _LONG_EXTRA and longer.any():
        q = m[longer].astype(np.longdouble)
        scale = _POW10_LONG[size[longer]]
        q = np.where(power[longer] >= 0, q * scale, q / scale)
        significand = np.ldexp(np.frexp(q)[0], _LONG_EXTRA + 53)  # an integer in np.longdouble
        half_way = np.fmod(significand, np.longdouble(2**_LONG_EXTRA)) == np.longdouble(2 ** (_LONG_EXTRA - 1))
        out[longer] = q.astype(np.float64)
        exact[np.flatnonzero(longer)[~half_way]] = True
    return out, exact


def _left_aligned(values: bytes, starts: np.ndarray, n_digits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(uint64 (T,) the integer of the n_digits digit values (bytes <= 9) from each start, bool
    (T,) whether it was read: at most 16 digits).

    The digits are read left-aligned, 8 or 16 wide; what follows them (values <= 9 too) adds
    less than 10**(width - n) and the floor division drops it.
    """
    width = 8 if int(n_digits.max()) <= 8 else _DIGITS
    x = _digit_value(np.frombuffer(values, np.uint8), starts, width)
    x //= _POW10_INT[width - np.minimum(n_digits, width)]
    return x, n_digits <= width


def _integers(values: bytes, starts: np.ndarray, ends: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """float64 (T,) of unsigned integer tokens (values: the section as digit values)."""
    x, fits = _left_aligned(values, starts, lengths)
    out = x.astype(np.float64)
    exact = fits & (x <= _EXACT_MANTISSA)
    if not exact.all():  # more than 2**53: np.fromstring rounds it
        digits = np.frombuffer(values, np.uint8) + np.uint8(48)
        out[~exact] = _fromstring_tokens(np.where(digits > 57, np.uint8(32), digits), starts[~exact], ends[~exact])
    return out


def _fromstring_tokens(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """float64 (T,): np.fromstring (trimesh's reader) of the tokens buf[starts[t]:ends[t]]."""
    _, text = _gather(buf, starts, ends)
    out = np.fromstring(text.tobytes(), sep=" ")
    if len(out) != len(starts):
        raise ValueError("a token did not read as one number")
    return out


# ---------------------------------------------------------------------------------------------
# Polygons to triangles


def _fans(offsets: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """int64 (sum(counts - 2), 3): positions (o, o+i, o+i+1), i = 1..n-2, of the fan of each
    polygon that starts at position o and has n corners, polygon after polygon."""
    per = counts - 2
    base = np.repeat(offsets, per)
    i = _ranges(np.ones(len(per), np.int64), per)
    return np.stack((base, base + i, base + i + 1), axis=1)


def _triangulate(counts: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """int64 (T, 3): polygons triangulated as trimesh.geometry.triangulate_quads does.

    counts: int (P,) corners per polygon (all >= 3); corners: int64 (sum(counts),) their vertex
    indices, polygon after polygon. Order: triangles, first halves (0, 1, 2) of the quads,
    second halves (2, 3, 0), then fans (0, i, i+1) of the larger polygons.
    """
    counts = np.asarray(counts, np.int64)
    if (counts == 3).all():
        return corners.reshape(-1, 3)
    offsets = np.cumsum(counts) - counts
    tri = offsets[counts == 3, None] + np.arange(3)
    quad = offsets[counts == 4, None] + np.arange(4)
    big = counts >= 5
    parts = [tri, quad[:, [0, 1, 2]], quad[:, [2, 3, 0]], _fans(offsets[big], counts[big])]
    return corners[np.concatenate(parts)]


def _triangulate_uniform(faces: np.ndarray) -> np.ndarray:
    """int64 (T, 3) of polygons int (F, n), n >= 3, as trimesh's faces setter does."""
    faces = np.asarray(faces, np.int64)
    if faces.shape[1] == 3:
        return faces
    return _triangulate(np.full(len(faces), faces.shape[1]), faces.reshape(-1))


# ---------------------------------------------------------------------------------------------
# PLY

_PLY_TYPES = {
    "char": "i1",
    "uchar": "u1",
    "short": "i2",
    "ushort": "u2",
    "int": "i4",
    "int8": "i1",
    "int16": "i2",
    "int32": "i4",
    "int64": "i8",
    "uint": "u4",
    "uint8": "u1",
    "uint16": "u2",
    "uint32": "u4",
    "uint64": "u8",
    "float": "f4",
    "float16": "f2",
    "float32": "f4",
    "float64": "f8",
    "double": "f8",
}  # trimesh.exchange.ply._dtypes
_PLY_FORMATS = {"ascii": "<", "binary_little_endian": "<", "binary_big_endian": ">"}
_INDEX_NAMES = ("vertex_indices", "vertex_index")
_TEXCOORD_PAIRS = (("texture_u", "texture_v"), ("u", "v"), ("s", "t"))  # trimesh re-splits on these


class _Prop:
    """One PLY property: a scalar of type ``dtype``, or a list of ``dtype`` with a ``count``
    type (numpy type codes without byte order)."""

    def __init__(self, name: str, dtype: str, count: str | None = None):
        self.name, self.dtype, self.count = name, dtype, count


def _read_ply(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """PLY (ascii, binary little or big endian) with a vertex and a face element."""
    header = _ply_header(data)
    if header is None:
        return None
    fmt, elements, start = header
    if not _plain_ply(elements):
        return None
    if fmt == "ascii":
        rows = _ply_ascii_rows(data[start:], elements)
    else:
        rows = _ply_binary_rows(data, start, elements, _PLY_FORMATS[fmt])
    if rows is None:
        return None
    vertex, (counts, indices) = rows
    return vertex, _triangulate(counts, indices)


def _ply_header(data: bytes) -> tuple[str, list[tuple[str, int, list[_Prop]]], int] | None:
    """(format, [(element, count, properties)], offset of the first data byte), or None for a
    header that is not plain ``ply`` / ``format`` / ``element`` / ``property`` / ``comment``
    lines (trimesh would misread it, or read it its own quirky way)."""
    lines, pos = [], 0
    while True:
        end = data.find(b"\n", pos)
        if end < 0 or len(lines) > 10_000:
            return None
        lines.append(data[pos:end])
        pos = end + 1
        if lines[-1].strip() == b"end_header":
            break
    if lines[0].strip() != b"ply" or len(lines) < 3:
        return None
    words = [line.decode("ascii").split() for line in lines[1:-1]]  # the header is a few lines
    fmt = words[0]
    if len(fmt) != 3 or fmt[0] != "format" or fmt[1] not in _PLY_FORMATS:
        return None
    elements: list[tuple[str, int, list[_Prop]]] = []
    for w in words[1:]:
        if not w or "end_header" in w:
            return None  # trimesh stops at a comment naming end_header, fails on a blank line
        if w[0] in ("comment", "obj_info"):
            if any("texturefile" in x.lower() for x in w):
                return None
        elif w[0] == "element" and len(w) == 3:
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property" and elements and len(w) == 3 and w[1] in _PLY_TYPES:
            elements[-1][2].append(_Prop(w[2], _PLY_TYPES[w[1]]))
        elif w[0] == "property" and elements and len(w) == 5 and w[1] == "list":
            if w[2] not in _PLY_TYPES or w[3] not in _PLY_TYPES:
                return None
            elements[-1][2].append(_Prop(w[4], _PLY_TYPES[w[3]], _PLY_TYPES[w[2]]))
        else:
            return None
    return fmt[1], elements, pos


def _plain_ply(elements: list[tuple[str, int, list[_Prop]]]) -> bool:
    """Exactly a vertex element (scalars, with x, y, z, no texture coordinates) and a face
    element (one integer list named vertex_indices or vertex_index, other scalars), both
    non-empty, property names unique."""
    by_name = {name: (count, props) for name, count, props in elements}
    if len(elements) != 2 or set(by_name) != {"vertex", "face"}:
        return False
    for count, props in by_name.values():
        names = [p.name for p in props]
        if count <= 0 or len(set(names)) != len(names):
            return False
    vertex = {p.name: p for p in by_name["vertex"][1]}
    if any(p.count is not None for p in vertex.values()) or not {"x", "y", "z"} <= set(vertex):
        return False
    if any(u in vertex and v in vertex for u, v in _TEXCOORD_PAIRS):
        return False
    face = by_name["face"][1]
    lists = [p for p in face if p.count is not None]
    named = [p for p in face if p.name in _INDEX_NAMES or p.name == "texcoord"]
    return (
        len(lists) == 1
        and named == lists
        and lists[0].name in _INDEX_NAMES
        and lists[0].dtype[0] in "iu"
        and lists[0].count[0] in "iu"
    )


def _ply_ascii_rows(body: bytes, elements) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]] | None:
    """ASCII PLY data: (vertices float64 (V, 3), (corners per face int64 (F,), their vertex
    indices int64)), reading one element row per line as trimesh does, or None.

    Read _LINES lines at a time (each block tokenized and read on its own), so that the
    temporaries stay small enough for malloc to reuse them."""
    if not _holds_only(body, _NUMBER_BYTES) or (b"\r" in body and body.count(b"\r") != body.count(b"\r\n")):
        return None  # so str.splitlines (trimesh) and b"\n" cut the same lines
    newlines = np.flatnonzero(np.frombuffer(body, np.uint8) == 10)
    n_lines = sum(count for _, count, _ in elements)
    if len(newlines) < n_lines - 1:
        return None
    end = int(newlines[n_lines - 1]) if len(newlines) >= n_lines else len(body)
    rest = body[end:]
    if rest.strip():  # trimesh ignores later lines, but reads them: one that is not numbers fails
        spans = _token_spans(np.frombuffer(rest, np.uint8))
        if _section_numbers(rest, *spans) is None:
            return None
    line_starts = np.concatenate(([0], newlines[: n_lines - 1] + 1, [end]))
    out, line = {}, 0
    for name, count, props in elements:
        read = _ply_ascii_vertices if name == "vertex" else _ply_ascii_faces
        parts = []
        for first_line in range(line, line + count, _LINES):
            block = line_starts[first_line : min(first_line + _LINES, line + count) + 1]
            part = _ply_ascii_block(body[block[0] : block[-1]], block[:-1] - block[0], props, read)
            if part is None:
                return None
            parts.append(part)
        if name == "vertex":
            out[name] = np.concatenate(parts)
        else:
            out[name] = tuple(np.concatenate(p) for p in zip(*parts, strict=True))
        line += count
    return out["vertex"], out["face"]


def _ply_ascii_block(text: bytes, line_starts: np.ndarray, props, read):
    """read(values, first token of each line, tokens per line, props) of a block of lines
    (text, their starts in it)."""
    starts, ends = _token_spans(np.frombuffer(text, np.uint8))
    if len(starts) == 0:
        return None
    first = np.searchsorted(starts, line_starts)
    per_line = np.diff(np.append(first, len(starts)))
    values = _chunk_numbers(text, starts, ends)
    return None if values is None else read(values, first, per_line, props)


def _ply_ascii_vertices(values, first, per_line, props) -> np.ndarray | None:
    """float64 (V, 3) from the vertex lines (each exactly one token per property)."""
    if (per_line != len(props)).any():
        return None
    table = values[first[0] : first[0] + len(first) * len(props)].reshape(len(first), len(props))
    column = {p.name: (j, p.dtype) for j, p in enumerate(props)}
    # trimesh casts each float64 to the declared type, then (Trimesh) to float64
    return np.stack([table[:, column[c][0]].astype(column[c][1]).astype(np.float64) for c in "xyz"], axis=1)


def _ply_ascii_faces(values, first, per_line, props) -> tuple[np.ndarray, np.ndarray] | None:
    """(corners per face int64 (F,), vertex indices int64) from the face lines, each holding
    the scalar properties and one list whose length matches the line."""
    at = next(j for j, p in enumerate(props) if p.count is not None)
    index_type = props[at].dtype
    n = values[first + at]
    if (n != np.floor(n)).any() or (n < 3).any() or (per_line != len(props) + n).any():
        return None
    counts = n.astype(np.int64)
    corners = values[_ranges(first + at + 1, counts)].astype(index_type)
    return counts, np.asarray(corners, np.int64)


def _ply_binary_rows(data: bytes, start: int, elements, order: str):
    """Binary PLY data: (vertices float64 (V, 3), (corners per face int64 (F,), vertex
    indices int64)); every face has the first face's list length (trimesh reads it so), the
    data must fill the file exactly. None otherwise."""
    blocks, offset = {}, start
    for name, count, props in elements:
        fields = []
        for p in props:
            if p.count is None:
                fields.append((p.name, order + p.dtype))
                continue
            at = offset + np.dtype(fields).itemsize if fields else offset
            if at + np.dtype(p.count).itemsize > len(data):
                return None
            n = int(np.frombuffer(data, order + p.count, 1, at)[0])
            if n < 3:
                return None
            fields.append((p.name, [("f0", order + p.count), ("f1", order + p.dtype, (n,))]))
        dtype = np.dtype(fields)
        blocks[name] = (offset, dtype, count)
        offset += count * dtype.itemsize
    if offset != len(data):
        return None  # trimesh: "PLY is unexpected length!"
    arrays = {name: np.frombuffer(data, dtype, count, at) for name, (at, dtype, count) in blocks.items()}
    vertex = np.stack([arrays["vertex"][c].astype(np.float64) for c in "xyz"], axis=1)
    index = next(p.name for name, _, props in elements if name == "face" for p in props if p.count is not None)
    faces = np.asarray(arrays["face"][index]["f1"], np.int64)
    return vertex, (np.full(len(faces), faces.shape[1]), faces.reshape(-1))


# ---------------------------------------------------------------------------------------------
# OBJ

# Line kinds, by the line's first bytes.
_LINE_OTHER, _LINE_V, _LINE_VT, _LINE_VN, _LINE_F, _LINE_SKIP, _LINE_USEMTL = range(7)
# trimesh finds lines by "\nv ", "\nvt ", "\nf ", "\nusemtl " ...: a word and one space.
_OBJ_KEYS = {
    b"v ": _LINE_V,
    b"vt ": _LINE_VT,
    b"vn ": _LINE_VN,
    b"f ": _LINE_F,
    b"usemtl ": _LINE_USEMTL,
    **dict.fromkeys((b"o ", b"g ", b"s ", b"o\n", b"g\n", b"s\n", b"mtllib "), _LINE_SKIP),
}


_KEY_V, _KEY_F = (int.from_bytes(k, "little") for k in (b"v ", b"f "))


def _read_obj(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Wavefront OBJ with v (vt, vn) and f lines of one material."""
    raw = _obj_text(data)
    if raw is None:
        return None
    buf = np.frombuffer(raw, np.uint8)
    starts, ends = _token_spans(buf)
    lines = _ObjLines(raw, buf, starts)
    if not lines.ok or not _one_material(raw, lines):
        return None
    tables = _obj_tables(raw, buf, starts, ends, lines)
    if tables is None:
        return None
    v, has_normals, index = tables
    faces = _obj_faces(raw, buf, starts, ends, lines, index)
    if faces is None:
        return None
    return _obj_mesh(v, faces, has_normals)


def _obj_text(data: bytes) -> bytes | None:
    """The file as trimesh.exchange.obj.load_obj reads it (stripped, \\r\\n as \\n, a \\n at
    both ends), or None for a \\ line continuation (trimesh joins the lines).

    Control bytes may stay: they split tokens here, and a numeric line holding one is refused
    later (the numeric sections hold only digits, marks, space and tab); elsewhere (comments,
    names) trimesh ignores them too."""
    if data.isascii():  # the same as the str steps, bytes.strip a subset of str.strip
        first, last = _stripped_span(data)
        if b"\r" in data:
            raw = b"\n" + data[first:last].replace(b"\r\n", b"\n") + b"\n"
        else:
            raw = b"".join((b"\n", memoryview(data)[first:last], b"\n"))  # one copy
    else:
        text = data.decode("utf-8")  # trimesh would guess another encoding
        raw = "\n{}\n".format(text.strip().replace("\r\n", "\n")).encode("utf-8")
    if b"\\" in raw and b"\\\n" in raw:
        return None
    return raw


def _stripped_span(data: bytes) -> tuple[int, int]:
    """(first, last): data[first:last] is data.strip(), found without copying the middle."""
    head, tail = data[:4096], data[-4096:]
    first = len(head) - len(head.lstrip()) if head.strip() else len(data) - len(data.lstrip())
    last = len(data) - len(tail) + len(tail.rstrip()) if tail.strip() else len(data.rstrip())
    return first, max(first, last)


class _ObjLines:
    """Every line of OBJ text (which starts and ends with \\n): its kind, byte span and token
    span; ok is False when a non-empty line is of a kind this reader does not know (indented
    lines included)."""

    def __init__(self, raw: bytes, buf: np.ndarray, starts: np.ndarray):
        newlines = np.flatnonzero(buf == 10)
        self.start, self.end = newlines[:-1] + 1, newlines[1:]
        self.first = np.searchsorted(starts, self.start)  # index of the line's first token
        self.count = np.diff(np.append(self.first, len(starts)))  # lines are contiguous
        words = _words(raw, self.start)
        self.kind = np.full(len(self.start), _LINE_OTHER, np.int8)
        two = words & np.uint64(0xFFFF)
        self.kind[two == _KEY_V] = _LINE_V
        self.kind[two == _KEY_F] = _LINE_F
        used = self.count > 0  # blank lines and whitespace-only ones mean nothing to trimesh
        rest = np.flatnonzero(used & (self.kind == _LINE_OTHER))  # few lines: comments, groups
        for key, kind in _OBJ_KEYS.items():
            hit = (words[rest] & np.uint64((1 << 8 * len(key)) - 1)) == int.from_bytes(key, "little")
            self.kind[rest[hit]] = kind
        self.kind[rest[(words[rest] & np.uint64(0xFF)) == ord("#")]] = _LINE_SKIP
        keyed = (self.kind != _LINE_SKIP) & (self.kind != _LINE_OTHER)
        self.ok = not (used & (self.kind == _LINE_OTHER)).any() and not (keyed & (self.count < 2)).any()

    def of(self, kind: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(byte start, byte end, first token, token count) of the lines of one kind."""
        pick = self.kind == kind
        return self.start[pick], self.end[pick], self.first[pick], self.count[pick]


def _words(raw: bytes, at: np.ndarray) -> np.ndarray:
    """uint64 (n,): the 8 bytes of raw from each position (little-endian; zeros past the end)."""
    out = np.zeros(len(at), np.uint64)
    inside = at <= len(raw) - 8
    if len(raw) >= 8:
        out[inside] = np.ndarray((len(raw) - 7,), dtype="<u8", buffer=raw, strides=(1,))[at[inside]]
    tail = raw[-8:] + bytes(8)  # the last few positions, padded
    late = at[~inside] - max(len(raw) - 8, 0)
    out[~inside] = np.ndarray((9,), dtype="<u8", buffer=tail, strides=(1,))[late]
    return out


def _one_material(raw: bytes, lines: _ObjLines) -> bool:
    """True when trimesh keeps the faces in one mesh: no ``usemtl``, or every ``usemtl`` line
    names the same material, one precedes the first face, and "usemtl " occurs nowhere else
    (trimesh splits the face text at each occurrence)."""
    start, end, _, _ = lines.of(_LINE_USEMTL)
    if raw.count(b"usemtl ") != len(start):
        return False
    if len(start) == 0:
        return True
    faces = lines.of(_LINE_F)[0]
    if len(start) > 64 or (len(faces) and faces[0] < start[0]):
        return False
    names = {raw[a + len(b"usemtl") : e].strip() for a, e in zip(start, end, strict=True)}  # <= 64 lines
    return len(names) == 1


def _blanked(raw: bytes, starts: np.ndarray, lines: _ObjLines, chosen: np.ndarray) -> bytearray:
    """raw with all but the values of the chosen lines (bool (L,)) replaced by spaces: their
    keywords (v, vt, vn, f: one or two bytes), every other non-empty line."""
    out = bytearray(raw)
    view = np.frombuffer(out, np.uint8)
    keyword = starts[lines.first[chosen]]
    view[keyword] = 32
    two = (lines.kind[chosen] == _LINE_VT) | (lines.kind[chosen] == _LINE_VN)
    view[keyword[two] + 1] = 32
    other = np.flatnonzero(~chosen & (lines.count > 0))  # comments, groups: few
    view[_ranges(lines.start[other], lines.end[other] - lines.start[other])] = 32
    return out


def _obj_tables(raw: bytes, buf, starts, ends, lines: _ObjLines):
    """(the v lines' x, y, z float64 (V, 3), whether there are vn lines, the f lines' indices
    from _obj_index_columns or None if the file holds a slash), or None when v, vt or vn lines hold
    unequal value counts (trimesh then guesses), too few, or a non-decimal, or a face index
    is not an integer.

    All these values are read together: the other lines blanked, one numeric section. Faces
    with slashes are read apart (_obj_slashed_indices).
    """
    faces = lines.kind == _LINE_F
    plain = b"/" not in raw
    numeric = np.isin(lines.kind, (_LINE_V, _LINE_VT, _LINE_VN) + ((_LINE_F,) if plain else ()))
    kind, count = lines.kind[numeric], lines.count[numeric] - 1
    if not (kind == _LINE_V).any() or not faces.any() or (lines.count[faces] < 4).any():
        return None  # no vertices, no faces, or a face of fewer than 3 corners
    section = _blanked(raw, starts, lines, numeric)
    if not _holds_only(section, _NUMBER_BYTES):
        return None
    chosen = np.repeat(numeric, lines.count)  # the tokens of those lines (lines cover all tokens)
    chosen[lines.first[numeric]] = False  # but their keywords
    in_face = np.repeat(faces & numeric, lines.count)
    values = _section_numbers(section, starts, ends, in_face, chosen)
    if values is None:
        return None
    in_face = in_face[chosen]
    offset = np.cumsum(count) - count  # each line's first value
    seen = {}
    for k, widths in ((_LINE_V, range(3, _MAX_TOKEN)), (_LINE_VT, (2, 3)), (_LINE_VN, (3,))):
        n = count[kind == k]
        if len(n) and ((n != n[0]).any() or n[0] not in widths):
            return None
        seen[k] = len(n) > 0
        if k == _LINE_V:
            v = values[_ranges(offset[kind == k], n)].reshape(len(n), n[0])[:, :3]
    index = _obj_index_columns(values[in_face], 1) if plain else None
    return v, seen[_LINE_VN], index


def _obj_faces(raw: bytes, buf, starts, ends, lines_all: _ObjLines, index):
    """The f lines as (polygons int64 (F, n) or triangles (T, 3) from mixed lines, texture
    indices like it or None, normal indices like it or None), 0-based as trimesh makes them
    (only positive ones shifted), or None. index: their indices if already read.

    All face tokens must share one form (v, v/vt, v//vn or v/vt/vn). Lines of equal length stay
    polygons (trimesh's vectorized path); mixed lengths are triangulated line by line.
    """
    _, _, first, count = lines_all.of(_LINE_F)
    if index is None:
        tokens = _ranges(first + 1, count - 1)
        if not _holds_only(_blanked(raw, starts, lines_all, lines_all.kind == _LINE_F), b"0123456789+-/ \t\n"):
            return None
        index = _obj_slashed_indices(raw, buf, starts[tokens], ends[tokens])
        if index is None:
            return None
    index, columns = index
    sides = [None if c is None else index[:, c] for c in columns]
    n = count - 1
    if (n == n[0]).all():
        return tuple(None if a is None else a.reshape(len(n), n[0]) for a in (index[:, 0], *sides))
    corners = _obj_line_triangles(n)
    return tuple(None if a is None else a[corners] for a in (index[:, 0], *sides))


def _obj_index_columns(values: np.ndarray, per_token: int):
    """(int64 (T, per_token) face indices, 0-based as trimesh makes them, (texture column or
    None, normal column or None)) from their float64 values."""
    index = values.astype(np.int64).reshape(-1, per_token)
    index[index > 0] -= 1  # 1-based; negative ones stay (numpy then counts them from the end)
    return index, {1: (None, None), 2: (1, None), 3: (1, 2)}[per_token]


def _obj_slashed_indices(raw: bytes, buf, starts, ends):
    """_obj_index_columns of the numbers in face tokens v/vt, v//vn or v/vt/vn (starts, ends:
    int64 (T,) their spans in buf), all of the form of the first (each token's slashes counted
    in its own row of a gathered copy), or None."""
    first = raw[starts[0] : ends[0]]
    parts = first.split(b"/")
    double = b"//" in first
    if len(parts) > 3 or not parts[0] or not parts[-1] or (double and len(parts) != 3):
        return None
    gathered = _gather(buf, starts, ends)
    if gathered is None:
        return None
    mat, section = gathered
    row = mat.shape[1] + 1
    text = section.tobytes()
    if b" /" in text or b"/ " in text or b"///" in text or (b"//" in text) != double:
        return None  # a token that starts or ends with a slash, or of another form

    def per_row(pos: np.ndarray) -> np.ndarray:
        return np.bincount(pos // row, minlength=len(mat))

    if (per_row(np.flatnonzero(section == 47)) != len(parts) - 1).any():
        return None
    if double and (per_row(np.flatnonzero((section[:-1] == 47) & (section[1:] == 47))) != 1).any():
        return None
    numbers = text.replace(b"/", b" ")
    n_starts, n_ends = _token_spans(np.frombuffer(numbers, np.uint8))
    per_token = len(parts) - double
    if (per_row(n_starts) != per_token).any():
        return None
    values = _section_numbers(numbers, n_starts, n_ends, integers=np.ones(len(n_starts), bool))
    if values is None:
        return None
    index, columns = _obj_index_columns(values, per_token)
    return index, ((None, 1) if double else columns)  # v//vn: the second number is the normal


def _obj_line_triangles(n: np.ndarray) -> np.ndarray:
    """int64 (T, 3): token positions of the triangles of face lines with n tokens each, line by
    line as trimesh's _parse_faces_fallback splits them: (0, 1, 2), a quad also (2, 3, 0), a
    larger polygon the fan (0, i, i+1)."""
    offsets = np.cumsum(n) - n
    tri = _fans(offsets, n)
    quads_second = np.flatnonzero(np.repeat(n == 4, n - 2) & (tri[:, 1] - tri[:, 0] == 2))
    tri[quads_second] = tri[quads_second][:, [1, 2, 0]]  # (0, 2, 3) -> (2, 3, 0)
    return tri


def _obj_mesh(v: np.ndarray, faces, has_normals: bool) -> tuple[np.ndarray, np.ndarray]:
    """(vertices float64 (V', 3), faces int64 (T, 3)) as trimesh builds them from the file's
    vertices v (V, 3) and (faces, texture, normal indices) (load_obj's two branches)."""
    f, tex, norm = faces
    if tex is not None:
        split = _unmerge(f, tex) if norm is None else _unmerge(f, tex, norm)
    elif has_normals and norm is not None:
        split = _unmerge(f, norm)
    else:
        used = np.zeros(len(v), dtype=bool)
        used[f] = True  # negative indices count from the end (numpy), out of range: IndexError
        inverse = np.zeros(len(v), dtype=np.int64)
        inverse[used] = np.arange(used.sum())
        split = inverse[f], used
    new_faces, keep = split
    return v[keep], _triangulate_uniform(new_faces)


def _unmerge(faces: np.ndarray, *others: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(new faces int64 like faces, vertex of each new vertex int64 (V',)): one new vertex per
    distinct (vertex, texture, normal) index tuple, ordered by vertex; step for step
    trimesh.visual.texture.unmerge_faces, so that ties sort the same."""
    stack = np.column_stack([faces.reshape(-1)] + [a.reshape(-1) for a in others])
    _, unique, inverse = np.unique(_hashable_rows(stack), return_index=True, return_inverse=True)
    pairs = stack[unique]
    order = pairs[:, 0].argsort()
    pairs = pairs[order]
    remap = np.zeros(len(order), dtype=np.int64)
    remap[order] = np.arange(len(order))
    return remap[inverse].reshape((-1, faces.shape[1])), pairs[:, 0]


def _hashable_rows(data: np.ndarray) -> np.ndarray:
    """One sortable value per row of int64 (n, d), d <= 4 here: trimesh.grouping.hashable_rows
    (rows bit-packed into uint64 when they fit, else viewed as raw bytes)."""
    precision = 64 // data.shape[1]
    threshold = 2 ** (precision - 1) - 1
    if data.max() < threshold and data.min() > -threshold:
        hashable = np.zeros(len(data), dtype=np.uint64)
        bitbang = (data.T + (threshold + 1)).astype(np.uint64)
        for offset, column in enumerate(bitbang):  # one step per column (d <= 3)
            np.bitwise_xor(hashable, column << (offset * precision), out=hashable)
        return hashable
    dtype = np.dtype((np.void, data.dtype.itemsize * data.shape[1]))
    return np.ascontiguousarray(data).view(dtype).reshape(-1)


# ---------------------------------------------------------------------------------------------
# STL

_STL_DTYPE = np.dtype([("normals", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attributes", "<u2")])


def _read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Binary STL (when the size matches the header's face count, as trimesh decides) or an
    ASCII STL of one solid."""
    if len(data) >= 84:
        n = int.from_bytes(data[80:84], "little")
        if len(data) - 84 == n * _STL_DTYPE.itemsize:
            if n == 0:
                return None
            blob = np.frombuffer(data, _STL_DTYPE, n, 84)
            return blob["vertices"].reshape(-1, 3).astype(np.float64), np.arange(3 * n, dtype=np.int64).reshape(-1, 3)
    return _read_stl_ascii(data)


def _read_stl_ascii(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """ASCII STL as trimesh's load_stl_ascii reads it: the numbers after each "vertex" to the
    end of its line, in the lowercased text between "solid" and "endsolid"."""
    text = data.decode("utf-8").strip()
    if not text.isascii():
        return None
    low = text.lower()
    start, end = low.find("solid"), low.find("endsolid")
    if start < 0 or end < start:
        return None
    after = end + len("endsolid")
    if low.find("solid", after) >= 0 and low.find("endsolid", after) >= 0:
        return None  # a second solid: trimesh makes a scene of them
    buf = np.frombuffer(low[start:end].encode("ascii"), np.uint8)
    word = np.frombuffer(b"vertex", np.uint8)
    cand = np.flatnonzero(buf[: max(len(buf) - 5, 0)] == word[0])
    hits = cand[(buf[cand[:, None] + np.arange(1, 6)] == word[1:]).all(1)] if len(cand) else cand
    newlines = np.flatnonzero(buf == 10)
    at = np.searchsorted(newlines, hits + 6)
    if len(hits) == 0 or at[-1] >= len(newlines):
        return None
    line_end = newlines[at]
    if (line_end[:-1] >= hits[1:]).any():
        return None  # two "vertex" on one line: trimesh's split would cut it
    # bytes from after each "vertex" up to and including its newline
    mark = np.zeros(len(buf) + 1, np.int64)
    np.add.at(mark, hits + 6, 1)
    np.add.at(mark, line_end + 1, -1)
    picked = buf[np.cumsum(mark[:-1]) > 0]
    section = picked.tobytes()
    if not _holds_only(section, _NUMBER_BYTES):
        return None
    starts, ends = _token_spans(picked)
    values = _section_numbers(section, starts, ends)
    if values is None or len(values) == 0 or len(values) % 9:
        return None
    vertices = values.reshape(-1, 3)
    return vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)


_READERS = {".ply": _read_ply, ".obj": _read_obj, ".stl": _read_stl}
