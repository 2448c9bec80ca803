/* Made target caps (model.h): the source cap mapped onto the target
 * boundary by the projection (functional H) with boundary correction,
 * each node put on the target's surface (the closest point of its
 * elements, or the plane of a planar boundary), checked not to fold
 * over, and installed in the model in place of the target's elements. */
#include "model_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

#define NONE ((size_t)-1)

/* ---- the target's shape: triangles in a uniform grid --------------------- */

typedef struct shape {
  size_t ntri;
  double *tri; /* [9 ntri] corners */
  double *nrm; /* [3 ntri] unit normals (the elements' orientation) */
  int *surf;   /* [ntri] surface of each */
  double lo[3], h;
  size_t dim[3];
  size_t *cell_ptr, *cell_tri;
  size_t *stamp, query; /* triangles seen by the current query */
  int plane;            /* no elements: the plane (c, n) */
  double c[3], n[3];
  int plane_surf;
} shape_t;

static void sub3(const double *a, const double *b, double *o)
{
  o[0] = a[0] - b[0];
  o[1] = a[1] - b[1];
  o[2] = a[2] - b[2];
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void cross3(const double *a, const double *b, double *o)
{
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

static void shape_free(shape_t *s)
{
  free(s->tri);
  free(s->nrm);
  free(s->surf);
  free(s->cell_ptr);
  free(s->cell_tri);
  free(s->stamp);
  memset(s, 0, sizeof *s);
}

/* The triangles of the target surfaces' 2-D elements (a quad: two; a
 * high-order element: its corners). */
static sls_status_t shape_triangles(const sls_msh_t *m, const sls_model_volume_t *V, shape_t *s)
{
  size_t b, i, t, n = 0;
  int pass;
  for (pass = 0; pass < 2; pass++) {
    for (t = 0; t < V->ntarget; t++)
      for (b = 0; b < m->nblocks; b++) {
        const sls_msh_block_t *bl = &m->blocks[b];
        int tri = bl->type == 2 || bl->type == 9 || (bl->type >= 20 && bl->type <= 25);
        int quad = bl->type == 3 || bl->type == 10 || bl->type == 16, ncorner = tri ? 3 : 4;
        if (bl->dim != 2 || bl->tag != V->target_surf[t] || !(tri || quad))
          continue; /* a line or point element on a surface has no area to land on */
        for (i = 0; i < bl->count; i++) {
          const size_t *e = bl->nodes + i * bl->nper;
          int k, ntr = ncorner - 2, c;
          for (k = 0; k < ntr; k++, n++) {
            size_t corner[3] = {e[0], e[k + 1], e[k + 2]};
            double d1[3], d2[3], len;
            if (!pass)
              continue;
            for (c = 0; c < 3; c++)
              memcpy(s->tri + 9 * n + 3 * c, m->xyz + 3 * corner[c], 3 * sizeof(double));
            sub3(s->tri + 9 * n + 3, s->tri + 9 * n, d1);
            sub3(s->tri + 9 * n + 6, s->tri + 9 * n, d2);
            cross3(d1, d2, s->nrm + 3 * n);
            len = sqrt(dot3(s->nrm + 3 * n, s->nrm + 3 * n));
            for (c = 0; c < 3; c++)
              s->nrm[3 * n + c] = len > 0 ? s->nrm[3 * n + c] / len : 0;
            s->surf[n] = bl->tag;
          }
        }
      }
    if (!pass) {
      s->ntri = n;
      s->tri = malloc((n ? 9 * n : 1) * sizeof *s->tri);
      s->nrm = malloc((n ? 3 * n : 1) * sizeof *s->nrm);
      s->surf = malloc((n ? n : 1) * sizeof *s->surf);
      s->stamp = calloc(n ? n : 1, sizeof *s->stamp);
      if (!s->tri || !s->nrm || !s->surf || !s->stamp)
        return SLS_ERR_NO_MEMORY;
      n = 0;
    }
  }
  return SLS_OK;
}

/* The grid cell along axis a of coordinate x, clamped to the grid (a
 * non-finite x, from data near the limits of double, goes to cell 0). */
static size_t cell_index(const shape_t *s, int a, double x)
{
  double f = floor((x - s->lo[a]) / s->h);
  if (!(f > 0))
    return 0;
  if (f >= (double)s->dim[a])
    return s->dim[a] - 1;
  return (size_t)f;
}

static void cell_range(const shape_t *s, const double *tri, size_t lo[3], size_t hi[3])
{
  int a, c;
  for (a = 0; a < 3; a++) {
    double mn = tri[a], mx = tri[a];
    for (c = 1; c < 3; c++) {
      mn = fmin(mn, tri[3 * c + a]);
      mx = fmax(mx, tri[3 * c + a]);
    }
    lo[a] = cell_index(s, a, mn);
    hi[a] = cell_index(s, a, mx);
  }
}

/* Cells of about one triangle's size, at most 8 per triangle. */
static sls_status_t shape_grid(shape_t *s)
{
  double hi[3], area = 0, ext = 0;
  size_t i, a, total, pass;
  for (a = 0; a < 3; a++) {
    s->lo[a] = INFINITY;
    hi[a] = -INFINITY;
  }
  for (i = 0; i < s->ntri; i++) {
    double d1[3], d2[3], c[3];
    int k;
    for (k = 0; k < 9; k++) {
      s->lo[k % 3] = fmin(s->lo[k % 3], s->tri[9 * i + k]);
      hi[k % 3] = fmax(hi[k % 3], s->tri[9 * i + k]);
    }
    sub3(s->tri + 9 * i + 3, s->tri + 9 * i, d1);
    sub3(s->tri + 9 * i + 6, s->tri + 9 * i, d2);
    cross3(d1, d2, c);
    area += 0.5 * sqrt(dot3(c, c));
  }
  for (a = 0; a < 3; a++)
    ext = fmax(ext, hi[a] - s->lo[a]);
  s->h = area > 0 ? 1.5 * sqrt(area / (double)s->ntri) : (ext > 0 ? ext : 1.0);
  if (!isfinite(ext) || !isfinite(s->h) || !(s->h > 0)) { /* data near the limits of double: one cell */
    s->h = 1.0;
    s->dim[0] = s->dim[1] = s->dim[2] = 1;
  } else
    for (;;) { /* sized in double: the ratios may be far beyond size_t */
      double dims[3], t = 1;
      for (a = 0; a < 3; a++)
        t *= dims[a] = floor((hi[a] - s->lo[a]) / s->h) + 1;
      if (t <= (double)(8 * s->ntri + 64)) {
        for (a = 0; a < 3; a++)
          s->dim[a] = (size_t)dims[a];
        break;
      }
      s->h *= 1.5;
    }
  total = s->dim[0] * s->dim[1] * s->dim[2];
  s->cell_ptr = calloc(total + 1, sizeof *s->cell_ptr);
  if (!s->cell_ptr)
    return SLS_ERR_NO_MEMORY;
  for (pass = 0; pass < 2; pass++) {
    for (i = 0; i < s->ntri; i++) {
      size_t l[3], u[3], x, y, z;
      cell_range(s, s->tri + 9 * i, l, u);
      for (z = l[2]; z <= u[2]; z++)
        for (y = l[1]; y <= u[1]; y++)
          for (x = l[0]; x <= u[0]; x++) {
            size_t c = (z * s->dim[1] + y) * s->dim[0] + x;
            if (pass)
              s->cell_tri[s->cell_ptr[c]++] = i;
            else
              s->cell_ptr[c + 1]++;
          }
    }
    if (!pass) {
      for (i = 0; i < total; i++)
        s->cell_ptr[i + 1] += s->cell_ptr[i];
      s->cell_tri = malloc((s->cell_ptr[total] ? s->cell_ptr[total] : 1) * sizeof *s->cell_tri);
      if (!s->cell_tri)
        return SLS_ERR_NO_MEMORY;
    }
  }
  for (i = total; i > 0; i--) /* the fill pass moved each start to the next */
    s->cell_ptr[i] = s->cell_ptr[i - 1];
  s->cell_ptr[0] = 0;
  return SLS_OK;
}

/* Closest point of triangle (a, b, c) to p (by the Voronoi regions of its
 * corners, edges and face). */
static void closest_on_triangle(const double *p, const double *a, const double *b, const double *c, double *o)
{
  double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, v, w, den;
  int k;
  sub3(b, a, ab);
  sub3(c, a, ac);
  sub3(p, a, ap);
  d1 = dot3(ab, ap);
  d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    memcpy(o, a, 3 * sizeof *o);
    return;
  }
  sub3(p, b, bp);
  d3 = dot3(ab, bp);
  d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    memcpy(o, b, 3 * sizeof *o);
    return;
  }
  vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    v = d1 / (d1 - d3);
    for (k = 0; k < 3; k++)
      o[k] = a[k] + v * ab[k];
    return;
  }
  sub3(p, c, cp);
  d5 = dot3(ab, cp);
  d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    memcpy(o, c, 3 * sizeof *o);
    return;
  }
  vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    w = d2 / (d2 - d6);
    for (k = 0; k < 3; k++)
      o[k] = a[k] + w * ac[k];
    return;
  }
  va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (k = 0; k < 3; k++)
      o[k] = b[k] + w * (c[k] - b[k]);
    return;
  }
  den = 1.0 / (va + vb + vc);
  v = vb * den;
  w = vc * den;
  for (k = 0; k < 3; k++)
    o[k] = a[k] + ab[k] * v + ac[k] * w;
}

/* The closest point of the shape to p into o; the triangle (or NONE for
 * the plane) is returned. */
static size_t shape_closest(shape_t *s, const double *p, double *o)
{
  size_t c[3], r, best = NONE, rmax = 0;
  double bd = INFINITY, dout = 0;
  int a;
  if (s->plane) {
    double d[3], t;
    sub3(p, s->c, d);
    t = dot3(d, s->n);
    for (a = 0; a < 3; a++)
      o[a] = p[a] - t * s->n[a];
    return NONE;
  }
  s->query++;
  for (a = 0; a < 3; a++) {
    double q;
    c[a] = cell_index(s, a, p[a]);
    q = fmax(0.0, fmax(s->lo[a] + (double)c[a] * s->h - p[a], p[a] - (s->lo[a] + (double)(c[a] + 1) * s->h)));
    dout += q * q;
    rmax = s->dim[a] > rmax ? s->dim[a] : rmax;
  }
  dout = sqrt(dout);
  for (r = 0; r <= rmax; r++) {
    size_t x, y, z;
    long lo[3], hi[3];
    for (a = 0; a < 3; a++) {
      lo[a] = (long)c[a] - (long)r;
      hi[a] = (long)c[a] + (long)r;
    }
    for (z = (size_t)(lo[2] < 0 ? 0 : lo[2]); (long)z <= hi[2] && z < s->dim[2]; z++)
      for (y = (size_t)(lo[1] < 0 ? 0 : lo[1]); (long)y <= hi[1] && y < s->dim[1]; y++)
        for (x = (size_t)(lo[0] < 0 ? 0 : lo[0]); (long)x <= hi[0] && x < s->dim[0]; x++) {
          size_t cell, i;
          if ((long)x != lo[0] && (long)x != hi[0] && (long)y != lo[1] && (long)y != hi[1] && (long)z != lo[2] &&
              (long)z != hi[2])
            continue; /* inside: searched in an earlier ring */
          cell = (z * s->dim[1] + y) * s->dim[0] + x;
          for (i = s->cell_ptr[cell]; i < s->cell_ptr[cell + 1]; i++) {
            size_t t = s->cell_tri[i];
            double q[3], d[3], dd;
            if (s->stamp[t] == s->query)
              continue;
            s->stamp[t] = s->query;
            closest_on_triangle(p, s->tri + 9 * t, s->tri + 9 * t + 3, s->tri + 9 * t + 6, q);
            sub3(q, p, d);
            dd = dot3(d, d);
            if (dd < bd) {
              bd = dd;
              best = t;
              memcpy(o, q, sizeof q);
            }
          }
        }
    /* everything not searched yet is at least r h - dout away */
    if (best != NONE && sqrt(bd) <= (double)r * s->h - dout)
      break;
  }
  return best;
}

/* No elements: the plane of the boundary (Newell's normal of the outer
 * loop, through the boundary's centroid), if the boundary lies in it. */
static sls_status_t shape_plane(sls_mprep_t *P, size_t v, shape_t *s)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  const sls_volume_t *vol = W->vol;
  const double *xyz = P->m->xyz;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, size, len, off = 0;
  size_t i, b0 = vol->loop_ptr[0], b1 = vol->loop_ptr[1];
  int a;
  memset(s, 0, sizeof *s);
  s->plane = 1;
  s->plane_surf = V->target_surf[0];
  for (i = 0; i < vol->nboundary; i++) {
    const double *p = xyz + 3 * W->tmap[vol->boundary[i]];
    for (a = 0; a < 3; a++) {
      s->c[a] += p[a] / (double)vol->nboundary;
      lo[a] = fmin(lo[a], p[a]);
      hi[a] = fmax(hi[a], p[a]);
    }
  }
  for (i = b0; i < b1; i++) {
    const double *p = xyz + 3 * W->tmap[vol->loop_nodes[i]];
    const double *q = xyz + 3 * W->tmap[vol->loop_nodes[i + 1 < b1 ? i + 1 : b0]];
    double d1[3], d2[3], c[3];
    sub3(p, s->c, d1);
    sub3(q, s->c, d2);
    cross3(d1, d2, c);
    for (a = 0; a < 3; a++)
      s->n[a] += c[a];
  }
  len = sqrt(dot3(s->n, s->n));
  size =
      sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
  if (!(len > 0))
    return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                         "target surface %d has no elements and its boundary encloses "
                         "no area: there is no shape to put the cap on",
                         s->plane_surf);
  for (a = 0; a < 3; a++)
    s->n[a] /= len;
  for (i = 0; i < vol->nboundary; i++) {
    double d[3];
    sub3(xyz + 3 * W->tmap[vol->boundary[i]], s->c, d);
    off = fmax(off, fabs(dot3(d, s->n)));
  }
  /* CAD puts a planar face's nodes on its plane to rounding: 1e-9 of the
   * size tells a plane from a curved face */
  if (off > 1e-9 * size)
    return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                         "target surface %d has no elements and its boundary is not planar (%.3g off its plane, size "
                         "%.3g): there is no shape to put the cap on; mesh the target (any elements)",
                         s->plane_surf, off, size);
  return SLS_OK;
}

/* ---- one made cap -------------------------------------------------------- */

/* Folds: every quad corner must turn the same way about the surface
 * normal as the cap does overall.  *flip = 1 when the cap runs against
 * the elements' normals (its quads are then written reversed). */
static sls_status_t check_folds(sls_mprep_t *P, size_t v, shape_t *s, const double *pos, int *flip)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  double total = 0, *nq = malloc((W->F ? 3 * W->F : 1) * sizeof *nq);
  size_t q;
  int k, a;
  if (!nq)
    return SLS_ERR_NO_MEMORY;
  for (q = 0; q < W->F; q++) { /* the normal at the quad's centroid */
    const size_t *Q = W->quads + 4 * q;
    double c[3] = {0, 0, 0}, o[3], d1[3], d2[3], av[3];
    size_t t;
    for (k = 0; k < 4; k++)
      for (a = 0; a < 3; a++)
        c[a] += 0.25 * pos[3 * Q[k] + a];
    t = shape_closest(s, c, o);
    memcpy(nq + 3 * q, t == NONE ? s->n : s->nrm + 3 * t, 3 * sizeof(double));
    sub3(pos + 3 * Q[2], pos + 3 * Q[0], d1);
    sub3(pos + 3 * Q[3], pos + 3 * Q[1], d2);
    cross3(d1, d2, av);
    total += dot3(av, nq + 3 * q);
  }
  *flip = total < 0;
  for (q = 0; q < W->F; q++) {
    const size_t *Q = W->quads + 4 * q;
    for (k = 0; k < 4; k++) {
      const double *p = pos + 3 * Q[k], *pn = pos + 3 * Q[(k + 1) % 4], *pp = pos + 3 * Q[(k + 3) % 4];
      double d1[3], d2[3], cr[3], turn;
      sub3(pn, p, d1);
      sub3(pp, p, d2);
      cross3(d1, d2, cr);
      turn = dot3(cr, nq + 3 * q) * (*flip ? -1.0 : 1.0);
      if (!(turn > 0)) {
        const size_t *tag = P->m->node_tag;
        free(nq);
        return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                             "the target cap made on surface %d would tangle: its quad at source node tags %zu %zu %zu "
                             "%zu folds over near (%.6g, %.6g, %.6g); mesh the target with quads that match the source "
                             "cap",
                             V->target_surf[0], tag[W->node[Q[0]]], tag[W->node[Q[1]]], tag[W->node[Q[2]]],
                             tag[W->node[Q[3]]], p[0], p[1], p[2]);
      }
    }
  }
  free(nq);
  return SLS_OK;
}

/* The made cap into the model: its inner nodes (new tags, on the surface
 * of their closest element), its quads (per surface), in place of the
 * target's elements. */
static sls_status_t install(sls_mprep_t *P, size_t v, shape_t *s, const double *pos, int flip)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  sls_msh_t *m = P->m;
  size_t j, b, q, t, nq, *quads = NULL, *etag = NULL;
  int *qs = malloc((W->F ? W->F : 1) * sizeof *qs);
  sls_status_t st = SLS_ERR_NO_MEMORY;
  quads = malloc((W->F ? 4 * W->F : 1) * sizeof *quads);
  etag = malloc((W->F ? W->F : 1) * sizeof *etag);
  if (!qs || !quads || !etag)
    goto done;
  {
    size_t first, ninner = 0, o;
    for (j = 0; j < W->N; j++)
      ninner += W->bpos[j] == NONE;
    if ((st = sls_msh_grow_nodes(m, ninner, &first)) != SLS_OK) /* one growth for the cap's nodes */
      goto done;
    for (j = 0, o = first; j < W->N; j++) {
      double c[3];
      if (W->bpos[j] != NONE)
        continue;
      t = s->plane ? NONE : shape_closest(s, pos + 3 * j, c);
      m->node_tag[o] = P->next_node_tag++;
      memcpy(m->xyz + 3 * o, pos + 3 * j, 3 * sizeof(double));
      m->node_dim[o] = 2;
      m->node_ent[o] = t == NONE ? s->plane_surf : s->surf[t];
      W->tmap[j] = o++;
    }
  }
  for (q = 0; q < W->F; q++) {
    const size_t *Q = W->quads + 4 * q;
    double c[3] = {0, 0, 0}, o[3];
    int k;
    for (k = 0; k < 4; k++) {
      for (t = 0; t < 3; t++)
        c[t] += 0.25 * pos[3 * Q[k] + t];
    }
    t = s->plane ? NONE : shape_closest(s, c, o);
    qs[q] = t == NONE ? s->plane_surf : s->surf[t];
  }
  for (b = m->nblocks; b-- > 0;) { /* the target's own elements go */
    for (t = 0; t < V->ntarget; t++)
      if (m->blocks[b].dim == 2 && m->blocks[b].tag == V->target_surf[t]) {
        sls_msh_remove_block(m, b);
        break;
      }
  }
  for (t = 0; t < V->ntarget; t++) {
    for (q = 0, nq = 0; q < W->F; q++) {
      const size_t *Q = W->quads + 4 * q;
      if (qs[q] != V->target_surf[t])
        continue;
      quads[4 * nq + 0] = W->tmap[Q[0]];
      quads[4 * nq + 1] = W->tmap[Q[flip ? 3 : 1]];
      quads[4 * nq + 2] = W->tmap[Q[2]];
      quads[4 * nq + 3] = W->tmap[Q[flip ? 1 : 3]];
      etag[nq++] = P->next_elem_tag++;
    }
    if (nq && (st = sls_msh_add_block(m, 2, V->target_surf[t], SLS_MSH_QUAD, 4, nq, etag, quads)) != SLS_OK)
      goto done;
  }
  V->target_made = 1;
  P->M->nmade++;
  st = SLS_OK;
done:
  free(qs);
  free(quads);
  free(etag);
  return st;
}

/* The made cap's positions: the projection's inner points plus the
 * boundary residuals spread by inverse squared distance on the source
 * cap, then onto the shape.  pos [3N]: boundary nodes at their target. */
static sls_status_t place(sls_mprep_t *P, size_t v, const sls_result_t *r, const double *mapped, shape_t *s,
                          double *pos)
{
  sls_mwork_t *W = &P->work[v];
  const sls_volume_t *vol = W->vol;
  const double *xyz = P->m->xyz;
  size_t i, b;
  double *res = malloc((vol->nboundary ? 3 * vol->nboundary : 1) * sizeof *res);
  if (!res)
    return SLS_ERR_NO_MEMORY;
  for (b = 0; b < vol->nboundary; b++) {
    size_t j = vol->boundary[b];
    const double *x = vol->source + 3 * j, *y = xyz + 3 * W->tmap[j];
    int a;
    for (a = 0; a < 3; a++) {
      double phi = r->A[3 * a] * x[0] + r->A[3 * a + 1] * x[1] + r->A[3 * a + 2] * x[2] + r->t[a];
      res[3 * b + a] = y[a] - phi;
      pos[3 * j + a] = y[a];
    }
  }
  for (i = 0; i < vol->ninner; i++) {
    size_t j = vol->inner[i];
    const double *z = vol->source + 3 * j;
    double c[3] = {0, 0, 0}, sw = 0, p[3];
    int a;
    for (b = 0; b < vol->nboundary; b++) {
      double d[3], d2, w;
      sub3(z, vol->source + 3 * vol->boundary[b], d);
      d2 = dot3(d, d);
      w = 1.0 / (d2 > 1e-280 ? d2 : 1e-280);
      sw += w;
      for (a = 0; a < 3; a++)
        c[a] += w * res[3 * b + a];
    }
    for (a = 0; a < 3; a++)
      p[a] = mapped[3 * i + a] + (sw > 0 ? c[a] / sw : 0);
    shape_closest(s, p, pos + 3 * j);
  }
  free(res);
  return SLS_OK;
}

/* ---- all the caps of a level: one batch -------------------------------- */

static sls_status_t build_batch(sls_mprep_t *P, const size_t *vols, size_t n, sls_batch_t *bt)
{
  size_t i, l, k;
  sls_status_t st;
  for (i = 0; i < n; i++) {
    sls_mwork_t *W = &P->work[vols[i]];
    const sls_volume_t *vol = W->vol;
    if ((st = sls_batch_begin_problem(bt, vol->name)) != SLS_OK)
      return st;
    for (l = 0; l < vol->nloops; l++) {
      if ((st = sls_batch_begin_loop(bt)) != SLS_OK)
        return st;
      for (k = vol->loop_ptr[l]; k < vol->loop_ptr[l + 1]; k++) {
        size_t j = vol->loop_nodes[k];
        if ((st = sls_batch_add_pair(bt, vol->source + 3 * j, P->m->xyz + 3 * W->tmap[j])) != SLS_OK)
          return st;
      }
    }
    for (k = 0; k < vol->ninner; k++)
      if ((st = sls_batch_add_inner(bt, vol->source + 3 * vol->inner[k])) != SLS_OK)
        return st;
  }
  return SLS_OK;
}

static sls_status_t make_one(sls_mprep_t *P, size_t v, const sls_result_t *r, const double *mapped)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  shape_t s;
  double *pos = NULL;
  int flip = 0;
  sls_status_t st;
  memset(&s, 0, sizeof s);
  if (r->status != SLS_OK)
    return sls_mvol_fail(V, r->status, "the projection that makes the target cap failed: %s",
                         sls_status_string(r->status));
  if (W->has_shape && (st = shape_triangles(P->m, V, &s)) != SLS_OK)
    goto done;
  if (s.ntri) {
    if ((st = shape_grid(&s)) != SLS_OK)
      goto done;
  } else { /* no element with an area: the plane of the boundary */
    shape_free(&s);
    if ((st = shape_plane(P, v, &s)) != SLS_OK)
      goto done;
  }
  st = SLS_ERR_NO_MEMORY;
  pos = malloc(3 * W->N * sizeof *pos);
  if (!pos)
    goto done;
  if ((st = place(P, v, r, mapped, &s, pos)) != SLS_OK || (st = check_folds(P, v, &s, pos, &flip)) != SLS_OK)
    goto done;
  st = install(P, v, &s, pos, flip);
done:
  shape_free(&s);
  free(pos);
  return st;
}

sls_status_t sls_mmake_caps(sls_mprep_t *P, const size_t *vols, size_t n)
{
  sls_batch_t *bt = NULL;
  sls_result_t *res = NULL;
  double *mapped = NULL;
  size_t *ok = malloc((n ? n : 1) * sizeof *ok), nok = 0, i, off = 0;
  sls_options_t o = P->opt;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!ok)
    return st;
  for (i = 0; i < n; i++) { /* the loops, from the cap with its source as target */
    st = sls_mcap_build(P, vols[i], 0);
    if (st == SLS_ERR_NO_MEMORY)
      goto done;
    if (st == SLS_OK)
      ok[nok++] = vols[i];
  }
  st = SLS_OK;
  if (!nok)
    goto done;
  if ((st = sls_batch_new(&bt)) != SLS_OK || (st = build_batch(P, ok, nok, bt)) != SLS_OK)
    goto done;
  {
    sls_batch_view_t bv = sls_batch_view(bt);
    size_t nin = sls_batch_view_ninner(&bv);
    st = SLS_ERR_NO_MEMORY;
    res = calloc(nok, sizeof *res);
    mapped = malloc((nin ? 3 * nin : 1) * sizeof *mapped);
    if (!res || !mapped)
      goto done;
    o.functional = SLS_FUNCTIONAL_H;
    st = P->cl ? sls_project_opencl(P->cl, &bv, &o, res, mapped) : sls_project_reference(&bv, &o, res, mapped);
    if (st != SLS_OK)
      goto done;
  }
  P->M->nbatches++;
  for (i = 0; i < nok; i++) {
    st = make_one(P, ok[i], &res[i], mapped + 3 * off);
    off += P->work[ok[i]].vol->ninner;
    if (st == SLS_ERR_NO_MEMORY)
      goto done;
  }
  st = SLS_OK;
done:
  sls_batch_destroy(bt);
  free(res);
  free(mapped);
  free(ok);
  return st;
}
