/* The sweep pipeline: volumes -> one batch of layer fits -> inner nodes
 * (map, correction, blend) -> hexahedra.  The inner-node pass runs either as
 * the sls_sweep_inner kernel (sweep_cl.c) or as the scalar loops below. */
#include <sweepls/sweep.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sweep_internal.h"

void sls_sweep_options_init(sls_sweep_options_t *opt)
{
  if (!opt)
    return;
  memset(opt, 0, sizeof *opt);
  sls_options_init(&opt->proj);
  opt->mode = SLS_SWEEP_CAPS;
  opt->correction = 1;
}

static void logf_(const sls_options_t *o, sls_log_level_t lv, const char *msg)
{
  if (o->log)
    o->log(o->log_user, lv, msg);
}

static void progress(const sls_sweep_options_t *o, const char *stage, double f)
{
  if (o->progress)
    o->progress(o->progress_user, stage, f);
}

void sls_sweep_layer_weights(const sls_volume_t *v, double *w)
{
  size_t L = v->nlayers, B = v->nboundary, k, b;
  for (k = 0; k <= L; k++)
    w[k] = 0;
  for (b = 0; b < B; b++) {
    double total = 0, run = 0;
    for (k = 0; k < L; k++) {
      const double *p = sls_volume_boundary_position(v, k, b), *q = sls_volume_boundary_position(v, k + 1, b);
      total += sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]));
    }
    for (k = 1; k <= L; k++) {
      const double *p = sls_volume_boundary_position(v, k - 1, b), *q = sls_volume_boundary_position(v, k, b);
      run += sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]));
      /* a column of zero length (a collapsed side) has no arc length to
       * follow: it counts with the even spacing k/L */
      w[k] += total > 0 ? run / total : (double)k / (double)L;
    }
  }
  for (k = 1; k <= L; k++)
    w[k] = B ? w[k] / (double)B : (double)k / (double)L;
  w[0] = 0;
  w[L] = 1;
}

size_t sls_sweep_estimate_bytes(const sls_volume_t *v, int opencl)
{
  double N, F, L, B, Q, nodes, hexes, slots, bytes;
  if (!v)
    return 0;
  N = (double)v->nnodes;
  F = (double)v->nquads;
  L = (double)v->nlayers;
  B = (double)v->nboundary;
  Q = (double)v->ninner;
  nodes = (L + 1) * N;
  hexes = L * F;
  slots = v->nlayers > 1 ? 2 * (L - 1) : 0;
  bytes = 56 * N + 32 * F + 24 * (L - 1) * B + 24 * (N + B) /* the volume and its topology */
      + slots * (48 * B + 24 * B + 400)                     /* pairs, residuals, fit results and maps */
      + 24 * (L - 1) * Q                                    /* inner nodes */
      + 24 * nodes + 64 * hexes                             /* the mesh */
      + 16 * hexes;                                         /* f_shape, shape */
  if (opencl) /* the device's copies: the batch, the inner pass, the quality kernel's nodes and hexes */
    bytes += slots * 56 * B + 48 * (L - 1) * Q + 24 * nodes + 48 * hexes;
  return bytes > 1e18 ? (size_t)1e18 : (size_t)bytes;
}

/* Layer a -> layer k of fit slot s (dir*(L-1) + k-1). */
static void slot_layers(sls_sweep_mode_t mode, size_t L, size_t s, size_t *from, size_t *to)
{
  size_t dir = s / (L - 1), k = s % (L - 1) + 1;
  *to = k;
  if (mode == SLS_SWEEP_ADVANCING)
    *from = dir ? k + 1 : k - 1;
  else
    *from = dir ? L : 0;
}

static sls_status_t build_batch(sls_volume_t *const *vols, size_t count, sls_sweep_mode_t mode, sls_batch_t *b)
{
  size_t v, s, l, i;
  sls_status_t st = SLS_OK;
  for (v = 0; v < count; v++) {
    const sls_volume_t *vol = vols[v];
    size_t L = vol->nlayers;
    if (L < 2)
      continue;
    for (s = 0; s < 2 * (L - 1); s++) {
      size_t from, to;
      slot_layers(mode, L, s, &from, &to);
      if ((st = sls_batch_begin_problem(b, vol->name)) != SLS_OK)
        return st;
      for (l = 0; l < vol->nloops; l++) {
        if ((st = sls_batch_begin_loop(b)) != SLS_OK)
          return st;
        for (i = vol->loop_ptr[l]; i < vol->loop_ptr[l + 1]; i++) {
          size_t bi = vol->boundary_index[vol->loop_nodes[i]];
          st = sls_batch_add_pair(b, sls_volume_boundary_position(vol, from, bi),
                                  sls_volume_boundary_position(vol, to, bi));
          if (st != SLS_OK)
            return st;
        }
      }
    }
  }
  return st;
}

/* The anchored map of a fit: phi(z) = A (z - c) + e. */
static void anchored_map(const sls_result_t *r, double *m15)
{
  int a;
  memcpy(m15, r->A, 9 * sizeof(double));
  for (a = 0; a < 3; a++) {
    m15[9 + a] = r->cX[a];
    m15[12 + a] = r->kase == SLS_CASE_G
        ? r->A[3 * a] * r->cX[0] + r->A[3 * a + 1] * r->cX[1] + r->A[3 * a + 2] * r->cX[2] + r->t[a]
        : r->cY[a];
  }
}

static void apply15(const double *m, const double *z, double *o)
{
  double d0 = z[0] - m[9], d1 = z[1] - m[10], d2 = z[2] - m[11];
  o[0] = m[0] * d0 + m[1] * d1 + m[2] * d2 + m[12];
  o[1] = m[3] * d0 + m[4] * d1 + m[5] * d2 + m[13];
  o[2] = m[6] * d0 + m[7] * d1 + m[8] * d2 + m[14];
}

/* Scalar route of the inner-node pass: the same mathematics as
 * kernels/sweep.cl, written separately, in double. */
static void inner_reference(const sls_sweep_plan_t *pl, size_t v, double *out)
{
  const sls_volume_t *vol = pl->vols[v];
  size_t L = vol->nlayers, B = vol->nboundary, Q = vol->ninner, jj, k, i, dir;
  const double *maps = pl->maps + 15 * pl->slot_off[v];
  const double *res = pl->res + 3 * pl->res_off[v];
  const double *w = pl->weights + pl->w_off[v];
  for (jj = 0; jj < Q; jj++) {
    size_t j = vol->inner[jj];
    for (dir = 0; dir < 2; dir++) {
      const double *cap = dir ? vol->target : vol->source;
      double f[3] = {cap[3 * j], cap[3 * j + 1], cap[3 * j + 2]};
      for (i = 0; i < L - 1; i++) {
        size_t kk = dir ? L - 1 - i : i + 1, from, to, sl = dir * (L - 1) + (kk - 1);
        double z[3], p[3], corr[3] = {0, 0, 0}, wk;
        slot_layers(pl->mode, L, sl, &from, &to);
        if (pl->mode == SLS_SWEEP_ADVANCING)
          memcpy(z, f, sizeof z);
        else
          memcpy(z, cap + 3 * j, sizeof z);
        apply15(maps + 15 * sl, z, p);
        if (pl->correction) {
          double sw = 0;
          for (k = 0; k < B; k++) {
            const double *bp = sls_volume_boundary_position(vol, from, k);
            const double *e = res + 3 * (sl * B + k);
            double d2 =
                (z[0] - bp[0]) * (z[0] - bp[0]) + (z[1] - bp[1]) * (z[1] - bp[1]) + (z[2] - bp[2]) * (z[2] - bp[2]);
            double wt = 1.0 / (d2 > 1e-280 ? d2 : 1e-280);
            sw += wt;
            corr[0] += wt * e[0];
            corr[1] += wt * e[1];
            corr[2] += wt * e[2];
          }
          corr[0] /= sw;
          corr[1] /= sw;
          corr[2] /= sw;
        }
        f[0] = p[0] + corr[0];
        f[1] = p[1] + corr[1];
        f[2] = p[2] + corr[2];
        wk = dir ? w[kk] : 1.0 - w[kk];
        {
          double *o = out + 3 * (pl->out_off[v] + (kk - 1) * Q + jj);
          if (dir) {
            o[0] += wk * f[0];
            o[1] += wk * f[1];
            o[2] += wk * f[2];
          } else {
            o[0] = wk * f[0];
            o[1] = wk * f[1];
            o[2] = wk * f[2];
          }
        }
      }
    }
  }
}

/* Sign of the swept volume of the first element layer, with the quads as
 * given: decides once per volume whether the quads must be reversed. */
static int needs_reverse(const sls_volume_t *v, const double *nodes)
{
  size_t q, N = v->nnodes;
  double total = 0;
  for (q = 0; q < v->nquads; q++) {
    const size_t *Qd = v->quads + 4 * q;
    /* the hex's volume has the sign of its corner-0 determinant, on a sound mesh */
    const double *p0 = nodes + 3 * Qd[0], *p1 = nodes + 3 * Qd[1], *p3 = nodes + 3 * Qd[3];
    const double *p4 = nodes + 3 * (N + Qd[0]);
    double a[3], b[3], c[3];
    int i;
    for (i = 0; i < 3; i++) {
      a[i] = p1[i] - p0[i];
      b[i] = p3[i] - p0[i];
      c[i] = p4[i] - p0[i];
    }
    total +=
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return total < 0;
}

void sls_sweep_result_destroy(sls_sweep_result_t *r)
{
  if (!r)
    return;
  free(r->nodes);
  free(r->hexes);
  free(r->node_off);
  free(r->hex_off);
  free(r->status);
  free(r->failed_layer);
  free(r->reversed);
  free(r->weights);
  free(r);
}

sls_status_t sls_sweep(sls_volume_t *const *vols, size_t count, const sls_sweep_options_t *opt, sls_opencl_t *cl,
                       sls_sweep_result_t **out)
{
  return sls_sweep_numbered(vols, count, 0, opt, cl, out);
}

/* Step 0: the result's and the plan's offsets and arrays; *nout: the inner
 * output points. */
static sls_status_t layout(sls_volume_t *const *vols, size_t count, const sls_sweep_options_t *opt,
                           sls_sweep_result_t *r, sls_sweep_plan_t *pl, size_t *nout)
{
  size_t v, nslots = 0, nres = 0, nw = 0;
  r->nvolumes = count;
  r->node_off = calloc(count + 1, sizeof *r->node_off);
  r->hex_off = calloc(count + 1, sizeof *r->hex_off);
  r->status = calloc(count ? count : 1, sizeof *r->status);
  r->failed_layer = calloc(count ? count : 1, sizeof *r->failed_layer);
  r->reversed = calloc(count ? count : 1, sizeof *r->reversed);
  pl->slot_off = calloc(count + 1, sizeof(size_t));
  pl->res_off = calloc(count + 1, sizeof(size_t));
  pl->w_off = calloc(count + 1, sizeof(size_t));
  pl->out_off = calloc(count + 1, sizeof(size_t));
  if (!r->node_off || !r->hex_off || !r->status || !r->failed_layer || !r->reversed || !pl->slot_off || !pl->res_off ||
      !pl->w_off || !pl->out_off)
    return SLS_ERR_NO_MEMORY;
  *nout = 0;
  for (v = 0; v < count; v++) {
    const sls_volume_t *vol = vols[v];
    size_t L = vol->nlayers;
    pl->slot_off[v] = nslots;
    pl->res_off[v] = nres;
    pl->w_off[v] = nw;
    pl->out_off[v] = *nout;
    nslots += 2 * (L - 1);
    nres += 2 * (L - 1) * vol->nboundary;
    nw += L + 1;
    *nout += (L - 1) * vol->ninner;
    r->node_off[v + 1] = r->node_off[v] + (L + 1) * vol->nnodes;
    r->hex_off[v + 1] = r->hex_off[v] + L * vol->nquads;
  }
  pl->slot_off[count] = nslots;
  pl->res_off[count] = nres;
  pl->w_off[count] = nw;
  pl->out_off[count] = *nout;
  r->nnodes = r->node_off[count];
  r->nhexes = r->hex_off[count];
  r->nproblems = nslots;
  pl->vols = vols;
  pl->count = count;
  pl->mode = opt->mode;
  pl->correction = opt->correction;
  pl->maps = malloc((15 * nslots + 1) * sizeof(double));
  pl->res = malloc((3 * nres + 1) * sizeof(double));
  r->weights = malloc((nw + 1) * sizeof(double));
  pl->weights = r->weights;
  r->nodes = malloc((3 * r->nnodes + 1) * sizeof(double));
  r->hexes = malloc((8 * r->nhexes + 1) * sizeof(size_t));
  if (!pl->maps || !pl->res || !r->weights || !r->nodes || !r->hexes)
    return SLS_ERR_NO_MEMORY;
  for (v = 0; v < count; v++)
    sls_sweep_layer_weights(vols[v], r->weights + pl->w_off[v]);
  return SLS_OK;
}

/* Step 1: every layer fit of every volume, one batch. */
static sls_status_t fit_layers(sls_volume_t *const *vols, size_t count, const sls_sweep_options_t *opt,
                               sls_opencl_t *cl, size_t nslots, sls_result_t *fits)
{
  sls_batch_t *batch = NULL;
  sls_status_t st;
  progress(opt, "fit", 0.0);
  if ((st = sls_batch_new(&batch)) != SLS_OK)
    return st;
  if ((st = build_batch(vols, count, opt->mode, batch)) == SLS_OK && nslots) { /* one-layer volumes fit nothing */
    sls_batch_view_t bv = sls_batch_view(batch);
    st = cl ? sls_project_opencl(cl, &bv, &opt->proj, fits, NULL) : sls_project_reference(&bv, &opt->proj, fits, NULL);
  }
  sls_batch_destroy(batch);
  progress(opt, "fit", 1.0);
  return st;
}

/* Step 2: volume v's anchored maps and boundary residuals e_i = b_k,i -
 * phi(b_a,i); a failed fit fails the volume (its first failure logged). */
static void maps_and_residuals(const sls_sweep_plan_t *pl, size_t v, size_t first, const sls_result_t *fits,
                               const sls_sweep_options_t *opt, sls_sweep_result_t *r)
{
  const sls_volume_t *vol = pl->vols[v];
  size_t L = vol->nlayers, B = vol->nboundary, s, i;
  char msg[256];
  r->status[v] = SLS_OK;
  for (s = 0; s < 2 * (L - 1); s++) {
    const sls_result_t *f = &fits[pl->slot_off[v] + s];
    double *m = pl->maps + 15 * (pl->slot_off[v] + s);
    size_t from, to;
    slot_layers(opt->mode, L, s, &from, &to);
    if (f->status != SLS_OK) {
      if (r->status[v] == SLS_OK) {
        r->status[v] = f->status;
        r->failed_layer[v] = to;
        snprintf(msg, sizeof msg, "volume %zu (%s): the fit from layer %zu to layer %zu failed: %s", first + v,
                 vol->name, from, to, sls_status_string(f->status));
        logf_(&opt->proj, SLS_LOG_WARNING, msg);
      }
      memset(m, 0, 15 * sizeof(double));
      for (i = 0; i < 3 * B; i++)
        pl->res[3 * (pl->res_off[v] + s * B) + i] = 0;
      continue;
    }
    anchored_map(f, m);
    for (i = 0; i < B; i++) {
      double ph[3], *e = pl->res + 3 * (pl->res_off[v] + s * B + i);
      const double *bt = sls_volume_boundary_position(vol, to, i);
      apply15(m, sls_volume_boundary_position(vol, from, i), ph);
      e[0] = bt[0] - ph[0];
      e[1] = bt[1] - ph[1];
      e[2] = bt[2] - ph[2];
    }
  }
}

/* Step 4: volume v's nodes (caps, the layers' boundary, the inner nodes
 * placed, or NaN when a fit failed) and its hexahedra, oriented once. */
static void nodes_and_hexes(const sls_sweep_plan_t *pl, size_t v, const double *inner, sls_sweep_result_t *r)
{
  const sls_volume_t *vol = pl->vols[v];
  size_t L = vol->nlayers, N = vol->nnodes, Q = vol->ninner, q, k, i;
  double *nd = r->nodes + 3 * r->node_off[v];
  size_t *hx = r->hexes + 8 * r->hex_off[v];
  int rev;
  memcpy(nd, vol->source, 3 * N * sizeof(double));
  memcpy(nd + 3 * L * N, vol->target, 3 * N * sizeof(double));
  for (k = 1; k < L; k++) {
    for (i = 0; i < vol->nboundary; i++)
      memcpy(nd + 3 * (k * N + vol->boundary[i]), sls_volume_boundary_position(vol, k, i), 3 * sizeof(double));
    for (i = 0; i < Q; i++) {
      double *o = nd + 3 * (k * N + vol->inner[i]);
      const double *p = inner + 3 * (pl->out_off[v] + (k - 1) * Q + i);
      if (r->status[v] == SLS_OK)
        memcpy(o, p, 3 * sizeof(double));
      else
        o[0] = o[1] = o[2] = NAN;
    }
  }
  rev = needs_reverse(vol, nd);
  r->reversed[v] = rev;
  for (k = 0; k < L; k++)
    for (q = 0; q < vol->nquads; q++) {
      const size_t *Qd = vol->quads + 4 * q;
      size_t a = Qd[0], b = rev ? Qd[3] : Qd[1], c = Qd[2], d = rev ? Qd[1] : Qd[3];
      size_t base = r->node_off[v] + k * N, *h = hx + 8 * (k * vol->nquads + q);
      h[0] = base + a;
      h[1] = base + b;
      h[2] = base + c;
      h[3] = base + d;
      h[4] = base + N + a;
      h[5] = base + N + b;
      h[6] = base + N + c;
      h[7] = base + N + d;
    }
}

sls_status_t sls_sweep_numbered(sls_volume_t *const *vols, size_t count, size_t first, const sls_sweep_options_t *opt,
                                sls_opencl_t *cl, sls_sweep_result_t **out)
{
  sls_sweep_options_t defaults;
  sls_sweep_plan_t pl;
  sls_sweep_result_t *r = NULL;
  sls_result_t *fits = NULL;
  double *inner = NULL;
  sls_status_t st;
  size_t v, nout = 0;

  memset(&pl, 0, sizeof pl);
  if (!out || (count && !vols))
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!opt) {
    sls_sweep_options_init(&defaults);
    opt = &defaults;
  }
  for (v = 0; v < count; v++)
    if (!vols[v] || !vols[v]->boundary || vols[v]->nlayers < 1 || (vols[v]->nlayers > 1 && !vols[v]->layers))
      return SLS_ERR_INVALID_ARGUMENT;
  st = SLS_ERR_NO_MEMORY;
  if (!(r = calloc(1, sizeof *r)))
    goto cleanup;
  if ((st = layout(vols, count, opt, r, &pl, &nout)) != SLS_OK)
    goto cleanup;
  st = SLS_ERR_NO_MEMORY;
  inner = calloc(3 * nout + 1, sizeof(double));
  fits = calloc(r->nproblems + 1, sizeof *fits);
  if (!inner || !fits)
    goto cleanup;
  if ((st = fit_layers(vols, count, opt, cl, r->nproblems, fits)) != SLS_OK)
    goto cleanup;
  for (v = 0; v < count; v++)
    maps_and_residuals(&pl, v, first, fits, opt, r);
  /* 3. inner nodes of every layer */
  progress(opt, "inner", 0.0);
  if (cl && nout && (st = sls_sweep_inner_cl(cl, &pl, &opt->proj, inner)) != SLS_OK)
    goto cleanup;
  for (v = 0; !cl && v < count; v++) {
    inner_reference(&pl, v, inner);
    progress(opt, "inner", (double)(v + 1) / (double)count);
  }
  progress(opt, "inner", 1.0);
  for (v = 0; v < count; v++)
    nodes_and_hexes(&pl, v, inner, r);
  *out = r;
  r = NULL;
  st = SLS_OK;
cleanup:
  sls_sweep_result_destroy(r);
  free(fits);
  free(inner);
  free(pl.maps);
  free(pl.res);
  free(pl.slot_off);
  free(pl.res_off);
  free(pl.w_off);
  free(pl.out_off);
  return st;
}
