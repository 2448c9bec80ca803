"""pip install into fresh virtual environments from a clean clone: the
package builds the library with CMake (scikit-build-core from PyPI) and
works from anywhere; and the same over an installed sweepls.

Cost: a local clone, one C build of the library (-j2) and a second pip run
that compiles nothing; the venvs see Debian's numpy, meshio and matplotlib
(--system-site-packages), so only scikit-build-core comes from PyPI.  A
network failure skips, but under CI=true it fails, like every check here."""
import os
import subprocess
import sys

import numpy as np
import pytest

import sweepls
from conftest import BUILD, DATA, ROOT, need

CHECK = r"""
import os, sys, numpy as np, sweepls
want_lib = sys.argv[1]
assert os.path.realpath(sweepls.library_path).startswith(os.path.realpath(want_lib)), sweepls.library_path
assert "site-packages" in sweepls.__file__, sweepls.__file__
b = sweepls.read_batch(sys.argv[2])
r = sweepls.project(b, backend="reference")
ref = np.load(sys.argv[3])
assert np.array_equal(r.A.view(np.uint64), ref.view(np.uint64)), "A differs from the build tree's"
sq = np.array([[0,0,0],[1,0,0],[1,1,0],[0,1,0]], float)
vol = sweepls.Volume(sq, np.array([[0,1,2,3]]), sq + [0, 0, 1], (sq + [0, 0, 0.5])[None])
mesh, summary = sweepls.sweep(vol, backend="reference")
assert summary["elements"] == 2 and abs(summary["f_shape"]["min"] - 3 * 0.5 ** (2 / 3) / 2.25) < 1e-12, summary
print("venv ok", sweepls.version, sweepls.library_path)
"""

NETWORK = ("Could not find a version", "NewConnectionError", "Temporary failure in name resolution",
           "No matching distribution", "Network is unreachable", "ConnectTimeout", "ReadTimeout")


def sh(*cmd, timeout=900, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)


def clean_env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SWEEPLS_LIBRARY", "PYTHONHOME")}
    env.update(CMAKE_BUILD_PARALLEL_LEVEL="2", PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    return env


def pip_install(venv, src, *extra):
    py = venv / "bin" / "python"
    p = sh(sys.executable, "-m", "venv", "--system-site-packages", venv)
    assert p.returncode == 0, p.stderr
    p = sh(py, "-m", "pip", "install", "--no-warn-script-location", *extra, src, env=clean_env(), cwd=venv)
    if p.returncode != 0 and any(s in p.stdout + p.stderr for s in NETWORK):
        need(False, "PyPI is not reachable: " + (p.stdout + p.stderr)[-400:])
    assert p.returncode == 0, (p.stdout + p.stderr)[-6000:]
    return py


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    d = tmp_path_factory.mktemp("pip")
    head = sh("git", "-C", ROOT, "rev-parse", "HEAD")
    need(head.returncode == 0, "the source tree is not a git repository")
    src = d / "clone"
    p = sh("git", "clone", "--quiet", "--no-checkout", ROOT, src)
    assert p.returncode == 0, p.stderr
    p = sh("git", "-C", src, "checkout", "--quiet", head.stdout.strip())
    assert p.returncode == 0, p.stderr
    ref = sweepls.project(sweepls.read_batch(os.path.join(DATA, "sample.batch")), backend="reference")
    np.save(d / "A.npy", ref.A)
    return d, src


def run_check(py, d, src, want_lib):
    p = sh(py, "-c", CHECK, want_lib, src / "tests" / "data" / "sample.batch", d / "A.npy", env=clean_env(), cwd="/")
    assert p.returncode == 0 and "venv ok" in p.stdout, p.stdout + p.stderr
    p = sh(py, "-m", "sweepls", "report", "--help", env=clean_env(), cwd="/")
    assert p.returncode == 0 and "--compare" in p.stdout, p.stderr


def test_pip_install_builds_the_library(clone):
    d, src = clone
    py = pip_install(d / "venv", src)
    run_check(py, d, src, str(d / "venv"))


def test_pip_install_over_an_installed_sweepls(clone):
    d, src = clone
    prefix = d / "prefix"
    p = sh("cmake", "--install", BUILD, "--prefix", prefix)
    assert p.returncode == 0, p.stderr
    py = pip_install(d / "venv-installed", src, "--config-settings=cmake.define.SWEEPLS_PYTHON_LIBRARY=installed",
                     f"--config-settings=cmake.define.CMAKE_PREFIX_PATH={prefix}")
    site = sh(py, "-c", "import sweepls, os; print(os.listdir(os.path.dirname(sweepls.__file__)))",
              env=clean_env(), cwd="/")
    assert "libsweepls.so" not in site.stdout and "_config.py" in site.stdout, site.stdout + site.stderr
    run_check(py, d, src, str(prefix))
