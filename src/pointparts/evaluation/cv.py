"""Choosing a setting by cross-validation over benchmark categories.

Each candidate setting has been scored per model (a ``models.csv`` of ``pointparts benchmark
--report``, or :meth:`BenchmarkResult.rows`). For every category in turn, the setting with the
lowest mean score over the *other* categories is chosen, and scored on the held-out category;
the mean of those held-out scores (the fold mean) says how well the choice generalises to
categories it was not made on, next to the full-set mean of each setting. Category means are
averaged with equal weight, as the benchmark's per-category tables are.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import FileFormatError, InvalidInputError

__all__ = ["CategoryCV", "category_cv", "read_scores"]


def read_scores(path: str | os.PathLike, metric: str = "ri") -> dict[str, tuple[str, float]]:
    """``{model id: (category, score)}`` from a benchmark report's ``models.csv``."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        msg = f"{path}: cannot read the per-model scores ({exc})"
        raise FileFormatError(msg) from None
    if not rows or not {"id", "category", metric} <= set(rows[0]):
        msg = f"{path}: not a models.csv with id, category and {metric!r} columns"
        raise FileFormatError(msg)
    return {row["id"]: (row["category"], float(row[metric])) for row in rows}


@dataclass(frozen=True)
class CategoryCV:
    """Leave-one-category-out choice of a setting.

    Attributes
    ----------
    fold_mean : float
        Mean over categories of the held-out score of the setting chosen without them.
    choices : dict
        ``{held-out category: setting chosen on the others}``.
    full : dict
        ``{setting: mean of the category means}`` over every category.
    best : str
        The setting with the lowest full-set mean.
    """

    fold_mean: float
    choices: dict[str, str]
    full: dict[str, float]
    best: str


def category_cv(scores: Mapping[str, Mapping[str, tuple[str, float]]]) -> CategoryCV:
    """Leave-one-category-out cross-validation of settings scored on the same models.

    Parameters
    ----------
    scores : mapping
        ``{setting: {model id: (category, score)}}``, lower is better, every setting scored on
        the same models.

    Returns
    -------
    CategoryCV

    Examples
    --------
    >>> a = {"1": ("cup", 0.1), "2": ("cup", 0.3), "3": ("ant", 0.2)}
    >>> b = {"1": ("cup", 0.1), "2": ("cup", 0.1), "3": ("ant", 0.4)}
    >>> cv = category_cv({"a": a, "b": b})
    >>> cv.choices, cv.best, round(cv.fold_mean, 3)
    ({'ant': 'b', 'cup': 'a'}, 'a', 0.3)
    """
    names = list(scores)
    if not names:
        msg = "category_cv needs at least one setting"
        raise InvalidInputError(msg)
    models = sorted(scores[names[0]])
    for name in names[1:]:
        if sorted(scores[name]) != models:
            msg = f"setting {name!r} is scored on other models than {names[0]!r}"
            raise InvalidInputError(msg)
    categories = sorted({scores[names[0]][m][0] for m in models})
    means = {name: {c: _mean(v for m, (cat, v) in scores[name].items() if cat == c) for c in categories}
             for name in names}
    full = {name: float(np.mean(list(means[name].values()))) for name in names}
    choices, held_out = {}, []
    for c in categories:
        others = [k for k in categories if k != c] or categories
        chosen = min(names, key=lambda name: (np.mean([means[name][k] for k in others]), names.index(name)))
        choices[c] = chosen
        held_out.append(means[chosen][c])
    return CategoryCV(fold_mean=float(np.mean(held_out)), choices=choices, full=full,
                      best=min(names, key=lambda name: (full[name], names.index(name))))


def _mean(values: Iterable[float]) -> float:
    return float(np.mean(list(values)))
