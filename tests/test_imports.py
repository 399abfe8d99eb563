"""``import pointparts`` and ``pointparts --version`` load no numerical library; the API is unchanged."""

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
