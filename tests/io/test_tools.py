"""What the tools users have see in our files: the table of docs/FORMATS.md, row by row.

Each test opens our output with the real reader (CloudCompare's command line, pymeshlab,
PyVista/VTK, Open3D, laspy, trimesh, Python's csv module) and checks the labels it shows;
a reader that does not install here is skipped with the reason.
"""

from __future__ import annotations

import csv
import shutil
import subprocess

import numpy as np
import pytest

from pointparts import PointpartsWarning, datasets, decompose
from pointparts.io import PointCloudData, load_result, read_points, result_data, write_result_points

pytestmark = pytest.mark.slow  # real third-party programs (CloudCompare, Open3D, ...): CI runs them


@pytest.fixture(scope="module")
def case():
    shape = datasets.dumbbell(1200, random_state=2)
    result = decompose(shape.points, shape.normals, method="fuzzy", n_parts=3)
    data = PointCloudData(shape.points, normals=shape.normals, source="dumbbell")
    colors = result_data(data, result).colors
    return data, result, colors


@pytest.fixture(scope="module")
def outputs(case, tmp_path_factory):
    data, result, _ = case
    folder = tmp_path_factory.mktemp("out")

    def path(ext: str, **options):
        p = folder / f"parts{ext}"
        if not p.exists():
            write_result_points(p, data, result, **options)
        return p
    return path


@pytest.fixture(scope="module")
def mesh_case(tmp_path_factory):
    trimesh = pytest.importorskip("trimesh")
    folder = tmp_path_factory.mktemp("mesh")
    capsule = trimesh.creation.capsule(height=3.0, radius=0.6, count=[24, 24])
    capsule.export(folder / "capsule.off")
    data = read_points(folder / "capsule.off", sample=3000)
    result = decompose(data.points, data.normals, method="fuzzy", n_parts=3)
    for ext in (".ply", ".obj", ".off"):
        write_result_points(folder / f"parts{ext}", data, result)
    from pointparts.io import face_labels

    return folder, data, result, face_labels(data, result.labels)


# --- CloudCompare (Debian's cloudcompare, driven headless) ----------------------------------------

def _cloudcompare_fields(path, tmp_path, *, mesh=False):
    """The columns CloudCompare loads from ``path`` (a mesh: its vertices), by its ASCII export."""
    if shutil.which("CloudCompare") is None or shutil.which("xvfb-run") is None:
        pytest.skip("CloudCompare and xvfb-run are not installed (Debian: apt-get install cloudcompare xvfb)")
    out = tmp_path / "cc.asc"
    extract = ["-EXTRACT_VERTICES"] if mesh else []
    done = subprocess.run(["xvfb-run", "-a", "CloudCompare", "-SILENT", "-AUTO_SAVE", "OFF", "-O", str(path),
                           *extract, "-C_EXPORT_FMT", "ASC", "-ADD_HEADER", "-SAVE_CLOUDS", "FILE", str(out)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0 and out.exists(), done.stdout[-2000:] + done.stderr[-2000:]
    lines = out.read_text().splitlines()
    names = lines[0].lstrip("/").split()
    return names, np.loadtxt(lines[1:], ndmin=2)


def test_cloudcompare_shows_ply_labels_and_levels(case, outputs, tmp_path):
    _, result, _ = case
    names, table = _cloudcompare_fields(outputs(".ply"), tmp_path)
    levels = [f"level_{d}" for d in range(result.max_depth + 1)]
    assert {"label", *levels, "R", "G", "B", "Nx"} <= set(names)
    np.testing.assert_array_equal(table[:, names.index("label")], result.labels)
    np.testing.assert_array_equal(table[:, names.index("level_1")], result.labels_at_depth(1))


@pytest.mark.parametrize("ext", [".txt", ".csv", ".xyz"])
def test_cloudcompare_shows_text_columns_as_scalar_fields(case, outputs, tmp_path, ext):
    _, result, colors = case
    names, table = _cloudcompare_fields(outputs(ext), tmp_path)
    # CloudCompare 2.11 recognises x y z, normals and colours and loads every other column
    # as an unnamed scalar field, in file order: label first.
    assert names[:6] == ["X", "Y", "Z", "R", "G", "B"] and "Scalar_field" in names
    np.testing.assert_array_equal(table[:, names.index("Scalar_field")], result.labels)
    np.testing.assert_array_equal(table[:, 3:6], colors)


def test_cloudcompare_guesses_pts_columns_as_rgb_then_scalar(case, outputs, tmp_path):
    # Leica's x y z intensity r g b: CloudCompare's unattended import takes columns 4-6 for a
    # colour (the label, red, green) and the 7th for a scalar field (its dialog can say otherwise).
    data, result, colors = case
    names, table = _cloudcompare_fields(outputs(".pts"), tmp_path)
    assert names == ["X", "Y", "Z", "R", "G", "B", "Scalar_field"]
    np.testing.assert_allclose(table[:, :3], data.points, atol=1e-6)
    np.testing.assert_array_equal(table[:, 3], result.labels)
    np.testing.assert_array_equal(table[:, 4:7], colors)


def test_cloudcompare_shows_the_labelled_mesh(mesh_case, tmp_path):
    folder, data, result, _ = mesh_case
    names, table = _cloudcompare_fields(folder / "parts.ply", tmp_path, mesh=True)
    assert {"label", "level_1", "R", "G", "B"} <= set(names) and len(table) == len(data.vertices)
    assert set(np.unique(table[:, names.index("label")])) == set(np.unique(result.labels))


# --- MeshLab (pymeshlab) ---------------------------------------------------------------------------

def test_meshlab_shows_quality_and_colours(case, outputs):
    pymeshlab = pytest.importorskip("pymeshlab", reason="pymeshlab does not install here")
    _, result, colors = case
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(outputs(".ply")))
    m = ms.current_mesh()
    np.testing.assert_array_equal(m.vertex_scalar_array(), result.labels)
    np.testing.assert_allclose(m.vertex_color_matrix()[:, :3] * 255, colors, atol=0.6)


@pytest.mark.parametrize("ext", [".ply", ".off", ".obj"])
def test_meshlab_shows_the_parts_of_a_mesh(mesh_case, ext):
    pymeshlab = pytest.importorskip("pymeshlab", reason="pymeshlab does not install here")
    folder, data, result, per_face = mesh_case
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(folder / f"parts{ext}"))
    m = ms.current_mesh()
    assert m.face_number() == len(data.faces) and m.has_face_color()
    # One face colour per part, the same faces together as the labels.
    if ext == ".obj":
        per_face = np.sort(per_face, kind="stable")  # the faces are written part by part
    rgb = np.round(m.face_color_matrix()[:, :3] * 255).astype(int)
    _, colour_ids = np.unique(rgb, axis=0, return_inverse=True)
    assert len(np.unique(colour_ids)) == len(np.unique(per_face))
    pairs = np.unique(np.column_stack([colour_ids.ravel(), per_face]), axis=0)
    assert len(pairs) == len(np.unique(per_face))
    if ext == ".ply":
        np.testing.assert_array_equal(m.face_scalar_array(), per_face)
        assert set(np.unique(m.vertex_scalar_array())) == set(np.unique(per_face))


# --- ParaView / PyVista (VTK's readers) ------------------------------------------------------------

@pytest.mark.parametrize("ext", [".vtp", ".vtk"])
def test_pyvista_shows_vtk_point_data(case, outputs, ext):
    pv = pytest.importorskip("pyvista", reason="pyvista does not install here")
    pytest.importorskip("vtkmodules", reason="vtk (the vtk extra) does not install here")
    _, result, colors = case
    mesh = pv.read(outputs(ext))
    assert mesh.n_points == len(result.labels) and mesh.n_cells == len(result.labels)
    np.testing.assert_array_equal(mesh.point_data["label"], result.labels)
    np.testing.assert_array_equal(mesh.point_data["level_1"], result.labels_at_depth(1))
    np.testing.assert_array_equal(mesh.point_data["RGB"], colors)
    assert mesh.active_scalars_name == "label"


def test_pyvista_ply_keeps_only_colours_and_normals(outputs):
    # Why .vtp exists: VTK's PLY reader drops every other vertex property.
    pv = pytest.importorskip("pyvista", reason="pyvista does not install here")
    assert set(pv.read(outputs(".ply")).point_data.keys()) == {"RGB", "Normals"}


def test_pyvista_reads_the_labelled_mesh_colours(mesh_case):
    pv = pytest.importorskip("pyvista", reason="pyvista does not install here")
    folder, data, _, _ = mesh_case
    mesh = pv.read(folder / "parts.ply")
    assert mesh.n_cells == len(data.faces) and "RGB" in mesh.cell_data


# --- Open3D --------------------------------------------------------------------------------------------

def test_open3d_tensor_reader_sees_ply_labels(case, outputs):
    o3d = pytest.importorskip("open3d", reason="open3d does not install here")
    _, result, _ = case
    pc = o3d.t.io.read_point_cloud(str(outputs(".ply")))
    np.testing.assert_array_equal(pc.point["scalar_label"].numpy().ravel(), result.labels)
    np.testing.assert_array_equal(pc.point["quality"].numpy().ravel(), result.labels)
    np.testing.assert_array_equal(pc.point["scalar_level_1"].numpy().ravel(), result.labels_at_depth(1))


@pytest.mark.parametrize("ext", [".xyz", ".pts", ".ply", ".pcd"])
def test_open3d_reads_every_point(case, outputs, ext):
    o3d = pytest.importorskip("open3d", reason="open3d does not install here")
    data, result, colors = case
    pc = o3d.io.read_point_cloud(str(outputs(ext)))
    np.testing.assert_allclose(np.asarray(pc.points), data.points, atol=1e-5)
    if ext in (".ply", ".pcd"):
        np.testing.assert_allclose(np.asarray(pc.normals), data.normals, atol=1e-5)
    if ext != ".xyz":
        np.testing.assert_allclose(np.asarray(pc.colors) * 255, colors, atol=0.6)
    if ext == ".pts":
        t = o3d.t.io.read_point_cloud(str(outputs(ext)))
        np.testing.assert_array_equal(t.point["intensities"].numpy().ravel(), result.labels)


def test_open3d_reads_npz_with_its_keys(case, tmp_path):
    o3d = pytest.importorskip("open3d", reason="open3d does not install here")
    data, result, colors = case
    p = tmp_path / "o3d.npz"
    write_result_points(p, data, result, keys="open3d")
    pc = o3d.t.io.read_point_cloud(str(p))
    np.testing.assert_allclose(pc.point["positions"].numpy(), data.points)
    np.testing.assert_array_equal(pc.point["label"].numpy().ravel(), result.labels)
    np.testing.assert_array_equal(pc.point["level_1"].numpy().ravel(), result.labels_at_depth(1))
    np.testing.assert_allclose(pc.point["normals"].numpy(), data.normals)
    np.testing.assert_allclose(pc.point["colors"].numpy() * 255, colors, atol=1e-3)
    np.testing.assert_array_equal(read_points(p).attributes["label"], result.labels)  # we read it too


# --- laspy ---------------------------------------------------------------------------------------------

def _las_input(tmp_path, laspy):
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales = np.full(3, 0.001)
    header.offsets = np.array([500000.0, 4000000.0, 0.0])
    header.vlrs.append(laspy.vlrs.known.WktCoordinateSystemVlr(_WKT))
    header.global_encoding.wkt = True
    shape = datasets.dumbbell(1200, random_state=2)
    las = laspy.LasData(header)
    xyz = shape.points * 10 + header.offsets
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.classification = np.full(len(xyz), 2, dtype=np.uint8)
    path = tmp_path / "in.las"
    las.write(path)
    return path


_WKT = ('PROJCS["WGS 84 / UTM zone 33N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,'
        '298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION['
        '"Transverse_Mercator"],PARAMETER["central_meridian",15],PARAMETER["scale_factor",0.9996],'
        'PARAMETER["false_easting",500000],UNIT["metre",1],AUTHORITY["EPSG","32633"]]')


def _wkt(las):
    from laspy.vlrs.known import WktCoordinateSystemVlr

    return [v.string for v in las.header.vlrs if isinstance(v, WktCoordinateSystemVlr)]


def test_las_keeps_header_crs_scale_and_format(tmp_path):
    laspy = pytest.importorskip("laspy", reason="laspy (the las extra) is not installed")
    source = _las_input(tmp_path, laspy)
    data = read_points(source)
    result = decompose(data.points, method="fuzzy", n_parts=3)
    for ext in (".las", ".laz"):
        out = tmp_path / f"parts{ext}"
        write_result_points(out, data, result, classification="label")
        got, was = laspy.read(out), laspy.read(source)
        assert got.header.point_format.id == was.header.point_format.id == 6
        np.testing.assert_array_equal(got.header.scales, was.header.scales)
        np.testing.assert_array_equal(got.header.offsets, was.header.offsets)
        assert _wkt(got) == _wkt(was) == [_WKT] and got.header.global_encoding.wkt
        np.testing.assert_array_equal(got.X, was.X)  # the stored integers themselves
        np.testing.assert_array_equal(got.label, result.labels)
        np.testing.assert_array_equal(got.classification, result.labels)
        np.testing.assert_array_equal(got.input_classification, was.classification)
        assert got.header.are_points_compressed == (ext == ".laz")
    assert (tmp_path / "parts.laz").stat().st_size < 0.5 * (tmp_path / "parts.las").stat().st_size


# --- other readers -----------------------------------------------------------------------------------

def test_csv_is_comma_separated_with_one_row_of_names(case, outputs):
    _, result, _ = case
    with open(outputs(".csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:3] == ["x", "y", "z"]
    assert [int(r["label"]) for r in rows] == result.labels.tolist()


def test_trimesh_sees_one_group_per_part(mesh_case):
    trimesh = pytest.importorskip("trimesh")
    folder, _, _, per_face = mesh_case
    scene = trimesh.load(folder / "parts.obj", group_material=False, split_object=True, process=False)
    assert len(scene.geometry) == len(np.unique(per_face))
    assert sorted(len(g.faces) for g in scene.geometry.values()) == sorted(np.bincount(per_face).tolist())


def test_our_viewers_read_our_files_back(case, outputs, mesh_case):
    _, result, _ = case
    for ext in (".ply", ".txt", ".csv", ".pcd", ".npz"):
        _, tree = load_result(outputs(ext))
        np.testing.assert_array_equal(tree.labels_at_depth(tree.max_depth), result.labels)
    folder, data, _, _ = mesh_case
    points, tree = load_result(folder / "parts.ply")
    assert len(points) == len(data.vertices) and tree.n_points == len(data.vertices)


def test_mesh_read_by_its_vertices_keeps_their_normals(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    trimesh.creation.capsule(height=3.0, radius=0.6, count=[16, 16]).export(tmp_path / "c.off")
    data = read_points(tmp_path / "c.off", vertices=True)
    result = decompose(data.points, data.normals, method="fuzzy", n_parts=2)
    write_result_points(tmp_path / "parts.ply", data, result)
    import plyfile

    ply = plyfile.PlyData.read(str(tmp_path / "parts.ply"))
    vertex = ply["vertex"]
    np.testing.assert_allclose(np.column_stack([vertex["nx"], vertex["ny"], vertex["nz"]]), data.normals)
    np.testing.assert_array_equal(vertex["scalar_label"], result.labels)
    np.testing.assert_array_equal(np.vstack(ply["face"]["vertex_indices"]), data.faces)


NAMES = {"return number": "return_number", "température": "temperature", "a" * 44: "a" * 32}


@pytest.fixture(scope="module")
def named(case):
    data, result, _ = case
    n = data.n_points
    values = {name: np.arange(n, dtype=np.int32) * (i + 2) for i, name in enumerate(NAMES)}
    values["return number"] %= 16  # becomes LAS's own return_number: 4 bits
    return PointCloudData(data.points, normals=data.normals, attributes=values), result, values


def _renamed_write(named, path):
    data, result, _ = named
    with pytest.warns(PointpartsWarning, match="property names are") as record:
        write_result_points(path, data, result)
    return str(record[0].message)


def test_laspy_reads_renamed_extra_bytes(named, tmp_path):
    laspy = pytest.importorskip("laspy", reason="laspy (the las extra) is not installed")
    message = _renamed_write(named, tmp_path / "p.las")
    assert message.endswith("renamed 'return number' -> 'return_number', 'température' -> 'temperature', "
                            f"'{'a' * 44}' -> '{'a' * 32}'")
    las = laspy.read(tmp_path / "p.las")
    for old, new in NAMES.items():
        np.testing.assert_array_equal(las[new], named[2][old])


@pytest.mark.parametrize("ext", [".vtp", ".vtk"])
def test_pyvista_reads_renamed_arrays(named, tmp_path, ext):
    pv = pytest.importorskip("pyvista", reason="pyvista does not install here")
    pytest.importorskip("vtkmodules", reason="vtk (the vtk extra) does not install here")
    _renamed_write(named, tmp_path / f"p{ext}")
    mesh = pv.read(tmp_path / f"p{ext}")
    for old, new in [("return number", "return_number"), ("température", "temperature")]:
        np.testing.assert_array_equal(mesh.point_data[new], named[2][old])


def test_csv_module_reads_renamed_columns_in_utf8(named, tmp_path):
    message = _renamed_write(named, tmp_path / "p.csv")
    assert message.endswith("renamed 'return number' -> 'return_number'")  # UTF-8 keeps the accent
    with open(tmp_path / "p.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["température"]) for r in rows] == named[2]["température"].tolist()
    assert [int(r["return_number"]) for r in rows] == named[2]["return number"].tolist()
