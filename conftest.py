"""Doctest collection: skip the thin aliases of old import paths (importing them only warns)."""

from pathlib import Path

_PACKAGE = Path(__file__).parent / "src" / "pointparts"

collect_ignore = [str(p) for p in _PACKAGE.glob("*.py") if "from ._moved import" in p.read_text(encoding="utf-8")]
