"""sweepls.to_pyvista with PyVista really installed, as a user has it.

PyVista is not a Debian package, so this makes a virtual environment that
sees Debian's numpy, matplotlib, pillow and VTK 9.1 (--system-site-packages)
and installs PyVista from PyPI into it: 0.38.6, the last line that runs on
VTK 9.1, with --no-deps so that pip does not pull VTK's own 100 MB wheel
over Debian's (scooby is its one other import).  In it:

- test_sweep.py's test_to_pyvista must pass there (not skip);
- the grid of a swept paper2 (H, and F with its inverted hexes) carries the
  mesh's points, hexes and cell data unchanged;
- PyVista's own cell quality (compute_cell_quality, VTK's vtkMeshQuality,
  Verdict inside) gives sweepls's shape on every hex.  Tolerance
  |pv - shape| <= 1e-12 + 1e-9 |shape|: both are the same formula in double
  (3 alpha^(2/3) / |A|^2 at the worst corner) computed by independent code
  over the same nodes, so they differ by rounding (seen: 1.2e-15); a
  wrong corner or a sign error changes the value by far more.

A network failure skips, but under CI=true it fails, like every check here."""
import os
import subprocess
import sys

import pytest

from conftest import ROOT, need, run_cli

PYVISTA = "pyvista==0.38.6"
NETWORK = ("Could not find a version", "NewConnectionError", "Temporary failure in name resolution",
           "No matching distribution", "Network is unreachable", "ConnectTimeout", "ReadTimeout")

CHECK = r"""
import sys, numpy as np, pyvista as pv, sweepls
from sweepls import _mesh
print("pyvista", pv.__version__)
for functional in ("H", "F"):
    mesh, summary = sweepls.sweep(sys.argv[1], functional=functional, backend="reference")
    grid = sweepls.to_pyvista(mesh)
    hexes = mesh.cells[0].data
    assert isinstance(grid, pv.UnstructuredGrid)
    assert grid.n_cells == len(hexes) == summary["elements"], (grid.n_cells, len(hexes))
    assert np.array_equal(grid.points, mesh.points)
    assert np.all(grid.celltypes == _mesh.VTK_HEXAHEDRON)
    conn = grid.cells.reshape(-1, 9)
    assert np.all(conn[:, 0] == 8) and np.array_equal(conn[:, 1:], hexes)
    for name in ("f_shape", "shape"):
        assert np.array_equal(grid.cell_data[name], mesh.cell_data[name][0]), name
    shape = mesh.cell_data["shape"][0]
    q = np.asarray(grid.compute_cell_quality("shape").cell_data["CellQuality"])
    d = np.abs(q - shape)
    assert np.all(d <= 1e-12 + 1e-9 * np.abs(shape)), (functional, d.max(), int(d.argmax()))
    inverted = int(np.count_nonzero(mesh.cell_data["f_shape"][0] == 0))
    assert inverted == summary["inverted"], (inverted, summary["inverted"])
    print(functional, "hexes", grid.n_cells, "inverted", inverted, "max |pv - shape|", float(d.max()))
assert inverted > 0, "F should invert some of paper2's hexes"
print("pyvista ok")
"""


def sh(*cmd, timeout=900, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture(scope="module")
def venv_python(tmp_path_factory):
    venv = tmp_path_factory.mktemp("pyvista") / "venv"
    p = sh(sys.executable, "-m", "venv", "--system-site-packages", venv)
    assert p.returncode == 0, p.stderr
    py = venv / "bin" / "python"
    env = dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    p = sh(py, "-m", "pip", "install", "--no-warn-script-location", "--no-deps", PYVISTA, "scooby", env=env)
    if p.returncode != 0 and any(s in p.stdout + p.stderr for s in NETWORK):
        need(False, "PyPI is not reachable: " + (p.stdout + p.stderr)[-400:])
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]
    p = sh(py, "-c", "import vtk, pyvista; print(vtk.vtkVersion.GetVTKVersion())")
    need(p.returncode == 0, "PyVista does not import over this machine's VTK: " + p.stderr[-600:])
    return py


def test_to_pyvista_in_venv(venv_python):
    # the package test itself, where PyVista is present: it must run, not skip
    p = sh(venv_python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs",
           os.path.join(ROOT, "tests", "python", "test_sweep.py"), "-k", "to_pyvista", cwd=ROOT)
    assert p.returncode == 0 and "1 passed" in p.stdout and "skipped" not in p.stdout, p.stdout + p.stderr


def test_pyvista_grid_and_quality(venv_python, tmp_path):
    run_cli("gen", "paper2", "-o", tmp_path / "paper2.vol")
    p = sh(venv_python, "-c", CHECK, tmp_path / "paper2.vol", cwd="/")
    assert p.returncode == 0 and "pyvista ok" in p.stdout, p.stdout + p.stderr
    print(p.stdout)
