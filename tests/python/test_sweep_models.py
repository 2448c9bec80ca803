"""sweepls.sweep on gmsh models (issue 11 over issue 8's model input),
against the CLI on the same inputs: the models are built with gmsh's
Python API (tests/model/models.py) at test time.  Checks: the mesh equal
to the CLI's .vtu bit for bit on both backends (nodes, hexes, f_shape,
shape, volume, sweep_layer), node_tag equal to the CLI's .msh node tags
(through gmsh's own reader), a model mixed with a volume file, a volume
that cannot be prepared, a model where none can, a truncated model, the
auto backend falling back while making caps, and the report of a model
sweep's .vtk knowing its layers."""
import os
import re
import sys

import meshio
import numpy as np
import pytest

import sweepls
from sweepls import report
from conftest import ROOT, need, run_cli, same_bits

try:
    import gmsh
except ImportError:  # scripts/test.sh installs python3-gmsh
    gmsh = None

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.join(ROOT, "tests", "model"))
if gmsh is not None:
    import models  # noqa: E402  (tests/model/models.py: it imports gmsh)

NAMES = ["stack", "side", "side_notarget", "loft_made", "loft_binary", "notch", "block_gmsh3d"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    need(gmsh is not None, "no gmsh Python API (python3-gmsh)")
    d = tmp_path_factory.mktemp("models")
    gmsh.initialize(["gmsh", "-v", "0"])
    try:
        out = {n: models.MODELS[n](str(d)) for n in NAMES}
    finally:
        gmsh.finalize()
    run_cli("gen", "paper2", "-o", d / "paper2.vol")
    out["paper2"] = {"path": str(d / "paper2.vol")}
    # block_gmsh3d (gmsh meshed the volume with hexes too) with no "target"
    # group: the volume cannot be prepared and its own hexes stay
    text = open(out["block_gmsh3d"]["path"]).read()
    assert text.count('"target"') == 1
    path = d / "block_kept.msh"
    path.write_text(text.replace('"target"', '"top"'))
    out["block_kept"] = {"path": str(path)}
    return out


def cli_vtu(inputs, backend, path, env=None, rc=(0,)):
    p = run_cli("sweep", "--backend", backend, *inputs, "-o", path, check_rc=rc, env=env)
    return meshio.read(path), p


def assert_same_mesh(mesh, cli):
    """mesh (sweepls.sweep's) equal to the CLI's .vtu: nodes and their
    order, hexes, and every cell data the CLI writes."""
    assert same_bits(mesh.points, cli.points)
    assert np.array_equal(mesh.cells[0].data, cli.cells_dict["hexahedron"])
    for name in ("f_shape", "shape"):
        assert same_bits(mesh.cell_data[name][0], cli.cell_data[name][0]), name
    for name in ("volume", "sweep_layer"):
        assert np.array_equal(mesh.cell_data[name][0], cli.cell_data[name][0]), name


@pytest.mark.parametrize("name", ["stack", "side", "loft_binary"])
def test_model_equals_cli_vtu(built, backend, name, tmp_path):
    """stack: two volumes, the middle cap made (on the device with opencl);
    side: two volumes sharing a linking side; loft_binary: MSH 4.1 binary."""
    info = built[name]
    cli, _ = cli_vtu([info["path"]], backend, tmp_path / "cli.vtu")
    mesh, summary = sweepls.sweep(info["path"], backend=backend)
    assert summary["backend"] == backend
    assert_same_mesh(mesh, cli)
    assert summary["elements"] == info["hexes"] == len(mesh.cells[0].data)
    table = summary["volumes"]
    assert [e["name"] for e in table] == info["volumes"] and {e["status"] for e in table} == {"ok"}
    # every hex made by the sweep: its layer in 0 .. L-1, its volume a row of the table
    lay, vol, ent = (mesh.cell_data[k][0] for k in ("sweep_layer", "sweep_volume", "volume"))
    assert lay.min() == 0 and lay.max() == info["layers"] - 1
    for i, e in enumerate(table):
        assert np.count_nonzero(vol == i) == e["hexes"] > 0
        assert np.all(ent[vol == i] == e["entity"])
        assert e["layers"] == info["layers"] and e["message"] == ""


def gmsh_nodes_and_hexes(path):
    """Node tags -> coordinates and the hexes (as node tags) of a .msh, by
    gmsh's own reader."""
    gmsh.initialize(["gmsh", "-v", "0"])
    try:
        gmsh.open(str(path))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, hex_nodes = gmsh.model.mesh.getElementsByType(5)
    finally:
        gmsh.finalize()
    return np.asarray(tags, dtype=np.int64), np.asarray(xyz).reshape(-1, 3), np.asarray(hex_nodes).reshape(-1, 8)


def rows(a):
    a = np.asarray(a, dtype=np.int64)
    return a[np.lexsort(a.T[::-1])]


@pytest.mark.parametrize("inputs", [["stack"], ["stack", "side"]])
def test_node_tags_are_the_cli_msh(built, inputs, tmp_path):
    """point_data node_tag: the tags the CLI's .msh gives the same nodes
    (every node, same coordinates bit for bit; the hexes, written with
    tags, are ours through node_tag); the input nodes keep their tags."""
    paths = [built[n]["path"] for n in inputs]
    run_cli("sweep", "--backend", "reference", *paths, "-o", tmp_path / "cli.msh")
    mesh, _ = sweepls.sweep(paths, backend="reference")
    tag = mesh.point_data["node_tag"]
    assert len(np.unique(tag)) == len(tag) == len(mesh.points)
    tags, xyz, hexes = gmsh_nodes_and_hexes(tmp_path / "cli.msh")
    assert np.array_equal(np.sort(tags), np.sort(tag))
    order = np.argsort(tags)
    assert same_bits(xyz[order][np.searchsorted(tags[order], tag)], mesh.points)
    assert np.array_equal(rows(tag[mesh.cells[0].data]), rows(hexes))
    # the first model keeps its input tags and coordinates
    in_tags, in_xyz, _ = gmsh_nodes_and_hexes(paths[0])
    pos = {t: i for i, t in enumerate(tag)}
    kept = [i for i, t in enumerate(in_tags) if t in pos]
    assert len(kept) > 0.5 * len(in_tags)
    assert same_bits(mesh.points[[pos[in_tags[i]] for i in kept]], in_xyz[kept])


def test_model_with_volume_file(built, backend, tmp_path):
    """A volume file before two models, swept in one run: the CLI's mesh
    (the models first, the first keeping its tags, the second shifted with
    the CLI's warning; then the volume as an entity of its own)."""
    paths = [built["paper2"]["path"], built["stack"]["path"], built["side"]["path"]]
    cli, p = cli_vtu(paths, backend, tmp_path / "cli.vtu")
    with pytest.warns(sweepls.SweeplsWarning) as rec:
        mesh, summary = sweepls.sweep(paths, backend=backend)
    shift = f"{paths[2]}: its node, element, entity and physical tags are shifted above the earlier model's"
    assert shift in [str(w.message) for w in rec] and f"sweepls: warning: {shift}" in p.stderr
    assert_same_mesh(mesh, cli)
    table = summary["volumes"]
    assert [e["name"] for e in table] == ["paper2", "A", "B", "left", "right"]
    assert [e["source"] for e in table] == [paths[0]] + [paths[1]] * 2 + [paths[2]] * 2
    # the models' volumes keep (stack) or shift (side) their entity tags; paper2 comes after them
    assert [e["entity"] for e in table] == [5, 1, 2, 3, 4]
    vol, ent = mesh.cell_data["sweep_volume"][0], mesh.cell_data["volume"][0]
    for i, e in enumerate(table):
        assert np.count_nonzero(vol == i) == e["hexes"] > 0 and np.all(ent[vol == i] == e["entity"])
    # paper2's hexes: after the models', as the volume file sweeps alone
    alone, _ = sweepls.sweep(built["paper2"]["path"], backend=backend)
    assert np.array_equal(mesh.cell_data["sweep_layer"][0][vol == 0], alone.cell_data["sweep_layer"][0])
    assert same_bits(mesh.cell_data["f_shape"][0][vol == 0], alone.cell_data["f_shape"][0])


def test_volume_that_cannot_be_prepared(built, tmp_path):
    """side_notarget: 'right' has no target face.  The CLI's words in a
    SweeplsWarning, the volume in summary['volumes'] with its status and
    message, 'left' swept: the CLI's mesh."""
    path = built["side_notarget"]["path"]
    cli, p = cli_vtu([path], "reference", tmp_path / "cli.vtu", rc=(1,))
    with pytest.warns(sweepls.SweeplsWarning) as rec:
        mesh, summary = sweepls.sweep(path, backend="reference")
    texts = [str(w.message) for w in rec]
    ours = [t for t in texts if "volume left out" in t]
    assert len(ours) == 1 and ours[0].startswith(f"{path}: volume 'right' (entity 2): volume has no target surface")
    assert f"sweepls: error: {ours[0]}\n" in p.stderr
    assert_same_mesh(mesh, cli)
    left, right = summary["volumes"]
    assert left["status"] == "ok" and left["hexes"] == built["side"]["hexes"] // 2 == summary["elements"]
    assert right["name"] == "right" and right["status"] == "invalid_argument" and right["hexes"] == 0
    assert right["entity"] == 2 and ours[0] == f"{path}: volume 'right' (entity 2): {right['message']}; volume left out"
    assert set(mesh.cell_data["sweep_volume"][0]) == {0}


def test_no_volume_can_be_prepared(built, tmp_path):
    """notch: its made cap would tangle; nothing to sweep, an empty mesh
    with the model's surface nodes (the CLI's counts), no error."""
    path = built["notch"]["path"]
    p = run_cli("sweep", "--backend", "reference", path, check_rc=(1,))
    tangle = r"volume 'notch' \(entity 1\): the target cap made .* would tangle"
    with pytest.warns(sweepls.SweeplsWarning, match=tangle):
        mesh, summary = sweepls.sweep(path, backend="reference")
    nn, nh = map(int, re.search(r"; (\d+) nodes, (\d+) hexes;", p.stdout).groups())
    assert len(mesh.points) == nn > 0 and len(mesh.cells[0].data) == nh == 0
    assert summary["volumes"][0]["status"] != "ok" and "would tangle" in summary["volumes"][0]["message"]
    assert len(mesh.point_data["node_tag"]) == nn


def test_truncated_model(built, tmp_path):
    """A model cut in its $Elements: SweeplsError naming the file and the
    line, the CLI's message."""
    text = open(built["stack"]["path"]).read().splitlines(keepends=True)
    cut = text.index("$Elements\n") + 5
    path = str(tmp_path / "cut.msh")
    with open(path, "w") as f:
        f.writelines(text[:cut])
    cli = run_cli("sweep", "--backend", "reference", path, check_rc=(2,)).stderr
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.sweep(path, backend="reference")
    assert e.value.status == "parse_error"
    assert re.match(re.escape(path) + r":\d+: ", e.value.messages[-1]), e.value.messages
    assert str(e.value).startswith(e.value.messages[-1]) and f"sweepls: error: {e.value.messages[-1]}\n" in cli
    # an earlier good model is not leaked or half-used: the same error
    with pytest.raises(sweepls.SweeplsError, match=re.escape(path)):
        sweepls.sweep([built["side"]["path"], path], backend="reference")


def test_auto_falls_back_while_making_caps(built, tmp_path, monkeypatch):
    """A device that cannot hold the made cap's projection (a 1 kB budget):
    auto warns as the CLI does and goes on with the reference (the model
    read again), for the whole run; opencl fails."""
    need(sweepls_has_opencl(), "no OpenCL device")
    monkeypatch.setenv("SWEEPLS_DEVICE_MEM_CAP", "1k")
    path = built["loft_made"]["path"]
    cli, p = cli_vtu([path], "auto", tmp_path / "cli.vtu", env=dict(os.environ))
    text = f"{path}: OpenCL failed making the target caps (device_memory); using the reference backend"
    assert f"sweepls: warning: {text}" in p.stderr
    with pytest.warns(sweepls.SweeplsWarning) as rec:
        mesh, summary = sweepls.sweep(path, backend="auto")
    assert text in [str(w.message) for w in rec]
    assert summary["backend"] == "reference" and summary["volumes"][0]["status"] == "ok"
    assert_same_mesh(mesh, cli)
    ref, _ = sweepls.sweep(path, backend="reference")
    assert same_bits(ref.points, mesh.points)
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.sweep(path, backend="opencl")
    assert e.value.status == "device_memory" and path in str(e.value)


def sweepls_has_opencl():
    from conftest import has_opencl

    return has_opencl()


@pytest.mark.parametrize("ext", [".vtk", ".vtu"])
def test_report_of_a_model_sweep(built, tmp_path, ext):
    """`sweepls report` on the CLI's mesh of a model: the layers come from
    its sweep_layer cell data (a model mesh is not numbered as a volume
    sweep), the per-layer figure is drawn; read_mesh gives the cell data."""
    out = tmp_path / f"stack{ext}"
    run_cli("sweep", "--backend", "reference", built["stack"]["path"], "-o", out)
    mesh, _ = sweepls.sweep(built["stack"]["path"], backend="reference")
    back = sweepls.read_mesh(out)
    for name in ("sweep_layer", "volume"):
        assert np.array_equal(back.cell_data[name][0], mesh.cell_data[name][0]), name
    html_path = tmp_path / "report.html"
    run_cli("report", out, "-o", html_path)
    page = open(html_path, encoding="utf-8").read()
    assert 'id="img-layers"' in page and "the sweep_layer cell data" in page
    assert "no per-layer figures" not in page
    data = report.load(str(out), "stack")
    assert np.array_equal(data.layer, mesh.cell_data["sweep_layer"][0])
    assert np.array_equal(data.volume, mesh.cell_data["volume"][0])


def test_model_hexes_not_swept_stay(built, tmp_path):
    """A volume left out keeps the model's own hexes (gmsh's), as in the
    CLI's mesh, with sweep_layer and sweep_volume -1; next to a swept
    model, the report's per-layer figure takes only the swept hexes."""
    kept, side = built["block_kept"]["path"], built["side"]["path"]
    cli, _ = cli_vtu([kept, side], "reference", tmp_path / "cli.vtu", rc=(1,))
    with pytest.warns(sweepls.SweeplsWarning, match="volume 'block' \\(entity 1\\): volume has no target surface"):
        mesh, summary = sweepls.sweep([kept, side], backend="reference")
    assert_same_mesh(mesh, cli)
    lay, vol, ent = (mesh.cell_data[k][0] for k in ("sweep_layer", "sweep_volume", "volume"))
    gmsh_hexes = ent == 1
    assert np.count_nonzero(gmsh_hexes) == 512 and np.all(lay[gmsh_hexes] == -1) and np.all(vol[gmsh_hexes] == -1)
    assert [e["status"] for e in summary["volumes"]] == ["invalid_argument", "ok", "ok"]
    assert set(vol[~gmsh_hexes]) == {1, 2} and lay[~gmsh_hexes].min() == 0
    run_cli("sweep", "--backend", "reference", kept, side, "-o", tmp_path / "cli.vtk", check_rc=(1,))
    data = report.load(str(tmp_path / "cli.vtk"), "kept")
    k, mn, mean = report.per_layer(data)
    assert k.tolist() == list(range(built["side"]["layers"]))
    for j in k:  # over the swept hexes of layer j only
        sel = lay == j
        assert mn[j] == data.f[sel].min() and np.isclose(mean[j], data.f[sel].mean(), rtol=1e-14, atol=0)
    report.build([str(tmp_path / "cli.vtk")], output=str(tmp_path / "r.html"))
