"""sweepls.project and sweepls.read_batch against the CLI's JSON Lines
(bit for bit), zero-copy input, statuses, and every bad argument."""
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import sweepls
from sweepls import _lib
from conftest import CLI, DATA, ROOT, from_json, json_lines, need, run_cli, same_bits

FIELDS = ("A", "t", "cX", "cY", "uX", "uY", "sigma", "rms")


def assert_equal_to_jsonl(res, lines, inner_ptr):
    """Every field of every problem equal to the CLI's line, bit for bit."""
    assert len(res) == len(lines)
    for p, obj in enumerate(lines):
        assert res.status[p] == obj["status"], (p, obj)
        assert res.case[p] == obj.get("case", ""), (p, obj)
        inner = res.inner[inner_ptr[p]:inner_ptr[p + 1]]
        if obj["status"] != "ok":
            for f in FIELDS:
                assert np.all(np.isnan(getattr(res, f)[p])), (p, f)
            assert np.all(np.isnan(inner))
            continue
        for f in FIELDS:
            ours = getattr(res, f)[p]
            if obj[f] is None:  # uX, uY of F and G
                assert np.all(np.isnan(ours)), (p, f)
                continue
            assert same_bits(ours, from_json(obj[f])), (p, f, ours, obj[f])
        want = np.array(obj["inner"], dtype=float).reshape(-1, 3)
        assert same_bits(inner, want), p


@pytest.mark.parametrize("functional", ["H", "F", "G", "H-user"])
def test_sample_equals_cli(backend, functional):
    path = os.path.join(DATA, "sample.batch")
    out = run_cli("project", "--backend", backend, "--functional", functional, path, check_rc=(0, 1)).stdout
    b = sweepls.read_batch(path, require_user=functional == "H-user")
    res = sweepls.project(b, functional=functional, backend=backend)
    assert res.backend == backend
    assert_equal_to_jsonl(res, json_lines(out), b.inner_ptr)


def test_builtin_sample_is_the_file():
    b = sweepls.read_batch(os.path.join(DATA, "sample.batch"))
    ours = sweepls.project(b, backend="reference")
    assert_equal_to_jsonl(ours, json_lines(run_cli("project", "--backend", "reference").stdout), b.inner_ptr)


def _loop(rng, m, radius, hole=False):
    th = np.sort(rng.uniform(0, 2 * np.pi, m))
    r = radius * rng.uniform(0.8, 1.2, m)
    pts = np.stack([r * np.cos(th), r * np.sin(th), 0.05 * radius * rng.standard_normal(m)], axis=1)
    return pts[::-1] if hole else pts


def generated_batch(seed=11, P=240):
    """Varied problems: rotations, scalings, offsets up to 1e4, holes,
    inner points, and problems that must fail (collinear: degenerate,
    a NaN: bad_value, 2 points: too_few_points)."""
    rng = np.random.default_rng(seed)
    xs, ys, loop_ptr, problem_ptr, zs, inner_ptr = [], [], [0], [0], [], [0]
    for p in range(P):
        loops = [_loop(rng, int(rng.integers(3, 30)), 1.0)]
        if p % 7 == 3:
            loops.append(_loop(rng, int(rng.integers(3, 12)), 0.3, hole=True))
        if p % 31 == 5:
            loops = [np.stack([np.linspace(0, 1, 6), 2 * np.linspace(0, 1, 6), np.zeros(6)], axis=1)]
        if p % 37 == 6:
            loops = [loops[0][:2]]
        q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        s = 10 ** rng.uniform(-1, 1)
        off = rng.uniform(-1e4, 1e4, 3) * (p % 3 == 0)
        lift = np.array([0, 0, s * rng.uniform(0.2, 2)])
        for X in loops:
            Y = (X @ q.T) * s * rng.uniform(0.9, 1.1) + off + lift + 1e-3 * rng.standard_normal(X.shape)
            X = X + off
            xs.append(X)
            ys.append(Y)
            loop_ptr.append(loop_ptr[-1] + len(X))
        if p % 41 == 7:
            xs[-1] = xs[-1].copy()
            xs[-1][1, 2] = np.nan
        problem_ptr.append(problem_ptr[-1] + len(loops))
        Z = rng.uniform(-0.7, 0.7, (int(rng.integers(0, 20)), 3)) * [1, 1, 0.05] + off
        zs.append(Z)
        inner_ptr.append(inner_ptr[-1] + len(Z))
    return (np.concatenate(xs), np.concatenate(ys), np.array(loop_ptr), np.array(problem_ptr),
            np.concatenate(zs), np.array(inner_ptr))


def write_batch(path, x, y, loop_ptr, problem_ptr, inner, inner_ptr):
    """The text format with repr() numbers, which strtod reads back exactly."""
    with open(path, "w") as f:
        f.write("sweepls-batch 1\n")
        for p in range(len(problem_ptr) - 1):
            f.write(f"problem gen{p}\n")
            for l in range(problem_ptr[p], problem_ptr[p + 1]):
                f.write(f"loop {loop_ptr[l + 1] - loop_ptr[l]}\n")
                for i in range(loop_ptr[l], loop_ptr[l + 1]):
                    f.write(" ".join(repr(float(v)) for v in (*x[i], *y[i])) + "\n")
            f.write(f"inner {inner_ptr[p + 1] - inner_ptr[p]}\n")
            for j in range(inner_ptr[p], inner_ptr[p + 1]):
                f.write(" ".join(repr(float(v)) for v in inner[j]) + "\n")
            f.write("end\n")


@pytest.mark.parametrize("functional", ["H", "F", "G"])
def test_generated_batch_equals_cli(backend, functional, tmp_path):
    arrays = generated_batch()
    path = tmp_path / "gen.batch"
    write_batch(path, *arrays)
    out = run_cli("project", "--backend", backend, "--functional", functional, path, check_rc=(1,)).stdout
    res = sweepls.project(*arrays, functional=functional, backend=backend)
    lines = json_lines(out)
    assert_equal_to_jsonl(res, lines, arrays[5])
    # the batch exercises the per-problem statuses, which stay in the array
    rank_failure = "singular" if functional == "G" else "degenerate"
    assert {"ok", rank_failure, "bad_value", "too_few_points"} <= set(res.status)
    assert set(res.case[res.ok]) <= {"3a", "3b", "F", "G"}


def test_no_copy_by_address(monkeypatch):
    """C-contiguous float64 and int64 arrays reach the library as they are."""
    x, y, lp, pp, z, ip = generated_batch(P=20)
    seen = {}
    real = _lib.lib.sls_project_reference

    def spy(view, opt, res, mapped):
        v = view._obj
        seen.update(x=v.x, y=v.y, z=v.z, loop=v.pair_ptr, prob=v.loop_ptr, inner=v.inner_ptr, mapped=mapped)
        return real(view, opt, res, mapped)

    monkeypatch.setattr(_lib.lib, "sls_project_reference", spy)
    out = np.empty_like(z)
    r = sweepls.project(x, y, lp, pp, z, ip, backend="reference", out=out)
    assert seen["x"] == x.ctypes.data and seen["y"] == y.ctypes.data and seen["z"] == z.ctypes.data
    assert seen["loop"] == lp.ctypes.data and seen["prob"] == pp.ctypes.data and seen["inner"] == ip.ctypes.data
    assert seen["mapped"] == out.ctypes.data and r.inner is out
    # other dtypes and strided arrays: one converted copy, the same results
    xf = np.asfortranarray(x)
    y32 = y.astype(np.float32).astype(np.float64)
    r2 = sweepls.project(xf, y32.astype(np.float32), lp.astype(np.int32), pp.tolist(), z[::1], ip,
                         backend="reference")
    assert seen["x"] != xf.ctypes.data
    r3 = sweepls.project(x, y32, lp, pp, z, ip, backend="reference")
    assert same_bits(r2.A, r3.A) and same_bits(r2.inner, r3.inner)


def test_no_copy_opencl(monkeypatch):
    need(_has_cl(), "no OpenCL device")
    x, y, lp, pp, z, ip = generated_batch(P=20)
    seen = {}
    real = _lib.lib.sls_project_opencl

    def spy(cl, view, opt, res, mapped):
        v = view._obj
        seen.update(x=v.x, y=v.y, z=v.z)
        return real(cl, view, opt, res, mapped)

    monkeypatch.setattr(_lib.lib, "sls_project_opencl", spy)
    sweepls.project(x, y, lp, pp, z, ip, backend="opencl")
    assert (seen["x"], seen["y"], seen["z"]) == (x.ctypes.data, y.ctypes.data, z.ctypes.data)


def _has_cl():
    from conftest import has_opencl

    return has_opencl()


def test_single_problem_defaults():
    """problem_ptr and inner_ptr may be left out for one problem."""
    rng = np.random.default_rng(3)
    x = _loop(rng, 12, 1.0)
    M = np.array([[1.1, 0.1, 0], [0, 0.9, 0.1], [0, 0, 1]])
    y = x @ M.T + [0, 0, 1]
    z = rng.uniform(-0.5, 0.5, (5, 3)) * [1, 1, 0]
    r = sweepls.project(x, y, [0, 12], inner=z, functional="F", backend="reference")
    assert r.status.tolist() == ["ok"] and r.case.tolist() == ["F"]
    # F reproduces an exact affine map of a non-planar loop
    assert np.allclose(r.A[0], M, atol=1e-12, rtol=0) and np.allclose(r.inner, z @ M.T + [0, 0, 1], atol=1e-12)
    assert np.all(np.isnan(r.uX)) and r.inner.shape == (5, 3)
    empty = sweepls.project(np.empty((0, 3)), np.empty((0, 3)), [0], [0], backend="reference")
    assert len(empty) == 0 and empty.inner.shape == (0, 3)


GOOD = dict(x=np.zeros((4, 3)), y=np.ones((4, 3)), loop_ptr=[0, 4], problem_ptr=[0, 1],
            inner=np.zeros((2, 3)), inner_ptr=[0, 2])

BAD = [
    ({"x": np.zeros((4, 2))}, "x: expected shape"),
    ({"x": np.zeros(12)}, "x: expected shape"),
    ({"x": None}, "x: an"),
    ({"x": [[1, 2, 3], [4, 5]]}, "x: not an"),
    ({"x": np.array([["a", "b", "c"]] * 4)}, "x: expected numbers"),
    ({"y": np.zeros((4, 4))}, "y: expected shape"),
    ({"y": np.zeros((5, 3))}, "x and y: must have the same length"),
    ({"loop_ptr": None}, "loop_ptr: the loops"),
    ({"loop_ptr": [0, 5]}, r"loop_ptr: the last offset must be len\(x\) = 4, got 5 \(it points past"),
    ({"loop_ptr": [0, 3]}, "loop_ptr: the last offset must be"),
    ({"loop_ptr": [1, 4]}, "loop_ptr: the first offset must be 0"),
    ({"loop_ptr": [0, 3, 2, 4]}, r"loop_ptr: offsets must not decrease, but loop_ptr\[2\] = 2"),
    ({"loop_ptr": [0, -1, 4]}, r"loop_ptr: loop_ptr\[1\] = -1 is negative"),
    ({"loop_ptr": [0.0, 4.0]}, "loop_ptr: expected integer offsets"),
    ({"loop_ptr": []}, "loop_ptr: expected a 1-D array of at least one"),
    ({"loop_ptr": [[0, 4]]}, "loop_ptr: expected a 1-D"),
    ({"problem_ptr": [0, 2]}, "problem_ptr: the last offset must be the number of loops = 1, got 2"),
    ({"problem_ptr": [0, 1, 0]}, "problem_ptr: offsets must not decrease"),
    ({"inner": np.zeros((2, 2))}, "inner: expected shape"),
    ({"inner_ptr": [0, 3]}, r"inner_ptr: the last offset must be len\(inner\) = 2, got 3"),
    ({"inner_ptr": [0, 1, 2]}, r"inner_ptr: expected nproblems \+ 1 = 2 offsets"),
    ({"inner_ptr": [2, 2]}, "inner_ptr: the first offset must be 0"),
    ({"functional": "K"}, "functional: expected one of H, F, G, H-user"),
    ({"functional": "H-user"}, "user: functional 'H-user' needs"),
    ({"user": np.zeros((2, 6))}, r"user: expected shape \(1, 2, 3\)"),
    ({"backend": "cuda"}, "backend: expected one of auto, opencl, reference"),
    ({"precision": "half"}, "precision: expected one of double, float"),
    ({"tau": 1.5}, r"tau: expected a number in \[0, 1\)"),
    ({"tau": "x"}, r"tau: expected a number in \[0, 1\)"),
    ({"tau": float("nan")}, r"tau: expected a number in \[0, 1\)"),
    ({"out": np.zeros((3, 3))}, r"out: expected a writeable C-contiguous float64 array of shape \(2, 3\)"),
    ({"out": np.zeros((2, 3), dtype=np.float32)}, "out: expected"),
]


@pytest.mark.parametrize("change,message", BAD, ids=[m.split(":")[0] + str(i) for i, (c, m) in enumerate(BAD)])
def test_bad_arguments(change, message):
    kw = dict(GOOD, backend="reference")
    kw.update(change)
    with pytest.raises(ValueError, match=message):
        sweepls.project(**kw)


def test_inner_ptr_needed_for_several_problems():
    with pytest.raises(ValueError, match="inner_ptr: needed to share 2 inner points among 2 problems"):
        sweepls.project(np.zeros((6, 3)), np.zeros((6, 3)), [0, 3, 6], [0, 1, 2], inner=np.zeros((2, 3)))


@pytest.mark.parametrize("name", ["batch_short_line.batch", "batch_count_less.batch", "batch_magic.batch"])
def test_read_errors_have_the_cli_message(name):
    path = os.path.join(ROOT, "tests", "bad", name)
    cli = run_cli("project", "--backend", "reference", path, check_rc=(2,)).stderr.strip()
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.read_batch(path)
    assert e.value.status == "parse_error"
    assert cli == f"sweepls: error: {e.value.messages[-1]}", (cli, str(e.value))
    assert str(e.value) == f"{e.value.messages[-1]} (parse_error)"


def test_missing_file_is_an_error():
    with pytest.raises(sweepls.SweeplsError) as e:
        sweepls.read_batch("/nonexistent/x.batch")
    assert "/nonexistent/x.batch" in str(e.value)


def _in_subprocess(code, **env):
    e = dict(os.environ, **env)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e)


def test_no_platform_raises_and_auto_falls_back():
    """With no OpenCL platform, backend="opencl" is a SweeplsError with the
    library's status, and auto warns once and uses the reference."""
    code = (
        "import warnings, sweepls\n"
        "b = sweepls.read_batch(%r)\n"
        "try:\n"
        "    sweepls.project(b, backend='opencl')\n"
        "    print('NO ERROR')\n"
        "except sweepls.SweeplsError as e:\n"
        "    print('status', e.status)\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    r = sweepls.project(b)\n"
        "print('auto', r.backend, len(w), w and w[0].category.__name__)\n" % os.path.join(DATA, "sample.batch"))
    p = _in_subprocess(code, OCL_ICD_VENDORS="/nonexistent", OCL_ICD_FILENAMES="")
    assert p.returncode == 0, p.stderr
    assert "status no_platform" in p.stdout, p.stdout
    assert "auto reference 1 SweeplsWarning" in p.stdout, p.stdout


def test_help_explains_every_argument():
    doc = sweepls.project.__doc__
    for arg in ("x, y", "loop_ptr", "problem_ptr", "inner", "inner_ptr", "functional", "tau", "backend",
                "precision", "user", "device", "out", "copy"):
        assert arg in doc, arg
    assert sweepls.project.__annotations__["return"] in ("ProjectResult", sweepls.ProjectResult)
