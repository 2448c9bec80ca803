"""sweepls.sweep against the CLI's .vtu and quality JSON, sweeps from
arrays, sweepls.quality on both backends, meshio round trips, the layer
numbering, and bad volumes."""
import json
import math
import os

import meshio
import numpy as np
import pytest

import sweepls
from conftest import ROOT, need, run_cli, same_bits


@pytest.fixture(scope="module")
def paper2(tmp_path_factory):
    d = tmp_path_factory.mktemp("paper2")
    run_cli("gen", "paper2", "-o", d / "paper2.vol")
    return d / "paper2.vol"


def json_nan(v):
    return math.nan if v is None else v


def assert_summary_equal(ours, cli):
    assert ours["elements"] == cli["elements"] and ours["inverted"] == cli["inverted"]
    assert ours["histogram"] == cli["histogram"]
    for k in ("f_shape", "shape"):
        for s, v in cli[k].items():
            assert same_bits(ours[k][s], json_nan(v)), (k, s, ours[k][s], v)


@pytest.mark.parametrize("functional", ["H", "F"])
def test_sweep_equals_cli_vtu(paper2, backend, functional, tmp_path):
    vtu, qj = tmp_path / "cli.vtu", tmp_path / "cli.json"
    run_cli("sweep", "--backend", backend, "--functional", functional, paper2, "-o", vtu, "--quality-json", qj)
    cli = meshio.read(vtu)
    mesh, summary = sweepls.sweep(paper2, functional=functional, backend=backend)
    assert summary["backend"] == backend
    assert same_bits(mesh.points, cli.points)
    assert np.array_equal(mesh.cells[0].data, cli.cells_dict["hexahedron"])
    for name in ("f_shape", "shape"):
        assert same_bits(mesh.cell_data[name][0], cli.cell_data[name][0]), name
    assert_summary_equal(summary, json.load(open(qj)))
    if functional == "F":
        assert summary["inverted"] > 0  # paper2's F inverts hexes next to the caps
    assert summary["volumes"][0]["status"] == "ok" and summary["volumes"][0]["layers"] == 16


def test_sweep_options_reach_the_library(paper2, tmp_path):
    vtu = tmp_path / "adv.vtu"
    run_cli("sweep", "--backend", "reference", "--mode", "advancing", "--correction", "off", "--functional", "G",
            paper2, "-o", vtu)
    mesh, _ = sweepls.sweep(paper2, functional="G", mode="advancing", correction=False, backend="reference")
    assert same_bits(mesh.points, meshio.read(vtu).points)


def grid_volume(n=6, L=5, bulge=0.3, seed=0):
    """A square cap of n x n quads on [0, 1]^2 with a bulge, swept along z
    through L layers; boundary nodes on the layers come from straight
    linking sides with a little noise."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    u, v = (i / n).ravel(), (j / n).ravel()
    src = np.stack([u, v, bulge * 0.2 * np.sin(np.pi * u) * np.sin(np.pi * v)], axis=1)
    tgt = src * [1.2, 0.9, 1] + [0.1, 0, 1.0]
    idx = lambda a, b: a * (n + 1) + b  # noqa: E731
    quads = np.array([[idx(a, b), idx(a + 1, b), idx(a + 1, b + 1), idx(a, b + 1)]
                      for a in range(n) for b in range(n)])
    bnd = np.flatnonzero((i.ravel() == 0) | (i.ravel() == n) | (j.ravel() == 0) | (j.ravel() == n))
    layers = np.array([(1 - k / L) * src[bnd] + (k / L) * tgt[bnd] + 1e-3 * rng.standard_normal((len(bnd), 3))
                       for k in range(1, L)])
    return sweepls.Volume(src, quads, tgt, layers, name="grid")


def write_volume(path, vol):
    r = lambda row: " ".join(repr(float(x)) for x in row)  # noqa: E731
    with open(path, "w") as f:
        f.write(f"sweepls-volume 1 {vol.name}\nnodes {len(vol.source)}\n")
        f.writelines(r(p) + "\n" for p in vol.source)
        f.write(f"quads {len(vol.quads)}\n")
        f.writelines(" ".join(map(str, q)) + "\n" for q in vol.quads)
        f.write("target\n")
        f.writelines(r(p) + "\n" for p in vol.target)
        f.write(f"layers {len(vol.layers) + 1}\n")
        for lay in vol.layers:
            f.write("layer\n")
            f.writelines(r(p) + "\n" for p in lay)
        f.write("end\n")


def test_sweep_from_arrays_equals_file_and_cli(backend, tmp_path):
    vol = grid_volume()
    path = tmp_path / "grid.vol"
    write_volume(path, vol)
    a, sa = sweepls.sweep(vol, backend=backend)
    t, st = sweepls.sweep((vol.source, vol.quads, vol.target, vol.layers), backend=backend)
    f, sf = sweepls.sweep(path, backend=backend)
    run_cli("sweep", "--backend", backend, path, "-o", tmp_path / "cli.vtu")
    cli = meshio.read(tmp_path / "cli.vtu")
    for m in (t, f):
        assert same_bits(a.points, m.points) and np.array_equal(a.cells[0].data, m.cells[0].data)
    assert same_bits(a.points, cli.points) and same_bits(a.cell_data["f_shape"][0], cli.cell_data["f_shape"][0])
    assert sa["elements"] == 6 * 6 * 5 and sa["inverted"] == 0
    assert a.cell_data["sweep_layer"][0].tolist() == np.repeat(np.arange(5), 36).tolist()


def test_several_volumes_one_failing(tmp_path):
    """A volume whose layer fit fails is left out, named in a warning and in
    summary["volumes"], as the CLI does; the others are kept."""
    good = grid_volume()
    bad = grid_volume(seed=1)
    bad.layers = bad.layers.copy()
    bad.layers[1] = bad.layers[1][0]  # every boundary node of layer 2 at one point
    with pytest.warns(sweepls.SweeplsWarning, match="volume 1 'grid': the layer fit to layer 2 failed"):
        mesh, summary = sweepls.sweep([good, bad, good], backend="reference")
    assert [v["status"] for v in summary["volumes"]] == ["ok", "degenerate", "ok"]
    assert summary["elements"] == 2 * 180 and len(mesh.points) == 2 * 49 * 6
    assert mesh.cell_data["sweep_volume"][0].tolist() == [0] * 180 + [2] * 180
    one, _ = sweepls.sweep(good, backend="reference")
    assert same_bits(mesh.points[:294], one.points) and same_bits(mesh.points[294:], one.points)


BAD_VOLUMES = [
    (dict(source=np.zeros((4, 2))), ValueError, "volume 0: source: expected shape"),
    (dict(target=np.zeros((5, 3))), ValueError, "volume 0: target: expected 49 nodes like source, got 5"),
    (dict(quads=np.zeros((3, 3), dtype=int)), ValueError, "volume 0: quads: expected shape"),
    (dict(quads=np.full((3, 4), 49)), ValueError, "volume 0: quads: quad 0 has node index 49, outside 0 .. 48"),
    (dict(quads=np.full((3, 4), -1)), ValueError, "quads: quad 0 has node index -1"),
    (dict(quads=np.zeros((3, 4))), ValueError, "quads: expected integer node indices"),
    (dict(layers=np.zeros((4, 7, 3))), ValueError, r"the cap has 24 boundary nodes, so layers must have shape \(4, 24, 3\)"),
    (dict(layers=np.zeros((4, 3))), ValueError, r"layers: expected shape \(L-1, B, 3\)"),
]


@pytest.mark.parametrize("change,exc,message", BAD_VOLUMES)
def test_bad_volume_arrays(change, exc, message):
    vol = grid_volume()
    for k, v in change.items():
        setattr(vol, k, v)
    with pytest.raises(exc, match=message):
        sweepls.sweep(vol, backend="reference")


def test_bad_volumes_give_the_library_message(tmp_path):
    vol = grid_volume()
    vol.quads = vol.quads[1:]  # node 0 is then used by no quad
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.sweep(vol, backend="reference")
    assert e.value.status == "invalid_argument" and "grid" in str(e.value) and "node 0" in str(e.value)
    path = os.path.join(ROOT, "tests", "bad", "vol_nonmanifold.vol")
    cli = run_cli("sweep", "--backend", "reference", path, check_rc=(2,)).stderr
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.sweep(path)
    assert e.value.status == "parse_error" and f"sweepls: error: {e.value.messages[-1]}" in cli
    for bad in (dict(functional="H-user"), dict(mode="sideways"), dict(tau=-1), dict(backend="x")):
        with pytest.raises(ValueError, match=list(bad)[0]):
            sweepls.sweep(path, **bad)
    with pytest.raises(ValueError, match="source: expected a path"):
        sweepls.sweep(42)


def test_quality_backends_and_values(backend):
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    pts = np.concatenate([cube, cube * [2, 1, 1] + [5, 0, 0], cube[[0, 3, 2, 1, 4, 7, 6, 5]] + [9, 0, 0]])
    hexes = np.arange(24).reshape(3, 8)
    f, s = sweepls.quality(pts, hexes, backend=backend)
    # cube 1; a 2x1x1 box: f_shape = 24 / (8 * 6 / 2^(2/3)) = 2^(2/3) / 2; mirrored: inverted
    want_f = [1.0, 2 ** (2 / 3) / 2, 0.0]
    assert np.allclose(f, want_f, atol=1e-12, rtol=0) and np.allclose(s, want_f, atol=1e-12, rtol=0)
    mesh, _ = sweepls.sweep(grid_volume(), functional="F", backend="reference")
    f1, s1 = sweepls.quality(mesh.points, mesh.cells[0].data, backend=backend)
    # the kernel in double against the reference: 1e-12 (sweepls/quality_cl.h)
    assert np.allclose(f1, mesh.cell_data["f_shape"][0], atol=1e-12, rtol=0)
    assert np.allclose(s1, mesh.cell_data["shape"][0], atol=1e-12, rtol=0)


@pytest.mark.parametrize("args,message", [
    ((np.zeros((8, 2)), np.zeros((1, 8), int)), "points: expected shape"),
    ((np.zeros((8, 3)), np.zeros((1, 7), int)), r"hexes: expected shape \(n, 8\)"),
    ((np.zeros((8, 3)), np.full((2, 8), 8)), "hexes: hex 0 has node index 8, outside 0 .. 7"),
    ((np.zeros((8, 3)), np.full((2, 8), -3)), "hexes: hex 0 has node index -3"),
    ((np.zeros((8, 3)), np.zeros((2, 8))), "hexes: expected integer node indices"),
])
def test_quality_bad_arguments(args, message):
    with pytest.raises(ValueError, match=message):
        sweepls.quality(*args, backend="reference")


def test_summarize_matches_the_cli(paper2, tmp_path):
    run_cli("sweep", "--backend", "reference", "--functional", "F", paper2, "-o", tmp_path / "m.vtk",
            "--quality-json", tmp_path / "q.json")
    m = sweepls.read_mesh(tmp_path / "m.vtk")
    f, s = sweepls.quality(m.points, m.cells[0].data, backend="reference")
    assert_summary_equal(sweepls.summarize(f, s), json.load(open(tmp_path / "q.json")))
    empty = sweepls.summarize(np.empty(0))
    assert empty["elements"] == 0 and math.isnan(empty["f_shape"]["min"])


@pytest.mark.parametrize("ext", [".vtu", ".vtk", ".msh"])
def test_meshio_round_trip(paper2, tmp_path, ext):
    """A sweep's mesh written by meshio and read back (by meshio and by
    sweepls.read_mesh) is the same mesh, with the same qualities."""
    mesh, _ = sweepls.sweep(paper2, functional="F", backend="reference")
    path = tmp_path / f"m{ext}"
    if ext == ".msh":
        meshio.write(path, meshio.Mesh(mesh.points, mesh.cells), file_format="gmsh", binary=False)
    else:
        meshio.write(path, mesh, binary=ext == ".vtu")  # ASCII .vtu rounds to 12 digits
    for back in (meshio.read(path), sweepls.read_mesh(path)):
        assert np.array_equal(back.points, mesh.points)
        assert np.array_equal(sweepls.hexes_of(back), mesh.cells[0].data)
        f, s = sweepls.quality(back.points, sweepls.hexes_of(back), backend="reference")
        assert same_bits(f, mesh.cell_data["f_shape"][0]) and same_bits(s, mesh.cell_data["shape"][0])
    if ext != ".msh":
        back = meshio.read(path)
        for name in ("f_shape", "shape", "sweep_layer", "sweep_volume"):
            assert np.array_equal(back.cell_data[name][0], mesh.cell_data[name][0]), name


def test_sweep_layers_from_the_numbering(paper2, tmp_path):
    """The CLI's .msh carries no cell data; the layers come back from its
    numbering, equal to what sweep() says; a renumbered mesh is not taken
    for a sweep."""
    run_cli("gen", "bulk", "--count", "3", "-o", tmp_path / "bulk.vol")
    for src in (paper2, tmp_path / "bulk.vol"):
        run_cli("sweep", "--backend", "reference", src, "-o", tmp_path / "m.msh")
        ours, _ = sweepls.sweep(src, backend="reference")
        m = sweepls.read_mesh(tmp_path / "m.msh")
        layer, vol = sweepls.sweep_layers(sweepls.hexes_of(m), len(m.points))
        assert np.array_equal(layer, ours.cell_data["sweep_layer"][0])
        assert np.array_equal(vol, ours.cell_data["sweep_volume"][0])
    hexes = sweepls.hexes_of(m)
    perm = np.random.default_rng(0).permutation(len(m.points))
    assert sweepls.sweep_layers(perm[hexes], len(m.points)) is None
    assert sweepls.sweep_layers(hexes[::-1], len(m.points)) is None
    assert sweepls.sweep_layers(hexes[:-1], len(m.points)) is None


def test_read_mesh_errors(tmp_path):
    bad = os.path.join(ROOT, "tests", "bad", "mesh_truncated.vtk")
    cli = run_cli("quality", bad, check_rc=(2,)).stderr
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.read_mesh(bad)
    assert f"sweepls: error: {e.value.messages[-1]}" in cli


def test_to_pyvista(paper2):
    try:
        import pyvista  # noqa: F401
    except ImportError:
        pytest.skip("PyVista is not installed (not a Debian package; pip install pyvista)")
    mesh, _ = sweepls.sweep(paper2, backend="reference")
    grid = sweepls.to_pyvista(mesh)
    assert grid.n_cells == len(mesh.cells[0].data) and np.array_equal(grid.points, mesh.points)
    assert np.array_equal(grid.cell_data["f_shape"], mesh.cell_data["f_shape"][0])
    assert np.all(grid.celltypes == sweepls._mesh.VTK_HEXAHEDRON)
