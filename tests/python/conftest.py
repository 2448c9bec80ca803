"""Shared by the Python tests: where the build is, the CLI, and need().

ctest (tests/CMakeLists.txt) sets SWEEPLS_LIBRARY (the build's shared
library), SWEEPLS_CLI (the build's CLI) and PYTHONPATH (python/); by hand,
``SWEEPLS_BUILD_DIR`` (default build/) is used for both."""
import json
import math
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("SWEEPLS_BUILD_DIR", os.path.join(ROOT, "build"))
os.environ.setdefault("SWEEPLS_LIBRARY", os.path.join(BUILD, "libsweepls.so"))
sys.path.insert(0, os.path.join(ROOT, "python"))
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [os.path.join(ROOT, "python"), os.environ.get("PYTHONPATH")]))
CLI = os.environ.get("SWEEPLS_CLI", os.path.join(BUILD, "sweepls"))
DATA = os.path.join(ROOT, "tests", "data")
CI = os.environ.get("CI") == "true"

import sweepls  # noqa: E402
from sweepls import _lib  # noqa: E402


def need(cond, why):
    """Skip when cond is false; under CI=true that is a failure: CI must
    run every check."""
    if not cond:
        if CI:
            pytest.fail(f"CI=true and this check cannot run: {why}")
        pytest.skip(why)


def has_opencl():
    try:
        _lib.opencl(None, "double")
        return True
    except sweepls.SweeplsError:
        return False


@pytest.fixture(params=["reference", "opencl"])
def backend(request):
    if request.param == "opencl":
        need(has_opencl(), "no OpenCL device")
    return request.param


def run_cli(*args, check_rc=(0,), **kw):
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, **kw)
    if check_rc is not None and p.returncode not in check_rc:
        raise AssertionError(f"sweepls {' '.join(map(str, args))} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


def json_lines(text):
    # parse_int: "-0" must stay -0.0 (json would make it the int 0)
    return [json.loads(line, parse_int=float) for line in text.splitlines() if line.strip()]


def same_bits(a, b):
    """a, b equal bit for bit (NaN == NaN, +0 != -0)."""
    import numpy as np

    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def from_json(v):
    """JSON null -> NaN, lists -> float arrays."""
    import numpy as np

    if v is None:
        return math.nan
    return np.array([[math.nan if e is None else e for e in r] if isinstance(r, list) else
                     (math.nan if r is None else r) for r in v], dtype=float) if isinstance(v, list) else float(v)
