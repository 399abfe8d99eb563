"""Tests of pointparts.evaluation.cv: leave-one-category-out choice of a setting."""

from __future__ import annotations

import pytest

from pointparts.errors import FileFormatError, InvalidInputError
from pointparts.evaluation.cv import category_cv, read_scores


def test_a_setting_that_wins_only_where_it_was_chosen_loses_on_the_folds():
    # "tuned" is best on cups and birds together (mean 0.15 against 0.2) but fails the ants;
    # "plain" is 0.2 everywhere. Full set: tuned (0.1 + 0.2 + 0.5) / 3 = 0.2667, plain 0.2.
    # Fold cup: chosen on bird+ant: plain (0.2 vs 0.35) -> 0.2; fold bird: on cup+ant: plain
    # (0.2 vs 0.3) -> 0.2; fold ant: on cup+bird: tuned (0.15 vs 0.2) -> 0.5. Mean 0.3.
    plain = {"1": ("cup", 0.2), "2": ("bird", 0.2), "3": ("ant", 0.2)}
    tuned = {"1": ("cup", 0.1), "2": ("bird", 0.2), "3": ("ant", 0.5)}
    cv = category_cv({"plain": plain, "tuned": tuned})
    assert cv.choices == {"ant": "tuned", "bird": "plain", "cup": "plain"}
    assert cv.fold_mean == pytest.approx(0.3)
    assert cv.full == pytest.approx({"plain": 0.2, "tuned": 0.8 / 3})
    assert cv.best == "plain"


def test_settings_must_share_their_models():
    with pytest.raises(InvalidInputError, match="other models"):
        category_cv({"a": {"1": ("cup", 0.1)}, "b": {"2": ("cup", 0.1)}})


def test_read_scores_from_a_report(tmp_path):
    path = tmp_path / "models.csv"
    path.write_text("id,category,parts,ri\n1,human,5,0.125000\n21,cup,2,0.250000\n", encoding="utf-8")
    assert read_scores(path) == {"1": ("human", 0.125), "21": ("cup", 0.25)}
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(FileFormatError, match="not a models.csv"):
        read_scores(tmp_path / "bad.csv")
