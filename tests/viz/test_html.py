"""Tests of pointparts.viz.html: the self-contained HTML viewer, checked in a real headless browser."""

from __future__ import annotations

import base64
import html
import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from pointparts import tree_from_levels
from pointparts.cli import main
from pointparts.errors import InvalidInputError, MissingDependencyError
from pointparts.io import PointCloudData, write_points
from pointparts.viz import viewer_figure, write_html

pytest.importorskip("plotly", reason="the HTML viewer needs the viewer extra (plotly)")


def _table(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A table: a top slab and four legs; levels (top | legs) then (top | each leg)."""
    top = rng.uniform([-2.0, -1.0, 0.0], [2.0, 1.0, 0.3], size=(1500, 3))
    legs, which = [], []
    for i, (x, y) in enumerate([(-1.7, -0.7), (1.7, -0.7), (-1.7, 0.7), (1.7, 0.7)]):
        legs.append(rng.uniform([x - 0.15, y - 0.15, -2.0], [x + 0.15, y + 0.15, 0.0], size=(400, 3)))
        which.append(np.full(400, i + 1))
    points = np.vstack([top, *legs])
    fine = np.concatenate([np.zeros(1500, dtype=int), *which])
    return points, np.stack([np.zeros(len(points), dtype=int), (fine > 0).astype(int), fine])


@pytest.fixture
def table():
    points, levels = _table(np.random.default_rng(7))
    return points, tree_from_levels(levels)


def _decode(spec: dict) -> np.ndarray:
    arr = np.frombuffer(base64.b64decode(spec["bdata"]), dtype=np.dtype(spec["dtype"]).newbyteorder("<"))
    if "shape" in spec:
        arr = arr.reshape([int(v) for v in spec["shape"].split(",")])
    return arr


# --- the figure and the file ---------------------------------------------------------------


def test_dropdown_switches_levels_with_the_right_parts(table):
    points, tree = table
    fig = viewer_figure(points, tree)
    menu = fig.layout.updatemenus[0]
    assert [b.label for b in menu.buttons] == ["level 1: 2 parts", "level 2: 5 parts"]
    assert menu.active == 1  # opens on the finest level
    for d, button in zip((1, 2), menu.buttons, strict=True):
        update = button.args[0]
        node = tree.nodes_at_depth(d)
        np.testing.assert_array_equal(_decode(update["marker.color"][0]), node)
        custom = _decode(update["customdata"][0])
        np.testing.assert_array_equal(custom[:, 0], node)  # hover: tree node
        np.testing.assert_array_equal(custom[:, 1], tree.size[node])  # hover: part size
        np.testing.assert_array_equal(custom[:, 2], tree.labels_at_depth(d))  # hover: label, as in the files
        assert "part %{customdata[2]}" in update["hovertemplate"][0]
        # The legend of the level: a coloured square, the label and the size of every part.
        legend = button.args[1]["annotations"][-1]["text"]
        for label in np.unique(tree.labels_at_depth(d)):
            at = np.flatnonzero(tree.labels_at_depth(d) == label)[0]
            r, g, b = tree.colors()[node[at]]
            square = f'<span style="color:rgb({r},{g},{b})">\u25a0</span>'
            assert f"{square} {label}: {tree.size[node[at]]:,}" in legend
    assert fig.layout.annotations[-1].text == menu.buttons[-1].args[1]["annotations"][-1]["text"]
    trace = fig.data[0]
    assert len(trace.x) == len(points)
    # Colour scale: node i is drawn in tree.colors()[i].
    marker = trace.marker
    positions = [pos for pos, _ in marker.colorscale]
    for node in range(tree.n_nodes):
        t = (node - marker.cmin) / (marker.cmax - marker.cmin)
        band = int(np.searchsorted(positions, t))  # first stop at or after t: the band's end
        r, g, b = tree.colors()[node]
        assert marker.colorscale[band - 1][1] == marker.colorscale[band][1] == f"rgb({r},{g},{b})"
    assert fig.layout.scene.aspectmode == "data"


def test_large_clouds_show_a_seeded_subsample_and_say_so(table, tmp_path):
    points, tree = table
    fig = viewer_figure(points, tree, max_points=1000, random_state=4)
    assert len(fig.data[0].x) == 1000
    assert "random subsample of 1,000 of the 3,100 points" in fig.layout.annotations[0].text
    again = viewer_figure(points, tree, max_points=1000, random_state=4)
    np.testing.assert_array_equal(np.asarray(fig.data[0].x), np.asarray(again.data[0].x))
    # The hover size is the part's size in the full cloud, not in the subsample.
    custom = _decode(fig.layout.updatemenus[0].buttons[0].args[0]["customdata"][0])
    assert set(custom[:, 1].tolist()) == {1500, 1600}
    out = write_html(tmp_path / "v.html", points, tree, max_points=1000)
    assert "random subsample of 1,000 of the 3,100 points" in out.read_text(encoding="utf-8")
    assert "subsample" not in json.dumps(viewer_figure(points, tree).layout.to_plotly_json())


def test_html_is_self_contained(table, tmp_path):
    out = write_html(tmp_path / "v.html", *table, title="my table")
    page = out.read_text(encoding="utf-8")
    assert "<title>my table</title>" in page
    assert len(page) > 3_000_000  # plotly.js is embedded
    assert not re.search(r"<script[^>]+src=", page)  # nothing fetched from the network


def test_bad_input(table, tmp_path):
    points, tree = table
    with pytest.raises(InvalidInputError, match="tree describes 3100 points but points has 5"):
        viewer_figure(points[:5], tree)
    with pytest.raises(InvalidInputError, match="max_points must be at least 1"):
        viewer_figure(points, tree, max_points=0)
    with pytest.raises(InvalidInputError, match="marker_size must be a positive number"):
        viewer_figure(points, tree, marker_size=-1)
    with pytest.raises(InvalidInputError, match="at most the tree's max depth 2"):
        viewer_figure(points, tree, levels=[1, 4])
    out = tmp_path / "v.html"
    out.write_text("keep")
    with pytest.raises(InvalidInputError, match="output file exists"):
        write_html(out, points, tree)
    assert out.read_text() == "keep"


def test_missing_plotly_names_the_extra(table, monkeypatch):
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)
    with pytest.raises(MissingDependencyError, match=r"pip install pointparts\[viewer\]"):
        viewer_figure(*table)


def test_cli_view(tmp_path, capsys):
    points, levels = _table(np.random.default_rng(2))
    attrs = {f"level_{d}": row.astype(np.int32) for d, row in enumerate(levels)}
    result = tmp_path / "result.ply"
    write_points(result, PointCloudData(points, attributes=attrs))
    out = tmp_path / "out.html"
    assert main(["-q", "view", str(result), "-o", str(out), "--max-points", "2000"]) == 0
    page = out.read_text(encoding="utf-8")
    assert "level 2: 5 parts" in page and "random subsample of 2,000 of the 3,100 points" in page
    assert main(["-q", "view", str(result), "-o", str(out)]) == 1
    assert "output file exists" in capsys.readouterr().err
    assert main(["-q", "view", str(tmp_path / "none.ply"), "-o", str(tmp_path / "x.html")]) == 1
    assert "none.ply: no such file" in capsys.readouterr().err


# --- in a real browser ---------------------------------------------------------------------

# Recorded into the page: uncaught errors, rejected promises and console errors; after load,
# every drop-down button is applied as a click would (Plotly[method](gd, ...args)) and the
# resulting colours are recorded. The result goes into <pre id="pp-probe"> for --dump-dom.
_PROBE = """<script>
window.__pp = {errors: [], levels: []};
window.addEventListener("error", function (e) { window.__pp.errors.push("Uncaught " + e.message); });
window.addEventListener("unhandledrejection", function (e) {
  window.__pp.errors.push("Unhandled " + e.reason);
});
(function () {
  var orig = console.error;
  console.error = function () {
    window.__pp.errors.push("console.error " + Array.prototype.join.call(arguments, " "));
    orig.apply(console, arguments);
  };
})();
window.addEventListener("load", function () {
  setTimeout(function () {
    var out = document.createElement("pre"); out.id = "pp-probe";
    var done = function () { out.textContent = JSON.stringify(window.__pp); document.body.appendChild(out); };
    try {
      var gd = document.querySelector(".plotly-graph-div");
      window.__pp.canvases = gd.querySelectorAll("canvas").length;
      var chain = Promise.resolve();
      gd.layout.updatemenus[0].buttons.forEach(function (b) {
        chain = chain.then(function () { return Plotly[b.method].apply(null, [gd].concat(b.args)); })
          .then(function () {
            var t = gd._fullData[0];
            window.__pp.levels.push({label: b.label, color: Array.from(t.marker.color),
                                     size: t.customdata.map(function (c) { return c[1]; })});
          });
      });
      chain.catch(function (e) { window.__pp.errors.push("restyle " + e); }).then(done);
    } catch (e) { window.__pp.errors.push("probe " + e); done(); }
  }, 300);
});
</script>"""


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    pytest.skip("no headless browser: chromium is not on PATH (.ci/run installs Debian's chromium; "
                "locally: apt-get install chromium)")


def _browse(tmp_path, page, *extra) -> subprocess.CompletedProcess:
    args = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1000,700",
            "--virtual-time-budget=15000", *extra, page.as_uri()]
    return subprocess.run(args, capture_output=True, text=True, timeout=180, check=False)


def _probe(tmp_path, page) -> dict:
    probed = tmp_path / f"probe-{page.name}"
    probed.write_text(page.read_text(encoding="utf-8").replace("<head>", "<head>" + _PROBE, 1),
                      encoding="utf-8")
    run = _browse(tmp_path, probed, "--dump-dom")
    found = re.search(r'<pre id="pp-probe">(.*?)</pre>', run.stdout, re.S)
    assert found, f"the page did not finish loading in chromium; stderr: {run.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


def test_probe_reports_javascript_errors(tmp_path):
    # The check below must be able to fail: a page with a broken script is reported.
    page = tmp_path / "broken.html"
    page.write_text("<html><head></head><body><script>undefinedFunction();</script></body></html>")
    report = _probe(tmp_path, page)
    assert any("Uncaught" in e and "undefinedFunction" in e for e in report["errors"])


@pytest.mark.slow
def test_viewer_in_headless_chromium(table, tmp_path):
    points, tree = table
    page = write_html(tmp_path / "viewer.html", points, tree)
    report = _probe(tmp_path, page)
    assert report["errors"] == []
    assert report["canvases"] >= 1  # the WebGL scene exists
    assert [lv["label"] for lv in report["levels"]] == ["level 1: 2 parts", "level 2: 5 parts"]
    for d, level in zip((1, 2), report["levels"], strict=True):
        node = tree.nodes_at_depth(d)
        assert level["color"] == node.tolist()
        assert level["size"] == tree.size[node].tolist()

    shot = tmp_path / "shot.png"
    run = _browse(tmp_path, page, f"--screenshot={shot}")
    assert shot.is_file(), f"no screenshot; stderr: {run.stderr[-2000:]}"
    image = pytest.importorskip("PIL.Image")
    with image.open(shot) as img:
        pixels = np.asarray(img.convert("RGB")).astype(float)
    assert pixels.shape == (700, 1000, 3)
    flat = pixels.reshape(-1, 3)
    coloured = flat[(np.ptp(flat, axis=1) > 40)]
    assert len(coloured) > 0.02 * len(flat), "the screenshot is blank"
    # The points are drawn in their parts' colours (the page opens on level 2).
    for node in np.unique(tree.nodes_at_depth(2)):
        c = tree.colors()[node].astype(float)
        close = np.linalg.norm(coloured - c, axis=1) < 40
        assert close.sum() > 50, f"part {node} is not visible in the screenshot"
