"""The HTML report, tested as a person would: paper2 swept with H and with
F, the report built by `sweepls report`, opened in headless Chromium,
screenshotted; the page must show its images and mark F's inverted hexes."""
import base64
import json
import os
import re
import shutil
import subprocess
import sys

import meshio
import numpy as np
import pytest

import sweepls
from conftest import BUILD, need, run_cli

MAGENTA = np.array([1.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    run_cli("gen", "paper2", "-o", d / "paper2.vol")
    for fn in ("H", "F"):
        run_cli("sweep", "--backend", "reference", "--functional", fn, d / "paper2.vol", "-o", d / f"{fn}.vtu",
                "--quality-json", d / f"{fn}.json")
    return d


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def browse(page, tmp, shot=None, height=2400):
    """Chromium headless: the DOM after load (and a screenshot)."""
    exe = chromium()
    need(exe, "chromium is not installed (Debian's chromium)")
    args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--disable-dev-shm-usage",
            f"--user-data-dir={tmp}/chromium-profile", "--virtual-time-budget=10000", f"--window-size=1300,{height}"]
    dom = subprocess.run(args + ["--dump-dom", f"file://{page}"], capture_output=True, text=True, timeout=180)
    assert dom.returncode == 0, dom.stderr[-2000:]
    if shot:
        p = subprocess.run(args + [f"--screenshot={shot}", f"file://{page}"], capture_output=True, text=True,
                           timeout=180)
        assert p.returncode == 0 and os.path.getsize(shot) > 10000, p.stderr[-2000:]
    return dom.stdout


def magenta_pixels(png):
    import matplotlib.image

    img = matplotlib.image.imread(png)[..., :3]
    return int(np.sum(np.all(np.abs(img - MAGENTA) < 0.1, axis=-1)))


def marks(dom):
    return {m[0]: (int(m[1]), int(m[2])) for m in
            re.findall(r'data-mesh="([^"]+)" data-cut-hexes="\d+" data-inverted-marked="(\d+)" '
                       r'data-worst-marked="(\d+)"', dom)}


def test_compare_report_in_chromium(meshes, tmp_path):
    page = tmp_path / "paper2-report.html"
    p = run_cli("report", meshes / "H.vtu", "--compare", meshes / "F.vtu", "--labels", "H,F", "-o", page)
    assert f"wrote {page}" in p.stderr
    text = page.read_text()
    # self-contained: every image embedded, nothing fetched
    imgs = re.findall(r'<img id="([^"]+)"[^>]*src="data:image/png;base64,([^"]+)"', text)
    assert [i for i, _ in imgs] == ["img-boundary", "img-cut", "img-histogram", "img-layers"]
    for _, b in imgs:
        assert base64.b64decode(b)[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(?!data:)', text)
    shot = tmp_path / "compare.png"
    dom = browse(page, tmp_path, shot)
    assert 'data-figures-shown="4"' in dom and "4 of 4 figures shown" in dom
    f_inv = json.load(open(meshes / "F.json"))["inverted"]
    assert f_inv > 0
    m = marks(dom)
    assert m["H"][0] == 0 and 0 < m["F"][0] <= f_inv, m
    # the summary table says what the CLI said
    row = re.search(r"inverted \(f_shape = 0\)</th>(.*?)</tr>", dom).group(1)
    assert re.findall(r">(\d+)</span>", row) == ["0", str(f_inv)]
    assert magenta_pixels(shot) > 200
    keep = os.path.join(BUILD, "report-paper2-screenshot.png")
    shutil.copyfile(shot, keep)  # for a person to look at (README's docs/report-paper2.png)


def test_inverted_marked_only_where_there_are_some(meshes, tmp_path):
    """F alone shows magenta (its inverted hexes); H alone shows none."""
    counts = {}
    for fn in ("H", "F"):
        page = tmp_path / f"{fn}.html"
        run_cli("report", meshes / f"{fn}.vtu", "-o", page)
        shot = tmp_path / f"{fn}.png"
        dom = browse(page, tmp_path, shot, height=1800)
        counts[fn] = magenta_pixels(shot)
        assert 'id="img-layers"' in dom
        assert len(re.findall(r'<tr class="inverted">', dom)) == (0 if fn == "H" else 10)
    assert counts["H"] == 0 and counts["F"] > 200, counts


def test_python_m_and_per_layer_data(meshes, tmp_path):
    """python -m sweepls report, default output name; the per-layer numbers
    are those of the mesh's own layers."""
    src = tmp_path / "F.vtu"
    shutil.copyfile(meshes / "F.vtu", src)
    p = subprocess.run([sys.executable, "-m", "sweepls", "report", str(src)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "F-report.html").exists()
    from sweepls import report

    d = report.load(str(src), "F")
    k, mn, mean = report.per_layer(d)
    mesh, _ = sweepls.sweep(meshes / "paper2.vol", functional="F", backend="reference")
    lay, f = mesh.cell_data["sweep_layer"][0], mesh.cell_data["f_shape"][0]
    assert k.tolist() == list(range(16))
    assert np.array_equal(mn, [f[lay == i].min() for i in k])
    assert np.allclose(mean, [f[lay == i].mean() for i in k], rtol=1e-12, atol=0)
    assert mn[0] == 0 and mn[5] > 0.5  # F inverts next to the source cap only


def test_not_a_sweep_has_no_layer_plot(meshes, tmp_path):
    m = meshio.read(meshes / "H.vtu")
    perm = np.random.default_rng(1).permutation(len(m.points))
    inv = np.argsort(perm)
    other = meshio.Mesh(m.points[perm], [("hexahedron", inv[m.cells[0].data])])
    path = tmp_path / "renumbered.vtu"
    meshio.write(path, other)
    run_cli("report", path, "-o", tmp_path / "r.html")
    text = (tmp_path / "r.html").read_text()
    assert 'id="img-layers"' not in text and "not a sweepls sweep" in text
    assert text.count("data:image/png;base64,") == 3


def test_report_errors_leave_nothing(meshes, tmp_path):
    out = tmp_path / "r.html"
    p = run_cli("report", tmp_path / "missing.vtu", "-o", out, check_rc=(2,))
    assert "missing.vtu" in p.stderr and not out.exists()
    p = run_cli("report", meshes / "H.vtu", "--compare", meshes / "F.vtu", "--labels", "A", "-o", out, check_rc=(2,))
    assert "labels: 1 labels for 2 meshes" in p.stderr and not out.exists()
    bad = os.path.join(os.path.dirname(__file__), "..", "bad", "mesh_truncated.vtk")
    p = run_cli("report", bad, "-o", out, check_rc=(2,))
    assert "mesh_truncated.vtk:" in p.stderr and not out.exists()
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".report-")]
    p = run_cli("report", "--help")
    assert "--compare" in p.stdout
