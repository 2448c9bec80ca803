"""The quality report: one self-contained HTML file (images embedded as
PNG data URIs) to look at, for one hex mesh or several of the same volume.

    sweepls report MESH [-o OUT.html] [--compare OTHER ...]
    python -m sweepls report ...
    sweepls.report.build(["h.vtu", "f.vtu"], labels=["H", "F"], output="r.html")

What it shows, for every mesh on the same axes and colour scale:

- the boundary (faces used by one hex) coloured by the f_shape of its hex,
  seen from two sides; inverted hexes (f_shape = 0) in magenta;
- a cut through the worst hex (the lowest f_shape over all meshes, the
  first mesh winning ties): the plane through its centre, normal to its
  first edge direction, the same plane for every mesh; the cut hexes
  coloured by f_shape, the inverted ones filled magenta, the other worst
  ones (the lowest 1%, at most 50) outlined in red;
- the f_shape histogram (the library's 20 bins), as a percentage of the
  elements on a log axis so that a few inverted hexes show;
- per layer the min and mean f_shape, when the mesh came from a sweep (see
  layers() for how that is known);
- the summary table and the ten worst hexes of each mesh.

The pictures are drawn with matplotlib's Agg canvas: no display needed.
Qualities are recomputed from the geometry by the library (the reference
backend by default), so meshes other programs wrote get them too.
"""
from __future__ import annotations

import base64
import datetime
import html
import io
import math
import os
import tempfile
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import _lib
from ._mesh import _hex_blocks, quality, read_mesh, summarize, sweep_layers

INVERTED = "#ff00ff"  # magenta: never produced by viridis
WORST = "#e41a1c"
CMAP = "viridis"
MAX_FACES = 200_000  # boundary faces drawn; beyond, every k-th
# hex faces in VTK_HEXAHEDRON order, outward for a positive hex
FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]])


@dataclass
class MeshData:
    label: str
    path: str
    points: np.ndarray
    hexes: np.ndarray
    f: np.ndarray
    s: np.ndarray
    summary: dict
    layer: Optional[np.ndarray]
    volume: Optional[np.ndarray]
    layer_source: str
    worst: np.ndarray  # indices, lowest f first

    @property
    def inverted(self) -> np.ndarray:
        return np.flatnonzero(self.f <= 0)


def layers(mesh, hexes: np.ndarray) -> Tuple[Optional[np.ndarray], Optional[np.ndarray], str]:
    """(layer, volume, how) of every hex, or (None, None, why not).

    1. Cell data ``sweep_layer`` when the file has it (the CLI's .vtk and
       .vtu, meshes of ``sweepls.sweep`` written with meshio), with
       ``sweep_volume`` (the input volume's index) or else ``volume`` (the
       entity tag of a model sweep) as the volume; layer -1 marks hexes the
       sweep did not make (a model's own 3-D elements);
    2. else the numbering ``sweepls sweep`` writes (node (k, j) of a volume
       is off + k*N + j, layer k's hexes are layer 0's plus k*N), recognised
       from the connectivity (sweepls.sweep_layers), so any file the CLI
       wrote (.vtk, .vtu, .msh) has its layers;
    3. else none: the per-layer plot says the mesh is not a sweep.
    """
    _, data = _hex_blocks(mesh)
    if "sweep_layer" in data and len(data["sweep_layer"]) == len(hexes):
        vol = data.get("sweep_volume", data.get("volume"))
        return (np.asarray(data["sweep_layer"], dtype=np.int64),
                None if vol is None else np.asarray(vol, dtype=np.int64), "the sweep_layer cell data")
    got = sweep_layers(hexes, len(mesh.points))
    if got is not None:
        return got[0], got[1], "the sweepls sweep numbering"
    return None, None, "not a sweepls sweep (no sweep_layer cell data, and not the sweep's numbering)"


def load(path: str, label: str, backend: str = "reference") -> MeshData:
    mesh = read_mesh(path)
    hexes = np.asarray(mesh.cells[0].data, dtype=np.int64)
    pts = np.asarray(mesh.points, dtype=np.float64)
    f, s = quality(pts, hexes, backend=backend)
    lay, vol, how = layers(mesh, hexes)
    order = np.argsort(f, kind="stable")
    k = max(1, min(50, math.ceil(0.01 * len(f)))) if len(f) else 0
    worst = np.union1d(order[:k], np.flatnonzero(f <= 0))
    worst = worst[np.argsort(f[worst], kind="stable")]
    return MeshData(label, path, pts, hexes, f, s, summarize(f, s), lay, vol, how, worst)


# ---------------------------------------------------------------- geometry


def boundary_faces(hexes: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(faces (k, 4) node indices, owner hex of each): the faces used by one hex."""
    fa = hexes[:, FACES].reshape(-1, 4)
    owner = np.repeat(np.arange(len(hexes)), 6)
    key = np.sort(fa, axis=1)
    order = np.lexsort(key.T[::-1])
    ks = key[order]
    same = np.all(ks[1:] == ks[:-1], axis=1)
    single = np.ones(len(ks), dtype=bool)
    single[1:] &= ~same
    single[:-1] &= ~same
    keep = order[single]
    return fa[keep], owner[keep]


def cut_plane(data: Sequence[MeshData]) -> Tuple[int, int, np.ndarray, np.ndarray]:
    """(mesh index, hex index, origin, normal) of the cut through the worst hex."""
    best = None
    for i, d in enumerate(data):
        if len(d.f):
            h = int(d.worst[0])
            if best is None or d.f[h] < data[best[0]].f[best[1]]:
                best = (i, h)
    if best is None:
        return 0, -1, np.zeros(3), np.array([0.0, 0.0, 1.0])
    i, h = best
    p = data[i].points[data[i].hexes[h]]
    n = (p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7])
    if not np.linalg.norm(n) > 0:
        ext = np.ptp(data[i].points, axis=0)
        n = np.eye(3)[int(np.argmin(ext))]
    return i, h, p.mean(axis=0), n / np.linalg.norm(n)


def plane_axes(data: MeshData, h: int, n: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """In-plane axes: e1 along the worst hex's sweep edges (0->4), e2 = n x e1."""
    p = data.points[data.hexes[h]] if h >= 0 else np.eye(3)
    k = (p[4:8] - p[0:4]).sum(axis=0) if h >= 0 else np.array([0.0, 0.0, 1.0])
    k = k - n * (k @ n)
    if not np.linalg.norm(k) > 1e-12:
        k = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
    e1 = k / np.linalg.norm(k)
    return np.cross(n, e1), e1


def section(points, hexes, origin, n, e_u, e_v):
    """Polygons (list of (k, 2) arrays in (u, v)) of the hexes the plane cuts, and their indices."""
    d = (points - origin) @ n
    dh = d[hexes]
    sel = np.flatnonzero((dh.min(axis=1) < 0) & (dh.max(axis=1) > 0))
    if len(sel) == 0:
        return [], sel
    da, db = dh[sel][:, EDGES[:, 0]], dh[sel][:, EDGES[:, 1]]
    pa, pb = points[hexes[sel][:, EDGES[:, 0]]], points[hexes[sel][:, EDGES[:, 1]]]
    hit = (da * db < 0) | ((da == 0) & (db != 0))
    t = np.where(hit, da / np.where(da - db == 0, 1, da - db), 0)
    P = pa + t[..., None] * (pb - pa)
    uv = np.stack([P @ e_u, P @ e_v], axis=-1)
    cnt = hit.sum(axis=1)
    c = (uv * hit[..., None]).sum(axis=1) / np.maximum(cnt, 1)[:, None]
    ang = np.arctan2(uv[..., 1] - c[:, None, 1], uv[..., 0] - c[:, None, 0])
    ang[~hit] = np.inf
    order = np.argsort(ang, axis=1)
    uv_sorted = np.take_along_axis(uv, order[..., None], axis=1)
    polys = [uv_sorted[r, :cnt[r]] for r in range(len(sel))]
    return polys, sel


# ---------------------------------------------------------------- figures


def _figure(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _face_colours(f):
    import matplotlib

    rgba = matplotlib.colormaps[CMAP](np.clip(f, 0, 1))
    rgba[f <= 0] = matplotlib.colors.to_rgba(INVERTED)
    return rgba


def fig_boundary(data: Sequence[MeshData], mark: Tuple[int, int]) -> str:
    from matplotlib import cm, colors
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    lo = np.min([d.points.min(axis=0) for d in data if len(d.points)], axis=0)
    hi = np.max([d.points.max(axis=0) for d in data if len(d.points)], axis=0)
    span = np.maximum(hi - lo, 1e-12 * max(1.0, float(np.max(hi - lo))))
    fig = _figure(11, 4.2 * len(data) + 0.4)
    views = [(24, -58, "from above"), (-24, 122, "from below, other side")]
    for r, d in enumerate(data):
        faces, owner = boundary_faces(d.hexes)
        step = max(1, len(faces) // MAX_FACES)
        faces, owner = faces[::step], owner[::step]
        cols = _face_colours(d.f[owner])
        for c, (elev, azim, name) in enumerate(views):
            ax = fig.add_subplot(len(data), 2, 2 * r + c + 1, projection="3d")
            pc = Poly3DCollection(d.points[faces], facecolors=cols,
                                  edgecolors=(0, 0, 0, 0.25) if len(faces) < 30000 else "none", linewidths=0.2)
            ax.add_collection3d(pc)
            if mark[0] == r and mark[1] >= 0:
                cen = d.points[d.hexes[mark[1]]].mean(axis=0)
                ax.scatter(*cen, s=60, marker="o", facecolors="none", edgecolors="black", linewidths=1.5)
            ax.set_xlim(lo[0], lo[0] + span[0]); ax.set_ylim(lo[1], lo[1] + span[1]); ax.set_zlim(lo[2], lo[2] + span[2])
            ax.set_box_aspect(span / span.max())
            ax.view_init(elev=elev, azim=azim)
            ax.set_title(f"{d.label}: {name} ({d.summary['inverted']} inverted)", fontsize=10)
            ax.tick_params(labelsize=7)
    fig.subplots_adjust(left=0.0, right=0.86, bottom=0.02, top=0.95, wspace=0.0, hspace=0.12)
    cax = fig.add_axes([0.89, 0.2, 0.02, 0.6])
    sm = cm.ScalarMappable(norm=colors.Normalize(0, 1), cmap=CMAP)
    fig.colorbar(sm, cax=cax).set_label("f_shape (inverted: magenta)")
    return _png(fig)


def _draw_section(ax, polys, fsel, worst, inv, lw):
    from matplotlib.collections import PolyCollection

    many = len(polys) > 4000
    ax.add_collection(PolyCollection(polys, facecolors=_face_colours(fsel),
                                     edgecolors="none" if many else (0, 0, 0, 0.35), linewidths=0.3 * lw))
    other = [p for p, w, v in zip(polys, worst, inv) if w and not v]
    if other:
        ax.add_collection(PolyCollection(other, facecolors="none", edgecolors=WORST, linewidths=2.0 * lw))
    if inv.any():
        ax.add_collection(PolyCollection([p for p, v in zip(polys, inv) if v], facecolors=INVERTED,
                                         edgecolors="black", linewidths=0.8 * lw))


def fig_cut(data: Sequence[MeshData], origin, n, e_u, e_v, focus) -> Tuple[str, List[Tuple[int, int, int]]]:
    """The cut figure (top row: the whole section; bottom row: around the
    worst hex) and, per mesh, (cut hexes, inverted marked, other worst marked)."""
    from matplotlib import cm, colors
    from matplotlib.patches import Patch, Rectangle

    nd = len(data)
    fig = _figure(min(5.0 * nd + 1.2, 16), 9.6)
    marked, top, bottom, lims = [], [], [], []
    for i, d in enumerate(data):
        polys, sel = section(d.points, d.hexes, origin, n, e_u, e_v)
        fsel, worst = d.f[sel], np.isin(sel, d.worst)
        inv = fsel <= 0
        ax, az = fig.add_subplot(2, nd, i + 1), fig.add_subplot(2, nd, nd + i + 1)
        top.append(ax)
        bottom.append(az)
        if polys:
            _draw_section(ax, polys, fsel, worst, inv, 1.0)
            _draw_section(az, polys, fsel, worst, inv, 1.6)
            allp = np.concatenate(polys)
            lims.append((allp.min(axis=0), allp.max(axis=0)))
        handles = []
        if inv.any():
            handles.append(Patch(facecolor=INVERTED, edgecolor="black", label=f"inverted ({int(inv.sum())})"))
        if (worst & ~inv).any():
            handles.append(Patch(facecolor="none", edgecolor=WORST, label=f"worst 1% ({int((worst & ~inv).sum())})"))
        if handles:
            az.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
        marked.append((len(sel), int(inv.sum()), int((worst & ~inv).sum())))
        ax.set_title(f"{d.label}: {len(sel)} hexes cut", fontsize=10)
        az.set_title(f"{d.label}: around the worst hex", fontsize=10)
        az.set_xlabel("in-plane: normal x sweep edge", fontsize=8)
        for a in (ax, az):
            a.set_ylabel("along the worst hex's sweep edges (0->4)", fontsize=8)
            a.tick_params(labelsize=7)
            a.set_aspect("equal")
    if lims:
        lo = np.min([l[0] for l in lims], axis=0)
        hi = np.max([l[1] for l in lims], axis=0)
        pad = 0.03 * (hi - lo).max()
        c = np.array([origin @ e_u, origin @ e_v])
        r = max(3 * focus, 0.02 * (hi - lo).max())
        # keep the window inside the section where it fits (a worst hex on the cap)
        c = np.where(hi - lo > 2 * r, np.clip(c, lo + r, hi - r), (lo + hi) / 2)
        for ax, az in zip(top, bottom):
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
            ax.add_patch(Rectangle(c - r, 2 * r, 2 * r, fill=False, edgecolor="black", linestyle=":", linewidth=1.0))
            az.set_xlim(c[0] - r, c[0] + r)
            az.set_ylim(c[1] - r, c[1] + r)
    fig.subplots_adjust(left=0.07, right=0.88, bottom=0.06, top=0.95, wspace=0.25, hspace=0.22)
    cax = fig.add_axes([0.91, 0.25, 0.018, 0.5])
    sm = cm.ScalarMappable(norm=colors.Normalize(0, 1), cmap=CMAP)
    fig.colorbar(sm, cax=cax).set_label("f_shape (inverted: magenta)")
    return _png(fig), marked


def fig_histogram(data: Sequence[MeshData]) -> str:
    fig = _figure(9, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    w = 0.05 / len(data)
    edges = np.arange(_lib.QUALITY_BINS) / _lib.QUALITY_BINS
    for i, d in enumerate(data):
        h = np.asarray(d.summary["histogram"], dtype=float)
        pct = 100 * h / max(1, d.summary["elements"])
        ax.bar(edges + i * w + w / 2, np.where(pct > 0, pct, np.nan), width=w * 0.95, label=d.label, align="center")
    ax.set_yscale("log")
    ax.set_xlim(0, 1)
    ax.set_xticks(np.linspace(0, 1, 11))
    ax.set_xlabel("f_shape (20 bins; bin 0 holds the inverted hexes, f_shape = 0)")
    ax.set_ylabel("% of the mesh's hexes (log)")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    return _png(fig)


def per_layer(d: MeshData) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(k, min f_shape, mean f_shape) per element layer k, over all volumes."""
    swept = d.layer >= 0 if d.layer is not None else None  # -1: a hex the sweep did not make
    if swept is None or not np.any(swept):
        return None
    lay, f = d.layer[swept], d.f[swept]
    L = int(lay.max()) + 1
    cnt = np.bincount(lay, minlength=L)
    mean = np.bincount(lay, weights=f, minlength=L) / np.maximum(cnt, 1)
    mn = np.full(L, np.inf)
    np.minimum.at(mn, lay, f)
    k = np.flatnonzero(cnt)
    return k, mn[k], mean[k]


def fig_layers(data: Sequence[MeshData]) -> Optional[str]:
    rows = [(d, per_layer(d)) for d in data]
    if not any(r for _, r in rows):
        return None
    fig = _figure(9, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    for i, (d, r) in enumerate(rows):
        if r is None:
            continue
        col = f"C{i}"
        ax.plot(r[0], r[2], "-o", color=col, ms=3, label=f"{d.label}: mean")
        ax.plot(r[0], r[1], "--v", color=col, ms=3, label=f"{d.label}: min")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("element layer k (0: next to the source cap)")
    ax.set_ylabel("f_shape")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    return _png(fig)


# ---------------------------------------------------------------- HTML

CSS = """
body{font-family:DejaVu Sans,Liberation Sans,Arial,sans-serif;margin:24px;color:#222;max-width:1250px}
h1{font-size:22px;margin-bottom:4px} h2{font-size:17px;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:28px}
.meta{color:#666;font-size:12px} table{border-collapse:collapse;font-size:13px;margin:8px 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#f3f3f3} td.l,th.l{text-align:left}
tr.inverted td{background:#ffe0ff} figure{margin:8px 0} img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:12px;color:#444;margin-top:4px} .note{color:#a60;font-size:13px} .bad{color:#c00;font-weight:bold}
"""

SCRIPT = """
window.addEventListener('load', function () {
  var ims = Array.prototype.slice.call(document.images);
  var ok = ims.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var s = document.getElementById('figures-shown');
  s.textContent = ok + ' of ' + ims.length + ' figures shown';
  document.body.setAttribute('data-figures-shown', ok);
});
"""


def _num(v, fmt="{:.4f}") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def _img(b64: str, ident: str, alt: str) -> str:
    return f'<img id="{ident}" alt="{html.escape(alt)}" src="data:image/png;base64,{b64}">'


def _summary_table(data: Sequence[MeshData]) -> str:
    head = "".join(f"<th>{html.escape(d.label)}</th>" for d in data)
    rows = [
        ("file", [html.escape(os.path.basename(d.path)) for d in data]),
        ("nodes", [str(len(d.points)) for d in data]),
        ("hexes", [str(d.summary["elements"]) for d in data]),
        ("inverted (f_shape = 0)", [f'<span class="{"bad" if d.summary["inverted"] else ""}">'
                                    f'{d.summary["inverted"]}</span>' for d in data]),
    ]
    for k, name in (("min", "min"), ("mean", "mean"), ("max", "max"), ("std", "std")):
        rows.append((f"f_shape {name}", [_num(d.summary["f_shape"][k]) for d in data]))
    for k in ("min", "mean", "max"):
        rows.append((f"shape {k}", [_num(d.summary["shape"][k]) for d in data]))
    swept = [d.layer is not None and len(d.layer) and d.layer.max() >= 0 for d in data]
    rows.append(("element layers", [str(int(d.layer.max()) + 1) if ok else "-" for d, ok in zip(data, swept)]))
    rows.append(("layers known from", [html.escape(d.layer_source) for d in data]))
    body = "".join(f'<tr><th class="l">{n}</th>' + "".join(f"<td>{v}</td>" for v in vals) + "</tr>"
                   for n, vals in rows)
    return f'<table id="summary-table"><tr><th class="l">mesh</th>{head}</tr>{body}</table>'


def _worst_table(d: MeshData, i: int) -> str:
    rows = []
    for h in d.worst[:10]:
        c = d.points[d.hexes[h]].mean(axis=0)
        lay = "-" if d.layer is None or d.layer[h] < 0 else str(int(d.layer[h]))
        vol = "-" if d.volume is None else str(int(d.volume[h]))
        cls = ' class="inverted"' if d.f[h] <= 0 else ""
        rows.append(f"<tr{cls}><td>{h}</td><td>{_num(d.f[h])}</td><td>{_num(d.s[h])}</td><td>{lay}</td>"
                    f"<td>{vol}</td><td>{c[0]:.4g}, {c[1]:.4g}, {c[2]:.4g}</td></tr>")
    return (f'<h3>{html.escape(d.label)}</h3><table id="worst-{i}"><tr><th>hex</th><th>f_shape</th><th>shape</th>'
            f'<th>layer</th><th>volume</th><th class="l">centre x, y, z</th></tr>{"".join(rows)}</table>')


def render(data: Sequence[MeshData], title: str) -> str:
    mi, h, origin, n = cut_plane(data)
    e_u, e_v = plane_axes(data[mi], h, n)
    boundary = fig_boundary(data, (mi, h))
    focus = float(np.ptp(data[mi].points[data[mi].hexes[h]], axis=0).max()) if h >= 0 else 1.0
    cut, marked = fig_cut(data, origin, n, e_u, e_v, focus)
    hist = fig_histogram(data)
    lay = fig_layers(data)
    when = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    marks = "".join(
        f'<li data-mesh="{html.escape(d.label)}" data-cut-hexes="{m[0]}" data-inverted-marked="{m[1]}" '
        f'data-worst-marked="{m[2]}">{html.escape(d.label)}: {m[0]} hexes cut, '
        f'<span class="{"bad" if m[1] else ""}">{m[1]} inverted</span> (filled magenta), '
        f'{m[2]} more of the worst 1% (outlined red)</li>' for d, m in zip(data, marked))
    worst_where = (f"hex {h} of {html.escape(data[mi].label)} (f_shape {_num(data[mi].f[h])}), centre "
                   f"({origin[0]:.4g}, {origin[1]:.4g}, {origin[2]:.4g}), plane normal "
                   f"({n[0]:.3f}, {n[1]:.3f}, {n[2]:.3f})") if h >= 0 else "no hexes"
    no_layers = [d for d in data if d.layer is None]
    layer_note = "".join(f'<p class="note">{html.escape(d.label)}: no per-layer figures: {html.escape(d.layer_source)}.</p>'
                         for d in no_layers)
    layer_fig = (f'<figure>{_img(lay, "img-layers", "min and mean f_shape per layer")}<figcaption>Min (dashed) '
                 f'and mean (solid) f_shape of each element layer, over all volumes of the mesh: where along the '
                 f'sweep the quality drops.</figcaption></figure>') if lay else ""
    parts = [
        f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
        f"<style>{CSS}</style></head><body data-meshes=\"{len(data)}\">",
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="meta">sweepls {html.escape(_lib.version)}, {when}; qualities recomputed from the geometry: '
        f"Knupp's f_shape and Verdict's shape (docs/ALGORITHM.md section 3). "
        f'<span id="figures-shown"></span></p>',
        '<section id="summary"><h2>Summary</h2>', _summary_table(data), "</section>",
        '<section id="boundary"><h2>Boundary coloured by f_shape</h2><figure>',
        _img(boundary, "img-boundary", "mesh boundary coloured by f_shape"),
        "<figcaption>Every boundary face takes the f_shape of its hex (same colour scale for every mesh); "
        "inverted hexes are magenta; the black circle is the worst hex, where the cut below goes.</figcaption>"
        "</figure></section>",
        '<section id="cut"><h2>Cut through the worst region</h2><figure>',
        _img(cut, "img-cut", "cut through the worst hex with the worst hexes marked"),
        f"<figcaption>The plane through {worst_where}, the same plane for every mesh. Hexes cut by it are "
        f"coloured by f_shape; below, the dotted square around the worst hex enlarged.</figcaption><ul id=\"cut-marks\">{marks}</ul></figure></section>",
        '<section id="histogram"><h2>f_shape histogram</h2><figure>',
        _img(hist, "img-histogram", "f_shape histogram"),
        "<figcaption>The library's 20 bins over [0, 1] (those of the summary), in % of each mesh's hexes on a "
        "log axis.</figcaption></figure></section>",
        f'<section id="layers"><h2>Quality along the sweep</h2>{layer_fig}{layer_note}</section>',
        '<section id="worst"><h2>Worst hexes</h2>',
        "".join(_worst_table(d, i) for i, d in enumerate(data)),
        "</section>",
        f"<script>{SCRIPT}</script></body></html>\n",
    ]
    return "".join(parts)


def default_output(mesh: str) -> str:
    base, _ = os.path.splitext(mesh)
    return base + "-report.html"


def build(meshes: Sequence[str], labels: Optional[Sequence[str]] = None, output: Optional[str] = None,
          title: Optional[str] = None, backend: str = "reference") -> str:
    """Write the report of meshes[0] (and the others, compared with it) to
    output (default: MESH's name with -report.html); returns the path.
    The file is written under a temporary name and renamed, so a failure
    leaves nothing under the asked name."""
    if not meshes:
        raise ValueError("meshes: at least one mesh is needed")
    labels = list(labels) if labels else [os.path.splitext(os.path.basename(m))[0] for m in meshes]
    if len(labels) != len(meshes):
        raise ValueError(f"labels: {len(labels)} labels for {len(meshes)} meshes")
    data = [load(os.fspath(m), lab, backend) for m, lab in zip(meshes, labels)]
    title = title or ("sweepls quality report: " + " vs ".join(labels))
    text = render(data, title)
    out = os.fspath(output) if output else default_output(os.fspath(meshes[0]))
    folder = os.path.dirname(os.path.abspath(out))
    fd, tmp = tempfile.mkstemp(prefix=".report-", suffix=".html.tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return out
