"""``import pointparts``, ``--version`` and the registry load no numerical library; the API is unchanged."""

from __future__ import annotations

import subprocess
import sys

import pointparts

HEAVY = ("numpy", "scipy", "igl", "edt", "maxflow", "rich", "plyfile")


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
                         check=True, capture_output=True, text=True)
    return set(out.stdout.split())


def test_import_and_version_load_no_numerical_library():
    assert not _modules_after("import pointparts") & set(HEAVY)
    loaded = _modules_after("from pointparts.cli import main\nmain(['--version'])")
    assert not loaded & set(HEAVY)
    assert "pointparts._decompose" not in loaded


def test_version_is_printed_before_the_subcommand_only():
    from pointparts.cli import _asks_version

    assert _asks_version(["--version"]) and _asks_version(["-q", "--version"])
    assert not _asks_version(["decompose", "--version"]) and not _asks_version([])


def test_every_public_name_resolves_to_its_object():
    from pointparts import _decompose, convexity, evaluation, io, result

    for name in pointparts.__all__:
        assert getattr(pointparts, name) is not None
    assert pointparts.decompose is _decompose.decompose
    assert pointparts.ConvexityOptions is convexity.ConvexityOptions
    assert pointparts.Decomposition is result.Decomposition
    assert pointparts.io is io and pointparts.evaluation is evaluation
    assert set(pointparts.METHODS) >= {"convexity", "fuzzy"}
    assert set(pointparts.__all__) <= set(dir(pointparts))


def test_decompose_refuses_a_bad_file_before_loading_the_methods(tmp_path):
    """The parser lists the methods' options from their declarations alone; scipy comes after reading."""
    bad = tmp_path / "bad.ply"
    bad.write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n")
    for source in (tmp_path / "missing.ply", bad):
        code = (f"from pointparts.cli import main\n"
                f"assert main(['decompose', {str(source)!r}, '-o', {str(tmp_path / 'out.ply')!r}]) == 1")
        loaded = _modules_after(code)
        assert not loaded & {"scipy", "igl", "edt", "maxflow", "pointparts._decompose"}
        assert {"pointparts.convexity._options", "pointparts.fuzzy._options"} <= loaded
    assert not (tmp_path / "out.ply").exists()


def test_the_registry_loads_without_the_methods_and_runs_them_when_called():
    loaded = _modules_after("import pointparts\nassert set(pointparts.METHODS) == {'convexity', 'fuzzy'}")
    assert not loaded & {"scipy", "pointparts.convexity._pipeline", "pointparts.fuzzy._pipeline"}
    code = ("import sys, pointparts\n"
            "from pointparts import METHODS, datasets\n"
            "shape = datasets.dumbbell(800, random_state=0)\n"
            "options = METHODS['convexity'].options(n_samples=300, resolution=48)\n"
            "result = pointparts.decompose(shape.points, shape.normals, method=options)\n"
            "assert result.params['method'] == 'convexity' and result.n_parts >= 2, result.n_parts\n")
    assert "pointparts.convexity._pipeline" in _modules_after(code)


def test_the_method_packages_public_names_are_their_objects_after_a_run():
    """A submodule imported by the pipeline must not shadow a public name (``fuzzy.simplify``)."""
    import types

    from pointparts import convexity, datasets, fuzzy

    shape = datasets.dumbbell(600, random_state=0)
    for method in ("convexity", "fuzzy"):
        pointparts.decompose(shape.points, shape.normals, method=method, n_jobs=1)
    for package in (convexity, fuzzy):
        for name in package.__all__:
            assert not isinstance(getattr(package, name), types.ModuleType), f"{package.__name__}.{name}"
        assert set(package.__all__) <= set(dir(package))

