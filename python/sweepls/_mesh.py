"""Hex meshes: sweepls.quality, sweepls.sweep, sweepls.read_mesh,
sweepls.summarize, sweepls.sweep_layers and sweepls.to_pyvista."""
from __future__ import annotations

import ctypes
import os
import warnings
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _lib
from ._lib import SweeplsError, SweeplsWarning
from ._project import choice, tau_value
from ._project import points as as_points

PathLike = Union[str, os.PathLike]
VTK_HEXAHEDRON = 12


def _indices(name: str, a, ncols: int, nnodes: int, what: str) -> np.ndarray:
    """a as a C-contiguous size_t (k, ncols) array of node indices < nnodes;
    int64 / uint64 C-contiguous input is used in place."""
    try:
        arr = np.asarray(a)
    except Exception as e:
        raise ValueError(f"{name}: not an (n, {ncols}) array of node indices ({e})") from None
    if arr.ndim != 2 or arr.shape[1] != ncols:
        raise ValueError(f"{name}: expected shape (n, {ncols}), got {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name}: expected integer node indices, got dtype {arr.dtype}")
    if arr.size:
        bad = (arr >= nnodes) | ((arr < 0) if arr.dtype.kind == "i" else False)
        if np.any(bad):
            e, c = np.argwhere(bad)[0]
            raise ValueError(f"{name}: {what} {e} has node index {arr[e, c]}, outside 0 .. {nnodes - 1}")
    if arr.dtype.itemsize == _lib.SIZE_T.itemsize and arr.flags.c_contiguous:
        return arr.view(_lib.SIZE_T)
    return np.ascontiguousarray(arr, dtype=_lib.SIZE_T)


# ---------------------------------------------------------------- quality


def _quality_c(cl: Optional[int], backend: str, precision: str, nodes: np.ndarray, hexes: np.ndarray,
               f: np.ndarray, s: np.ndarray) -> str:
    """Fills f, s; returns the backend that ran."""
    n, nh = len(nodes), len(hexes)
    with _lib.Messages() as m:
        if cl:
            q = ctypes.c_void_p()
            st = _lib.lib.sls_quality_cl_new(cl, _lib.PRECISIONS[precision], _lib.LOG_CB, None, ctypes.byref(q))
            if st == _lib.SLS_OK:
                st = _lib.lib.sls_quality_cl_run(q, _lib.ptr(nodes), n, _lib.ptr(hexes), nh, _lib.ptr(f), _lib.ptr(s))
            _lib.lib.sls_quality_cl_destroy(q)
            if st == _lib.SLS_OK:
                return "opencl"
            if backend != "auto":
                m.check(st, "OpenCL quality kernel")
            warnings.warn(f"OpenCL quality kernel failed ({_lib.status_name(st)}); using the reference",
                          SweeplsWarning, stacklevel=3)
        m.check(_lib.lib.sls_hex_quality_reference(_lib.ptr(nodes), n, _lib.ptr(hexes), nh, _lib.ptr(f), _lib.ptr(s)),
                "quality")
    return "reference"


def quality(points: np.ndarray, hexes: np.ndarray, backend: str = "auto", precision: str = "double",
            *, device: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Knupp's f_shape and Verdict's shape of every hex.

    points : (n, 3) array of node coordinates.
    hexes : (nhex, 8) integer array of node indices, in the VTK_HEXAHEDRON
        (= gmsh type 5) order.
    backend : "auto" (default: the OpenCL kernel when a device builds it,
        else the reference with a SweeplsWarning), "opencl" or "reference".
    precision : "double" (default) or "float" (the kernel in float; the
        reference is always double).
    device : OpenCL device index (None: the library's pick).

    Returns (f_shape, shape), two (nhex,) float64 arrays in [0, 1]; 0 for
    an inverted hex.  C-contiguous float64 points and int64 / uint64 hexes
    are passed without a copy.  Raises ValueError naming the argument for a
    wrong shape or an index out of range.
    """
    choice("backend", backend, _lib.BACKENDS)
    choice("precision", precision, tuple(_lib.PRECISIONS))
    nodes = as_points("points", points)
    hx = _indices("hexes", hexes, 8, len(nodes), "hex")
    f = np.empty(len(hx))
    s = np.empty(len(hx))
    cl = _lib.engine(backend, device, precision)
    _quality_c(cl, backend, precision, nodes, hx, f, s)
    return f, s


def summarize(f_shape: np.ndarray, shape: Optional[np.ndarray] = None) -> Dict:
    """The library's quality summary of per-hex f_shape (and shape) values,
    in the layout of ``sweepls sweep --quality-json``:
    ``{"elements", "inverted", "f_shape": {"min", "max", "mean", "std"},
    "shape": {"min", "max", "mean"}, "histogram": [20 counts]}``
    (histogram bin b counts b/20 <= f < (b+1)/20, f = 1 in the last; NaN
    where a statistic has no value, e.g. for no elements)."""
    f = np.ascontiguousarray(f_shape, dtype=np.float64).reshape(-1)
    s = None if shape is None else np.ascontiguousarray(shape, dtype=np.float64).reshape(-1)
    if s is not None and s.shape != f.shape:
        raise ValueError(f"shape: expected {len(f)} values like f_shape, got {len(s)}")
    q = _lib.QualitySummary()
    with _lib.Messages() as m:
        m.check(_lib.lib.sls_quality_summarize(_lib.ptr(f), _lib.ptr(s), len(f), ctypes.byref(q)), "summary")
    return {
        "elements": int(q.elements),
        "inverted": int(q.inverted),
        "f_shape": {"min": q.f_min, "max": q.f_max, "mean": q.f_mean, "std": q.f_std},
        "shape": {"min": q.s_min, "max": q.s_max, "mean": q.s_mean},
        "histogram": [int(c) for c in q.histogram],
    }


# ---------------------------------------------------------------- meshes


def _meshio():
    import meshio  # imported late: project() and quality() do not need it

    return meshio


def _hex_blocks(mesh) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """The hexahedra of a meshio.Mesh (all hexahedron blocks, in order) and
    their cell data."""
    idx = [i for i, c in enumerate(mesh.cells) if c.type == "hexahedron"]
    if not idx:
        return np.empty((0, 8), dtype=np.int64), {}
    hexes = np.concatenate([mesh.cells[i].data for i in idx]).astype(np.int64, copy=False)
    data = {}
    for name, blocks in mesh.cell_data.items():
        try:
            data[name] = np.concatenate([np.asarray(blocks[i]).reshape(len(mesh.cells[i].data), -1).squeeze(1)
                                         for i in idx])
        except (ValueError, IndexError):
            continue  # vector-valued or inconsistent data: not ours
    return hexes, data


def hexes_of(mesh) -> np.ndarray:
    """The (nhex, 8) int64 hexahedra of a meshio.Mesh."""
    return _hex_blocks(mesh)[0]


def read_mesh(path: PathLike):
    """Read a hex mesh into a meshio.Mesh (hexahedra only).

    ``.vtk`` (legacy ASCII) and ``.msh`` (gmsh 4.1 / 2.2 ASCII) go through
    the library's readers (errors name the file and line, SweeplsError);
    a ``.vtk``'s integer cell data ``sweep_layer`` and ``volume`` come with
    it (what ``sweepls sweep`` writes; the qualities are recomputed by
    whoever needs them).  Other formats (``.vtu``, ...) go through meshio,
    keeping the hexahedra's cell data.  Other cell types are dropped.
    """
    meshio = _meshio()
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext in (".vtk", ".msh"):
        mp = ctypes.POINTER(_lib.HexMesh)()
        with _lib.Messages() as m:
            m.check(_lib.lib.sls_hexmesh_read(os.fsencode(p), _lib.LOG_CB, None, ctypes.byref(mp)), p)
        try:
            c = mp.contents
            nodes = _lib.as_array(c.nodes, 3 * c.nnodes, np.float64, (c.nnodes, 3))
            hexes = _lib.as_array(c.hex, 8 * c.nhex, _lib.SIZE_T, (c.nhex, 8)).astype(np.int64)
            data = {name: [_lib.as_array(arr, c.nhex, np.intc).astype(np.int64)]
                    for name, arr in (("sweep_layer", c.cell_layer), ("volume", c.cell_volume)) if arr}
        finally:
            _lib.lib.sls_hexmesh_destroy(mp)
        return meshio.Mesh(nodes, [("hexahedron", hexes)], cell_data=data)
    if not os.path.isfile(p):
        raise SweeplsError("io_error", [f"{p}: cannot open: no such file"])
    try:
        m = meshio.read(p)
    except Exception as e:  # meshio's ReadError and whatever its readers raise
        raise SweeplsError("parse_error", [f"{p}: {e}"]) from e
    hexes, data = _hex_blocks(m)
    if len(hexes) == 0:
        raise SweeplsError("parse_error", [f"{p}: no hexahedra in the mesh"])
    return meshio.Mesh(np.asarray(m.points, dtype=np.float64)[:, :3], [("hexahedron", hexes)],
                       cell_data={k: [v] for k, v in data.items()})


def to_pyvista(mesh):
    """A pyvista.UnstructuredGrid of a meshio.Mesh's hexahedra with their
    cell data (f_shape, shape, sweep_layer, ...).  Needs PyVista."""
    try:
        import pyvista
    except ImportError as e:
        raise ImportError("sweepls.to_pyvista needs PyVista (pip install pyvista)") from e
    hexes, data = _hex_blocks(mesh)
    cells = np.hstack([np.full((len(hexes), 1), 8, dtype=np.int64), hexes]).ravel()
    types = np.full(len(hexes), VTK_HEXAHEDRON, dtype=np.uint8)
    grid = pyvista.UnstructuredGrid(cells, types, np.asarray(mesh.points, dtype=np.float64))
    for name, values in data.items():
        grid.cell_data[name] = values
    return grid


def sweep_layers(hexes: np.ndarray, nnodes: int) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """(layer, volume) of every hex when the mesh has the numbering
    ``sweepls sweep`` writes, else None.

    That numbering: volume by volume, node (k, j) of a volume (layer k, cap
    node j of N) is off + k*N + j, and the hexes of layer k are those of
    layer 0 plus k*N, layer by layer.  It is recognised from the
    connectivity alone, so it works for any file format; every hex and every
    node must fit the pattern, else None.
    """
    hexes = np.asarray(hexes, dtype=np.int64)
    nh = len(hexes)
    if nh == 0:
        return None
    d = hexes[:, 4:8] - hexes[:, 0:4]
    if np.any(d != d[:, :1]):
        return None
    layer = np.empty(nh, dtype=np.int64)
    vol = np.empty(nh, dtype=np.int64)
    s = off = v = 0
    while s < nh:
        N = int(d[s, 0])
        if N <= 0 or off + 2 * N > nnodes:
            return None
        win = hexes[s:s + N + 1]
        in0 = np.all((win[:, :4] >= off) & (win[:, :4] < off + N), axis=1)
        F = int(np.argmin(in0)) if not np.all(in0) else len(win)
        if F == 0:
            return None
        base = hexes[s:s + F]
        Lmax = min((nh - s) // F, (nnodes - off) // N - 1)
        blocks = hexes[s:s + Lmax * F].reshape(Lmax, F, 8) - (np.arange(Lmax) * N)[:, None, None]
        match = np.all(blocks == base, axis=(1, 2))
        L = int(np.argmin(match)) if not np.all(match) else Lmax
        layer[s:s + L * F] = np.repeat(np.arange(L), F)
        vol[s:s + L * F] = v
        s += L * F
        off += (L + 1) * N
        v += 1
    if off != nnodes:
        return None
    return layer, vol


# ---------------------------------------------------------------- sweep


@dataclass
class Volume:
    """One sweep volume as arrays (what a ``sweepls-volume 1`` block holds).

    source : (N, 3) the source cap's nodes; quads : (F, 4) 0-based node
    indices, consistently oriented; target : (N, 3) the target cap's nodes,
    same numbering; layers : (L-1, B, 3) the cap's B boundary nodes on the
    inner layers 1 .. L-1, in increasing order of their source node index
    (L element layers; shape (0, B, 3) or (0, 3) for L = 1).
    """

    source: np.ndarray
    quads: np.ndarray
    target: np.ndarray
    layers: np.ndarray
    name: Optional[str] = None


VolumeSource = Union[PathLike, Volume, Tuple, Sequence]


class _Model:
    """A gmsh model among the inputs: read, then prepared (sls_model_prepare
    takes the sls_msh_t over)."""

    def __init__(self, path: str, msh):
        self.path = path
        self.msh = msh  # POINTER(Msh) until prepared
        self.model = None  # POINTER(Model) once prepared
        self.index: Optional[np.ndarray] = None  # [nvolumes] size_t: volume v's place in the sweep, or NONE
        self.rows: List[int] = []  # [nvolumes]: volume v's row in summary["volumes"]

    def free(self):
        if self.msh:
            _lib.lib.sls_msh_destroy(self.msh)
        if self.model:
            _lib.lib.sls_model_destroy(self.model)
        self.msh = self.model = None


class _CVolumes:
    """The C volumes of a sweep and who frees them.

    Inputs are collected in ``pending`` (volumes, and gmsh models until they
    are prepared); ``flatten`` then lays them out in the input order, as the
    CLI does: ``ptrs`` / ``src`` the volumes to sweep, ``rows`` one
    (sweep index or None, model k or -1, model volume v or -1) per volume
    of the input, prepared or not (the rows of summary["volumes"])."""

    def __init__(self):
        self.ptrs: List = []
        self.lists: List[Tuple] = []  # (array from the reader, count)
        self.single: List = []
        self.src: List[str] = []
        self.pending: List[Tuple] = []  # ("volume", ptr, src) or ("model", _Model)
        self.models: List[_Model] = []
        self.rows: List[Tuple[Optional[int], int, int]] = []

    def add(self, ptr, src: str) -> None:
        self.pending.append(("volume", ptr, src))

    def flatten(self) -> None:
        """Every volume ready to sweep into ptrs, in the input order (a
        model's ready volumes at the model's place, in its entity order)."""
        self.ptrs, self.src, self.rows = [], [], []
        for item in self.pending:
            if item[0] == "volume":
                self.rows.append((len(self.ptrs), -1, -1))
                self.ptrs.append(item[1])
                self.src.append(item[2])
                continue
            m = item[1]
            nv = m.model.contents.nvolumes
            vols = (ctypes.POINTER(_lib.Volume) * max(nv, 1))()
            idx = (ctypes.c_size_t * max(nv, 1))()
            n = ctypes.c_size_t()
            _lib.lib.sls_model_ready(m.model, vols, idx, ctypes.byref(n))
            first = len(self.ptrs)
            m.index = np.full(nv, _lib.NONE, dtype=_lib.SIZE_T)
            m.rows = []
            k = self.models.index(m)
            for v in range(nv):
                if idx[v] != _lib.NONE:
                    m.index[v] = first + idx[v]
                m.rows.append(len(self.rows))
                self.rows.append((int(m.index[v]) if idx[v] != _lib.NONE else None, k, v))
            for i in range(n.value):
                self.ptrs.append(vols[i])
                self.src.append(m.path)

    def free(self):
        for arr, n in self.lists:
            _lib.lib.sls_volume_list_destroy(arr, n)
        for v in self.single:
            _lib.lib.sls_volume_destroy(v)
        for m in self.models:
            m.free()  # a model's volumes are its own
        self.lists, self.single, self.ptrs, self.pending, self.models = [], [], [], [], []


def _read_msh(p: str):
    """A gmsh model read by the library; SweeplsError with its FILE:LINE
    (or FILE: byte N) message otherwise."""
    mp = _lib.MshP()
    with _lib.Messages() as m:
        st = _lib.lib.sls_msh_read_file(os.fsencode(p), _lib.LOG_CB, None, ctypes.byref(mp))
        m.check(st, "" if m.lines and m.lines[-1].startswith(p) else p)  # the message names the file
    return mp


def _add_path(cv: _CVolumes, path: PathLike) -> None:
    """Every volume of a file.  The one place where a path's format is
    decided: a gmsh model (first line ``$MeshFormat``, sls_msh_file_is_msh),
    prepared later with the others; else a ``sweepls-volume 1`` file."""
    p = os.fspath(path)
    if _lib.lib.sls_msh_file_is_msh(os.fsencode(p)):
        m = _Model(p, _read_msh(p))
        cv.models.append(m)
        cv.pending.append(("model", m))
        return
    arr = _lib.VolumePP()
    n = ctypes.c_size_t()
    with _lib.Messages() as m:
        m.check(_lib.lib.sls_volume_read_file(os.fsencode(p), _lib.LOG_CB, None, ctypes.byref(arr), ctypes.byref(n)), p)
    cv.lists.append((arr, n.value))
    for i in range(n.value):
        cv.add(arr[i], p)


def _add_arrays(cv: _CVolumes, vol: Volume, index: int) -> None:
    what = f"volume {index}"
    src = as_points(f"{what}: source", vol.source)
    tgt = as_points(f"{what}: target", vol.target)
    if tgt.shape != src.shape:
        raise ValueError(f"{what}: target: expected {len(src)} nodes like source, got {len(tgt)}")
    quads = _indices(f"{what}: quads", vol.quads, 4, len(src), "quad")
    lay = np.asarray(vol.layers, dtype=np.float64)
    if lay.ndim == 2 and lay.shape == (0, 3):
        lay = lay.reshape(0, 0, 3)
    if lay.ndim != 3 or lay.shape[2] != 3:
        raise ValueError(f"{what}: layers: expected shape (L-1, B, 3), got {lay.shape}")
    L = lay.shape[0] + 1
    v = ctypes.POINTER(_lib.Volume)()
    name = (vol.name or f"volume{index}").encode()
    with _lib.Messages() as m:
        m.check(_lib.lib.sls_volume_new(name, len(src), len(quads), L, ctypes.byref(v)), what)
        cv.single.append(v)
        c = v.contents
        ctypes.memmove(c.source, src.ctypes.data, src.nbytes)
        ctypes.memmove(c.target, tgt.ctypes.data, tgt.nbytes)
        ctypes.memmove(c.quads, quads.ctypes.data, quads.nbytes)
        m.check(_lib.lib.sls_volume_analyse(v, _lib.LOG_CB, None), what)
        B = c.nboundary
        if L > 1:
            if lay.shape[1] != B:
                raise ValueError(f"{what}: layers: the cap has {B} boundary nodes, so layers must have shape "
                                 f"({L - 1}, {B}, 3), got {lay.shape}")
            lay = np.ascontiguousarray(lay)
            ctypes.memmove(c.layers, lay.ctypes.data, lay.nbytes)
        m.check(_lib.lib.sls_volume_check_layers(v, _lib.LOG_CB, None), what)
    cv.add(v, "<arrays>")


def _volumes(source: VolumeSource) -> _CVolumes:
    """Every input read (gmsh models read, not yet prepared)."""
    cv = _CVolumes()
    items = source if isinstance(source, list) else [source]
    try:
        for i, it in enumerate(items):
            if isinstance(it, (str, os.PathLike)):
                _add_path(cv, it)
            elif isinstance(it, Volume):
                _add_arrays(cv, it, i)
            elif isinstance(it, tuple) and len(it) in (4, 5):
                _add_arrays(cv, Volume(*it), i)
            else:
                raise ValueError(f"source: expected a path, a sweepls.Volume, a tuple (source, quads, target, layers) "
                                 f"or a list of those, got {type(it).__name__}")
        if not cv.pending:
            raise ValueError("source: no volume to sweep")
    except BaseException:
        cv.free()
        raise
    return cv


def _prepare_models(cv: _CVolumes, opt: _lib.Options, cl: Optional[int], backend: str) -> Optional[int]:
    """sls_model_prepare on every model, as ``sweepls sweep`` does: the
    made caps' projection on cl; with backend auto a failing device falls
    back to the reference (the file read again: prepare consumed it), and
    the rest of the run stays there.  Volumes that cannot be prepared are
    named in a SweeplsWarning (the CLI's words).  Returns the backend left."""
    for m in cv.models:
        msh, m.msh = m.msh, None
        out = _lib.ModelP()
        with _lib.Messages() as msg:
            st = _lib.lib.sls_model_prepare(msh, ctypes.byref(opt), cl, ctypes.byref(out))
            if st not in (_lib.SLS_OK, _lib.SLS_ERR_INVALID_ARGUMENT) and cl and backend == "auto":
                warnings.warn(f"{m.path}: OpenCL failed making the target caps ({_lib.status_name(st)}); "
                              f"using the reference backend", SweeplsWarning, stacklevel=3)
                cl = None
                st = _lib.lib.sls_model_prepare(_read_msh(m.path), ctypes.byref(opt), None, ctypes.byref(out))
            if out:
                m.model = out
            msg.check(st, m.path)
        M = m.model.contents
        if M.nmade:
            _lib._log.info("%s: made %d target cap(s) in %d projection batch(es)", m.path, M.nmade, M.nbatches)
        for v in range(M.nvolumes):
            V = M.vols[v]
            if V.status != _lib.SLS_OK:
                warnings.warn(f"{m.path}: volume '{_text(V.name)}' (entity {V.tag}): {_text(V.message)}; "
                              f"volume left out", SweeplsWarning, stacklevel=3)
    return cl


def _text(b: Optional[bytes]) -> str:
    return b.decode("utf-8", "replace") if b else ""


def _layer_fit_failures(r: _lib.SweepResult, cv: _CVolumes) -> List[str]:
    """The CLI's message for every volume whose layer fit failed (numbered
    by its place in the sweep, as the CLI numbers it)."""
    status = _lib.as_array(r.status, r.nvolumes, np.intc)
    failed = _lib.as_array(r.failed_layer, r.nvolumes, _lib.SIZE_T)
    return [f"{cv.src[w]}: volume {w} '{_text(cv.ptrs[w].contents.name)}': the layer fit to layer {int(failed[w])} "
            f"failed: {_lib.status_name(status[w])}; volume left out" for w in range(r.nvolumes) if status[w]]


def _entry(r: _lib.SweepResult, cv: _CVolumes, w: int, entity: Optional[int]) -> Dict:
    """summary["volumes"] for volume w of the sweep."""
    c = cv.ptrs[w].contents
    st = int(r.status[w])
    n = int(r.node_off[w + 1] - r.node_off[w])
    h = int(r.hex_off[w + 1] - r.hex_off[w])
    return {"name": _text(c.name), "source": cv.src[w], "status": _lib.status_name(st),
            "failed_layer": int(r.failed_layer[w]) if st else None, "layers": int(c.nlayers), "nodes": n, "hexes": h,
            "entity": entity,
            "message": f"the layer fit to layer {int(r.failed_layer[w])} failed: {_lib.status_name(st)}" if st else ""}


def _mesh_of_result(r: _lib.SweepResult, cv: _CVolumes):
    """Nodes, hexes, sweep_layer, sweep_volume of the volumes that swept,
    renumbered compactly (as the CLI writes them), and the volume table."""
    nv = r.nvolumes
    node_off = _lib.as_array(r.node_off, nv + 1, _lib.SIZE_T).astype(np.int64)
    hex_off = _lib.as_array(r.hex_off, nv + 1, _lib.SIZE_T).astype(np.int64)
    status = _lib.as_array(r.status, nv, np.intc)
    nodes = _lib.as_array(r.nodes, 3 * r.nnodes, np.float64, (r.nnodes, 3))
    hexes = _lib.as_array(r.hexes, 8 * r.nhexes, _lib.SIZE_T, (r.nhexes, 8)).astype(np.int64)
    keep_n, keep_h, lay, vols, table = [], [], [], [], []
    on = 0
    for v in range(nv):
        c = cv.ptrs[v].contents
        table.append(_entry(r, cv, v, None))
        if status[v] != _lib.SLS_OK:
            continue
        n0, n1, h0, h1 = node_off[v], node_off[v + 1], hex_off[v], hex_off[v + 1]
        keep_n.append(nodes[n0:n1])
        keep_h.append(hexes[h0:h1] - n0 + on)
        lay.append(np.repeat(np.arange(c.nlayers, dtype=np.int64), c.nquads)[: h1 - h0])
        vols.append(np.full(h1 - h0, v, dtype=np.int64))
        on += n1 - n0
    cat = lambda a, shape, dt: np.concatenate(a) if a else np.empty(shape, dtype=dt)  # noqa: E731
    return (cat(keep_n, (0, 3), np.float64), cat(keep_h, (0, 8), np.int64), cat(lay, (0,), np.int64),
            cat(vols, (0,), np.int64), table)


@dataclass
class _ModelMesh:
    nodes: np.ndarray
    hexes: np.ndarray
    layer: np.ndarray  # cell_layer: -1 for hexes the sweep did not make
    volume: np.ndarray  # the row in summary["volumes"], -1 likewise
    entity: np.ndarray  # cell_volume: the volume entity's tag
    node_tag: np.ndarray
    table: List[Dict]


def _blocks(msh) -> List:
    c = msh.contents
    return [c.blocks[b] for b in range(c.nblocks)]


def _model_mesh(rp, cv: _CVolumes, notes: List[str]) -> _ModelMesh:
    """The conforming mesh of a run with models, as ``sweepls sweep`` builds
    it (sls_cli_inputs_mesh): the first model's sls_model_output, the later
    ones' appended (their tags shifted: a note says so), then the volumes
    not from a model, each an entity of its own (sls_msh_add_swept_volumes);
    its hexes by sls_msh_hexmesh.  notes gets the warnings to give."""
    L = _lib.lib
    r = rp.contents
    status = _lib.as_array(r.status, r.nvolumes, np.intc)
    allp = _lib.MshP()
    hm = ctypes.POINTER(_lib.HexMesh)()
    block_row: List[int] = []  # per block of the mesh: the row of the volume whose sweep made it, else -1
    entity: Dict[int, Optional[int]] = {}  # row -> entity tag in the mesh
    with _lib.Messages() as msg:
        try:
            for m in cv.models:
                M = m.model.contents
                one = _lib.MshP()
                msg.check(L.sls_model_output(m.model, rp, m.index.ctypes.data_as(_lib.c_size_p), ctypes.byref(one)),
                          "mesh")
                shifted, shift = ctypes.c_int(), 0
                row_of_tag = {M.vols[v].tag: m.rows[v] for v in range(M.nvolumes)}
                block_row += [row_of_tag.get(b.tag, -1) if b.dim == 3 and b.type == _lib.MSH_HEX and b.layer_quads
                              else -1 for b in _blocks(one)]
                if not allp:  # the first model's mesh is the start, tags kept
                    allp = one
                else:
                    try:
                        n3, o3 = allp.contents.nent[3], one.contents.nent[3]
                        first3 = one.contents.ent[3][0].tag if o3 else 0
                        msg.check(L.sls_msh_append(allp, one, ctypes.byref(shifted)), "mesh")
                        shift = allp.contents.ent[3][n3].tag - first3 if o3 else 0
                    finally:
                        L.sls_msh_destroy(one)
                for v in range(M.nvolumes):
                    entity[m.rows[v]] = M.vols[v].tag + shift
                if shifted.value:
                    notes.append(f"{m.path}: its node, element, entity and physical tags are shifted above the "
                                 f"earlier model's")
            # the volumes not from a model, in the sweep's order: one entity and one block each that swept
            plain = [(w, row) for row, (w, k, _) in enumerate(cv.rows) if k < 0]
            which = np.array([w for w, _ in plain], dtype=_lib.SIZE_T)
            vols = (ctypes.POINTER(_lib.Volume) * max(len(cv.ptrs), 1))(*cv.ptrs)
            b0 = allp.contents.nblocks
            msg.check(L.sls_msh_add_swept_volumes(allp, vols, rp, which.ctypes.data_as(_lib.c_size_p), len(which)),
                      "mesh")
            c = allp.contents
            swept = [row for w, row in plain if status[w] == _lib.SLS_OK]
            assert c.nblocks - b0 == len(swept)  # one hex block per volume swept (model.h)
            for i, row in enumerate(swept):
                block_row.append(row)
                entity[row] = c.blocks[b0 + i].tag
            msg.check(L.sls_msh_hexmesh(allp, ctypes.byref(hm)), "mesh")
            h = hm.contents
            c = allp.contents
            used = np.zeros(c.nnodes, dtype=bool)
            volume = []
            for b, bl in enumerate(_blocks(allp)):
                used[_lib.as_array(bl.nodes, bl.count * bl.nper, _lib.SIZE_T)] = True
                if bl.type == _lib.MSH_HEX:
                    volume.append(np.full(bl.count, block_row[b], dtype=np.int64))
            node_tag = _lib.as_array(c.node_tag, c.nnodes, _lib.SIZE_T)[used].astype(np.int64)
            out = _ModelMesh(
                nodes=_lib.as_array(h.nodes, 3 * h.nnodes, np.float64, (h.nnodes, 3)),
                hexes=_lib.as_array(h.hex, 8 * h.nhex, _lib.SIZE_T, (h.nhex, 8)).astype(np.int64),
                layer=_lib.as_array(h.cell_layer, h.nhex, np.intc).astype(np.int64),
                volume=np.concatenate(volume) if volume else np.empty(0, dtype=np.int64),
                entity=_lib.as_array(h.cell_volume, h.nhex, np.intc).astype(np.int64),
                node_tag=node_tag, table=[])
            assert len(node_tag) == h.nnodes and len(out.volume) == h.nhex  # sls_msh_hexmesh's own rules
        finally:
            if hm:
                L.sls_hexmesh_destroy(hm)
            if allp:
                L.sls_msh_destroy(allp)
    for row, (w, k, v) in enumerate(cv.rows):
        if w is not None:
            out.table.append(_entry(r, cv, w, entity.get(row)))
            continue
        V = cv.models[k].model.contents.vols[v]
        out.table.append({"name": _text(V.name), "source": cv.models[k].path, "status": _lib.status_name(V.status),
                          "failed_layer": None, "layers": None, "nodes": 0, "hexes": 0, "entity": entity.get(row),
                          "message": _text(V.message)})
    return out


def sweep(source: VolumeSource, functional: str = "H", mode: str = "caps", correction: bool = True,
          tau: float = 1e-6, backend: str = "auto", precision: str = "double", *, device: Optional[int] = None):
    """Sweep volumes into a hexahedral mesh, as ``sweepls sweep`` does.

    source : a path, a sweepls.Volume, a tuple (source, quads, target,
        layers) of arrays (see Volume), or a list of these; all are swept in
        one run (every layer fit in one batch).  A path is a
        ``sweepls-volume 1`` file (every volume in it) or a gmsh model (a
        file whose first line is ``$MeshFormat``: MSH 4.1 ASCII or binary,
        or 2.2; README "Sweeping gmsh models" says what it must hold): its
        volumes are prepared by the library (caps matched or made on the
        backend, layers walked along the sides) and swept with the others.
    functional : "H" (default), "F" or "G" (a model's made caps always use
        H, as in the CLI).
    mode : "caps" (default: weighted projection from both caps) or
        "advancing" (layer by layer from both caps).
    correction : boundary error correction (inverse squared distance),
        default True.
    tau, backend, precision, device : as for sweepls.project; the quality
        runs on the same backend (the OpenCL kernel or the reference).  With
        "auto", a device that fails (making a model's caps, sweeping or in
        the quality kernel) gives a SweeplsWarning and the rest of the run
        uses the reference, as the CLI does.

    Returns (mesh, summary).  mesh: a meshio.Mesh with one "hexahedron"
    block (VTK_HEXAHEDRON node order) and cell data "f_shape", "shape",
    "sweep_layer" (the element layer k, 0 at the source cap) and
    "sweep_volume" (the volume's row in summary["volumes"], i.e. its index
    in the input order).

    - Without a model the mesh is numbered as the CLI writes it: volume by
      volume, node (k, j) of a volume (layer k, cap node j of N) at
      off + k*N + j (see sweepls.sweep_layers).
    - With a model (alone or among other inputs) it is the CLI's one
      conforming mesh, node for node and hex for hex the same as its .vtu
      or .vtk of the same inputs: the models' meshes first (the first
      model keeps its node, element, entity and physical tags, later ones
      are shifted above, with a SweeplsWarning), then every other volume as
      a volume entity of its own.  Its points are every node some element
      of that mesh uses (a face two volumes share once; the surface nodes
      of a volume left out too), with point data "node_tag": the node's tag
      in the mesh ``sweepls sweep -o OUT.msh`` writes (an input node keeps
      its tag).  Cell data "volume" is the hex's volume entity tag (as in
      the CLI's VTK formats); a model's own 3-D elements that were not
      swept stay, with sweep_layer and sweep_volume -1.

    summary: the quality summary (see sweepls.summarize) plus "backend" and
    "volumes", one dict per input volume in the input order (a model's in
    the order of its 3-D entities): name, source (the path, or
    "<arrays>"), status ("ok" or the library's status name), failed_layer,
    layers, nodes and hexes (the sweep's counts, 0 for a volume not swept),
    entity (its volume entity tag in a run with a model, else None) and
    message ("" when ok).  A volume that is left out gives a SweeplsWarning
    in the CLI's words and keeps its row: one whose layer fit fails
    ("PATH: volume W 'NAME': the layer fit to layer K failed: STATUS;
    volume left out", W its place in the sweep), and a model's volume that
    cannot be prepared ("PATH: volume 'NAME' (entity T): MESSAGE; volume
    left out"; layers None).

    Raises ValueError for bad arguments or arrays (naming them),
    SweeplsError with the library's message for a file that does not read
    (``FILE:LINE: ...``, or ``FILE: byte N: ...`` for a binary .msh), a
    volume whose topology is wrong or a whole-call failure.
    """
    meshio = _meshio()
    choice("functional", functional, ("H", "F", "G"))
    choice("mode", mode, ("caps", "advancing"))
    choice("backend", backend, _lib.BACKENDS)
    choice("precision", precision, tuple(_lib.PRECISIONS))
    tau = tau_value(tau)
    cv = _volumes(source)
    r = ctypes.POINTER(_lib.SweepResult)()
    notes: List[str] = []
    mm: Optional[_ModelMesh] = None
    try:
        so = _lib.SweepOptions()
        _lib.lib.sls_sweep_options_init(ctypes.byref(so))
        so.proj = _lib.make_options(functional, tau, precision)
        so.mode = 1 if mode == "advancing" else 0
        so.correction = 1 if correction else 0
        cl = _lib.engine(backend, device, precision)
        if cv.models:
            cl = _prepare_models(cv, so.proj, cl, backend)
        cv.flatten()
        arr = (ctypes.POINTER(_lib.Volume) * len(cv.ptrs))(*cv.ptrs)
        with _lib.Messages() as m:
            st = _lib.lib.sls_sweep(arr, len(cv.ptrs), ctypes.byref(so), cl, ctypes.byref(r))
            if st != _lib.SLS_OK and cl and backend == "auto":
                warnings.warn(f"OpenCL sweep failed ({_lib.status_name(st)}); using the reference backend",
                              SweeplsWarning, stacklevel=2)
                cl = None
                st = _lib.lib.sls_sweep(arr, len(cv.ptrs), ctypes.byref(so), None, ctypes.byref(r))
            m.check(st, "sweep")
        failures = _layer_fit_failures(r.contents, cv)
        if cv.models:
            mm = _model_mesh(r, cv, notes)
            nodes, hexes, table = mm.nodes, mm.hexes, mm.table
        else:
            nodes, hexes, layer, volume, table = _mesh_of_result(r.contents, cv)
    finally:
        if r:
            _lib.lib.sls_sweep_result_destroy(r)
        cv.free()
    for text in failures + notes:
        warnings.warn(text, SweeplsWarning, stacklevel=2)
    f = np.empty(len(hexes))
    s = np.empty(len(hexes))
    ran = _quality_c(cl, backend, precision, nodes, hexes.view(_lib.SIZE_T), f, s)
    summary = summarize(f, s)
    summary["volumes"] = table
    summary["backend"] = ran
    if mm is None:
        mesh = meshio.Mesh(nodes, [("hexahedron", hexes)],
                           cell_data={"f_shape": [f], "shape": [s], "sweep_layer": [layer], "sweep_volume": [volume]})
    else:
        mesh = meshio.Mesh(nodes, [("hexahedron", hexes)], point_data={"node_tag": mm.node_tag},
                           cell_data={"f_shape": [f], "shape": [s], "sweep_layer": [mm.layer],
                                      "sweep_volume": [mm.volume], "volume": [mm.entity]})
    return mesh, summary
