/* Reference hex quality (ALGORITHM.md 3): scalar double, per element. */
#include <sweepls/quality.h>

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "sls_io.h"

/* Corner table of ALGORITHM.md 3: corner k, then the nodes ending a, b, c. */
static const int corner_tab[8][4] = {
    {0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7}, {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3},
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
  *alpha = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  *norm2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + c[0] * c[0] +
      c[1] * c[1] + c[2] * c[2];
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
  diag2 = (hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]);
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

sls_status_t sls_hex_quality_reference(const double *nodes, size_t nnodes, const size_t *hex, size_t nhex,
                                       double *f_shape, double *shape)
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

/* ---- exact sums (quality.h) ---------------------------------------------- */

#define XSUM_CARRY_EVERY 1024 /* a digit takes < 2^53 per add: 2^10 adds stay < 2^63 */

void sls_xsum_init(sls_xsum_t *s) { memset(s, 0, sizeof *s); }

void sls_xsum_normalize(sls_xsum_t *s)
{
  int i;
  for (i = 0; i + 1 < SLS_XSUM_DIGITS; i++) {
    int64_t low = s->digit[i] & 0xffffffff;              /* two's complement: the digit mod 2^32 */
    s->digit[i + 1] += (s->digit[i] - low) / 4294967296; /* exact: a multiple of 2^32 */
    s->digit[i] = low;
  }
  s->pending = 0;
}

void sls_xsum_add(sls_xsum_t *s, double x)
{
  uint64_t u, m;
  int e, b, sh;
  int64_t lo, hi;
  memcpy(&u, &x, sizeof u);
  e = (int)((u >> 52) & 0x7ff);
  m = u & 0xfffffffffffffull;
  if (e == 0x7ff) {
    if (m)
      s->nan++;
    else if (u >> 63)
      s->ninf++;
    else
      s->pinf++;
    return;
  }
  if (e == 0) {
    if (!m)
      return;
    e = 1; /* subnormal: m 2^-1074 */
  } else
    m |= (uint64_t)1 << 52;
  /* |x| = m 2^(e - 1075) = m 2^(b - 1074) with b = e - 1 in [0, 2045]:
   * m 2^sh = hi 2^32 + lo lands on digits b/32 and b/32 + 1 */
  b = e - 1;
  sh = b & 31;
  lo = (int64_t)((m << sh) & 0xffffffffu);
  hi = (int64_t)(m >> (32 - sh));
  if (u >> 63) {
    s->digit[b >> 5] -= lo;
    s->digit[(b >> 5) + 1] -= hi;
  } else {
    s->digit[b >> 5] += lo;
    s->digit[(b >> 5) + 1] += hi;
  }
  if (++s->pending >= XSUM_CARRY_EVERY)
    sls_xsum_normalize(s);
}

void sls_xsum_merge(sls_xsum_t *dst, const sls_xsum_t *src)
{
  sls_xsum_t t = *src;
  int i;
  sls_xsum_normalize(&t);
  sls_xsum_normalize(dst);
  for (i = 0; i < SLS_XSUM_DIGITS; i++)
    dst->digit[i] += t.digit[i];
  dst->nan += t.nan;
  dst->pinf += t.pinf;
  dst->ninf += t.ninf;
  sls_xsum_normalize(dst);
}

/* Bit p of the normalised non-negative fixed-point number. */
static int xsum_bit(const sls_xsum_t *s, int p) { return (int)((s->digit[p >> 5] >> (p & 31)) & 1); }

double sls_xsum_value(const sls_xsum_t *s0)
{
  sls_xsum_t s = *s0;
  int i, top = -1, neg, p, k, sticky = 0;
  uint64_t mant = 0;
  double v;
  if (s.nan || (s.pinf && s.ninf))
    return NAN;
  if (s.pinf || s.ninf)
    return s.pinf ? INFINITY : -INFINITY;
  sls_xsum_normalize(&s);
  neg = s.digit[SLS_XSUM_DIGITS - 1] < 0;
  if (neg) {
    for (i = 0; i < SLS_XSUM_DIGITS; i++)
      s.digit[i] = -s.digit[i];
    sls_xsum_normalize(&s);
  }
  if ((uint64_t)s.digit[SLS_XSUM_DIGITS - 1] >> 32)
    return neg ? -INFINITY : INFINITY; /* beyond 2^1038 */
  for (i = SLS_XSUM_DIGITS - 1; i >= 0 && top < 0; i--)
    for (k = 31; k >= 0; k--)
      if ((s.digit[i] >> k) & 1) {
        top = 32 * i + k;
        break;
      }
  if (top < 0)
    return 0.0;
  if (top >= 1024 + 1074)
    return neg ? -INFINITY : INFINITY;
  if (top < 53) { /* an exact multiple of 2^-1074 below 2^-1021 */
    mant = (uint64_t)s.digit[0] | ((uint64_t)s.digit[1] << 32);
    v = ldexp((double)mant, -1074);
    return neg ? -v : v;
  }
  for (p = top; p > top - 53; p--)
    mant = (mant << 1) | (uint64_t)xsum_bit(&s, p);
  for (p = top - 54; p >= 0 && !sticky; p--) {
    if ((p & 31) == 31 && s.digit[p >> 5] == 0) { /* a whole zero digit */
      p -= 31;
      continue;
    }
    sticky = xsum_bit(&s, p);
  }
  if (xsum_bit(&s, top - 53) && (sticky || (mant & 1)))
    mant++; /* to nearest, ties to even; 2^53 is still exact */
  v = ldexp((double)mant, top - 52 - 1074);
  return neg ? -v : v;
}

/* ---- summaries ------------------------------------------------------------ */

void sls_quality_acc_init(sls_quality_acc_t *a)
{
  memset(a, 0, sizeof *a);
  a->f_min = a->s_min = INFINITY;
  a->f_max = a->s_max = -INFINITY;
  sls_xsum_init(&a->f_sum);
  sls_xsum_init(&a->s_sum);
  sls_xsum_init(&a->f_dev2);
}

void sls_quality_acc_add(sls_quality_acc_t *a, const double *f_shape, const double *shape, size_t n)
{
  size_t i;
  for (i = 0; i < n; i++) {
    double f = f_shape[i];
    int b;
    if (!(f > 0.0))
      a->inverted++;
    sls_xsum_add(&a->f_sum, f);
    if (isnan(f)) {
      a->f_nan++;
      continue;
    }
    if (f < a->f_min)
      a->f_min = f;
    if (f > a->f_max)
      a->f_max = f;
    b = (int)floor(f * SLS_QUALITY_BINS);
    a->histogram[b < 0 ? 0 : b >= SLS_QUALITY_BINS ? SLS_QUALITY_BINS - 1 : b]++;
  }
  a->elements += n;
  if (!shape)
    return;
  a->with_shape += n;
  for (i = 0; i < n; i++) {
    double v = shape[i];
    sls_xsum_add(&a->s_sum, v);
    if (isnan(v)) {
      a->s_nan++;
      continue;
    }
    if (v < a->s_min)
      a->s_min = v;
    if (v > a->s_max)
      a->s_max = v;
  }
}

double sls_quality_acc_mean(const sls_quality_acc_t *a)
{
  return a->elements ? sls_xsum_value(&a->f_sum) / (double)a->elements : NAN;
}

void sls_quality_acc_add_dev(sls_quality_acc_t *a, const double *f_shape, size_t n, double mean)
{
  size_t i;
  for (i = 0; i < n; i++) {
    double d = f_shape[i] - mean;
    sls_xsum_add(&a->f_dev2, d * d);
  }
}

void sls_quality_acc_merge(sls_quality_acc_t *dst, const sls_quality_acc_t *src)
{
  int b;
  dst->elements += src->elements;
  dst->inverted += src->inverted;
  for (b = 0; b < SLS_QUALITY_BINS; b++)
    dst->histogram[b] += src->histogram[b];
  dst->f_nan += src->f_nan;
  dst->s_nan += src->s_nan;
  dst->with_shape += src->with_shape;
  dst->f_min = src->f_min < dst->f_min ? src->f_min : dst->f_min;
  dst->f_max = src->f_max > dst->f_max ? src->f_max : dst->f_max;
  dst->s_min = src->s_min < dst->s_min ? src->s_min : dst->s_min;
  dst->s_max = src->s_max > dst->s_max ? src->s_max : dst->s_max;
  sls_xsum_merge(&dst->f_sum, &src->f_sum);
  sls_xsum_merge(&dst->s_sum, &src->s_sum);
  sls_xsum_merge(&dst->f_dev2, &src->f_dev2);
}

void sls_quality_acc_finish(const sls_quality_acc_t *a, sls_quality_summary_t *out)
{
  double n = (double)a->elements, fsum, ssum;
  int b;
  memset(out, 0, sizeof *out);
  out->elements = (size_t)a->elements;
  out->inverted = (size_t)a->inverted;
  for (b = 0; b < SLS_QUALITY_BINS; b++)
    out->histogram[b] = (size_t)a->histogram[b];
  out->f_min = out->f_max = out->f_mean = out->f_std = NAN;
  out->s_min = out->s_max = out->s_mean = NAN;
  if (!a->elements)
    return;
  fsum = sls_xsum_value(&a->f_sum);
  out->f_mean = fsum / n;
  out->f_std = sqrt(sls_xsum_value(&a->f_dev2) / n);
  if (!isnan(fsum) && !a->f_nan) { /* a NaN anywhere makes the extremes NaN */
    out->f_min = a->f_min;
    out->f_max = a->f_max;
  }
  if (a->with_shape != a->elements)
    return;
  ssum = sls_xsum_value(&a->s_sum);
  out->s_mean = ssum / n;
  if (!isnan(ssum) && !a->s_nan) {
    out->s_min = a->s_min;
    out->s_max = a->s_max;
  }
}

sls_status_t sls_quality_summarize(const double *f_shape, const double *shape, size_t n, sls_quality_summary_t *out)
{
  sls_quality_acc_t a;
  if (!out || (n && !f_shape))
    return SLS_ERR_INVALID_ARGUMENT;
  sls_quality_acc_init(&a);
  sls_quality_acc_add(&a, f_shape, shape, n);
  sls_quality_acc_add_dev(&a, f_shape, n, sls_quality_acc_mean(&a));
  sls_quality_acc_finish(&a, out);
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

sls_status_t sls_quality_write_json_file(const char *path, const sls_quality_summary_t *q, sls_log_fn log,
                                         void *log_user)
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
  fprintf(f, "f_shape  min %.6f  max %.6f  mean %.6f  std %.6f\n", q->f_min, q->f_max, q->f_mean, q->f_std);
  fprintf(f, "shape    min %.6f  max %.6f  mean %.6f  (Verdict min-corner)\n", q->s_min, q->s_max, q->s_mean);
  fputs("f_shape histogram:\n", f);
  for (b = 0; b < SLS_QUALITY_BINS; b++)
    if (q->histogram[b] > peak)
      peak = q->histogram[b];
  for (b = 0; b < SLS_QUALITY_BINS; b++) {
    size_t c = q->histogram[b];
    /* bars up to 50 characters; a non-empty bin shows at least one mark */
    width = peak ? (int)((c * 50 + peak - 1) / peak) : 0;
    fprintf(f, "  [%.2f, %.2f%c %10zu |", b / 20.0, (b + 1) / 20.0, b == SLS_QUALITY_BINS - 1 ? ']' : ')', c);
    for (j = 0; j < width; j++)
      fputc('#', f);
    fputc('\n', f);
  }
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}
