"""The broken-file corpus: every bad input gives its own one-line message, through the library
and through ``pointparts decompose`` (exit 1, no traceback, no output file); and the CLI's I/O
options on good files, with the method replaced by a stand-in so that only I/O is tested."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import plyfile
import pytest

from pointparts import cli
from pointparts.errors import FileFormatError, InvalidInputError
from pointparts.io import load_result, read_points
from pointparts.result import Decomposition, PartTree

DATA = Path(__file__).parents[1] / "data"


def _ply(n_declared, rows, fmt="ascii", normals=False):
    props = ["x", "y", "z"] + (["nx", "ny", "nz"] if normals else [])
    head = f"ply\nformat {fmt} 1.0\nelement vertex {n_declared}\n"
    head += "".join(f"property float {p}\n" for p in props) + "end_header\n"
    if fmt == "ascii":
        return head.encode() + "".join(" ".join(f"{v:g}" for v in r) + "\n" for r in rows).encode()
    return head.encode() + np.asarray(rows, dtype="<f4").tobytes()


def _grid(n=12):
    return [[i % 4, i // 4, 0] for i in range(n)]


def _pcd_lying():
    head = (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 50\nHEIGHT 1\n"
            b"POINTS 50\nDATA ascii\n")
    return head + b"".join(f"{i} {i % 3} 0\n".encode() for i in range(12))


# name, file content (None: not created; "dir": a directory), exception, message after "<path>: "
CORPUS = [
    ("missing.ply", None, InvalidInputError, r"no such file"),
    ("folder.ply", "dir", InvalidInputError, r"is a directory, expected a point cloud or mesh file"),
    ("empty.ply", b"", FileFormatError, r"file is empty"),
    ("cloud.foo", b"0 0 0\n", FileFormatError, r"unknown extension '\.foo' \(readable: \.csv, "),
    ("count.ply", _ply(20, _grid(12)), FileFormatError,
     r"the PLY header declares 20 vertex rows but the data holds only 12 \(it ends after line 19\)"),
    ("cut.ply", _ply(12, _grid(12), fmt="binary_little_endian")[:-20], FileFormatError,
     r"truncated binary PLY: the header declares 12 vertex rows but the data ends at row 10 "
     r"\(file ends at byte \d+, data starts at byte \d+\)"),
    ("junk.ply", bytes(range(256)) * 4, FileFormatError,
     r"not a valid PLY file: bad header at line 1: expected 'ply'"),
    ("ragged.xyz", b"0 0 0\n" * 11 + b"1 1\n", FileFormatError,
     r"line 12 has 2 columns, expected 3 \(as on line 1\)"),
    ("nan.xyz", b"0 0 0\n" * 5 + b"nan 0 0\n" + b"1 1 1\n" * 6, FileFormatError,
     r"line 6: point 5 has a NaN or infinite coordinate"),
    ("inf.ply", _ply(12, [*_grid(11), [np.inf, 0, 0]]), FileFormatError,
     r"1 points have a NaN or infinite coordinate \(first: point 11\)"),
    ("few.xyz", b"0 0 0\n1 0 0\n0 1 0\n1 1 1\n2 2 2\n", InvalidInputError,
     r"has 5 points, but the decomposition needs at least 10"),
    ("zero_normals.ply", _ply(12, [[*p, 0, 0, int(i != 3)] for i, p in enumerate(_grid(12))], normals=True),
     FileFormatError, r"1 normals have zero length \(first: point 3\)"),
    ("nofaces.off", b"OFF\n12 0 0\n" + b"".join(f"{i} {i % 2} 0\n".encode() for i in range(12)),
     FileFormatError, r"mesh has no faces \(a point cloud belongs in \.ply, \.xyz, \.pcd or \.npy\)"),
    ("nofaces.obj", b"".join(f"v {i} {i % 2} 0\n".encode() for i in range(12)), FileFormatError,
     r"mesh has no faces"),
    ("lying.pcd", _pcd_lying(), FileFormatError,
     r"PCD header says POINTS 50 but only 12 data lines follow \(from line 10\)"),
]


def _make(tmp_path, name, content):
    path = tmp_path / name
    if content == "dir":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    return path


@pytest.mark.parametrize(("name", "content", "error", "message"), CORPUS, ids=[c[0] for c in CORPUS])
def test_library_error(tmp_path, name, content, error, message):
    path = _make(tmp_path, name, content)
    with pytest.raises(error, match="^" + str(path).replace(".", r"\.") + ": " + message):
        read_points(path)


@pytest.mark.parametrize(("name", "content", "error", "message"), CORPUS, ids=[c[0] for c in CORPUS])
def test_cli_error(tmp_path, capsys, name, content, error, message):
    path = _make(tmp_path, name, content)
    out = tmp_path / "out"
    out.mkdir()
    status = cli.main(["-q", "decompose", str(path), "-o", str(out / "parts.ply"), "--labels",
                       str(out / "labels.txt"), "--tree", str(out / "tree.json")])
    err = capsys.readouterr().err
    assert status == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"pointparts: error: {path}: ")
    assert re.search(message, lines[0])
    assert "Traceback" not in err
    assert list(out.iterdir()) == []


# --- the CLI's I/O options on good input, with a stand-in for the method -------------------------

@pytest.fixture
def fake_method(monkeypatch):
    """Replace pointparts.decompose by a stand-in that cuts the points in three slabs along x."""
    calls = []

    def decompose(points, normals=None, viewpoint=None, **kwargs):
        calls.append((points, normals, kwargs))
        n = len(points)
        order = np.argsort(points[:, 0], kind="stable")
        slab = np.empty(n, dtype=np.int64)
        slab[order] = np.arange(n) * 3 // n
        point_node = np.array([1, 3, 4])[slab]
        sizes = np.bincount(slab, minlength=3)
        tree = PartTree(parent=np.array([-1, 0, 0, 2, 2]), depth=np.array([0, 1, 1, 2, 2]),
                        size=np.array([n, sizes[0], sizes[1] + sizes[2], sizes[1], sizes[2]]),
                        representative=np.zeros(5, np.int64), weight=np.ones(5), point_node=point_node)
        return Decomposition(labels=tree.labels_at_depth(2), tree=tree, membership=None,
                             boundary_mask=np.zeros(n, bool), base_indices=np.arange(n), patch=np.arange(n),
                             normals=np.tile([0.0, 0.0, 1.0], (n, 1)) if normals is None else normals)

    monkeypatch.setattr("pointparts._decompose.decompose", decompose)
    return calls


def test_cli_writes_every_output(tmp_path, fake_method, capsys):
    src = DATA / "tiny_ascii.ply"
    out = tmp_path / "parts.ply"
    status = cli.main(["-q", "decompose", str(src), "-o", str(out), "--labels", str(tmp_path / "l.txt"),
                       "--tree", str(tmp_path / "t.json")])
    assert status == 0, capsys.readouterr().err
    v = plyfile.PlyData.read(str(out))["vertex"]
    assert len(v) == 12 and "segment" in v.data.dtype.names and "scalar_level_2" in v.data.dtype.names
    labels = np.loadtxt(tmp_path / "l.txt", dtype=np.int64)
    assert labels.tolist() == v["scalar_label"].tolist()
    assert (tmp_path / "t.json").stat().st_size > 0


@pytest.mark.parametrize("suffix", [".pcd", ".txt", ".csv", ".npz", ".las", ".laz"])
def test_cli_output_format_by_suffix(tmp_path, fake_method, suffix):
    if suffix in (".las", ".laz"):
        pytest.importorskip("laspy", reason="laspy (the las extra) is not installed")
    out = tmp_path / f"parts{suffix}"
    assert cli.main(["-q", "decompose", str(DATA / "tiny.xyz"), "-o", str(out)]) == 0
    back = read_points(out)
    assert back.n_points == 12 and "label" in back.attributes and back.colors is not None
    _, tree = load_result(out)  # render and view read every format back
    assert tree.labels_at_depth(tree.max_depth).tolist() == back.attributes["label"].tolist()
    raw = out.read_bytes()
    if suffix == ".csv":
        assert raw.startswith(b"x,y,z,") and b" " not in raw
    if suffix == ".laz":
        import laspy

        assert laspy.read(out).header.are_points_compressed


def test_cli_refuses_existing_output_before_working(tmp_path, fake_method, capsys):
    out = tmp_path / "parts.ply"
    out.write_bytes(b"keep me")
    assert cli.main(["-q", "decompose", str(DATA / "tiny.xyz"), "-o", str(out)]) == 1
    assert "output file exists" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me" and fake_method == []
    assert cli.main(["-q", "decompose", str(DATA / "tiny.xyz"), "-o", str(out), "--overwrite"]) == 0
    assert out.read_bytes()[:3] == b"ply"


def test_cli_unwritable_suffix_fails_before_working(tmp_path, fake_method, capsys):
    assert cli.main(["-q", "decompose", str(DATA / "tiny.xyz"), "-o", str(tmp_path / "parts.stl")]) == 1
    assert "cannot write '.stl' files" in capsys.readouterr().err
    assert fake_method == [] and list(tmp_path.iterdir()) == []


def test_cli_mesh_sampling_and_face_labels(tmp_path, fake_method):
    seg = tmp_path / "faces.seg"
    assert cli.main(["-q", "decompose", str(DATA / "octahedron.off"), "--sample", "600", "--seed", "3",
                     "--face-labels", str(seg)]) == 0
    points, normals, kwargs = fake_method[0]
    assert points.shape == (600, 3) and normals is not None and kwargs["random_state"] == 3
    assert len(seg.read_text().split()) == 8


def test_cli_vertices_mode(tmp_path, fake_method):
    import trimesh

    path = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    out = tmp_path / "parts.ply"
    assert cli.main(["-q", "decompose", str(path), "--vertices", "-o", str(out),
                     "--face-labels", str(tmp_path / "f.txt")]) == 0
    ply = plyfile.PlyData.read(str(out))
    assert len(ply["vertex"]) == 42 and len(ply["face"]) == 80  # a labelled mesh comes back
    assert len((tmp_path / "f.txt").read_text().split()) == 80


def test_cli_face_labels_need_a_mesh(tmp_path, fake_method, capsys):
    args = ["-q", "decompose", str(DATA / "tiny.xyz"), "--face-labels", str(tmp_path / "f.txt")]
    assert cli.main(args) == 1
    assert "--face-labels needs a mesh input" in capsys.readouterr().err
    assert fake_method == []


def test_cli_formats(capsys):
    assert cli.main(["formats"]) == 0
    out = capsys.readouterr().out
    for ext in (".ply", ".xyz", ".off", ".pcd", ".las", ".npz"):
        assert ext in out
