"""The numpy PLY/OBJ/STL readers (tsvdag.mesh_readers) against trimesh, array for array.

load_mesh must return exactly what it returned when trimesh read every file: the same float32
vertices (bit for bit) and the same faces in the same order. Each case writes a file, reads it
with the fast reader (asserting that it took the file, or that it declined one it must leave to
trimesh) and with trimesh as load_mesh used to, and compares.
"""

import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tsvdag import mesh_readers
from tsvdag.errors import TsvdagInputError
from tsvdag.mesh_readers import read_mesh
from tsvdag.meshio import check_mesh, load_mesh

SHARED = Path("/work/shared/data/meshes")
HYPOTHESIS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def trimesh_arrays(path) -> tuple[np.ndarray, np.ndarray]:
    """float64 vertices and int64 faces as load_mesh read them through trimesh."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loaded = trimesh.load(str(path), force="mesh", process=False)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    return vertices, faces


def assert_same(path, fast: bool = True) -> None:
    """The fast reader takes the file (fast) or declines it, and load_mesh equals trimesh's."""
    ours = read_mesh(path)
    expected_v, expected_f = trimesh_arrays(path)
    if not fast:
        assert ours is None, f"{path} should be left to trimesh"
    else:
        assert ours is not None, f"{path} fell back to trimesh"
        v, f = ours
        assert v.dtype == np.float64 and f.dtype == np.int64
        assert v.shape == expected_v.shape and f.shape == expected_f.shape
        assert v.tobytes() == expected_v.tobytes(), "vertices differ (float64 bits)"
        np.testing.assert_array_equal(f, expected_f)
    try:
        want_v, want_f = check_mesh(expected_v, expected_f, str(path))
    except TsvdagInputError as e:  # a degenerate random mesh: the same error as before
        with pytest.raises(TsvdagInputError) as got:
            load_mesh(path)
        assert str(got.value) == str(e)
        return
    v32, f64 = load_mesh(path)
    assert v32.dtype == want_v.dtype == np.float32 and f64.dtype == want_f.dtype == np.int64
    assert v32.tobytes() == want_v.tobytes(), "float32 vertices differ"
    np.testing.assert_array_equal(f64, want_f)


def write(tmp_path, name: str, data) -> Path:
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


# --- (1) the shared real-world meshes -----------------------------------------------------------

SHARED_FILES = (
    sorted(p.name for p in SHARED.glob("*") if p.suffix in (".ply", ".obj", ".stl")) if SHARED.is_dir() else []
)


@pytest.mark.parametrize("name", SHARED_FILES or ["(none)"])
def test_shared_meshes_take_the_fast_path(name):
    if not SHARED_FILES:
        pytest.skip(f"{SHARED} is not here")
    assert_same(SHARED / name)


def test_bunny_loads_without_trimesh_or_scipy():
    bunny = SHARED / "stanford_bunny_zipper.ply"
    if not bunny.is_file():
        pytest.skip(f"{bunny} is not here")
    code = (
        "import sys; from tsvdag.meshio import load_mesh; v, f = load_mesh(sys.argv[1]); "
        "print(len(v), len(f), 'trimesh' in sys.modules, 'scipy' in sys.modules)"
    )
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    out = subprocess.run([sys.executable, "-c", code, str(bunny)], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["35947", "69451", "False", "False"]


# --- (2) every format variant, written small -----------------------------------------------------

PLY_HEAD = "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 5\n"
PLY_VERTS = [(0.1, -0.0, 1e-3), (1.5, 0.0, 2.25), (-0.3333333333333333, 1, 0.7), (4, 5, 6.000001), (0.5, 0.5, 0.5)]


def ply_ascii(faces: list[list[int]], count_type="uchar", extra_face="", newline="\n") -> str:
    lines = [
        "ply",
        "format ascii 1.0",
        "comment zipper-like: extra vertex properties",
        "element vertex 5",
        "property float x",
        "property float y",
        "property double z",
        "property float confidence",
        "property uchar red",
        f"element face {len(faces)}",
        f"property list {count_type} int vertex_indices",
        *([f"property {extra_face} flags"] if extra_face else []),
        "end_header",
    ]
    numbers = [f"{x:.17g} {'-0' if y == 0 else y} {z!r} 0.5 {i} " for i, (x, y, z) in enumerate(PLY_VERTS)]
    rows = [" ".join(map(str, [len(f), *f, *([7] if extra_face else [])])) for f in faces]
    return newline.join(lines + numbers + rows) + newline


@pytest.mark.parametrize("count_type", ["uchar", "int", "uint8", "ushort"])
@pytest.mark.parametrize(
    "faces",
    [
        [[0, 1, 2], [1, 2, 3], [2, 3, 4]],
        [[0, 1, 2, 3], [1, 2, 3, 4]],  # quads: all first halves, then all second halves
        [[0, 1, 2, 3], [0, 1, 2], [0, 1, 2, 3, 4]],  # mixed: triangles, quads, then fans
    ],
)
def test_ply_ascii(tmp_path, faces, count_type):
    assert_same(write(tmp_path, "a.ply", ply_ascii(faces, count_type)))


def test_ply_ascii_crlf_face_properties_and_element_order(tmp_path):
    assert_same(write(tmp_path, "a.ply", ply_ascii([[0, 1, 2], [2, 3, 4]], extra_face="int", newline="\r\n")))
    face_first = (
        "ply\nformat ascii 1.0\nelement face 2\nproperty list int int vertex_index\nelement vertex 4\n"
        "property float x\nproperty float y\nproperty float z\nend_header\n3 0 1 2\n3 1 2 3\n"
        "0 0 0\n1 0 0\n0 1 0\n.5 .5 1.\n9 9 9\n"  # a line after the last element: ignored
    )
    assert_same(write(tmp_path, "b.ply", face_first))


def ply_binary(order: str, faces: np.ndarray, count=("uchar", "u1"), index=("int", "i4")) -> bytes:
    fmt = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    vertex = np.zeros(5, [("x", order + "f4"), ("y", order + "f4"), ("z", order + "f8"), ("intensity", order + "f4")])
    vertex["x"], vertex["y"], vertex["z"] = np.array(PLY_VERTS).T
    vertex["intensity"] = 0.25
    n = faces.shape[1]
    face = np.zeros(len(faces), [("n", order + count[1]), ("i", order + index[1], (n,)), ("red", "u1")])
    face["n"], face["i"] = n, faces
    head = (
        f"ply\nformat {fmt} 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty double z\n"
        f"property float intensity\nelement face {len(faces)}\nproperty list {count[0]} {index[0]} vertex_indices\n"
        "property uchar red\nend_header\n"
    )
    return head.encode() + vertex.tobytes() + face.tobytes()


@pytest.mark.parametrize("order", ["<", ">"])
@pytest.mark.parametrize("count", [("uchar", "u1"), ("int", "i4")])
@pytest.mark.parametrize("faces", [np.array([[0, 1, 2], [2, 3, 4]]), np.array([[0, 1, 2, 3], [1, 2, 3, 4]])])
def test_ply_binary(tmp_path, order, count, faces):
    assert_same(write(tmp_path, "b.ply", ply_binary(order, faces, count, ("uint", "u4"))))


OBJ_VERTS = "v 0.1 -0.0 1e-3\nv 1.5 0 2.25\nv -0.33333333333333331 1 0.7\nv 4 5 6.000001\nv 0.5 0.5 0.5\nv 9 9 9\n"


@pytest.mark.parametrize(
    "faces",
    [
        "f 1 2 3\nf 3 4 5\n",  # vertex 6 is unused: trimesh drops it
        "f 1/1 2/2 3/1\nf 3/2 4/1 5/1\n",  # v/vt: vertices split per (v, vt)
        "f 1//1 2//1 3//2\nf 3//2 4//1 5//1\n",  # v//vn: split per (v, vn), as there are vn lines
        "f 1/1/1 2/2/1 3/1/2\nf 3/2/2 4/1/1 5/1/1\n",
        "f -6 -5 -4\nf -4 -3 -2\n",  # negative indices count from the end of the file's vertices
        "f 1 2 3 4\nf 2 3 4 5\n",  # quads, equal lines: all first halves, then the second halves
        "f 1 2 3 4\nf 2 3 4\nf 1 2 3 4 5\n",  # mixed lines: split line by line
        "f 1/1 2/2 3/1 4/2\nf 1/2 3/1 5/2\n",
    ],
)
def test_obj(tmp_path, faces):
    text = "# exported by hand\nmtllib none.mtl\no thing\n\n" + OBJ_VERTS + "vt 0 0\nvt 1 1\nvn 0 0 1\nvn 1 0 0\n"
    assert_same(write(tmp_path, "a.obj", text + "g part\nusemtl only\ns 1\n" + faces))
    assert_same(write(tmp_path, "b.obj", (text + "\n# between\n" + faces).replace("\n", "\r\n")))


def test_obj_without_normals_and_with_extra_columns(tmp_path):
    colours = OBJ_VERTS.replace("\n", " 0.2 0.4 0.6\n")  # vertex colours after x y z
    assert_same(write(tmp_path, "a.obj", colours + "f 1//1 2//1 3//1\nf 1//1 4//1 5//1\n"))  # v//vn, no vn lines
    assert_same(write(tmp_path, "c.obj", colours + "f 0 4 5\n"))  # 0 stays 0: the first vertex
    assert_same(write(tmp_path, "b.obj", OBJ_VERTS.replace("\n", " 1\n") + "f 1 2 3\n"))  # v x y z w


def stl_ascii(triangles: np.ndarray, name="part") -> str:
    facets = "".join(
        "  facet normal 0 0 1\n    outer loop\n"
        + "".join(f"      vertex {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n" for p in t)
        + "    endloop\n  endfacet\n"
        for t in triangles
    )
    return f"solid {name}\n{facets}endsolid {name}\n"


def stl_binary(triangles: np.ndarray) -> bytes:
    data = np.zeros(len(triangles), [("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    data["v"] = triangles
    return b"solid but binary".ljust(80) + np.uint32(len(triangles)).tobytes() + data.tobytes()


TRIANGLES = np.array([PLY_VERTS[:3], PLY_VERTS[2:], PLY_VERTS[1:4]], np.float64)


def test_stl(tmp_path):
    assert_same(write(tmp_path, "a.stl", stl_ascii(TRIANGLES)))
    assert_same(write(tmp_path, "b.stl", stl_ascii(TRIANGLES, "").upper().replace("\n", "\r\n")))
    assert_same(write(tmp_path, "c.stl", stl_binary(TRIANGLES.astype(np.float32))))


def test_blocks_and_chunks_join_seamlessly(tmp_path, monkeypatch):
    """Large files are read some lines (PLY) or tokens at a time; tiny blocks cut everywhere."""
    monkeypatch.setattr(mesh_readers, "_CHUNK", 2)
    monkeypatch.setattr(mesh_readers, "_LINES", 3)
    assert_same(write(tmp_path, "a.ply", ply_ascii([[0, 1, 2, 3], [0, 1, 2], [0, 1, 2, 3, 4], [4, 3, 2]])))
    text = OBJ_VERTS + "vt 0 0\nvt 1 1\nvn 0 0 1\n# c\n"
    assert_same(write(tmp_path, "a.obj", text + "f 1 2 3 4\nf -1 -2 -3\nf 1 2 3 4 5\n"))
    assert_same(write(tmp_path, "b.obj", text + "f 1/1/1 2/2/1 3/1/1\nf 3/2/1 4/1/1 5/1/1\n"))
    assert_same(write(tmp_path, "a.stl", stl_ascii(TRIANGLES)))


# Random meshes in every format, numbers written every way a file may write them.

NUMBER_STYLES = ["%.6f", "%.9g", "%.17g", "%e", "%.3E", "%r", "%.1f", "%.20f", "%.0f"]


@st.composite
def meshes(draw):
    n = draw(st.integers(3, 12))
    coordinate = st.one_of(st.floats(-1e3, 1e3, allow_nan=False), st.sampled_from([0.0, -0.0, 1e-7, 123456789.0]))
    vertices = np.array(draw(st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=n, max_size=n)))
    corners = st.lists(st.integers(0, n - 1), min_size=3, max_size=draw(st.sampled_from([3, 4, 6])))
    faces = draw(st.lists(corners, min_size=1, max_size=10))
    style = draw(st.sampled_from(NUMBER_STYLES))
    return vertices, faces, style


def fmt(style: str, x: float) -> str:
    text = style % float(x)  # a Python float: repr(np.float64) is "np.float64(...)"
    return text.replace("0.", ".", 1) if style == "%.6f" and text.startswith("0.") else text


@HYPOTHESIS
@given(mesh=meshes(), newline=st.sampled_from(["\n", "\r\n"]))
def test_random_ply_ascii(tmp_path, mesh, newline):
    vertices, faces, style = mesh
    head = f"ply\nformat ascii 1.0\nelement vertex {len(vertices)}\n"
    head += "property double x\nproperty float y\nproperty float z\n"
    head += f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    rows = [" ".join(fmt(style, c) for c in v) for v in vertices] + [" ".join(map(str, [len(f), *f])) for f in faces]
    assert_same(write(tmp_path, "r.ply", (head + "\n".join(rows) + "\n").replace("\n", newline)))


@HYPOTHESIS
@given(mesh=meshes(), order=st.sampled_from("<>"))
def test_random_ply_binary(tmp_path, mesh, order):
    vertices, faces, _ = mesh
    n = len(faces[0])
    faces = np.array([(f * 3)[:n] for f in faces])  # binary PLY: one list length (the first face's)
    fmt_name = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    head = f"ply\nformat {fmt_name} 1.0\nelement vertex {len(vertices)}\nproperty float x\nproperty float y\n"
    head += f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    face = np.zeros(len(faces), [("n", "u1"), ("i", order + "i4", (n,))])
    face["n"], face["i"] = n, faces
    data = head.encode() + vertices.astype(order + "f4").tobytes() + face.tobytes()
    assert_same(write(tmp_path, "r.ply", data))


@HYPOTHESIS
@given(mesh=meshes(), form=st.sampled_from(["{v}", "{v}/{t}", "{v}//{n}", "{v}/{t}/{n}"]), negative=st.booleans())
def test_random_obj(tmp_path, mesh, form, negative):
    vertices, faces, style = mesh
    lines = ["v " + " ".join(fmt(style, c) for c in v) for v in vertices] + ["vt 0 1", "vt 1 0", "vn 0 0 1"]
    for k, f in enumerate(faces):
        tokens = [form.format(v=i - len(vertices) if negative else i + 1, t=1 + (i + k) % 2, n=1) for i in f]
        lines.append("f " + " ".join(tokens))
    assert_same(write(tmp_path, "r.obj", "\n".join(lines) + "\n"))


@HYPOTHESIS
@given(mesh=meshes(), binary=st.booleans())
def test_random_stl(tmp_path, mesh, binary):
    vertices, faces, style = mesh
    triangles = vertices[np.array([f[:3] for f in faces])]
    if binary:
        data = stl_binary(triangles.astype(np.float32))
    else:
        facets = "".join(
            "facet normal 0 0 0\nouter loop\n"
            + "".join("vertex " + " ".join(fmt(style, c) for c in p) + "\n" for p in t)
            + "endloop\nendfacet\n"
            for t in triangles
        )
        data = "solid r\n" + facets + "endsolid r\n"
    assert_same(write(tmp_path, "r.stl", data))


DECIMAL = st.from_regex(r"\A[+-]?([0-9]{1,16}(\.[0-9]{0,16})?|\.[0-9]{1,16})([eE][+-]?[0-9]{1,3})?\Z")
DECIMAL_RE = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


@settings(max_examples=300, deadline=None)
@given(tokens=st.lists(st.one_of(DECIMAL, st.text("0123456789.eE+-", min_size=1, max_size=8)), min_size=1, max_size=20))
def test_numbers_read_as_np_fromstring(tokens):
    """Every plain decimal reads to np.fromstring's double (trimesh's reader), bit for bit; any
    other token makes the whole section decline."""
    section = " ".join(tokens).encode()
    starts, ends = mesh_readers._token_spans(np.frombuffer(section, np.uint8))
    ours = mesh_readers._section_numbers(section, starts, ends)
    plain = all(DECIMAL_RE.fullmatch(t) for t in tokens)
    if plain:
        assert ours is not None
    if ours is not None:
        theirs = np.array([np.fromstring(t, sep=" ")[0] for t in tokens])
        assert ours.tobytes() == theirs.tobytes()


LONG = st.builds(
    lambda digits, point, exponent, sign: sign + (digits[:point] + "." + digits[point:]) + exponent,
    st.integers(10**15, 10**20).map(str),
    st.integers(0, 21),
    st.sampled_from(["", "e-5", "e+3", "E-27", "e25", "e-30"]),
    st.sampled_from(["", "-"]),
)
HALF_WAY = ["9007199254740993", "18014398509481986", "1.8014398509481986e16", "9007199254740993e-5", "3602879701896397"]


@settings(max_examples=200, deadline=None)
@given(tokens=st.lists(LONG, min_size=1, max_size=30))
def test_long_decimals_and_half_way_cases(tokens):
    """17 to 20 digits (%.17g files) and exact half-way points between doubles (round to even)."""
    section = " ".join(tokens + HALF_WAY).encode()
    starts, ends = mesh_readers._token_spans(np.frombuffer(section, np.uint8))
    ours = mesh_readers._section_numbers(section, starts, ends)
    assert ours is not None and ours.tobytes() == np.fromstring(section, sep=" ").tobytes()


# --- (3) files left to trimesh --------------------------------------------------------------------

FALLBACKS = {
    "materials.obj": OBJ_VERTS + "usemtl a\nf 1 2 3\nusemtl b\nf 3 4 5\n",  # one mesh per material
    "before_material.obj": OBJ_VERTS + "f 1 2 3\nusemtl a\nf 3 4 5\n",
    "polyline.obj": OBJ_VERTS + "l 1 2\nf 1 2 3\n",
    "indented.obj": OBJ_VERTS + "  f 1 2 3\nf 2 3 4\n",
    "continued.obj": OBJ_VERTS + "f 1 2 \\\n3\n",
    "tristrips.ply": PLY_HEAD
    + "property float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    + "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
    + "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 2 2\n3 0 1 2\n4 0 1 2 3\n",
    "texcoords.ply": PLY_HEAD
    + "property float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 1\n"
    + "property list uchar int vertex_indices\nend_header\n"
    + "0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n1 1 0 1 1\n2 2 2 0 0\n3 0 1 2\n",
    "nan.ply": PLY_HEAD
    + "property float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    + "end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 inf\n2 2 2\n3 0 1 2\n",
    "two_solids.stl": stl_ascii(TRIANGLES[:1], "a") + stl_ascii(TRIANGLES[1:], "b"),
}


@pytest.mark.parametrize("name", sorted(FALLBACKS))
def test_files_left_to_trimesh_load_as_before(tmp_path, name):
    assert_same(write(tmp_path, name, FALLBACKS[name]), fast=False)


# --- (4) bad files ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name,data",
    [
        ("garbage.ply", b"\x00\x01garbage\xff" * 20),
        ("garbage.obj", b"\x00\x01garbage\xff" * 20),
        ("garbage.stl", b"\x00\x01garbage\xff" * 20),
        ("header_only.ply", PLY_HEAD.encode()),
        ("truncated.ply", ply_binary("<", np.array([[0, 1, 2], [2, 3, 4]]))[:-7]),
        ("truncated.stl", stl_binary(TRIANGLES.astype(np.float32))[:-10]),
        ("faceless.obj", OBJ_VERTS.encode()),
        ("out_of_range.obj", (OBJ_VERTS + "f 1 2 70\n").encode()),
        ("empty.stl", b""),
    ],
)
def test_bad_files_raise_one_clear_error(tmp_path, name, data):
    path = write(tmp_path, name, data)
    assert read_mesh(path) is None
    with pytest.raises(TsvdagInputError, match=name):
        load_mesh(path)
