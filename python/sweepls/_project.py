"""sweepls.project: the layer projector over the library's batch view, and
sweepls.read_batch: the text batch format into arrays."""
from __future__ import annotations

import ctypes
import os
import warnings
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Union

import numpy as np

from . import _lib
from ._lib import SweeplsError, SweeplsWarning

ArrayLike = Union[np.ndarray, Sequence]


# ---------------------------------------------------------------- checks
# Every check names the argument; nothing reaches the library that could
# make it read past an array.


def points(name: str, a: ArrayLike, allow_none: bool = False) -> Optional[np.ndarray]:
    """a as a C-contiguous float64 (n, 3) array: the same object when it is
    one already (no copy), else one converted copy."""
    if a is None:
        if allow_none:
            return None
        raise ValueError(f"{name}: an (n, 3) array of float64 is needed, got None")
    try:
        arr = np.asarray(a)
    except Exception as e:  # ragged lists and the like
        raise ValueError(f"{name}: not an (n, 3) array of numbers ({e})") from None
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"{name}: expected numbers, got an array of dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name}: expected shape (n, 3), got {arr.shape}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def offsets(name: str, a: ArrayLike, end: int, end_what: str) -> np.ndarray:
    """a as a size_t offset array: 1-D integers, starting at 0, never
    decreasing, ending at end.  A C-contiguous int64 / uint64 array is
    handed on in place (viewed as size_t, no copy)."""
    try:
        arr = np.asarray(a)
    except Exception as e:
        raise ValueError(f"{name}: not a 1-D array of offsets ({e})") from None
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(f"{name}: expected a 1-D array of at least one offset, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name}: expected integer offsets, got dtype {arr.dtype}")
    if arr.dtype.kind == "i" and np.any(arr < 0):
        i = int(np.argmax(arr < 0))
        raise ValueError(f"{name}: {name}[{i}] = {arr[i]} is negative")
    if int(arr[0]) != 0:
        raise ValueError(f"{name}: the first offset must be 0, got {arr[0]}")
    down = arr[1:] < arr[:-1]
    if np.any(down):
        i = int(np.argmax(down))
        raise ValueError(f"{name}: offsets must not decrease, but {name}[{i + 1}] = {arr[i + 1]} "
                         f"< {name}[{i}] = {arr[i]}")
    if int(arr[-1]) != end:
        past = " (it points past the array)" if int(arr[-1]) > end else ""
        raise ValueError(f"{name}: the last offset must be {end_what} = {end}, got {arr[-1]}{past}")
    if arr.dtype.itemsize == _lib.SIZE_T.itemsize and arr.flags.c_contiguous:
        return arr.view(_lib.SIZE_T)
    return np.ascontiguousarray(arr, dtype=_lib.SIZE_T)


def choice(name: str, value, allowed) -> None:
    if value not in allowed:
        raise ValueError(f"{name}: expected one of {', '.join(map(str, allowed))}, got {value!r}")


def tau_value(tau) -> float:
    try:
        t = float(tau)
    except (TypeError, ValueError):
        raise ValueError(f"tau: expected a number in [0, 1), got {tau!r}") from None
    if not (0 <= t < 1):
        raise ValueError(f"tau: expected a number in [0, 1), got {tau!r}")
    return t


# ---------------------------------------------------------------- results


@dataclass
class ProjectResult:
    """The maps of a batch, one entry per problem, and the mapped points.

    Per problem p: ``status[p]`` and ``case[p]`` are the CLI's names
    (``"ok"``, ``"degenerate"``, ...; ``"3a"``, ``"3b"``, ``"F"``, ``"G"``,
    ``"H-user"`` or ``""``); the map is phi(z) = A[p] z + t[p]; ``cX``,
    ``cY`` the centroids, ``uX``, ``uY`` the parameters of H (NaN for F and
    G), ``sigma`` the singular values of A_F (A_G for G), descending,
    ``rms`` the fit's residual.  Every map field of a problem whose status
    is not ``"ok"`` is NaN, and so are its mapped inner points.
    ``inner`` (q, 3): the mapped inner points, in input order.
    ``backend``: ``"opencl"`` or ``"reference"``, the one that ran.
    """

    status: np.ndarray
    case: np.ndarray
    A: np.ndarray
    t: np.ndarray
    cX: np.ndarray
    cY: np.ndarray
    uX: np.ndarray
    uY: np.ndarray
    sigma: np.ndarray
    rms: np.ndarray
    inner: np.ndarray
    backend: str = "reference"

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the problems with status "ok"."""
        return self.status == "ok"

    def __len__(self) -> int:
        return len(self.status)


def _unpack(res: np.ndarray, mapped: np.ndarray, backend: str) -> ProjectResult:
    P = len(res)
    st = res["status"]
    bad = st != _lib.SLS_OK
    kase = _lib.CASE_NAMES[res["kase"]] if P else np.empty(0, dtype="<U6")

    def field_(name, shape):
        a = np.array(res[name], dtype=np.float64).reshape((P,) + shape)
        a[bad] = np.nan
        return a

    uX, uY = field_("uX", (3,)), field_("uY", (3,))
    no_u = (kase == "F") | (kase == "G")
    uX[no_u] = np.nan
    uY[no_u] = np.nan
    rms = np.array(res["rms"], dtype=np.float64)
    rms[bad] = np.nan
    return ProjectResult(
        status=_lib.STATUS_NAMES[st] if P else np.empty(0, dtype="<U16"),
        case=kase,
        A=field_("A", (3, 3)),
        t=field_("t", (3,)),
        cX=field_("cX", (3,)),
        cY=field_("cY", (3,)),
        uX=uX,
        uY=uY,
        sigma=field_("sigma", (3,)),
        rms=rms,
        inner=mapped,
        backend=backend,
    )


# ---------------------------------------------------------------- batches


@dataclass
class Batch:
    """A batch in the library's layout (what ``read_batch`` returns and
    ``project`` takes): ``x``, ``y`` (n, 3) the pairs, ``loop_ptr``
    (nloops + 1), ``problem_ptr`` (nproblems + 1), ``inner`` (q, 3),
    ``inner_ptr`` (nproblems + 1), ``user`` (nproblems, 2, 3) uX, uY or
    None, ``names`` the problem names."""

    x: np.ndarray
    y: np.ndarray
    loop_ptr: np.ndarray
    problem_ptr: np.ndarray
    inner: np.ndarray
    inner_ptr: np.ndarray
    user: Optional[np.ndarray] = None
    names: List[str] = field(default_factory=list)

    @property
    def nproblems(self) -> int:
        return len(self.problem_ptr) - 1


def read_batch(path: Union[str, os.PathLike], require_user: bool = False) -> Batch:
    """Read a ``sweepls-batch 1`` text file (``"-"``: stdin) with the
    library's reader.

    Raises SweeplsError (status ``"parse_error"``, the message naming the
    file and line, as the CLI prints it) on a bad file.  ``require_user``:
    every problem must carry a ``user`` line (for functional "H-user").
    """
    err = ctypes.create_string_buffer(1024)
    b = ctypes.c_void_p()
    with _lib.Messages() as m:
        st = _lib.lib.sls_batch_read_path(os.fsencode(path), 1 if require_user else 0, ctypes.byref(b), err, 1024)
        if st != _lib.SLS_OK:
            msg = err.value.decode("utf-8", "replace")
            raise SweeplsError(_lib.status_name(st), m.lines + ([msg] if msg else []))
    try:
        v = _lib.lib.sls_batch_view(b)
        P = v.nproblems
        loop_ptr = _lib.as_array(v.loop_ptr, P + 1, _lib.SIZE_T)
        nloops = int(loop_ptr[-1])
        pair_ptr = _lib.as_array(v.pair_ptr, nloops + 1, _lib.SIZE_T)
        n = int(pair_ptr[-1])
        inner_ptr = _lib.as_array(v.inner_ptr, P + 1, _lib.SIZE_T)
        q = int(inner_ptr[-1])
        user = _lib.as_array(v.u, 6 * P, np.float64, (P, 2, 3)) if v.u else None
        return Batch(
            x=_lib.as_array(v.x, 3 * n, np.float64, (n, 3)),
            y=_lib.as_array(v.y, 3 * n, np.float64, (n, 3)),
            loop_ptr=pair_ptr,
            problem_ptr=loop_ptr,
            inner=_lib.as_array(v.z, 3 * q, np.float64, (q, 3)),
            inner_ptr=inner_ptr,
            user=user,
            names=[_lib.lib.sls_batch_name(b, p).decode("utf-8", "replace") for p in range(P)],
        )
    finally:
        _lib.lib.sls_batch_destroy(b)


# ---------------------------------------------------------------- project


def project(
    x: Union[ArrayLike, Batch],
    y: Optional[ArrayLike] = None,
    loop_ptr: Optional[ArrayLike] = None,
    problem_ptr: Optional[ArrayLike] = None,
    inner: Optional[ArrayLike] = None,
    inner_ptr: Optional[ArrayLike] = None,
    functional: str = "H",
    tau: float = 1e-6,
    backend: str = "auto",
    precision: str = "double",
    *,
    user: Optional[ArrayLike] = None,
    device: Optional[int] = None,
    out: Optional[np.ndarray] = None,
) -> ProjectResult:
    """Project a whole batch of layers in one library call.

    The batch is the library's CSR view (``sls_batch_view_t``):

    x, y : (n, 3) arrays
        The point pairs: x[i] a boundary node of the layer projected from,
        y[i] the same node on the layer projected to.
    loop_ptr : (nloops + 1,) integers
        Loop l holds the pairs loop_ptr[l] .. loop_ptr[l+1]-1; starts at 0,
        never decreases, ends at n.  The outer loop counter-clockwise and
        the holes clockwise, seen from the side the normal points to.
    problem_ptr : (nproblems + 1,) integers, optional
        Problem p holds the loops problem_ptr[p] .. problem_ptr[p+1]-1;
        starts at 0, ends at nloops.  None: one problem with every loop.
    inner : (q, 3) array, optional
        The inner points to map (None: none).
    inner_ptr : (nproblems + 1,) integers, optional
        Problem p owns inner[inner_ptr[p] : inner_ptr[p+1]]; starts at 0,
        ends at q.  May be left out for a single problem.
    functional : "H" (default), "F", "G" or "H-user"
        H: automatic parameters (Table 1 of the paper); F: the classical
        fit; G: Knupp's shifted fit; H-user: eq. 8 with ``user``.
    tau : float
        Rank threshold in [0, 1), default 1e-6 (at least 1e-3 in float).
    backend : "auto" (default), "opencl" or "reference"
        auto uses OpenCL when a device builds the kernels, else the
        reference with a SweeplsWarning (also when the OpenCL call fails).
    precision : "double" (default) or "float"
        float computes in float on the device; the reference is double.
    user : (nproblems, 2, 3) or (nproblems, 6), keyword only
        uX then uY of every problem; needed for functional "H-user".
    device : int, keyword only
        OpenCL device index as ``sweepls devices`` lists them (None: the
        first GPU, else the first device).
    out : (q, 3) float64 C-contiguous array, keyword only
        Where to write the mapped points (reused between calls, it saves
        the allocation); returned as ``result.inner``.

    Copies: x, y and inner that are C-contiguous float64 arrays, and offset
    arrays of int64 / uint64, are handed to the library as they are (no
    copy; they must not change during the call).  Other dtypes and
    non-contiguous arrays are converted with one copy each.

    ``x`` may also be a Batch (from ``read_batch``): its arrays are used.

    Returns a ProjectResult.  Per-problem failures (``"degenerate"``,
    ``"bad_value"``, ...) are in ``result.status`` and never raise.

    Raises ValueError, naming the argument, for a wrong shape, x and y of
    different lengths, offsets that are not integers, do not start at 0,
    decrease or point past their array, an unknown functional, backend or
    precision, a bad tau, a missing ``user`` for H-user; SweeplsError with
    the library's status and message for a whole-call failure (e.g.
    backend="opencl" with no device).
    """
    if isinstance(x, Batch):
        b = x
        x, y, loop_ptr, problem_ptr, inner, inner_ptr = b.x, b.y, b.loop_ptr, b.problem_ptr, b.inner, b.inner_ptr
        if user is None:
            user = b.user
    choice("functional", functional, tuple(_lib.FUNCTIONALS))
    choice("backend", backend, _lib.BACKENDS)
    choice("precision", precision, tuple(_lib.PRECISIONS))
    tau = tau_value(tau)
    x = points("x", x)
    y = points("y", y)
    if x.shape != y.shape:
        raise ValueError(f"x and y: must have the same length, got {len(x)} and {len(y)} pairs")
    n = len(x)
    if loop_ptr is None:
        raise ValueError("loop_ptr: the loops' offsets into the pairs are needed (e.g. [0, len(x)] for one loop)")
    pair_ptr = offsets("loop_ptr", loop_ptr, n, "len(x)")
    nloops = len(pair_ptr) - 1
    lp = offsets("problem_ptr", [0, nloops] if problem_ptr is None else problem_ptr, nloops, "the number of loops")
    P = len(lp) - 1
    z = points("inner", inner, allow_none=True)
    q = 0 if z is None else len(z)
    if inner_ptr is None:
        if q and P != 1:
            raise ValueError(f"inner_ptr: needed to share {q} inner points among {P} problems")
        inner_ptr = [0, q] if P == 1 else np.zeros(P + 1, dtype=_lib.SIZE_T)
    ip = offsets("inner_ptr", inner_ptr, q, "len(inner)")
    if len(ip) != P + 1:
        raise ValueError(f"inner_ptr: expected nproblems + 1 = {P + 1} offsets, got {len(ip)}")
    u = None
    if user is not None:
        u = np.asarray(user)
        if u.dtype.kind not in "fiu" or u.shape not in ((P, 2, 3), (P, 6)):
            raise ValueError(f"user: expected shape ({P}, 2, 3) or ({P}, 6) of numbers, got {u.shape} {u.dtype}")
        u = np.ascontiguousarray(u, dtype=np.float64)
    elif functional == "H-user":
        raise ValueError("user: functional 'H-user' needs uX, uY for every problem")
    if out is not None:
        if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (q, 3)
                and out.flags.c_contiguous and out.flags.writeable):
            raise ValueError(f"out: expected a writeable C-contiguous float64 array of shape ({q}, 3)")
        mapped = out
    else:
        mapped = np.empty((q, 3), dtype=np.float64)
    if z is None:
        z = mapped  # q == 0: a valid pointer, never read

    view = _lib.BatchView(P, _lib.ptr(lp), _lib.ptr(pair_ptr), _lib.ptr(x), _lib.ptr(y), _lib.ptr(ip),
                          _lib.ptr(z) if q else None, _lib.ptr(u))
    opt = _lib.make_options(functional, tau, precision)
    res = np.zeros(P, dtype=_lib.RESULT_DTYPE)
    cl = _lib.engine(backend, device, precision)
    with _lib.Messages() as m:
        st = _lib.SLS_OK
        if cl:
            st = _lib.lib.sls_project_opencl(cl, ctypes.byref(view), ctypes.byref(opt), _lib.ptr(res), _lib.ptr(mapped))
            if st != _lib.SLS_OK and backend == "auto":
                warnings.warn(f"OpenCL backend failed ({_lib.status_name(st)}); using the reference backend",
                              SweeplsWarning, stacklevel=2)
                cl = None
            else:
                m.check(st, "opencl backend")
        if not cl:
            m.check(_lib.lib.sls_project_reference(ctypes.byref(view), ctypes.byref(opt), _lib.ptr(res),
                                                    _lib.ptr(mapped)), "reference backend")
    return _unpack(res, mapped, "opencl" if cl else "reference")
