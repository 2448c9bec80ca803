"""Loading libsweepls with ctypes: the library, its structs, its log
callback, errors and the OpenCL handles shared by every call.

The library is found, in this order:

1. ``$SWEEPLS_LIBRARY``: a path to ``libsweepls.so`` (the tests set it to
   the build tree's; ``sweepls report`` of the CLI sets it to its own);
2. the copy bundled in the package (``pip install .`` builds one);
3. the installed library recorded at build time (``pip install .`` with
   ``-Ccmake.define.SWEEPLS_PYTHON_LIBRARY=installed``), then the system's
   ``libsweepls.so.0`` (``cmake --install``).
"""
from __future__ import annotations

import atexit
import ctypes
import ctypes.util
import logging
import os
import threading
import warnings
from typing import List, Optional, Tuple

import numpy as np

_log = logging.getLogger("sweepls")

# ---------------------------------------------------------------- errors


class SweeplsError(RuntimeError):
    """A whole-call failure of the library.

    ``status`` is the library's status name (``"parse_error"``,
    ``"no_platform"``, ...); ``messages`` the error messages the library
    logged during the call; ``str()`` is the last of them (or the status
    name when it logged none).
    """

    def __init__(self, status: str, messages: Optional[List[str]] = None, what: str = ""):
        self.status = status
        self.messages = list(messages or [])
        text = self.messages[-1] if self.messages else status
        if what:
            text = f"{what}: {text}"
        if self.messages and status not in text:
            text = f"{text} ({status})"
        super().__init__(text)


class SweeplsWarning(UserWarning):
    """A warning of the library (e.g. a device without fp64 computing in
    float) or of the binding (e.g. the OpenCL backend falling back)."""


# ---------------------------------------------------------------- loading

_HERE = os.path.dirname(os.path.abspath(__file__))


def _candidates() -> List[str]:
    out = []
    env = os.environ.get("SWEEPLS_LIBRARY")
    if env:
        return [env]
    for name in ("libsweepls.so", "libsweepls.so.0", "libsweepls.dylib"):
        p = os.path.join(_HERE, name)
        if os.path.exists(p):
            out.append(p)
    try:
        from . import _config  # written by the wheel build in "installed" mode

        out.append(_config.LIBRARY)
    except ImportError:
        pass
    found = ctypes.util.find_library("sweepls")
    if found:
        out.append(found)
    out.append("libsweepls.so.0")
    return out


def _load() -> Tuple[ctypes.CDLL, str]:
    errors = []
    for path in _candidates():
        try:
            return ctypes.CDLL(path), path
        except OSError as e:
            errors.append(f"{path}: {e}")
    raise ImportError(
        "sweepls: cannot load libsweepls (set SWEEPLS_LIBRARY to the library's path, "
        "or pip install the package, which builds it); tried: " + "; ".join(errors)
    )


lib, library_path = _load()

# ---------------------------------------------------------------- types

c_size_p = ctypes.POINTER(ctypes.c_size_t)
c_double_p = ctypes.POINTER(ctypes.c_double)
LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p)
PROGRESS_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_double)

SIZE_T = np.dtype(np.uintp)
assert SIZE_T.itemsize == ctypes.sizeof(ctypes.c_size_t)


class Options(ctypes.Structure):  # sls_options_t
    _fields_ = [
        ("functional", ctypes.c_int),
        ("tau", ctypes.c_double),
        ("precision", ctypes.c_int),
        ("log", LOG_FN),
        ("log_user", ctypes.c_void_p),
        ("device_mem_cap", ctypes.c_size_t),
    ]


class BatchView(ctypes.Structure):  # sls_batch_view_t
    _fields_ = [
        ("nproblems", ctypes.c_size_t),
        ("loop_ptr", ctypes.c_void_p),
        ("pair_ptr", ctypes.c_void_p),
        ("x", ctypes.c_void_p),
        ("y", ctypes.c_void_p),
        ("inner_ptr", ctypes.c_void_p),
        ("z", ctypes.c_void_p),
        ("u", ctypes.c_void_p),
    ]


# sls_result_t as a numpy record, so that the fields of a whole batch are
# strided views of one array (no per-problem Python work).
RESULT_DTYPE = np.dtype(
    [
        ("status", np.intc),
        ("kase", np.intc),
        ("A", np.float64, (9,)),
        ("t", np.float64, (3,)),
        ("cX", np.float64, (3,)),
        ("cY", np.float64, (3,)),
        ("uX", np.float64, (3,)),
        ("uY", np.float64, (3,)),
        ("sigma", np.float64, (3,)),
        ("rms", np.float64),
    ],
    align=True,
)

QUALITY_BINS = 20


class QualitySummary(ctypes.Structure):  # sls_quality_summary_t
    _fields_ = [
        ("elements", ctypes.c_size_t),
        ("inverted", ctypes.c_size_t),
        ("f_min", ctypes.c_double),
        ("f_max", ctypes.c_double),
        ("f_mean", ctypes.c_double),
        ("f_std", ctypes.c_double),
        ("s_min", ctypes.c_double),
        ("s_max", ctypes.c_double),
        ("s_mean", ctypes.c_double),
        ("histogram", ctypes.c_size_t * QUALITY_BINS),
    ]


class SweepOptions(ctypes.Structure):  # sls_sweep_options_t
    _fields_ = [
        ("proj", Options),
        ("mode", ctypes.c_int),
        ("correction", ctypes.c_int),
        ("progress", PROGRESS_FN),
        ("progress_user", ctypes.c_void_p),
    ]


class SweepResult(ctypes.Structure):  # sls_sweep_result_t
    _fields_ = [
        ("nvolumes", ctypes.c_size_t),
        ("nnodes", ctypes.c_size_t),
        ("nodes", c_double_p),
        ("nhexes", ctypes.c_size_t),
        ("hexes", c_size_p),
        ("node_off", c_size_p),
        ("hex_off", c_size_p),
        ("status", ctypes.POINTER(ctypes.c_int)),
        ("failed_layer", c_size_p),
        ("reversed", ctypes.POINTER(ctypes.c_int)),
        ("weights", c_double_p),
        ("nproblems", ctypes.c_size_t),
    ]


class Volume(ctypes.Structure):  # sls_volume_t
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("nnodes", ctypes.c_size_t),
        ("nquads", ctypes.c_size_t),
        ("nlayers", ctypes.c_size_t),
        ("source", c_double_p),
        ("quads", c_size_p),
        ("target", c_double_p),
        ("layers", c_double_p),
        ("nboundary", ctypes.c_size_t),
        ("boundary", c_size_p),
        ("boundary_index", c_size_p),
        ("nloops", ctypes.c_size_t),
        ("loop_ptr", c_size_p),
        ("loop_nodes", c_size_p),
        ("ninner", ctypes.c_size_t),
        ("inner", c_size_p),
    ]


class HexMesh(ctypes.Structure):  # sls_hexmesh_t
    _fields_ = [
        ("nnodes", ctypes.c_size_t),
        ("nodes", c_double_p),
        ("nhex", ctypes.c_size_t),
        ("hex", c_size_p),
        ("f_shape", c_double_p),
        ("shape", c_double_p),
        ("cell_volume", ctypes.POINTER(ctypes.c_int)),
        ("cell_layer", ctypes.POINTER(ctypes.c_int)),
    ]


VolumePP = ctypes.POINTER(ctypes.POINTER(Volume))
c_int_p = ctypes.POINTER(ctypes.c_int)


class MshEntity(ctypes.Structure):  # sls_msh_entity_t
    _fields_ = [
        ("tag", ctypes.c_int),
        ("box", ctypes.c_double * 6),
        ("nphys", ctypes.c_size_t),
        ("phys", c_int_p),
        ("nbound", ctypes.c_size_t),
        ("bound", c_int_p),
    ]


class MshPhysical(ctypes.Structure):  # sls_msh_physical_t
    _fields_ = [("dim", ctypes.c_int), ("tag", ctypes.c_int), ("name", ctypes.c_char_p)]


class MshBlock(ctypes.Structure):  # sls_msh_block_t
    _fields_ = [
        ("dim", ctypes.c_int),
        ("tag", ctypes.c_int),
        ("type", ctypes.c_int),
        ("nper", ctypes.c_size_t),
        ("count", ctypes.c_size_t),
        ("etag", c_size_p),
        ("nodes", c_size_p),
        ("where", ctypes.c_size_t),
        ("layer_quads", ctypes.c_size_t),
    ]


class MshPeriodic(ctypes.Structure):  # sls_msh_periodic_t
    _fields_ = [
        ("dim", ctypes.c_int),
        ("tag", ctypes.c_int),
        ("master", ctypes.c_int),
        ("npairs", ctypes.c_size_t),
        ("pairs", c_size_p),
    ]


class Msh(ctypes.Structure):  # sls_msh_t
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("version", ctypes.c_double),
        ("binary", ctypes.c_int),
        ("has_entities", ctypes.c_int),
        ("nnodes", ctypes.c_size_t),
        ("node_tag", c_size_p),
        ("xyz", c_double_p),
        ("node_dim", c_int_p),
        ("node_ent", c_int_p),
        ("nent", ctypes.c_size_t * 4),
        ("ent", ctypes.POINTER(MshEntity) * 4),
        ("nphys", ctypes.c_size_t),
        ("phys", ctypes.POINTER(MshPhysical)),
        ("nblocks", ctypes.c_size_t),
        ("blocks", ctypes.POINTER(MshBlock)),
        ("nperiodic", ctypes.c_size_t),
        ("periodic", ctypes.POINTER(MshPeriodic)),
    ]


class ModelVolume(ctypes.Structure):  # sls_model_volume_t
    _fields_ = [
        ("tag", ctypes.c_int),
        ("name", ctypes.c_char_p),
        ("status", ctypes.c_int),
        ("message", ctypes.c_char_p),
        ("vol", ctypes.POINTER(Volume)),
        ("cap_node", c_size_p),
        ("target_node", c_size_p),
        ("column_node", c_size_p),
        ("target_made", ctypes.c_int),
        ("source_surf", c_int_p),
        ("nsource", ctypes.c_size_t),
        ("target_surf", c_int_p),
        ("ntarget", ctypes.c_size_t),
    ]


class Model(ctypes.Structure):  # sls_model_t
    _fields_ = [
        ("msh", ctypes.POINTER(Msh)),
        ("nvolumes", ctypes.c_size_t),
        ("vols", ctypes.POINTER(ModelVolume)),
        ("nmade", ctypes.c_size_t),
        ("nbatches", ctypes.c_size_t),
    ]


MshP = ctypes.POINTER(Msh)
ModelP = ctypes.POINTER(Model)


def _sig(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


_P = ctypes.c_void_p
_I = ctypes.c_int
_S = ctypes.c_size_t
_sig("sls_version", ctypes.c_char_p)
_sig("sls_status_string", ctypes.c_char_p, _I)
_sig("sls_case_string", ctypes.c_char_p, _I)
_sig("sls_options_init", None, ctypes.POINTER(Options))
_sig("sls_project_reference", _I, ctypes.POINTER(BatchView), ctypes.POINTER(Options), _P, _P)
_sig("sls_project_opencl", _I, _P, ctypes.POINTER(BatchView), ctypes.POINTER(Options), _P, _P)
_sig("sls_opencl_new_auto", _I, _I, LOG_FN, _P, ctypes.POINTER(_P))
_sig("sls_opencl_build", _I, _P, _I)
_sig("sls_opencl_destroy", None, _P)
_sig("sls_opencl_has_fp64", _I, _P)
_sig("sls_opencl_device_name", ctypes.c_char_p, _P)
_sig("sls_batch_read_path", _I, ctypes.c_char_p, ctypes.c_uint, ctypes.POINTER(_P), ctypes.c_char_p, _S)
_sig("sls_batch_destroy", None, _P)
_sig("sls_batch_view", BatchView, _P)
_sig("sls_batch_name", ctypes.c_char_p, _P, _S)
_sig("sls_hex_quality_reference", _I, _P, _S, _P, _S, _P, _P)
_sig("sls_quality_cl_new", _I, _P, _I, LOG_FN, _P, ctypes.POINTER(_P))
_sig("sls_quality_cl_run", _I, _P, _P, _S, _P, _S, _P, _P)
_sig("sls_quality_cl_destroy", None, _P)
_sig("sls_quality_summarize", _I, _P, _P, _S, ctypes.POINTER(QualitySummary))
_sig("sls_sweep_options_init", None, ctypes.POINTER(SweepOptions))
_sig("sls_sweep", _I, _P, _S, ctypes.POINTER(SweepOptions), _P, ctypes.POINTER(ctypes.POINTER(SweepResult)))
_sig("sls_sweep_result_destroy", None, ctypes.POINTER(SweepResult))
_sig("sls_volume_new", _I, ctypes.c_char_p, _S, _S, _S, ctypes.POINTER(ctypes.POINTER(Volume)))
_sig("sls_volume_destroy", None, ctypes.POINTER(Volume))
_sig("sls_volume_list_destroy", None, VolumePP, _S)
_sig("sls_volume_analyse", _I, ctypes.POINTER(Volume), LOG_FN, _P)
_sig("sls_volume_check_layers", _I, ctypes.POINTER(Volume), LOG_FN, _P)
_sig("sls_volume_read_file", _I, ctypes.c_char_p, LOG_FN, _P, ctypes.POINTER(VolumePP), c_size_p)
_sig("sls_hexmesh_read", _I, ctypes.c_char_p, LOG_FN, _P, ctypes.POINTER(ctypes.POINTER(HexMesh)))
_sig("sls_hexmesh_destroy", None, ctypes.POINTER(HexMesh))
_sig("sls_msh_file_is_msh", _I, ctypes.c_char_p)
_sig("sls_msh_new", _I, ctypes.c_char_p, ctypes.POINTER(MshP))
_sig("sls_msh_destroy", None, MshP)
_sig("sls_msh_read_file", _I, ctypes.c_char_p, LOG_FN, _P, ctypes.POINTER(MshP))
_sig("sls_msh_append", _I, MshP, MshP, c_int_p)
_sig("sls_msh_add_swept_volumes", _I, MshP, _P, ctypes.POINTER(SweepResult), c_size_p, _S)
_sig("sls_msh_hexmesh", _I, MshP, ctypes.POINTER(ctypes.POINTER(HexMesh)))
_sig("sls_model_prepare", _I, MshP, ctypes.POINTER(Options), _P, ctypes.POINTER(ModelP))
_sig("sls_model_destroy", None, ModelP)
_sig("sls_model_ready", None, ModelP, ctypes.POINTER(ctypes.POINTER(Volume)), c_size_p, c_size_p)
_sig("sls_model_output", _I, ModelP, ctypes.POINTER(SweepResult), c_size_p, ctypes.POINTER(MshP))
_sig("sls_gen_params_init", None, _P)
_sig("sls_gen", _I, ctypes.c_char_p, _P, LOG_FN, _P, ctypes.POINTER(VolumePP), c_size_p)

SLS_OK = 0
SLS_ERR_INVALID_ARGUMENT = 7
SLS_ERR_NO_PLATFORM = 11
STATUS_COUNT = 15
NONE = ctypes.c_size_t(-1).value  # (size_t)-1
MSH_HEX = 5  # gmsh element type of a hexahedron
STATUS_NAMES = np.array([lib.sls_status_string(i).decode() for i in range(STATUS_COUNT)])
CASE_NAMES = np.array([lib.sls_case_string(i).decode() for i in range(7)])
FUNCTIONALS = {"H": 0, "F": 1, "G": 2, "H-user": 3}
PRECISIONS = {"double": 0, "float": 1}
BACKENDS = ("auto", "opencl", "reference")

version = lib.sls_version().decode()


def status_name(st: int) -> str:
    return lib.sls_status_string(st).decode()


assert status_name(SLS_ERR_INVALID_ARGUMENT) == "invalid_argument"  # the enum as sweepls.h numbers it


# ---------------------------------------------------------------- logging
# One C callback for the whole process; what the library says during a call
# is collected per thread, warnings go to the warnings module, info and
# debug to the "sweepls" logger.

_tls = threading.local()


def _on_log(user, level, msg):
    text = msg.decode("utf-8", "replace") if msg else ""
    stack = getattr(_tls, "stack", None)
    if level >= 3:
        if stack:
            stack[-1].append(text)
        else:
            _log.error("%s", text)
    elif level == 2:
        if stack:
            stack[-1].append(text)
        warnings.warn(text, SweeplsWarning, stacklevel=4)
    else:
        _log.log(logging.INFO if level == 1 else logging.DEBUG, "%s", text)


LOG_CB = LOG_FN(_on_log)


class Messages:
    """``with Messages() as m:`` collects what the library logs (warnings
    and errors) during a call into ``m.lines``."""

    def __enter__(self):
        if not hasattr(_tls, "stack"):
            _tls.stack = []
        self.lines: List[str] = []
        _tls.stack.append(self.lines)
        return self

    def __exit__(self, *exc):
        _tls.stack.pop()
        return False

    def check(self, st: int, what: str = "") -> None:
        """Raise SweeplsError for a status that is not SLS_OK."""
        if st != SLS_OK:
            raise SweeplsError(status_name(st), self.lines, what)


def make_options(functional: str = "H", tau: float = 1e-6, precision: str = "double") -> Options:
    o = Options()
    lib.sls_options_init(ctypes.byref(o))
    o.functional = FUNCTIONALS[functional]
    o.tau = tau
    o.precision = PRECISIONS[precision]
    o.log = LOG_CB
    return o


# ---------------------------------------------------------------- OpenCL
# One sls_opencl_t per device index, built once per precision and kept for
# the process (building the kernels costs far more than a small batch).

_cl_handles: dict = {}
_cl_failed: dict = {}  # device key -> the SweeplsError it gave (not retried)
_cl_lock = threading.Lock()


def opencl(device: Optional[int], precision: str) -> int:
    """The OpenCL handle for a device (None: the library's pick) with the
    kernels of a precision built; raises SweeplsError when there is none."""
    key = -1 if device is None else int(device)
    with _cl_lock, Messages() as m:
        if (key, precision) in _cl_failed:
            raise _cl_failed[key, precision]
        try:
            h = _cl_handles.get(key)
            if h is None:
                p = ctypes.c_void_p()
                m.check(lib.sls_opencl_new_auto(key, LOG_CB, None, ctypes.byref(p)), "OpenCL backend")
                h = _cl_handles[key] = [p.value, set()]
            if precision not in h[1]:
                m.check(lib.sls_opencl_build(h[0], PRECISIONS[precision]), "OpenCL backend")
                h[1].add(precision)
        except SweeplsError as e:
            _cl_failed[key, precision] = e
            raise
        return h[0]


def engine(backend: str, device: Optional[int], precision: str) -> Optional[int]:
    """The OpenCL handle the backend asks for, or None for the reference.
    auto falls back to the reference with one SweeplsWarning."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "reference":
        return None
    try:
        return opencl(device, precision)
    except SweeplsError as e:
        if backend == "opencl":
            raise
        warnings.warn(f"OpenCL backend unavailable ({e}); using the reference backend", SweeplsWarning, stacklevel=3)
        return None


def device_name(cl: Optional[int]) -> str:
    return lib.sls_opencl_device_name(cl).decode() if cl else "reference"


@atexit.register
def _release():
    for h in _cl_handles.values():
        lib.sls_opencl_destroy(h[0])
    _cl_handles.clear()


# ---------------------------------------------------------------- arrays


def ptr(a: Optional[np.ndarray]) -> Optional[int]:
    return None if a is None else a.ctypes.data


def as_array(p, n: int, dtype, shape=None) -> np.ndarray:
    """A copy of n elements at the C pointer p."""
    dtype = np.dtype(dtype)
    if n == 0 or not p:
        return np.empty(shape if shape is not None else (0,), dtype=dtype)
    buf = (ctypes.c_char * (n * dtype.itemsize)).from_address(ctypes.cast(p, ctypes.c_void_p).value)
    a = np.frombuffer(buf, dtype=dtype, count=n).copy()
    return a.reshape(shape) if shape is not None else a
