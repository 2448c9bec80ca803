/* Reference hex quality (ALGORITHM.md 3): scalar double, per element. */
#include <sweepls/quality.h>

#include <math.h>
#include <string.h>

#include "sls_io.h"

/* Corner table of ALGORITHM.md 3: corner k, then the nodes ending a, b, c. */
static const int corner_tab[8][4] = {
  {0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7},
  {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3},
};

static void corner(const double *p, int k, double *alpha, double *norm2)
{
  const double *o = p + 3 * corner_tab[k][0];
  const double *pa = p + 3 * corner_tab[k][1];
  const double *pb = p + 3 * corner_tab[k][2];
  const double *pc = p + 3 * corner_tab[k][3];
  double a[3], b[3], c[3];
  int i;
  for (i = 0; i < 3; i++) {
    a[i] = pa[i] - o[i];
    b[i] = pb[i] - o[i];
    c[i] = pc[i] - o[i];
  }
  *alpha = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
           a[2] * (b[0] * c[1] - b[1] * c[0]);
  *norm2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + b[0] * b[0] + b[1] * b[1] + b[2] * b[2] +
           c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
}

double sls_hex_fshape(const double p[24])
{
  double sum = 0.0, alpha, n2;
  int k;
  for (k = 0; k < 8; k++) {
    corner(p, k, &alpha, &n2);
    if (!(alpha > 0.0))
      return 0.0;
    sum += n2 / cbrt(alpha * alpha);
  }
  if (!(sum > 0.0) || !isfinite(sum))
    return 0.0;
  return 24.0 / sum;
}

double sls_hex_shape(const double p[24])
{
  double lo[3], hi[3], diag2, s, q[24], best = 1.0, alpha, n2, v;
  int i, k;
  for (i = 0; i < 3; i++)
    lo[i] = hi[i] = p[i];
  for (k = 1; k < 8; k++)
    for (i = 0; i < 3; i++) {
      if (p[3 * k + i] < lo[i])
        lo[i] = p[3 * k + i];
      if (p[3 * k + i] > hi[i])
        hi[i] = p[3 * k + i];
    }
  diag2 = (hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
          (hi[2] - lo[2]) * (hi[2] - lo[2]);
  if (!(diag2 > 0.0) || !isfinite(diag2))
    return 0.0;
  s = 1.0 / sqrt(diag2);
  for (i = 0; i < 24; i++)
    q[i] = (p[i] - lo[i % 3]) * s;
  for (k = 0; k < 8; k++) {
    corner(q, k, &alpha, &n2);
    if (!(alpha > SLS_SHAPE_DET_EPS))
      return 0.0;
    v = 3.0 * cbrt(alpha * alpha) / n2;
    if (v < best)
      best = v;
  }
  return best;
}

sls_status_t sls_hex_quality_reference(const double *nodes, size_t nnodes, const size_t *hex,
                                       size_t nhex, double *f_shape, double *shape)
{
  size_t e;
  int k, i;
  double p[24];
  if ((nhex && (!nodes || !hex)))
    return SLS_ERR_INVALID_ARGUMENT;
  for (e = 0; e < nhex; e++) {
    for (k = 0; k < 8; k++) {
      size_t n = hex[8 * e + k];
      if (n >= nnodes)
        return SLS_ERR_INVALID_ARGUMENT;
      for (i = 0; i < 3; i++)
        p[3 * k + i] = nodes[3 * n + i];
    }
    if (f_shape)
      f_shape[e] = sls_hex_fshape(p);
    if (shape)
      shape[e] = sls_hex_shape(p);
  }
  return SLS_OK;
}

sls_status_t sls_quality_summarize(const double *f_shape, const double *shape, size_t n,
                                   sls_quality_summary_t *out)
{
  size_t i;
  double sum = 0.0, sumsq = 0.0, ssum = 0.0, mean;
  if (!out || (n && !f_shape))
    return SLS_ERR_INVALID_ARGUMENT;
  memset(out, 0, sizeof *out);
  out->elements = n;
  out->f_min = out->f_max = out->f_mean = out->f_std = NAN;
  out->s_min = out->s_max = out->s_mean = NAN;
  if (n == 0)
    return SLS_OK;
  out->f_min = INFINITY;
  out->f_max = -INFINITY;
  for (i = 0; i < n; i++) {
    double f = f_shape[i];
    int b;
    if (!(f > 0.0))
      out->inverted++;
    if (f < out->f_min)
      out->f_min = f;
    if (f > out->f_max)
      out->f_max = f;
    sum += f;
    if (isnan(f)) {
      out->f_min = out->f_max = NAN;
      continue;
    }
    b = (int)floor(f * SLS_QUALITY_BINS);
    if (b < 0)
      b = 0;
    if (b >= SLS_QUALITY_BINS)
      b = SLS_QUALITY_BINS - 1;
    out->histogram[b]++;
  }
  mean = sum / (double)n;
  /* two-pass variance: no cancellation when all values are close to 1 */
  for (i = 0; i < n; i++)
    sumsq += (f_shape[i] - mean) * (f_shape[i] - mean);
  out->f_mean = mean;
  out->f_std = sqrt(sumsq / (double)n);
  if (isnan(sum))
    out->f_min = out->f_max = NAN;
  if (shape) {
    out->s_min = INFINITY;
    out->s_max = -INFINITY;
    for (i = 0; i < n; i++) {
      if (shape[i] < out->s_min)
        out->s_min = shape[i];
      if (shape[i] > out->s_max)
        out->s_max = shape[i];
      ssum += shape[i];
    }
    out->s_mean = ssum / (double)n;
    if (isnan(ssum))
      out->s_min = out->s_max = NAN;
  }
  return SLS_OK;
}

static void put_num(FILE *f, double v)
{
  if (isfinite(v))
    fprintf(f, "%.17g", v);
  else
    fputs("null", f);
}

sls_status_t sls_quality_write_json(FILE *f, const sls_quality_summary_t *q)
{
  int b;
  if (!f || !q)
    return SLS_ERR_INVALID_ARGUMENT;
  fprintf(f, "{\"elements\":%zu,\"inverted\":%zu,\"f_shape\":{\"min\":", q->elements, q->inverted);
  put_num(f, q->f_min);
  fputs(",\"max\":", f);
  put_num(f, q->f_max);
  fputs(",\"mean\":", f);
  put_num(f, q->f_mean);
  fputs(",\"std\":", f);
  put_num(f, q->f_std);
  fputs("},\"shape\":{\"min\":", f);
  put_num(f, q->s_min);
  fputs(",\"max\":", f);
  put_num(f, q->s_max);
  fputs(",\"mean\":", f);
  put_num(f, q->s_mean);
  fputs("},\"histogram\":[", f);
  for (b = 0; b < SLS_QUALITY_BINS; b++)
    fprintf(f, "%s%zu", b ? "," : "", q->histogram[b]);
  fputs("]}\n", f);
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}

sls_status_t sls_quality_write_json_file(const char *path, const sls_quality_summary_t *q,
                                         sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st;
  if (!q)
    return SLS_ERR_INVALID_ARGUMENT;
  st = sls_atomic_open(&a, path, log, log_user);
  if (st != SLS_OK)
    return st;
  st = sls_quality_write_json(a.f, q);
  return sls_atomic_close(&a, st == SLS_OK, log, log_user);
}

sls_status_t sls_quality_print(FILE *f, const sls_quality_summary_t *q)
{
  size_t peak = 0;
  int b, j, width;
  if (!f || !q)
    return SLS_ERR_INVALID_ARGUMENT;
  fprintf(f, "elements %zu, inverted (f_shape = 0) %zu\n", q->elements, q->inverted);
  fprintf(f, "f_shape  min %.6f  max %.6f  mean %.6f  std %.6f\n", q->f_min, q->f_max, q->f_mean,
          q->f_std);
  fprintf(f, "shape    min %.6f  max %.6f  mean %.6f  (Verdict min-corner)\n", q->s_min, q->s_max,
          q->s_mean);
  fputs("f_shape histogram:\n", f);
  for (b = 0; b < SLS_QUALITY_BINS; b++)
    if (q->histogram[b] > peak)
      peak = q->histogram[b];
  for (b = 0; b < SLS_QUALITY_BINS; b++) {
    size_t c = q->histogram[b];
    /* bars up to 50 characters; a non-empty bin shows at least one mark */
    width = peak ? (int)((c * 50 + peak - 1) / peak) : 0;
    fprintf(f, "  [%.2f, %.2f%c %10zu |", b / 20.0, (b + 1) / 20.0, b == SLS_QUALITY_BINS - 1 ? ']' : ')',
            c);
    for (j = 0; j < width; j++)
      fputc('#', f);
    fputc('\n', f);
  }
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}
