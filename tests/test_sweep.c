/* Sweep pipeline checks that need no generator:
 *  - a rigid sweep (a bumpy cap rotated and translated layer by layer, its
 *    boundary moved rigidly) reproduces the rigidly moved inner nodes to
 *    1e-9 of the volume's size, with and without correction, in both modes;
 *  - node numbering k*N + j and hex connectivity (VTK order, positive volume);
 *  - layer weights equal k/L for evenly spaced layers and follow the arc
 *    length for uneven ones;
 *  - a volume whose layer fit fails is reported and does not spoil the others.
 * Usage: test_sweep [reference|opencl]
 */
#include "sls_test.h"

#include <sweepls/quality.h>
#include <sweepls/sweep.h>

/* 0: a rotation with a curved translation; 1: a translation along z in
 * even steps; 2: along z with steps growing as (k/L)^2 */
static int g_motion = 0;

static void rigid(int k, int L, const double *p, double *o)
{
  double R[9], axis[3] = {0.2, 1.0, 0.3};
  double f = (double)k / L, t[3] = {0.5 * f, 0.2 * f * f, 3.0 * f};
  int r;
  sls_test_rotation(axis, g_motion ? 0.0 : 0.8 * f, R);
  if (g_motion) {
    t[0] = t[1] = 0;
    t[2] = g_motion == 1 ? 0.1 * L * f : 3.0 * f * f;
  }
  for (r = 0; r < 3; r++)
    o[r] = R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2] + t[r];
}

/* An n x n grid cap on a bumpy surface; layer k = rigid motion k of it.
 * spacing != 0 makes the layers unevenly spaced (k -> (k/L)^2). */
static sls_volume_t *make_volume(int n, int L, double bump, int uneven, double scale)
{
  sls_volume_t *v = NULL;
  int i, j, k;
  size_t b;
  if (sls_volume_new("rigid", (size_t)n * n, (size_t)(n - 1) * (n - 1), (size_t)L, &v) != SLS_OK)
    return NULL;
  for (j = 0; j < n; j++)
    for (i = 0; i < n; i++) {
      double *p = v->source + 3 * (j * n + i);
      double x = (double)i / (n - 1) - 0.5, y = (double)j / (n - 1) - 0.5;
      p[0] = scale * x;
      p[1] = scale * y;
      p[2] = scale * bump * cos(M_PI * x) * cos(M_PI * y);
    }
  for (j = 0; j < n - 1; j++)
    for (i = 0; i < n - 1; i++) {
      size_t *q = v->quads + 4 * (j * (n - 1) + i);
      q[0] = j * n + i;
      q[1] = j * n + i + 1;
      q[2] = (j + 1) * n + i + 1;
      q[3] = (j + 1) * n + i;
    }
  for (i = 0; i < n * n; i++) {
    double s[3];
    int a;
    for (a = 0; a < 3; a++)
      s[a] = v->source[3 * i + a] / scale;
    rigid(L, L, s, v->target + 3 * i);
    for (a = 0; a < 3; a++)
      v->target[3 * i + a] *= scale;
  }
  if (sls_volume_analyse(v, sls_test_log, NULL) != SLS_OK) {
    sls_volume_destroy(v);
    return NULL;
  }
  for (k = 1; k < L; k++)
    for (b = 0; b < v->nboundary; b++) {
      double s[3], *o = v->layers + 3 * ((k - 1) * v->nboundary + b);
      int a;
      for (a = 0; a < 3; a++)
        s[a] = v->source[3 * v->boundary[b] + a] / scale;
      (void)uneven;
      rigid(k, L, s, o);
      for (a = 0; a < 3; a++)
        o[a] *= scale;
    }
  return v;
}

static void test_rigid(sls_test_ctx_t *ctx)
{
  static const double scales[2] = {1.0, 1e3};
  int mode, corr, si;
  for (si = 0; si < 2; si++)
    for (mode = 0; mode < 2; mode++)
      for (corr = 0; corr < 2; corr++) {
        int n = 7, L = 6, k;
        double scale = scales[si];
        sls_volume_t *v = make_volume(n, L, 0.2, 0, scale);
        sls_sweep_options_t o;
        sls_sweep_result_t *r = NULL;
        double maxerr = 0;
        size_t j;
        CHECK(v != NULL, "volume");
        if (!v)
          return;
        sls_sweep_options_init(&o);
        o.mode = mode ? SLS_SWEEP_ADVANCING : SLS_SWEEP_CAPS;
        o.correction = corr;
        o.proj.log = sls_test_log;
        CHECK(sls_sweep(&v, 1, &o, ctx->cl, &r) == SLS_OK, "sweep call");
        if (!r) {
          sls_volume_destroy(v);
          continue;
        }
        CHECK(r->status[0] == SLS_OK, "status %s", sls_status_string(r->status[0]));
        CHECK(r->nnodes == (size_t)(L + 1) * n * n, "nodes %zu", r->nnodes);
        CHECK(r->nhexes == (size_t)L * (n - 1) * (n - 1), "hexes %zu", r->nhexes);
        for (k = 0; k <= L; k++)
          for (j = 0; j < (size_t)(n * n); j++) {
            double s[3], e[3];
            const double *p = r->nodes + 3 * ((size_t)k * n * n + j);
            int a;
            for (a = 0; a < 3; a++)
              s[a] = v->source[3 * j + a] / scale;
            rigid(k, L, s, e);
            for (a = 0; a < 3; a++) {
              double d = fabs(p[a] - scale * e[a]) / scale;
              if (!(d <= maxerr))
                maxerr = d;
            }
          }
        /* 1e-9 of the volume's size (here the cap's width, `scale`) */
        CHECK(maxerr <= 1e-9, "rigid sweep mode %d correction %d scale %g: max error %.3g of the size", mode, corr,
              scale, maxerr);
        /* hex 0 of layer 0: VTK order over quad 0, then the same quad one layer up */
        {
          size_t *h = r->hexes, N = (size_t)n * n;
          CHECK(h[4] == h[0] + N && h[5] == h[1] + N && h[6] == h[2] + N && h[7] == h[3] + N, "hex layering");
          CHECK(h[8 * (n - 1) * (n - 1)] == v->quads[0] + N, "second layer starts at N");
        }
        sls_sweep_result_destroy(r);
        sls_volume_destroy(v);
      }
}

/* Arc-length weights: k/L for even steps, (k/L)^2 for steps growing so. */
static void test_weights(void)
{
  int motion, k, L = 5;
  for (motion = 1; motion <= 2; motion++) {
    sls_volume_t *v;
    double w[6];
    g_motion = motion;
    v = make_volume(4, L, 0.1, 0, 1.0);
    CHECK(v != NULL, "volume");
    if (!v)
      continue;
    sls_sweep_layer_weights(v, w);
    for (k = 0; k <= L; k++) {
      double f = (double)k / L, want = motion == 1 ? f : f * f;
      CHECK(sls_close(w[k], want, 1e-12, 0), "motion %d: w[%d] = %.17g, expected %.17g", motion, k, w[k], want);
    }
    sls_volume_destroy(v);
  }
  g_motion = 0;
}

/* Boundary correction does its job: the boundary of the inner layers bulges
 * out on one side (a loop that is no affine image of the caps' loops), and
 * the inner nodes next to the boundary must follow it.  Figure: for every
 * quad edge joining a boundary node of the bulging side to an inner node,
 * the ratio of its
 * length on layer k to its length on the source cap; we report the mean
 * |ratio - 1| and the hex quality with and without correction. */
static void test_correction(sls_test_ctx_t *ctx)
{
  int n = 11, L = 8, corr, k;
  double dev[2] = {0, 0}, fmin[2] = {1, 1}, fmean[2] = {0, 0};
  sls_volume_t *v;
  size_t b, q, e;
  g_motion = 1;
  v = make_volume(n, L, 0.0, 0, 1.0);
  g_motion = 0;
  CHECK(v != NULL, "volume");
  if (!v)
    return;
  for (k = 1; k < L; k++)
    for (b = 0; b < v->nboundary; b++) {
      double *p = v->layers + 3 * ((k - 1) * v->nboundary + b);
      if (p[0] > 0.49) /* the x = +0.5 side bulges out, most at mid-height */
        p[0] += 0.12 * sin(M_PI * k / L) * cos(M_PI * p[1]);
    }
  for (corr = 0; corr < 2; corr++) {
    sls_sweep_options_t o;
    sls_sweep_result_t *r = NULL;
    size_t nedge = 0, h;
    sls_sweep_options_init(&o);
    o.correction = corr;
    CHECK(sls_sweep(&v, 1, &o, ctx->cl, &r) == SLS_OK && r && r->status[0] == SLS_OK, "correction sweep");
    if (!r)
      continue;
    for (k = 1; k < L; k++)
      for (q = 0; q < v->nquads; q++)
        for (e = 0; e < 4; e++) {
          size_t a = v->quads[4 * q + e], c = v->quads[4 * q + (e + 1) % 4];
          int ba = v->boundary_index[a] != SLS_NOT_BOUNDARY, bc = v->boundary_index[c] != SLS_NOT_BOUNDARY;
          const double *pa, *pc, *sa, *sc;
          double l0, l1;
          if (ba == bc || (ba ? v->source[3 * a] : v->source[3 * c]) < 0.49)
            continue; /* only the edges that reach the bulging side */
          pa = r->nodes + 3 * ((size_t)k * v->nnodes + a);
          pc = r->nodes + 3 * ((size_t)k * v->nnodes + c);
          sa = v->source + 3 * a;
          sc = v->source + 3 * c;
          l0 = sqrt((sa[0] - sc[0]) * (sa[0] - sc[0]) + (sa[1] - sc[1]) * (sa[1] - sc[1]) +
                    (sa[2] - sc[2]) * (sa[2] - sc[2]));
          l1 = sqrt((pa[0] - pc[0]) * (pa[0] - pc[0]) + (pa[1] - pc[1]) * (pa[1] - pc[1]) +
                    (pa[2] - pc[2]) * (pa[2] - pc[2]));
          dev[corr] += fabs(l1 / l0 - 1);
          nedge++;
        }
    dev[corr] /= (double)(nedge ? nedge : 1);
    for (h = 0; h < r->nhexes; h++) {
      double P[24];
      int c;
      for (c = 0; c < 8; c++)
        memcpy(P + 3 * c, r->nodes + 3 * r->hexes[8 * h + c], 3 * sizeof(double));
      {
        double f = sls_hex_fshape(P);
        fmin[corr] = f < fmin[corr] ? f : fmin[corr];
        fmean[corr] += f / (double)r->nhexes;
      }
    }
    sls_sweep_result_destroy(r);
  }
  printf("correction figure: boundary-adjacent edge |length ratio - 1|: %.4f without, %.4f with correction; "
         "f_shape min/mean %.4f/%.4f without, %.4f/%.4f with\n",
         dev[0], dev[1], fmin[0], fmean[0], fmin[1], fmean[1]);
  /* measured: 0.32 -> 0.17 and min f_shape 0.87 -> 0.95 (inverse squared
   * distance spreads each residual over the whole loop, so it follows only
   * part of the bulge); the bounds leave room for rounding, not for a
   * correction that does nothing */
  CHECK(dev[1] < 0.65 * dev[0], "correction must make the inner nodes follow the boundary: %.4f vs %.4f", dev[1],
        dev[0]);
  CHECK(fmin[1] > fmin[0] + 0.02, "correction must raise min f_shape here: %.4f vs %.4f", fmin[1], fmin[0]);
  sls_volume_destroy(v);
}

/* Two volumes in one run, the first with a collapsed (collinear) inner
 * layer boundary: its fit fails, the second comes out right. */
static void test_bad_volume(sls_test_ctx_t *ctx)
{
  sls_volume_t *v[2];
  sls_sweep_options_t o;
  sls_sweep_result_t *r = NULL;
  size_t b;
  int n = 5, L = 4;
  v[0] = make_volume(n, L, 0.1, 0, 1.0);
  v[1] = make_volume(n, L, 0.1, 0, 1.0);
  CHECK(v[0] && v[1], "volumes");
  if (!v[0] || !v[1])
    return;
  for (b = 0; b < v[0]->nboundary; b++) { /* layer 2: every boundary node on one line */
    double *p = v[0]->layers + 3 * (1 * v[0]->nboundary + b);
    p[0] = (double)b;
    p[1] = 2.0 * b;
    p[2] = 0;
  }
  sls_sweep_options_init(&o);
  CHECK(sls_sweep(v, 2, &o, ctx->cl, &r) == SLS_OK, "sweep call");
  if (r) {
    CHECK(r->status[0] == SLS_DEGENERATE, "bad volume: %s", sls_status_string(r->status[0]));
    CHECK(r->failed_layer[0] == 2, "failed layer %zu", r->failed_layer[0]);
    CHECK(r->status[1] == SLS_OK, "good volume: %s", sls_status_string(r->status[1]));
    {
      size_t N = (size_t)n * n, j = (size_t)(n + 1); /* an inner node */
      const double *p = r->nodes + 3 * (r->node_off[1] + 2 * N + j);
      double e[3];
      rigid(2, L, v[1]->source + 3 * j, e);
      CHECK(fabs(p[0] - e[0]) + fabs(p[1] - e[1]) + fabs(p[2] - e[2]) < 1e-9, "good volume's inner node");
      CHECK(isnan(r->nodes[3 * (r->node_off[0] + 2 * N + j)]), "bad volume's inner nodes are NaN");
    }
  }
  sls_sweep_result_destroy(r);
  sls_volume_destroy(v[0]);
  sls_volume_destroy(v[1]);
}

/* A volume of one element layer has no inner layer: no fit, the hexes
 * join the caps directly; beside a volume of several layers, one call. */
static void test_one_layer(sls_test_ctx_t *ctx)
{
  sls_volume_t *v[2];
  sls_sweep_result_t *r = NULL;
  int n = 5;
  size_t N = (size_t)n * n, i;
  v[0] = make_volume(n, 1, 0.1, 0, 1.0);
  v[1] = make_volume(n, 3, 0.1, 0, 1.0);
  CHECK(v[0] && v[1], "volumes");
  if (!v[0] || !v[1])
    return;
  CHECK(sls_sweep(v, 2, NULL, ctx->cl, &r) == SLS_OK, "one-layer sweep call");
  if (r) {
    CHECK(r->status[0] == SLS_OK && r->status[1] == SLS_OK, "statuses %s %s", sls_status_string(r->status[0]),
          sls_status_string(r->status[1]));
    CHECK(r->hex_off[1] == v[0]->nquads && r->node_off[1] == 2 * N, "one layer: %zu hexes, %zu nodes", r->hex_off[1],
          r->node_off[1]);
    CHECK(r->nproblems == 4, "fits %zu (the one-layer volume has none)", r->nproblems);
    for (i = 0; i < 3 * N; i++)
      CHECK(r->nodes[i] == v[0]->source[i] && r->nodes[3 * N + i] == v[0]->target[i], "caps kept at %zu", i);
  }
  sls_sweep_result_destroy(r);
  sls_volume_destroy(v[0]);
  sls_volume_destroy(v[1]);
}

int main(int argc, char **argv)
{
  sls_test_ctx_t ctx;
  sls_test_init(&ctx, argc, argv);
  test_rigid(&ctx);
  test_weights();
  test_correction(&ctx);
  test_bad_volume(&ctx);
  test_one_layer(&ctx);
  sls_test_done(&ctx);
  return sls_test_report(ctx.kind == SLS_TB_OPENCL ? "test_sweep opencl" : "test_sweep reference");
}
