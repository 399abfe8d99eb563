"""The hostile-input corpus: malformed files, memory bombs, odd paths and bad option values.

Every case is made by code (the bombs would be large or are easier to read as code), so the
corpus is this list; ``python tests/corpus/hostile.py DIR`` writes its files into DIR to try
them by hand. Each case gives the one line ``pointparts`` must print after
``pointparts: error: `` (a regular expression, ``{path}`` standing for the input file) and
the exit status; cases with status 0 are hostile but valid files that must be accepted.
"""

from __future__ import annotations

import io
import os
import re
import struct
import sys
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GRID = [(i % 4, (i // 4) % 3, i // 12) for i in range(24)]
"""24 points of a 4 x 3 x 2 grid, a valid cloud."""


@dataclass
class Case:
    """One corpus entry.

    ``content``: the file's bytes, or a function making the file at the path it is given
    (FIFOs, links, folders), or None for a path that does not exist.
    """

    name: str
    content: bytes | Callable[[Path], None] | None
    message: str
    status: int = 1
    args: list[str] = field(default_factory=list)
    command: str = "decompose"
    kind: str = ""
    whole: bool = False
    """The message is the whole text after ``pointparts: error: `` (not after ``{path}: ``)."""

    def make(self, folder: Path) -> Path:
        path = folder / self.name
        if callable(self.content):
            self.content(path)
        elif self.content is not None:
            path.write_bytes(self.content)
        return path


# --- builders ------------------------------------------------------------------------------------

def _rows(rows, fmt="{:g}") -> bytes:
    return "".join(" ".join(fmt.format(v) for v in r) + "\n" for r in rows).encode()


def ply_head(count, props=("x", "y", "z"), fmt="ascii", extra="") -> bytes:
    head = f"ply\nformat {fmt} 1.0\nelement vertex {count}\n"
    head += "".join(f"property float {p}\n" for p in props) + extra + "end_header\n"
    return head.encode()


def ply_ascii(rows=GRID, count=None, props=("x", "y", "z"), extra="", body=b"") -> bytes:
    return ply_head(len(rows) if count is None else count, props, extra=extra) + _rows(rows) + body


def ply_binary(rows=GRID, count=None, order="<", extra="", body=b"") -> bytes:
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    return (ply_head(len(rows) if count is None else count, fmt=fmt, extra=extra)
            + np.asarray(rows, dtype=f"{order}f4").tobytes() + body)


_FACE = "element face {}\nproperty list uchar int vertex_indices\n"


def pcd(points=GRID, header=None, data="ascii", body=None) -> bytes:
    n = len(points)
    head = header if header is not None else (
        f"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\n"
        f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n")
    if body is None:
        body = _rows(points) if data == "ascii" else np.asarray(points, "<f4").tobytes()
    return head.encode() + body


def npy(array=None, header=None, body=b"") -> bytes:
    buf = io.BytesIO()
    if header is not None:
        np.lib.format.write_array_header_1_0(buf, header)
        return buf.getvalue() + body
    np.save(buf, np.asarray(GRID, float) if array is None else array, allow_pickle=True)
    return buf.getvalue()


def npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


class _Precompressed:
    """Stands in for zipfile's compressor: the data written is already a raw deflate stream."""

    def compress(self, data: bytes) -> bytes:
        return data

    def flush(self) -> bytes:
        return b""


def npz_bomb(chunks: int = 240) -> bytes:
    """A valid ``points`` and an unused member of 4 GB of zeros (about 4 MB compressed).

    The 16 MB chunk of zeros is deflated once, ending in a full flush (a byte-aligned point
    after which nothing refers back), so the stream of ``chunks`` copies is valid deflate data;
    the member's CRC is not filled in (a reader that checks shapes first never gets there).
    """
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(head, {"descr": "<f8", "fortran_order": False,
                                                "shape": (chunks << 21,)})
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    start = deflate.compress(head.getvalue()) + deflate.flush(zlib.Z_FULL_FLUSH)
    chunk = deflate.compress(bytes(1 << 24)) + deflate.flush(zlib.Z_FULL_FLUSH)
    stream = start + chunk * chunks + deflate.flush()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("points.npy", npy(np.asarray(GRID, float)))
        with z.open("junk.npy", "w", force_zip64=True) as f:
            f._compressor = _Precompressed()
            f.write(stream)
            f._file_size = len(head.getvalue()) + (chunks << 24)
    return buf.getvalue()


def npz_lying_member() -> bytes:
    """``points`` whose zip entry claims far more bytes than its NPY header (a zip bomb's trick)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        head = io.BytesIO()
        np.lib.format.write_array_header_1_0(head, {"descr": "<f8", "fortran_order": False,
                                                    "shape": (10**11, 3)})
        z.writestr("points.npy", head.getvalue() + bytes(1 << 20))
    return buf.getvalue()


def off(nv=None, nf=None, verts=None, faces=None, head="OFF") -> bytes:
    verts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)] if verts is None else verts
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)] if faces is None else faces
    nv = len(verts) if nv is None else nv
    nf = len(faces) if nf is None else nf
    text = f"{head}\n{nv} {nf} 0\n" + "".join(" ".join(str(v) for v in p) + "\n" for p in verts)
    text += "".join(f"{len(f)} " + " ".join(str(i) for i in f) + "\n" for f in faces)
    return text.encode()


CUBE_V = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
CUBE_QUADS = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]


def obj_cube(relative=False, comment="") -> bytes:
    """A unit cube written vertex by vertex; ``relative``: faces by negative indices."""
    lines = [comment] if comment else []
    lines += [f"v {x} {y} {z}" for x, y, z in CUBE_V]
    for quad in CUBE_QUADS:
        idx = [i - 9 for i in quad] if relative else quad
        lines.append("f " + " ".join(f"{i}/{i}/{i}" if relative else str(i) for i in idx))
    return ("\n".join(lines) + "\n").encode("latin-1")


def obj(text: str) -> bytes:
    return text.encode()


def stl_binary(count=None, n=12, cut=0) -> bytes:
    tris = np.array([[CUBE_V[a], CUBE_V[b], CUBE_V[c]] for a, b, c in
                     [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
                      (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]], "<f4")[:n]
    rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tris
    raw = b"\0" * 80 + struct.pack("<I", len(tris) if count is None else count) + rec.tobytes()
    return raw[:len(raw) - cut]


def stl_ascii(name="cube", encoding="ascii") -> bytes:
    tris = stl_binary()[84:]
    rec = np.frombuffer(tris, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    out = f"solid {name}\n"
    for t in rec["v"]:
        out += "facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {a:g} {b:g} {c:g}\n" for a, b, c in t)
        out += "endloop\nendfacet\n"
    return (out + f"endsolid {name}\n").encode(encoding)


def las(cut=0, count=None, compress=False) -> bytes:
    from pointparts.io import PointCloudData
    from pointparts.io.las import write_las

    buf = io.BytesIO()
    write_las(buf, PointCloudData(np.asarray(GRID, float)), compress=compress)
    raw = bytearray(buf.getvalue())
    if count is not None:  # LAS 1.4: legacy count at byte 107, 64-bit count at byte 247
        struct.pack_into("<I", raw, 107, min(count, 2**32 - 1))
        struct.pack_into("<Q", raw, 247, count)
    return bytes(raw[:len(raw) - cut])


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _loop(path: Path) -> None:
    os.symlink(path.name, path)


def _dangling(path: Path) -> None:
    os.symlink(path.name + ".gone", path)


def _folder(path: Path) -> None:
    path.mkdir()


def gz(raw: bytes) -> bytes:
    import gzip

    return gzip.compress(raw, mtime=0)


XYZ = _rows(GRID)
ATTRS = ("x,y,z,return number,température," + "a" * 44 + "\n").encode() + _rows(
    [(*r, 1, 2, 3) for r in GRID]).replace(b" ", b",")
"""A CSV whose column names not every output format can hold."""
NUM = r"\d+(\.\d+)?"
"""A number in a message (byte counts and sizes vary with the header text)."""

# --- the cases -----------------------------------------------------------------------------------

E = re.escape

CASES: list[Case] = [
    # memory bombs: a declared size far beyond the bytes present
    Case("bomb_vertices.ply", ply_ascii(count=10**12), E("the PLY header declares 1000000000000 vertex rows but "
         "the data holds only 24 (it ends after line 31)"), kind="bomb"),
    Case("bomb_faces_1e9.ply", ply_binary(extra=_FACE.format(10**9), body=b"\x03" + bytes(12)),
         E("truncated binary PLY: the header's 1000000000 face rows need at least 1000000000 bytes but 13 "
           "remain (file ends at byte 480)"),
         kind="bomb"),
    Case("bomb_faces_1e8.ply", ply_binary(GRID[:8], extra=_FACE.format(10**8), body=b"\x03" + bytes(12)),
         E("truncated binary PLY: the header's 100000000 face rows need at least 100000000 bytes but 13 "
           "remain (file ends at byte 286)"),
         kind="bomb"),
    Case("bomb_ascii_faces.ply", ply_ascii(extra=_FACE.format(10**10), body=b"3 0 1 2\n"),
         E("the PLY header declares 10000000000 face rows but the data holds only 1 (it ends after line 34)"),
         kind="bomb"),
    Case("bomb_shape.npy", npy(header={"descr": "<f8", "fortran_order": False, "shape": (10**12, 3)},
                               body=bytes(100)),
         E("the NPY header's shape (1000000000000, 3) of float64 need at least 21.8 TB but the file holds "
           "100 bytes of data"), kind="bomb"),
    Case("bomb_overflow.npy", npy(header={"descr": "<f8", "fortran_order": False, "shape": (2**62, 2**62)},
                                  body=bytes(100)),
         r"the NPY header's shape \(4611686018427387904, 4611686018427387904\) of float64 need at least "
         r"[\d.e+]+ TB but the file holds 100 bytes of data", kind="bomb"),
    Case("bomb_member.npz", npz_bomb(), E("array 'junk' must have shape (24,) like the points, got (503316480,)"),
         kind="bomb"),
    Case("bomb_points.npz", npz_lying_member(),
         E("NPZ member 'points.npy' of shape (100000000000, 3) need at least 2.18 TB but the file holds ")
         + NUM + " [KM]B of data", kind="bomb"),
    Case("bomb_compressed.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
                                    "400000000\nHEIGHT 1\nPOINTS 400000000\nDATA binary_compressed\n",
                                    body=struct.pack("<II", 16, 4_800_000_000 % 2**32) + bytes(16)),
         r"PCD header says POINTS 400000000 \(4800000000 bytes\) but the compressed block at byte \d+ holds "
         r"505032704 bytes", kind="bomb"),
    Case("bomb_lzf_ratio.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
                                   "100000000\nHEIGHT 1\nPOINTS 100000000\nDATA binary_compressed\n",
                                   body=struct.pack("<II", 16, 1_200_000_000) + bytes(16)),
         E("corrupt binary_compressed PCD: its 16 compressed bytes cannot hold the 1200000000 bytes it "
           "declares (LZF expands at most 132 times)"), kind="bomb"),
    Case("bomb_binary.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
                                "1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA binary\n", body=bytes(48)),
         r"PCD header says POINTS 1000000000000 \(12000000000000 bytes of binary data from byte \d+\) but the "
         r"file ends at byte \d+, after 4 points", kind="bomb"),
    Case("bomb_vertices.off", b"OFF\n1000000000000 1000000000000 0\n0 0 0\n",
         E("the header (line 2) declares 1000000000000 vertices and 1000000000000 faces, but the file ends "
           "after 1 vertices and 0 faces"), kind="bomb"),
    Case("bomb_triangles.stl", stl_binary(count=10**9),
         E("truncated or corrupt binary STL: the header declares 1000000000 triangles (50000000084 bytes) "
           "but the file has 684 bytes"), kind="bomb"),
    Case("bomb_points.las", las(count=10**12),
         r"the LAS header's 1000000000000 points of \d+ bytes need at least [\d.]+ TB but the file holds "
         r"[\d.]+ (bytes|KB) of data", kind="bomb"),
    Case("bomb_points.laz", las(count=10**13, compress=True),
         r"the LAS header's 10000000000000 points of \d+ bytes need at least [\d.]+ TB but the file holds "
         r"[\d.]+ (KB|MB) of data", kind="bomb"),
    Case("bomb_1e8.laz", las(count=10**8, compress=True),
         r"the LAS header's 100000000 points of \d+ bytes need at least [\d.]+ GB but the file holds "
         r"[\d.]+ (KB|MB) of data", kind="bomb"),
    # PLY
    Case("x_list.ply", (
        b"ply\nformat ascii 1.0\nelement vertex 24\nproperty list uchar float x\nproperty float y\n"
        b"property float z\nend_header\n" + b"1 0 0 0\n" * 24), E("PLY vertex property 'x' is a list, "
                                                                  "expected a number")),
    Case("z_list_binary.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 24\nproperty float x\n"
         b"property float y\nproperty list uchar float z\nend_header\n" + (bytes(8) + b"\x01" + bytes(4)) * 24,
         E("PLY vertex property 'z' is a list, expected a number")),
    Case("negative_count.ply", ply_ascii(count=-5),
         E("not a valid PLY file: element 'vertex' has a negative count -5")),
    Case("count_text.ply", ply_ascii(count="many"), r"not a valid PLY file: bad header at line 3: .*"),
    Case("no_end_header.ply", b"ply\nformat ascii 1.0\nelement vertex 24\nproperty float x\n",
         r"not a valid PLY file: .*"),
    Case("not_ply.ply", b"solid cube\nfacet normal 0 0 1\n",
         E("not a valid PLY file: bad header at line 1: expected 'ply'")),
    Case("bad_format.ply", ply_ascii().replace(b"format ascii", b"format zip"),
         r"not a valid PLY file: bad header at line 2: .*"),
    Case("bad_type.ply", ply_ascii().replace(b"property float x", b"property float128 x"),
         r"not a valid PLY file: bad header at line 4: .*"),
    Case("no_z.ply", ply_ascii([r[:2] for r in GRID], props=("x", "y")),
         E("PLY vertex element has no z property (found: x, y)")),
    Case("no_vertex.ply", b"ply\nformat ascii 1.0\nelement point 24\nproperty float x\nproperty float y\n"
         b"property float z\nend_header\n" + XYZ, E("PLY file has no 'vertex' element (found: point)")),
    Case("text_value.ply", ply_ascii() .replace(b"1 2 1\n", b"one two 1\n"),
         r"malformed PLY vertex data at row 21 \(line 29\): .*"),
    Case("short_row.ply", ply_ascii(GRID[:23], count=24) + b"1 1\n", r"malformed PLY vertex data at row 23 "
         r"\(line 31\): .*"),
    Case("long_row.ply", ply_ascii(GRID[:23], count=24) + b"1 1 1 1\n", r"malformed PLY vertex data at row 23 "
         r"\(line 31\): .*"),
    Case("count_over.ply", ply_ascii(count=40), E("the PLY header declares 40 vertex rows but the data holds "
                                                  "only 24 (it ends after line 31)")),
    Case("cut_binary.ply", ply_binary()[:-20], r"truncated binary PLY: the header declares 24 vertex rows but "
         r"the data ends at row 22 \(file ends at byte \d+, data starts at byte \d+\)"),
    Case("cut_big_endian.ply", ply_binary(order=">")[:-7], r"truncated binary PLY: the header declares 24 "
         r"vertex rows but the data ends at row 23 \(file ends at byte \d+, data starts at byte \d+\)"),
    Case("face_out_of_range.ply", ply_ascii(extra=_FACE.format(1), body=b"3 0 1 99\n"),
         E("PLY face 0 refers to vertex 99 but the file has 24 vertices")),
    Case("face_negative.ply", ply_ascii(extra=_FACE.format(1), body=b"3 0 -1 2\n"),
         E("PLY face 0 refers to vertex -1 but the file has 24 vertices")),
    Case("face_two.ply", ply_ascii(extra=_FACE.format(2), body=b"3 0 1 2\n2 0 1\n"),
         E("PLY face 1 has 2 vertices, expected at least 3")),
    Case("face_list_cut.ply", ply_binary(extra=_FACE.format(2), body=b"\x03" + bytes(12) + b"\xff" + bytes(8)),
         r"(truncated binary PLY: .*|malformed PLY face data at row 1: .*)"),
    Case("face_no_indices.ply", ply_ascii(extra="element face 1\nproperty list uchar int corners\n",
                                          body=b"3 0 1 2\n"), E("PLY face element has no vertex_indices list")),
    Case("inf.ply", ply_ascii([*GRID[:23], (np.inf, 0, 0)]),
         E("1 points have a NaN or infinite coordinate (first: point 23)")),
    Case("nan.ply", ply_binary([(np.nan, 0, 0), *GRID[1:]]),
         E("1 points have a NaN or infinite coordinate (first: point 0)")),
    Case("zero_normals.ply", ply_ascii([(*p, 0, 0, int(i != 3)) for i, p in enumerate(GRID)],
                                       props=("x", "y", "z", "nx", "ny", "nz")),
         E("1 normals have zero length (first: point 3)")),
    Case("few.ply", ply_ascii(GRID[:5]), E("has 5 points, but the decomposition needs at least 10")),
    Case("header_only.ply", ply_ascii([]), E("has 0 points, but the decomposition needs at least 10")),
    Case("empty.ply", b"", E("file is empty")),
    Case("utf16.ply", ply_ascii().decode().encode("utf-16"), E("not a valid PLY file: bad header at line 1: "
                                                               "expected 'ply'")),
    Case("gzip.ply", gz(ply_ascii()), E("is a gzip-compressed file, not .ply data; decompress it first "
                                        "(gunzip)")),
    Case("bzip2.ply", b"BZh91AY&SY" + bytes(40), E("is a bzip2-compressed file, not .ply data; decompress it "
                                                    "first (bunzip2)")),
    Case("random.ply", bytes(range(256)) * 8, E("not a valid PLY file: bad header at line 1: expected 'ply'")),
    # text
    Case("ragged.xyz", XYZ + b"1 1\n", E("line 25 has 2 columns, expected 3 (as on line 1)")),
    Case("two_columns.xyz", _rows([r[:2] for r in GRID]), E("line 1 has 2 columns, expected at least 3 (x y z)")),
    Case("word.xyz", XYZ.replace(b"3 2 1\n", b"3 two 1\n"), E("line 24: 'two' is not a number")),
    Case("nan.xyz", b"nan 0 0\n" + XYZ, E("line 1: point 0 has a NaN or infinite coordinate")),
    Case("inf.xyz", XYZ + b"1e999 0 0\n", E("line 25: point 24 has a NaN or infinite coordinate")),
    Case("nul.xyz", XYZ + b"\x00\x01", E("not a text point file: binary data (NUL byte at byte offset 144)")),
    Case("latin1.xyz", XYZ + "0 0 0 # caf\xe9\n".encode("latin-1"),
         E("not a text point file: byte offset 155 is not UTF-8 text")),
    Case("utf16.xyz", XYZ.decode().encode("utf-16-le"), r"not a text point file: binary data \(NUL byte at "
         r"byte offset 1\)"),
    Case("comments_only.xyz", b"# nothing here\n// nor here\n", E("no data lines (only comments or a header)")),
    Case("blank.xyz", b"\n \n\t\n", E("file is empty")),
    Case("count_wrong.pts", b"30\n" + XYZ, E("line 1 declares 30 points but 24 data lines follow")),
    Case("no_z.csv", b"x,y,w\n" + XYZ.replace(b" ", b","), E("header has no z column (found: x, y, w)")),
    Case("twice.csv", b"x,y,z,x\n" + _rows([(*r, 1) for r in GRID]).replace(b" ", b","),
         E("header names column 'x' twice")),
    Case("header_ragged.csv", b"x,y,z,k\n" + XYZ.replace(b" ", b","),
         E("line 2 has 3 columns, expected 4 (as in the header)")),
    Case("gzip.xyz", gz(XYZ), E("is a gzip-compressed file, not .xyz data; decompress it first (gunzip)")),
    Case("zip.txt", npz(points=np.zeros((3, 3))), E("is a zip-compressed file, not .txt data; decompress it "
                                                     "first (unzip)")),
    Case("few.xyz", XYZ[:30], E("has 5 points, but the decomposition needs at least 10")),
    Case("bom.csv", b"\xef\xbb\xbfx,y,z\n" + XYZ.replace(b" ", b","), "", status=0),
    Case("bom.xyz", b"\xef\xbb\xbf" + XYZ, "", status=0),
    Case("crlf.xyz", XYZ.replace(b"\n", b"\r\n"), "", status=0),
    # PCD
    Case("negative.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS -5\n"
                             "DATA ascii\n", body=b""), E("PCD header has a negative POINTS -5")),
    Case("negative_width.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH -24\n"
                                   "HEIGHT -1\nPOINTS 24\nDATA ascii\n"), E("PCD header has a negative WIDTH -24")),
    Case("width_height.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\n"
                                 "HEIGHT 3\nPOINTS 24\nDATA ascii\n"),
         E("PCD header says POINTS 24 but WIDTH x HEIGHT is 5 x 3 = 15")),
    Case("ragged.pcd", pcd(GRID[:23], body=_rows(GRID[:23]) + b"1 1\n").replace(b"23", b"24"),
         E("PCD data row 24 has 2 values, the header declares 3")),
    Case("lying.pcd", pcd().replace(b"POINTS 24", b"POINTS 50").replace(b"WIDTH 24", b"WIDTH 50"),
         E("PCD header says POINTS 50 but only 24 data lines follow (from line 11)")),
    Case("word.pcd", pcd(body=XYZ.replace(b"3 2 1", b"3 two 1")), r"malformed PCD ascii data: .*"),
    Case("cut.pcd", pcd(data="binary")[:-10], r"PCD header says POINTS 24 \(288 bytes of binary data from "
         r"byte \d+\) but the file ends at byte \d+, after 23 points"),
    Case("cut_block.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 24\nHEIGHT 1\n"
                              "POINTS 24\nDATA binary_compressed\n", body=struct.pack("<II", 200, 288) + bytes(10)),
         r"binary_compressed PCD block declares 200 bytes from byte \d+ but the file ends at byte \d+"),
    Case("corrupt_lzf.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 24\n"
                                "HEIGHT 1\nPOINTS 24\nDATA binary_compressed\n",
                                body=struct.pack("<II", 8, 288) + b"\xe0\xff\xff\xff\xff\xff\xff\xff"),
         r"corrupt LZF data in binary_compressed PCD \(block at byte \d+\): .*"),
    Case("no_size_header.pcd", pcd(header="FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 24\n"
                                   "HEIGHT 1\nPOINTS 24\nDATA binary_compressed\n", body=b"\x01\x02"),
         r"binary_compressed PCD ends at byte \d+, before its 8-byte size header"),
    Case("bad_data.pcd", pcd(data="zip"), E("PCD DATA must be ascii, binary or binary_compressed, got 'zip'")),
    Case("unknown_key.pcd", b"COLOUR red\n" + pcd(), E("not a PCD file: unknown header entry 'COLOUR' on line 1")),
    Case("no_fields.pcd", pcd(header="SIZE 4 4 4\nTYPE F F F\nPOINTS 24\nDATA ascii\n"),
         E("PCD header has no FIELDS line")),
    Case("sizes.pcd", pcd().replace(b"SIZE 4 4 4", b"SIZE 4 4"), E("PCD header SIZE has 2 entries for 3 FIELDS")),
    Case("type.pcd", pcd().replace(b"TYPE F F F", b"TYPE F F Q"),
         E("PCD field 'z' has unsupported TYPE Q SIZE 4 COUNT 1")),
    Case("count_text.pcd", pcd().replace(b"COUNT 1 1 1", b"COUNT 1 1 x"),
         r"PCD header has a non-integer SIZE, COUNT, WIDTH, HEIGHT or POINTS: .*"),
    Case("no_data.pcd", b"FIELDS x y z\nSIZE 4 4 4\n", E("PCD header ends without a DATA line (line 3)")),
    Case("latin1.pcd", "# caf\xe9\n".encode("latin-1") + pcd(),
         E("not a PCD file: header line 1 (byte offset 0) is not ASCII text")),
    Case("no_z.pcd", pcd([r[:2] for r in GRID], header="FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 24\n"
                         "HEIGHT 1\nPOINTS 24\nDATA ascii\n"), E("PCD has no z field (fields: x, y)")),
    # NPY / NPZ
    Case("pickle.npy", npy(np.array([{"a": 1}] * 24, dtype=object)),
         E("not a valid NPY file: it holds Python objects (pickled data is never loaded)")),
    Case("complex.npy", npy(np.asarray(GRID, float) + 1j), E("the array holds complex numbers (complex128), "
                                                             "expected real numbers")),
    Case("text.npy", npy(np.asarray(GRID, float).astype(str)), r"the array holds text \(<U\d+\), expected real "
         r"numbers"),
    Case("flat.npy", npy(np.arange(72.0)), E("expected an (n, 3) or (n, 6) numeric array, got shape (72,) of "
                                             "float64")),
    Case("two_columns.npy", npy(np.zeros((24, 2))), E("expected an (n, 3) or (n, 6) numeric array, got shape "
                                                      "(24, 2) of float64")),
    Case("cut.npy", npy()[:-9], E("the NPY header's shape (24, 3) of float64 need at least 576 bytes but the "
                                  "file holds 567 bytes of data")),
    Case("magic.npy", b"NUMPY" + bytes(100), r"not a valid NPY file: .*"),
    Case("structured_no_z.npy", npy(np.zeros(24, dtype=[("x", "f4"), ("y", "f4")])),
         E("structured array needs fields x, y, z and one dimension (fields: x, y)")),
    Case("structured_complex.npy", npy(np.zeros(24, dtype=[("x", "f4"), ("y", "f4"), ("z", "c8")])),
         E("field 'z' holds complex numbers (complex64), expected real numbers")),
    Case("archive.npy", npz(points=np.zeros((24, 3))), E("is an NPZ archive (zip), not a single NPY array; "
                                                         "name it .npz")),
    Case("faces_minus_one.npz", npz(points=np.asarray(GRID, float), faces=np.array([[0, 1, -1]])),
         E("'faces' row 0 refers to vertex -1, but there are 24 points (indices run from 0 to 23)")),
    Case("faces_out_of_range.npz", npz(points=np.asarray(GRID, float), faces=np.array([[0, 1, 2], [0, 1, 24]])),
         E("'faces' row 1 refers to vertex 24, but there are 24 points (indices run from 0 to 23)")),
    Case("faces_float.npz", npz(points=np.asarray(GRID, float), faces=np.array([[0, 1, 2.5]])),
         E("'faces' holds dtype float64 (float64), expected integers")),
    Case("faces_shape.npz", npz(points=np.asarray(GRID, float), faces=np.arange(6)),
         E("'faces' must have shape (f, 3), got (6,)")),
    Case("points_text.npz", npz(points=np.asarray(GRID, float).astype(str)),
         r"'points' holds text \(<U\d+\), expected real numbers"),
    Case("points_complex.npz", npz(points=np.asarray(GRID, float) * 1j),
         E("'points' holds complex numbers (complex128), expected real numbers")),
    Case("points_pickle.npz", npz(points=np.array([None] * 72, dtype=object).reshape(24, 3)),
         E("not a valid NPZ member 'points.npy': it holds Python objects (pickled data is never loaded)")),
    Case("no_points.npz", npz(vertices=np.zeros((24, 3))), E("NPZ archive has no 'points' array (found: "
                                                             "vertices)")),
    Case("points_shape.npz", npz(points=np.zeros((24, 2))), E("'points' must have shape (n, 3), got (24, 2)")),
    Case("normals_shape.npz", npz(points=np.asarray(GRID, float), normals=np.ones((23, 3))),
         E("'normals' must have shape (24, 3) like the points, got (23, 3)")),
    Case("attribute_length.npz", npz(points=np.asarray(GRID, float), k=np.arange(5)),
         E("array 'k' must have shape (24,) like the points, got (5,)")),
    Case("cut.npz", npz(points=np.asarray(GRID, float))[:-30], r"not a valid NPZ file: .*"),
    Case("single.npz", npy(), E("expected an .npz archive, got a single array")),
    Case("garbage.npz", b"PK\x03\x04" + bytes(60), r"not a valid NPZ file: .*"),
    # OFF / OBJ / STL
    Case("huge_value.off", off(verts=[("1e999999", 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]),
         E("1 mesh vertices have a NaN or infinite coordinate (first: vertex 0)")),
    Case("long_number.off", off(verts=[("1" * 5000, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]),
         E("1 mesh vertices have a NaN or infinite coordinate (first: vertex 0)")),
    Case("negative_count.off", b"OFF\n-3 1 0\n0 0 0\n", E("line 2: expected 'vertex_count face_count "
                                                          "edge_count', got '-3 1 0'")),
    Case("face_out_of_range.off", off(faces=[(0, 1, 9)]), E("line 7: face 0 refers to vertex 9, but there are "
                                                           "4 vertices")),
    Case("face_two.off", off(faces=[(0, 1)]), E("line 7: face 0 is not 'k i_1 ... i_k' with k >= 3: '2 0 1'")),
    Case("face_huge_k.off", off(faces=[(0, 1, 2)]).replace(b"3 0 1 2", b"1000000000000 0 1 2"),
         E("line 7: face 0 is not 'k i_1 ... i_k' with k >= 3: '1000000000000 0 1 2'")),
    Case("vertex_word.off", off(verts=[("a", 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]),
         E("line 3: vertex 0 is not 3 numbers: 'a 0 0'")),
    Case("not_off.off", b"PLY\n3 1 0\n", E("line 1: expected an OFF header ('OFF', 'COFF', 'NOFF'), got 'PLY'")),
    Case("4off.off", b"4OFF\n1 0 0\n0 0 0 0\n", E("line 1: 4OFF (4D vertices) is not supported")),
    Case("binary.off", b"OFF BINARY\n\x00\x00\x00\x04", E("binary OFF is not supported (NUL byte near the "
                                                           "start); save it as ASCII OFF")),
    Case("no_faces.off", off(faces=[]), E("mesh has no faces (a point cloud belongs in .ply, .xyz, .pcd or "
                                          ".npy)")),
    Case("flat.off", off(verts=[(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)]), E("mesh has zero surface area")),
    Case("short.off", off(nv=10), E("the header (line 2) declares 10 vertices and 4 faces, but the file ends "
                                    "after 8 vertices and 0 faces")),
    Case("latin1.off", b"OFF # caf\xe9\n" + off()[4:], "", status=0),
    Case("relative_cube.obj", obj_cube(relative=True), "", status=0),
    Case("latin1.obj", obj_cube(comment="# mat\xe9riau"), "", status=0),
    Case("index_zero.obj", obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
         E("line 4: face refers to vertex 0, but OBJ vertices are numbered from 1 (or -1 back)")),
    Case("relative_too_far.obj", obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"),
         E("line 4: face refers to vertex -4, but only 3 vertices come before it")),
    Case("forward.obj", obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
         E("line 4: face refers to vertex 4, but the file has 3 vertices")),
    Case("beyond.obj", obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1000000000000000000000000000000\n"),
         E("line 4: face refers to vertex 1000000000000000000000000000000, but the file has only 5 lines")),
    Case("face_two.obj", obj("v 0 0 0\nv 1 0 0\nf 1 2\n"), E("line 3: a face needs at least 3 vertices, got 2")),
    Case("face_word.obj", obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 b 3\n"),
         E("line 4: face corner 'b' is not a vertex index")),
    Case("vertex_word.obj", obj("v 0 zero 0\n"), E("line 1: vertex 1 is not 3 numbers: 'v 0 zero 0'")),
    Case("vertex_short.obj", obj("v 0 0\n"), E("line 1: vertex 1 is not 3 numbers: 'v 0 0'")),
    Case("no_vertices.obj", obj("# nothing\ng group\n"), E("no vertices ('v' lines) in this OBJ file")),
    Case("points_only.obj", obj("".join(f"v {x} {y} {z}\n" for x, y, z in GRID)),
         E("mesh has no faces (a point cloud belongs in .ply, .xyz, .pcd or .npy)")),
    Case("binary.obj", b"v 0 0 0\n\x00\x01\x02", E("not an OBJ file: binary data (NUL byte at byte offset 8)")),
    Case("cut.stl", stl_binary(cut=30), E("truncated or corrupt binary STL: the header declares 12 triangles "
                                          "(684 bytes) but the file has 654 bytes")),
    Case("tiny.stl", b"\x00" * 50, E("not an STL file: 50 bytes, shorter than a binary STL header (84 bytes)")),
    Case("garbage.stl", b"solid x\nfacet normal a b c\n", r"(not a valid STL file: .*|no mesh could be read "
         r"from this STL file)"),
    Case("latin1.stl", stl_ascii("caf\xe9", "latin-1"), "", status=0),
    Case("solid_binary.stl", b"solid but binary" + stl_binary()[16:], "", status=0),
    # LAS / LAZ
    Case("cut.las", las(cut=100), r"the LAS header's 24 points of \d+ bytes need at least [\d.]+ (KB|bytes) "
         r"but the file holds [\d.]+ (KB|bytes) of data"),
    Case("header_only.las", las()[:200], r"not a valid LAS/LAZ file: .*"),
    Case("garbage.las", b"LASF" + bytes(300), r"not a valid LAS/LAZ file: .*"),
    Case("not_las.las", XYZ, r"not a valid LAS/LAZ file: .*"),
    Case("cut.laz", las(cut=60, compress=True), r"not a valid LAS/LAZ file: .*"),
    # paths
    Case("missing.ply", None, E("no such file")),
    Case("folder.ply", _folder, E("is a directory, expected a point cloud or mesh file")),
    Case("fifo.xyz", _fifo, E("is a FIFO (named pipe), not a regular file; save the data to a file first")),
    Case("loop.ply", _loop, E("Too many levels of symbolic links")),
    Case("dangling.ply", _dangling, E("is a broken symbolic link")),
    Case("cloud.foo", XYZ, E("unknown extension '.foo' (readable: .csv, .las, .laz, .npy, .npz, .obj, .off, "
                             ".pcd, .ply, .pts, .stl, .txt, .xyz)")),
    Case("noextension", XYZ, E("no file extension (readable: .csv, .las, .laz, .npy, .npz, .obj, .off, .pcd, "
                               ".ply, .pts, .stl, .txt, .xyz)")),
]

def option_case(*args, **kwargs) -> Case:
    """A valid input with a bad option: the message is the whole error text."""
    return Case(*args, whole=True, kind="option", **kwargs)


OPTION_CASES: list[Case] = [
    option_case("seed.xyz", XYZ, E("--seed must be an integer from 0 to 4294967295, got -1"), args=["--seed", "-1"]),
    option_case("seed_big.xyz", XYZ, E("--seed must be an integer from 0 to 4294967295, got 4294967296"),
         args=["--seed", str(2**32)]),
    option_case("sample.off", off(), E("--sample must be an integer from 10 to 100000000, got 1000000000000"),
         args=["--sample", "1000000000000"]),
    option_case("sample_small.off", off(), E("--sample must be an integer from 10 to 100000000, got 5"),
         args=["--sample", "5"]),
    option_case("parts_zero.xyz", XYZ, E("--parts must be an integer at least 1, got 0"), args=["--parts", "0"]),
    option_case("parts_many.xyz", XYZ, "{path}: " + E("--parts 1000000000 asks for more parts than the 24 points it "
                                               "has"), args=["--parts", "1000000000"]),
    option_case("depth.xyz", XYZ, E("--depth must be an integer at least 1, got 0; omit it for no limit"),
         args=["--depth", "0"]),
    option_case("tau.xyz", XYZ, E("convexity.tau must be a number in [0, 1], got 'abc'"),
         args=["--set", "convexity.tau=abc"]),
    option_case("tau_range.xyz", XYZ, E("convexity.tau must be a number in [0, 1], got 2.0"), args=["--set", "tau=2"]),
    option_case("set_form.xyz", XYZ, E("--set takes [METHOD.]NAME=VALUE, got 'tau'"), args=["--set", "tau"]),
    option_case("set_method.xyz", XYZ, E("--set nope.tau: unknown method 'nope'; methods: convexity, fuzzy"),
         args=["--set", "nope.tau=1"]),
    option_case("fallback.xyz", XYZ, E("--fallback must be one of convexity, fuzzy or none, got 'bogus'"),
         args=["--fallback", "bogus"]),
    option_case("same_output.xyz", XYZ, E("{out}/x.txt: given as both -o and --labels; each output needs its own file"),
         args=["-o", "{out}/x.txt", "--labels", "{out}/x.txt", "--overwrite"]),
    option_case("output_is_input.xyz", XYZ, E("{path}: is the input file; -o must name another file"),
         args=["-o", "{path}", "--overwrite"]),
    option_case("suffix.xyz", XYZ, r"\{out\}/parts\.stl: cannot write '\.stl' files \(writable: .*\)",
         args=["-o", "{out}/parts.stl"]),
    option_case("no_folder.xyz", XYZ, E("{out}/none/l.txt: output folder {out}/none does not exist"),
         args=["--labels", "{out}/none/l.txt"]),
    option_case("face_labels.xyz", XYZ, "{path}: " + E("--face-labels needs a mesh input (.off, .obj, .stl or a PLY "
                                                "with faces)"), args=["--face-labels", "{out}/f.txt"]),
    # names a format cannot hold are renamed to its convention (a warning, silenced by -q)
    option_case("names.csv", ATTRS, "", status=0, args=["-o", "{out}/p.xyz"]),
    option_case("space.csv", ATTRS.replace("température".encode(), b"t"), "", status=0, args=["-o", "{out}/p.txt"]),
    option_case("long_name.csv", ATTRS, "", status=0, args=["-o", "{out}/p.las"]),
    option_case("space_name.csv", ATTRS, "", status=0, args=["-o", "{out}/p.ply"]),
    option_case("return_range.csv", ATTRS.replace(b",1,2,3\n", b",99,2,3\n", 1),
                E("{out}/p.las: cannot hold the input's properties: 'return_number' holds values from 1 to 99, "
                  "outside the 0..15 of the LAS dimension of that name (rename it)"), args=["-o", "{out}/p.las"]),
    option_case("size.ply", ply_ascii(), E("--size: width and height must be from 16 to 8192 pixels, got "
                                    "'100000x100000'"), command="render",
         args=["-o", "{out}/a.png", "--size", "100000x100000"]),
    option_case("size_form.ply", ply_ascii(), E("--size must be WIDTHxHEIGHT in pixels, such as 1200x1000, got '12'"),
         command="render", args=["-o", "{out}/a.png", "--size", "12"]),
    option_case("level.ply", ply_ascii(), E("--level must be a level number (0, 1, ...) or 'all', got 'top'"),
         command="render", args=["-o", "{out}/a.png", "--level", "top"]),
    option_case("max_points.ply", ply_ascii(), E("--max-points must be an integer at least 1, got 0"), command="view",
         args=["-o", "{out}/a.html", "--max-points", "0"]),
]


def main(folder: str) -> None:
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    for case in CASES + OPTION_CASES:
        case.make(out)
    print(f"{len(CASES) + len(OPTION_CASES)} cases written to {out}")


if __name__ == "__main__":
    main(sys.argv[1])
