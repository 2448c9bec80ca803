/* The sweep on the built-in volumes (issue 3):
 *  - paper2: H gives f_shape >= 0.95 for every hex and no inverted hex; F
 *    gives inverted or zero-volume hexes;
 *  - paper1: H raises min f_shape over F (both modes), F has the higher max;
 *  - holes: no inverted hex with H;
 *  - with an OpenCL device: the OpenCL route against the reference route on
 *    every generated volume, in double and in float, nodes and qualities.
 * Usage: test_sweep_gen [reference|opencl]
 *
 * Tolerances of the cross-check: double, nodes 1e-9 of the volume's size
 * and qualities 1e-7 absolute; float, 1e-5 and 1e-3 (the same as
 * `sweepls check VOLUME`, see host/cli/cmd_sweep.c for the reasoning).
 */
#include "sls_test.h"

#include <sweepls/gen.h>
#include <sweepls/quality.h>
#include <sweepls/sweep.h>

typedef struct {
  double fmin, fmax, fmean;
  size_t inverted, n;
} qstat_t;

static sls_sweep_result_t *sweep(sls_volume_t **v, size_t n, sls_functional_t f, sls_sweep_mode_t mode,
                                 sls_precision_t prec, sls_opencl_t *cl)
{
  sls_sweep_options_t o;
  sls_sweep_result_t *r = NULL;
  sls_sweep_options_init(&o);
  o.proj.functional = f;
  o.proj.precision = prec;
  o.proj.log = sls_test_log;
  o.mode = mode;
  CHECK(sls_sweep(v, n, &o, cl, &r) == SLS_OK, "sweep call");
  return r;
}

static qstat_t quality(const sls_sweep_result_t *r)
{
  qstat_t q = {1, 0, 0, 0, 0};
  double *f = malloc((r->nhexes + 1) * sizeof *f), *s = malloc((r->nhexes + 1) * sizeof *s);
  size_t i;
  CHECK(f && s, "memory");
  if (f && s && sls_hex_quality_reference(r->nodes, r->nnodes, r->hexes, r->nhexes, f, s) == SLS_OK)
    for (i = 0; i < r->nhexes; i++) {
      q.fmin = f[i] < q.fmin ? f[i] : q.fmin;
      q.fmax = f[i] > q.fmax ? f[i] : q.fmax;
      q.fmean += f[i] / (double)r->nhexes;
      q.inverted += f[i] == 0;
      q.n++;
    }
  free(f);
  free(s);
  return q;
}

static sls_volume_t **gen(const char *name, int count, size_t *n)
{
  sls_gen_params_t p;
  sls_volume_t **v = NULL;
  sls_gen_params_init(&p);
  if (count)
    p.count = count;
  if (!strcmp(name, "bulk")) {
    p.res = 8;
    p.layers = 6;
  } else if (!strcmp(name, "rotated")) {
    p.res = 12;
    p.layers = 12;
  }
  CHECK(sls_gen(name, &p, sls_test_log, NULL, &v, n) == SLS_OK, "gen %s", name);
  return v;
}

static void test_paper(sls_test_ctx_t *ctx)
{
  size_t n = 0;
  sls_volume_t **v = gen("paper2", 0, &n);
  int mode;
  if (!v)
    return;
  for (mode = 0; mode < 2; mode++) {
    sls_sweep_mode_t m = mode ? SLS_SWEEP_ADVANCING : SLS_SWEEP_CAPS;
    sls_sweep_result_t *h = sweep(v, n, SLS_FUNCTIONAL_H, m, SLS_PRECISION_DOUBLE, ctx->cl);
    sls_sweep_result_t *f = sweep(v, n, SLS_FUNCTIONAL_F, m, SLS_PRECISION_DOUBLE, ctx->cl);
    if (h && f) {
      qstat_t qh = quality(h), qf = quality(f);
      printf("paper2 %s: H min %.4f mean %.4f inverted %zu; F min %.4f mean %.4f inverted %zu\n",
             mode ? "advancing" : "caps", qh.fmin, qh.fmean, qh.inverted, qf.fmin, qf.fmean, qf.inverted);
      CHECK(qh.inverted == 0 && qh.fmin >= 0.95, "paper2 H: min f_shape %.4f, %zu inverted", qh.fmin, qh.inverted);
      CHECK(qf.inverted > 0 || qf.fmin < 1e-6, "paper2 F must flip/flatten: min %.4g, %zu inverted", qf.fmin,
            qf.inverted);
    }
    sls_sweep_result_destroy(h);
    sls_sweep_result_destroy(f);
  }
  sls_volume_list_destroy(v, n);

  v = gen("paper1", 0, &n);
  if (!v)
    return;
  for (mode = 0; mode < 2; mode++) {
    sls_sweep_mode_t m = mode ? SLS_SWEEP_ADVANCING : SLS_SWEEP_CAPS;
    sls_sweep_result_t *h = sweep(v, n, SLS_FUNCTIONAL_H, m, SLS_PRECISION_DOUBLE, ctx->cl);
    sls_sweep_result_t *f = sweep(v, n, SLS_FUNCTIONAL_F, m, SLS_PRECISION_DOUBLE, ctx->cl);
    if (h && f) {
      qstat_t qh = quality(h), qf = quality(f);
      printf("paper1 %s: H min %.4f max %.4f mean %.4f; F min %.4f max %.4f mean %.4f\n", mode ? "advancing" : "caps",
             qh.fmin, qh.fmax, qh.fmean, qf.fmin, qf.fmax, qf.fmean);
      CHECK(qh.fmin > qf.fmin, "paper1: H must raise min f_shape over F: %.4f vs %.4f", qh.fmin, qf.fmin);
      CHECK(qf.fmax > qh.fmax, "paper1: F has the higher max: %.4f vs %.4f", qf.fmax, qh.fmax);
    }
    sls_sweep_result_destroy(h);
    sls_sweep_result_destroy(f);
  }
  sls_volume_list_destroy(v, n);

  v = gen("holes", 0, &n);
  if (!v)
    return;
  for (mode = 0; mode < 2; mode++) {
    sls_sweep_result_t *h =
        sweep(v, n, SLS_FUNCTIONAL_H, mode ? SLS_SWEEP_ADVANCING : SLS_SWEEP_CAPS, SLS_PRECISION_DOUBLE, ctx->cl);
    if (h) {
      qstat_t qh = quality(h);
      CHECK(h->status[0] == SLS_OK && qh.inverted == 0 && qh.fmin > 0, "holes H: %zu inverted", qh.inverted);
    }
    sls_sweep_result_destroy(h);
  }
  sls_volume_list_destroy(v, n);
}

static double max_node_diff(const sls_sweep_result_t *a, const sls_sweep_result_t *b, size_t *bad_status)
{
  size_t v, i;
  int k;
  double worst = 0;
  for (v = 0; v < b->nvolumes; v++) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, size = 0;
    if (a->status[v] != b->status[v]) {
      (*bad_status)++;
      continue;
    }
    if (b->status[v] != SLS_OK)
      continue;
    for (i = b->node_off[v]; i < b->node_off[v + 1]; i++)
      for (k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], b->nodes[3 * i + k]);
        hi[k] = fmax(hi[k], b->nodes[3 * i + k]);
      }
    for (k = 0; k < 3; k++)
      size += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    size = sqrt(size);
    for (i = 3 * b->node_off[v]; i < 3 * b->node_off[v + 1]; i++) {
      double d = fabs(a->nodes[i] - b->nodes[i]) / size;
      if (!(d <= worst))
        worst = isnan(d) ? INFINITY : d;
    }
  }
  return worst;
}

static double max_quality_diff(const sls_sweep_result_t *a, const sls_sweep_result_t *b)
{
  double *fa = malloc((a->nhexes + 1) * sizeof *fa), *sa = malloc((a->nhexes + 1) * sizeof *sa);
  double *fb = malloc((b->nhexes + 1) * sizeof *fb), *sb = malloc((b->nhexes + 1) * sizeof *sb);
  double worst = 0;
  size_t i, v, h;
  if (fa && sa && fb && sb && sls_hex_quality_reference(a->nodes, a->nnodes, a->hexes, a->nhexes, fa, sa) == SLS_OK &&
      sls_hex_quality_reference(b->nodes, b->nnodes, b->hexes, b->nhexes, fb, sb) == SLS_OK)
    for (v = 0; v < b->nvolumes; v++) {
      if (b->status[v] != SLS_OK || a->status[v] != SLS_OK)
        continue;
      for (h = b->hex_off[v]; h < b->hex_off[v + 1]; h++) {
        double d = fmax(fabs(fa[h] - fb[h]), fabs(sa[h] - sb[h]));
        if (!(d <= worst))
          worst = isnan(d) ? INFINITY : d;
      }
    }
  else
    worst = INFINITY;
  (void)i;
  free(fa);
  free(sa);
  free(fb);
  free(sb);
  return worst;
}

static void test_crosscheck(sls_test_ctx_t *ctx)
{
  static const char *const names[] = {"paper1", "paper2", "twist", "holes", "bulk", "rotated"};
  size_t g;
  int mode, fu, prec;
  if (!ctx->cl)
    return;
  for (g = 0; g < sizeof names / sizeof names[0]; g++) {
    size_t n = 0;
    sls_volume_t **v = gen(names[g], 12, &n);
    if (!v)
      continue;
    for (prec = 0; prec < 2; prec++)
      for (mode = 0; mode < 2; mode++)
        for (fu = 0; fu < 3; fu++) {
          static const sls_functional_t fs[3] = {SLS_FUNCTIONAL_H, SLS_FUNCTIONAL_F, SLS_FUNCTIONAL_G};
          sls_sweep_mode_t m = mode ? SLS_SWEEP_ADVANCING : SLS_SWEEP_CAPS;
          sls_precision_t pr = prec ? SLS_PRECISION_FLOAT : SLS_PRECISION_DOUBLE;
          int is_float = prec || !sls_opencl_has_fp64(ctx->cl);
          double ntol = is_float ? 1e-5 : 1e-9, qtol = is_float ? 1e-3 : 1e-7;
          sls_sweep_result_t *a = sweep(v, n, fs[fu], m, pr, ctx->cl);
          sls_sweep_result_t *b = sweep(v, n, fs[fu], m, pr, NULL);
          if (a && b) {
            size_t bad = 0;
            double dn = max_node_diff(a, b, &bad), dq = max_quality_diff(a, b);
            printf("crosscheck %-6s %-9s %s %s: nodes %.3e of size, quality %.3e\n", names[g],
                   mode ? "advancing" : "caps",
                   fu == 0       ? "H"
                       : fu == 1 ? "F"
                                 : "G",
                   is_float ? "float" : "double", dn, dq);
            CHECK(bad == 0, "%s: %zu status mismatches", names[g], bad);
            CHECK(dn <= ntol, "%s mode %d functional %d prec %d: nodes differ by %.3e of the size", names[g], mode, fu,
                  prec, dn);
            CHECK(dq <= qtol, "%s mode %d functional %d prec %d: quality differs by %.3e", names[g], mode, fu, prec,
                  dq);
          }
          sls_sweep_result_destroy(a);
          sls_sweep_result_destroy(b);
        }
    sls_volume_list_destroy(v, n);
  }
}

int main(int argc, char **argv)
{
  sls_test_ctx_t ctx;
  sls_test_init(&ctx, argc, argv);
  test_paper(&ctx);
  test_crosscheck(&ctx);
  sls_test_done(&ctx);
  return sls_test_report(ctx.kind == SLS_TB_OPENCL ? "test_sweep_gen opencl" : "test_sweep_gen reference");
}
