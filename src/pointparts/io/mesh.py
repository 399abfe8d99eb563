"""Triangle meshes: OFF and OBJ (read by hand, with line numbers in errors), STL (trimesh).

A reader returns the mesh vertices as ``points`` and its triangles as ``faces``;
:func:`pointparts.io.read_points` then samples the surface or keeps the vertices.
"""

from __future__ import annotations

import io
import os
import re
from typing import IO

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name
from .ply import _read_bytes

__all__ = ["parts_mtl", "read_obj", "read_off", "read_trimesh", "write_off", "write_parts_obj",
           "write_parts_off"]


def _strip(line: str) -> str:
    return line.split("#", 1)[0].strip()


def read_off(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read an OFF mesh (``OFF``, ``COFF``, ``NOFF`` headers; polygons become triangle fans).

    Parameters
    ----------
    file : str, PathLike or binary file
        ASCII OFF file.

    Returns
    -------
    PointCloudData
        Vertices as ``points`` (vertex normals of ``NOFF`` as ``normals``), ``faces``.

    Raises
    ------
    FileFormatError
        On a bad header or counts, a short file, a malformed line or an index out of range;
        the message gives the line number.

    Examples
    --------
    >>> d = read_off(io.BytesIO(b"OFF\\n3 1 0\\n0 0 0\\n1 0 0\\n0 1 0\\n3 0 1 2\\n"))
    >>> d.points.shape, d.faces.tolist()
    ((3, 3), [[0, 1, 2]])
    """
    name = source_name(file)
    raw = _read_bytes(file)
    if not raw.strip():
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    if raw[:4].upper() == b"OFF\x00" or b"\x00" in raw[:256]:
        msg = f"{name}: binary OFF is not supported (NUL byte near the start); save it as ASCII OFF"
        raise FileFormatError(msg)
    lines = raw.decode("latin-1").splitlines()  # comments may be in any 8-bit encoding; numbers are ASCII
    it = ((no, _strip(s)) for no, s in enumerate(lines, start=1))
    it = ((no, s) for no, s in it if s)
    no, first = next(it, (1, ""))
    m = re.match(r"^(ST)?(C)?(N)?(4)?OFF\b\s*(.*)$", first)
    if not m:
        msg = f"{name}: line {no}: expected an OFF header ('OFF', 'COFF', 'NOFF'), got {first[:40]!r}"
        raise FileFormatError(msg)
    has_normals = bool(m.group(3))
    if m.group(4):
        msg = f"{name}: line {no}: 4OFF (4D vertices) is not supported"
        raise FileFormatError(msg)
    rest = m.group(5).strip()
    if rest:
        count_no, count_line = no, rest
    else:
        count_no, count_line = next(it, (no + 1, ""))
    try:
        counts = [int(t) for t in count_line.split()]
    except ValueError:
        counts = []
    if len(counts) < 2 or min(counts[:2]) < 0:
        msg = (f"{name}: line {count_no}: expected 'vertex_count face_count edge_count', "
               f"got {count_line[:40]!r}")
        raise FileFormatError(msg)
    nv, nf = counts[0], counts[1]
    rows = [(n, s) for n, s in it]
    if len(rows) < nv + nf:
        have_v = min(len(rows), nv)
        have_f = max(len(rows) - nv, 0)
        msg = (f"{name}: the header (line {count_no}) declares {nv} vertices and {nf} faces, but the file "
               f"ends after {have_v} vertices and {have_f} faces")
        raise FileFormatError(msg)
    ncol = 6 if has_normals else 3
    verts = np.empty((nv, ncol))
    for i in range(nv):
        n, s = rows[i]
        tok = s.split()
        try:
            verts[i] = [float(t) for t in tok[:ncol]]
        except ValueError:
            msg = f"{name}: line {n}: vertex {i} is not {ncol} numbers: {s[:60]!r}"
            raise FileFormatError(msg) from None
        if len(tok) < ncol:
            msg = f"{name}: line {n}: vertex {i} has {len(tok)} values, expected {ncol}"
            raise FileFormatError(msg)
    tris: list[list[int]] = []
    for j in range(nf):
        n, s = rows[nv + j]
        try:
            tok = [int(t) for t in s.split()]
        except ValueError:
            tok = []
        k = tok[0] if tok else -1
        if k < 3 or len(tok) < k + 1:
            msg = f"{name}: line {n}: face {j} is not 'k i_1 ... i_k' with k >= 3: {s[:60]!r}"
            raise FileFormatError(msg)
        idx = tok[1:k + 1]
        bad = [v for v in idx if v < 0 or v >= nv]
        if bad:
            msg = f"{name}: line {n}: face {j} refers to vertex {bad[0]}, but there are {nv} vertices"
            raise FileFormatError(msg)
        tris.extend([idx[0], idx[t], idx[t + 1]] for t in range(1, k - 1))
    faces = np.array(tris, dtype=np.int64).reshape(-1, 3)
    return PointCloudData(points=verts[:, :3].copy(), normals=verts[:, 3:].copy() if has_normals else None,
                          faces=faces, source=name)


def write_off(file: str | os.PathLike | IO[bytes], data: PointCloudData) -> None:
    """Write the vertices and triangles of a mesh as ASCII OFF.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        A mesh whose ``points`` are its vertices (``faces`` set, ``face_index`` None).

    Raises
    ------
    FileFormatError
        If ``data`` has no faces over its points (OFF cannot hold a point cloud here).

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_off(buf, PointCloudData(np.eye(3), faces=np.array([[0, 1, 2]])))
    >>> read_off(io.BytesIO(buf.getvalue())).faces.tolist()
    [[0, 1, 2]]
    """
    if data.faces is None or data.face_index is not None:
        msg = f"{source_name(file)}: OFF output needs a mesh whose points are its vertices (use --vertices)"
        raise FileFormatError(msg)
    buf = io.StringIO()
    buf.write(f"OFF\n{data.n_points} {len(data.faces)} 0\n")
    np.savetxt(buf, data.points, fmt="%.17g")
    np.savetxt(buf, np.column_stack([np.full(len(data.faces), 3), data.faces]), fmt="%d")
    out = buf.getvalue().encode()
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            fh.write(out)
    else:
        file.write(out)


def _obj_index(name: str, no: int, token: bytes, n_before: int, n_lines: int) -> int:
    """0-based vertex index of an OBJ face corner ``v``, ``v/t``, ``v//n`` or ``v/t/n``."""
    head = token.split(b"/", 1)[0]
    try:
        i = int(head)
    except ValueError:
        msg = f"{name}: line {no}: face corner {token.decode('latin-1')!r} is not a vertex index"
        raise FileFormatError(msg) from None
    if i == 0:
        msg = f"{name}: line {no}: face refers to vertex 0, but OBJ vertices are numbered from 1 (or -1 back)"
        raise FileFormatError(msg)
    if i < 0:
        if -i > n_before:
            msg = (f"{name}: line {no}: face refers to vertex {i}, but only {n_before} vertices come "
                   "before it")
            raise FileFormatError(msg)
        return n_before + i
    if i > n_lines:  # no vertex of the file (and it may not fit in int64)
        msg = f"{name}: line {no}: face refers to vertex {i}, but the file has only {n_lines} lines"
        raise FileFormatError(msg)
    return i - 1


def read_obj(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read the vertices and faces of a Wavefront OBJ file (polygons become triangle fans).

    Read by hand, because trimesh 5.2.5 reads negative (relative) face indices wrongly: ``f -3
    -2 -1`` means the last three vertices defined so far (a cube written that way becomes one
    square in trimesh). Texture and normal indices (``v/t/n``), groups, materials, lines
    and points are ignored; names may be in any 8-bit encoding.

    Parameters
    ----------
    file : str, PathLike or binary file
        OBJ file.

    Returns
    -------
    PointCloudData
        Vertices as ``points`` and triangles as ``faces`` (None when the file has none).

    Raises
    ------
    FileFormatError
        On a vertex that is not three numbers, a face with fewer than 3 corners, or an
        index of no vertex; the message gives the line.

    Examples
    --------
    >>> d = read_obj(io.BytesIO(b"v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 1 1 0\\nf 1 2 3\\nf -3 -1 -2\\n"))
    >>> d.faces.tolist()
    [[0, 1, 2], [1, 3, 2]]
    """
    name = source_name(file)
    raw = _read_bytes(file)
    if not raw.strip():
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    nul = raw.find(b"\x00")
    if nul >= 0:
        msg = f"{name}: not an OBJ file: binary data (NUL byte at byte offset {nul})"
        raise FileFormatError(msg)
    verts: list[list[float]] = []
    tris: list[tuple[int, int, int]] = []
    corners_line: list[int] = []
    pending = b""
    lines = raw.split(b"\n")
    for no, line in enumerate(lines, start=1):
        line = pending + line.split(b"#", 1)[0].strip()
        if line.endswith(b"\\"):
            pending = line[:-1] + b" "
            continue
        pending = b""
        tok = line.split()
        if not tok:
            continue
        if tok[0] == b"v":
            try:
                verts.append([float(t) for t in tok[1:4]])
            except ValueError:
                verts.append([])
            if len(verts[-1]) != 3:
                text = line[:60].decode("latin-1")
                msg = f"{name}: line {no}: vertex {len(verts)} is not 3 numbers: {text!r}"
                raise FileFormatError(msg)
        elif tok[0] == b"f":
            if len(tok) < 4:
                msg = f"{name}: line {no}: a face needs at least 3 vertices, got {len(tok) - 1}"
                raise FileFormatError(msg)
            idx = [_obj_index(name, no, t, len(verts), len(lines)) for t in tok[1:]]
            tris.extend((idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1))
            corners_line.extend([no] * (len(idx) - 2))
    points = np.array(verts, dtype=np.float64).reshape(-1, 3)
    if not len(points):
        msg = f"{name}: no vertices ('v' lines) in this OBJ file"
        raise FileFormatError(msg)
    faces = np.array(tris, dtype=np.int64).reshape(-1, 3)
    bad = np.flatnonzero((faces >= len(points)).any(axis=1))
    if bad.size:
        f = int(bad[0])
        msg = (f"{name}: line {corners_line[f]}: face refers to vertex {int(faces[f].max()) + 1}, but the "
               f"file has {len(points)} vertices")
        raise FileFormatError(msg)
    return PointCloudData(points=points, faces=faces if len(faces) else None, source=name)


def _check_stl_size(name: str, raw: bytes) -> None:
    """Refuse a binary STL whose triangle count does not match its length (ASCII STL starts 'solid')."""
    count = int.from_bytes(raw[80:84], "little") if len(raw) >= 84 else -1
    if count >= 0 and len(raw) == 84 + 50 * count:
        return
    if raw.lstrip()[:5].lower() == b"solid":
        return
    if count < 0:
        msg = f"{name}: not an STL file: {len(raw)} bytes, shorter than a binary STL header (84 bytes)"
    else:
        msg = (f"{name}: truncated or corrupt binary STL: the header declares {count} triangles "
               f"({84 + 50 * count} bytes) but the file has {len(raw)} bytes")
    raise FileFormatError(msg)


def read_trimesh(file: str | os.PathLike | IO[bytes], *, file_type: str | None = None) -> PointCloudData:
    """Read an OBJ or STL mesh with trimesh (STL vertices are welded; nothing else is repaired).

    Parameters
    ----------
    file : str, PathLike or binary file
        Mesh file.
    file_type : str or None, default=None
        ``"obj"`` or ``"stl"``; None takes the file extension.

    Returns
    -------
    PointCloudData
        Vertices as ``points``, triangles as ``faces`` (None when the file has none).

    Raises
    ------
    FileFormatError
        If trimesh cannot parse the file.

    Examples
    --------
    >>> d = read_trimesh(io.BytesIO(b"v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 3\\n"), file_type="obj")
    >>> d.faces.tolist()
    [[0, 1, 2]]
    """
    import trimesh

    name = source_name(file)
    if file_type is None:
        file_type = os.path.splitext(name)[1].lstrip(".").lower()
    raw = _read_bytes(file)
    if not raw.strip():
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    if file_type == "stl":
        _check_stl_size(name, raw)
    try:
        loaded = trimesh.load(io.BytesIO(raw), file_type=file_type, process=False, maintain_order=True)
    except Exception as exc:  # trimesh raises many types for malformed input
        msg = f"{name}: not a valid {file_type.upper()} file: {type(exc).__name__}: {exc}"
        raise FileFormatError(msg) from None
    if isinstance(loaded, trimesh.Scene):
        meshes = [g for g in loaded.geometry.values() if isinstance(g, trimesh.Trimesh)]
        clouds = [g for g in loaded.geometry.values() if isinstance(g, trimesh.PointCloud)]
        loaded = trimesh.util.concatenate(meshes) if meshes else (clouds[0] if clouds else None)
    if isinstance(loaded, trimesh.PointCloud) and len(loaded.vertices):
        # Vertices without faces: read_points reports "mesh has no faces".
        return PointCloudData(points=np.asarray(loaded.vertices, dtype=np.float64).copy(), source=name)
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.vertices) == 0:
        msg = f"{name}: no mesh could be read from this {file_type.upper()} file"
        raise FileFormatError(msg)
    if file_type == "stl":
        # STL stores every triangle on its own: weld equal vertices so that they are shared.
        loaded.merge_vertices()
    faces = np.asarray(loaded.faces, dtype=np.int64).reshape(-1, 3)
    return PointCloudData(points=np.asarray(loaded.vertices, dtype=np.float64).copy(),
                          faces=faces if len(faces) else None, source=name)


def _write_bytes(file: str | os.PathLike | IO[bytes], out: bytes) -> None:
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            fh.write(out)
    else:
        file.write(out)


def write_parts_off(file: str | os.PathLike | IO[bytes], vertices: np.ndarray, faces: np.ndarray,
                    face_colors: np.ndarray) -> None:
    """Write a mesh as ASCII OFF with an RGB colour on every face (MeshLab shows them).

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    vertices : (v, 3) float
    faces : (f, 3) int
    face_colors : (f, 3) uint8

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_parts_off(buf, np.eye(3), np.array([[0, 1, 2]]), np.array([[255, 0, 0]], np.uint8))
    >>> buf.getvalue().decode().splitlines()[-1]
    '3 0 1 2 255 0 0'
    """
    buf = io.StringIO()
    buf.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
    np.savetxt(buf, np.asarray(vertices, dtype=np.float64), fmt="%.17g")
    rows = np.column_stack([np.full(len(faces), 3), np.asarray(faces),
                            np.asarray(face_colors, dtype=np.int64)])
    np.savetxt(buf, rows, fmt="%d")
    _write_bytes(file, buf.getvalue().encode())


def write_parts_obj(file: str | os.PathLike | IO[bytes], vertices: np.ndarray, faces: np.ndarray,
                    face_labels: np.ndarray, mtl_name: str | None = None) -> None:
    """Write a mesh as OBJ with one group (``g part_<k>``) and one material per part.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    vertices : (v, 3) float
    faces : (f, 3) int
    face_labels : (f,) int
        Part of every face; the faces are written part by part.
    mtl_name : str, optional
        Material library file the OBJ refers to (``mtllib``), whose ``part_<k>`` materials
        :func:`parts_mtl` writes; Blender and MeshLab colour the parts by them.

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_parts_obj(buf, np.eye(3), np.array([[0, 1, 2]]), np.array([4]))
    >>> buf.getvalue().decode().splitlines()[-3:]
    ['g part_4', 'usemtl part_4', 'f 1 2 3']
    """
    face_labels = np.asarray(face_labels, dtype=np.int64)
    buf = io.StringIO()
    buf.write("# pointparts: one group per part\n")
    if mtl_name:
        buf.write(f"mtllib {mtl_name}\n")
    np.savetxt(buf, np.asarray(vertices, dtype=np.float64), fmt="v %.17g %.17g %.17g")
    faces = np.asarray(faces, dtype=np.int64) + 1
    for label in np.unique(face_labels):
        buf.write(f"g part_{label}\nusemtl part_{label}\n")
        np.savetxt(buf, faces[face_labels == label], fmt="f %d %d %d")
    _write_bytes(file, buf.getvalue().encode())


def parts_mtl(colors: dict[int, np.ndarray]) -> bytes:
    """An MTL material library with one diffuse colour ``part_<k>`` per part.

    Examples
    --------
    >>> parts_mtl({0: np.array([255, 0, 0])}).decode().splitlines()[:2]
    ['newmtl part_0', 'Kd 1 0 0']
    """
    lines = []
    for label, rgb in sorted(colors.items()):
        kd = " ".join(f"{c / 255:.6g}" for c in np.asarray(rgb, dtype=np.float64))
        lines += [f"newmtl part_{label}", f"Kd {kd}", "Ka 0 0 0", "illum 1", ""]
    return "\n".join(lines).encode()


_readers = {".off": read_off, ".obj": read_obj, ".stl": read_trimesh}
_writers = {".off": write_off}
