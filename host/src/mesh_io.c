/* Hex mesh files: .vtk (legacy ASCII), .vtu (XML ASCII), .msh (gmsh). */
#define _POSIX_C_SOURCE 200809L /* sysconf */
#include <sweepls/mesh_io.h>

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <pthread.h>
#include <unistd.h>

#include "sls_io.h"

sls_status_t sls_hexmesh_new(size_t nnodes, size_t nhex, int with_quality, sls_hexmesh_t **out)
{
  sls_hexmesh_t *m;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (nnodes > SIZE_MAX / 24 || nhex > SIZE_MAX / 64)
    return SLS_ERR_NO_MEMORY;
  m = calloc(1, sizeof *m);
  if (!m)
    return SLS_ERR_NO_MEMORY;
  m->nnodes = nnodes;
  m->nhex = nhex;
  m->nodes = calloc(3 * (nnodes ? nnodes : 1), sizeof(double));
  m->hex = calloc(8 * (nhex ? nhex : 1), sizeof(size_t));
  if (with_quality) {
    m->f_shape = calloc(nhex ? nhex : 1, sizeof(double));
    m->shape = calloc(nhex ? nhex : 1, sizeof(double));
  }
  if (!m->nodes || !m->hex || (with_quality && (!m->f_shape || !m->shape))) {
    sls_hexmesh_destroy(m);
    return SLS_ERR_NO_MEMORY;
  }
  *out = m;
  return SLS_OK;
}

void sls_hexmesh_destroy(sls_hexmesh_t *m)
{
  if (!m)
    return;
  free(m->nodes);
  free(m->hex);
  free(m->f_shape);
  free(m->shape);
  free(m);
}

static sls_status_t check_mesh(const sls_hexmesh_t *m, const char *path, sls_log_fn log, void *user)
{
  size_t i;
  if (!m || !path || (m->nnodes && !m->nodes) || (m->nhex && !m->hex))
    return SLS_ERR_INVALID_ARGUMENT;
  for (i = 0; i < 8 * m->nhex; i++)
    if (m->hex[i] >= m->nnodes) {
      sls_io_logf(log, user, SLS_LOG_ERROR, "%s: hex %zu uses node %zu of %zu; nothing written", path, i / 8,
                  m->hex[i], m->nnodes);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  return SLS_OK;
}

/* ---- writers ------------------------------------------------------- */

/* Every number goes through a 1 MiB buffer and the formatters below, not
 * through printf: %.17g through printf was a quarter of a 1 M-hex sweep. */

/* Powers of ten 10^p, p in [SLS_P10_MIN, SLS_P10_MAX], as long double (x87:
 * 64-bit significand).  p >= 0: correctly rounded from the exact integer;
 * p < 0: 1 / 10^-p, within 1 ulp. */
#define SLS_P10_MIN (-300)
#define SLS_P10_MAX 345

typedef struct fmt_tab {
  long double p10[SLS_P10_MAX - SLS_P10_MIN + 1];
  /* the same as m * 2^b, m in [2^63, 2^64): the hot path multiplies in
   * integers */
  uint64_t m[SLS_P10_MAX - SLS_P10_MIN + 1];
  int b[SLS_P10_MAX - SLS_P10_MIN + 1];
} fmt_tab_t;

static void fmt_tab_init(fmt_tab_t *t)
{
  uint32_t big[40]; /* 10^345 < 2^1147 < 2^(32*36) */
  size_t n = 1, i;
  int p;
  big[0] = 1;
  for (p = 0; p <= SLS_P10_MAX; p++) {
    /* big = 10^p: its top 64 bits, rounded to nearest (ties to even) */
    int top = 31;
    uint64_t mant, rbit, sticky = 0;
    int shift;
    while (!(big[n - 1] >> top))
      top--;
    shift = (int)(32 * (n - 1)) + top - 63; /* bits below the top 64 */
    if (shift <= 0) {
      uint64_t v = 0;
      for (i = n; i-- > 0;)
        v = (v << 32) | big[i];
      t->p10[p - SLS_P10_MIN] = (long double)v;
    } else {
      int b;
      mant = 0;
      for (b = 0; b < 64; b++) {
        int bit = shift + 63 - b;
        mant = (mant << 1) | ((big[bit / 32] >> (bit % 32)) & 1u);
      }
      rbit = (big[(shift - 1) / 32] >> ((shift - 1) % 32)) & 1u;
      for (b = 0; b < shift - 1 && !sticky; b++)
        sticky = (big[b / 32] >> (b % 32)) & 1u;
      if (rbit && (sticky || (mant & 1u))) {
        mant++;
        if (!mant) {
          mant = (uint64_t)1 << 63;
          shift++;
        }
      }
      t->p10[p - SLS_P10_MIN] = ldexpl((long double)mant, shift);
    }
    /* big *= 10 */
    {
      uint64_t carry = 0;
      for (i = 0; i < n; i++) {
        uint64_t v = (uint64_t)big[i] * 10u + carry;
        big[i] = (uint32_t)v;
        carry = v >> 32;
      }
      if (carry)
        big[n++] = (uint32_t)carry;
    }
  }
  for (p = -1; p >= SLS_P10_MIN; p--)
    t->p10[p - SLS_P10_MIN] = 1.0L / t->p10[-p - SLS_P10_MIN];
  for (p = SLS_P10_MIN; p <= SLS_P10_MAX; p++) {
    int e;
    long double f = frexpl(t->p10[p - SLS_P10_MIN], &e); /* [0.5, 1) */
    t->m[p - SLS_P10_MIN] = (uint64_t)ldexpl(f, 64);
    t->b[p - SLS_P10_MIN] = e - 64;
  }
}

static const char fmt_d2[] = "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
                             "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
                             "8081828384858687888990919293949596979899";

/* Decimal digits of v at o; returns the count. */
static size_t fmt_u64(char *o, uint64_t v)
{
  size_t n = 1;
  uint64_t t = v;
  char *e;
  while (t >= 100) {
    n += 2;
    t /= 100;
  }
  n += t >= 10;
  e = o + n;
  while (v >= 100) {
    unsigned r = (unsigned)(v % 100);
    v /= 100;
    e -= 2;
    memcpy(e, fmt_d2 + 2 * r, 2);
  }
  if (v >= 10)
    memcpy(e - 2, fmt_d2 + 2 * v, 2);
  else
    e[-1] = (char)('0' + v);
  return n;
}

/* Exactly 8 digits of v < 10^8 at o. */
static void fmt_8(char *o, uint32_t v)
{
  uint32_t a = v / 10000, b = v % 10000;
  memcpy(o, fmt_d2 + 2 * (a / 100), 2);
  memcpy(o + 2, fmt_d2 + 2 * (a % 100), 2);
  memcpy(o + 4, fmt_d2 + 2 * (b / 100), 2);
  memcpy(o + 6, fmt_d2 + 2 * (b % 100), 2);
}

/* round(mx 2^ex 10^p): the 128-bit product of mx and 10^p's 64-bit
 * significand, kept to 8 bits below the unit and rounded there. */
#if defined(__SIZEOF_INT128__)
static uint64_t fmt_scaled(uint64_t mx, int ex, int p, const fmt_tab_t *t)
{
  __extension__ typedef unsigned __int128 u128;
  u128 prod = (u128)mx * t->m[p - SLS_P10_MIN];
  int sh = -(ex + t->b[p - SLS_P10_MIN]) - 8; /* bits dropped below 1/256 */
  if (sh >= 128)
    return 0;
  /* sh < 0 only for the smallest subnormals, whose mx is then tiny */
  prod = sh >= 0 ? prod >> sh : prod << -sh;
  return (uint64_t)((prod + 128) >> 8);
}
#endif

/* x with 17 significant digits in the layout of printf's %.17g; returns
 * the length written at o (at most 25).  The digits are x * 10^p rounded
 * to an integer, with 10^p's significand to 64 bits (within 1 ulp: 1.1e-19
 * relative) and the product truncated at 1/256: within 0.52 of the last
 * digit, which is always less than half a binary ulp of x (the 17-digit
 * spacing is at most 0.9 of the smaller neighbour gap), so strtod reads
 * back exactly x.  The last digit may differ from glibc's correctly
 * rounded one. */
static size_t fmt_double(char *o, double x, const fmt_tab_t *t)
{
  static const uint64_t e16 = 10000000000000000ull, e17 = 100000000000000000ull;
  char dig[20], *s = o;
  uint64_t bits, D;
  int e2, E, nd, i, ex;
  uint64_t mx;
#if LDBL_MANT_DIG < 64 || !defined(__SIZEOF_INT128__)
  /* no 64-bit long double or 128-bit integers: the error bound above
   * does not hold */
  (void)t, (void)e16, (void)e17, (void)dig, (void)D, (void)e2, (void)E, (void)nd, (void)i, (void)ex, (void)mx, (void)bits;
  return (size_t)snprintf(o, 26, "%.17g", x);
#else
  memcpy(&bits, &x, sizeof bits);
  if (bits >> 63)
    *s++ = '-';
  if (((bits >> 52) & 0x7ff) == 0x7ff) {
    memcpy(s, (bits << 12) ? "nan" : "inf", 3);
    return (size_t)(s + 3 - o);
  }
  if (!(bits << 1)) {
    *s++ = '0';
    return (size_t)(s - o);
  }
  e2 = (int)((bits >> 52) & 0x7ff) - 1023;
  if (e2 == -1023)
    e2 = ilogb(x);
  mx = bits & (((uint64_t)1 << 52) - 1);
  if (e2 > -1023)
    mx |= (uint64_t)1 << 52;
  ex = e2 > -1023 ? e2 - 52 : -1074; /* |x| = mx 2^ex */
  /* floor(e2 log10 2) (78913 / 2^18 ~ log10 2, exact for |e2| < 1650):
   * E itself or E - 1 */
  E = e2 >= 0 ? (int)(((long)e2 * 78913) >> 18) : -(int)((-(long)e2 * 78913 + (1 << 18) - 1) >> 18);
  D = fmt_scaled(mx, ex, 16 - E, t);
  if (D >= e17) {
    E++;
    D = fmt_scaled(mx, ex, 16 - E, t);
    if (D >= e17) { /* rounded up to 10^17 */
      D = e16;
      E++;
    }
  } else if (D < e16) { /* only by rounding at the very top of a decade */
    E--;
    D = fmt_scaled(mx, ex, 16 - E, t);
    if (D >= e17) {
      D = e16;
      E++;
    }
  }
  {
    uint64_t hi = D / 100000000u; /* 9 digits */
    uint32_t h = (uint32_t)hi;
    dig[0] = (char)('0' + h / 100000000u);
    fmt_8(dig + 1, h % 100000000u);
    fmt_8(dig + 9, (uint32_t)(D - hi * 100000000u));
  }
  nd = 17;
  while (nd > 1 && dig[nd - 1] == '0')
    nd--;
  if (E >= -4 && E < 17) {
    if (E >= 0) {
      memcpy(s, dig, (size_t)E + 1);
      s += E + 1;
      if (nd > E + 1) {
        *s++ = '.';
        memcpy(s, dig + E + 1, (size_t)(nd - E - 1));
        s += nd - E - 1;
      }
    } else {
      *s++ = '0';
      *s++ = '.';
      for (i = 0; i < -E - 1; i++)
        *s++ = '0';
      memcpy(s, dig, (size_t)nd);
      s += nd;
    }
  } else {
    int ae = E < 0 ? -E : E;
    *s++ = dig[0];
    if (nd > 1) {
      *s++ = '.';
      memcpy(s, dig + 1, (size_t)nd - 1);
      s += nd - 1;
    }
    *s++ = 'e';
    *s++ = E < 0 ? '-' : '+';
    if (ae < 10)
      *s++ = '0';
    s += fmt_u64(s, (uint64_t)ae);
  }
  return (size_t)(s - o);
#endif
}

typedef struct wbuf {
  FILE *f;
  char *buf;
  size_t n, cap;
  int err;
  fmt_tab_t *tab;
} wbuf_t;

#define WB_CAP ((size_t)1 << 20)
#define WB_LINE 512 /* room every put below asks for at most */

static sls_status_t wb_open(wbuf_t *w, FILE *f)
{
  memset(w, 0, sizeof *w);
  w->f = f;
  w->cap = WB_CAP;
  w->buf = malloc(WB_CAP);
  w->tab = malloc(sizeof *w->tab);
  if (!w->buf || !w->tab) {
    free(w->buf);
    free(w->tab);
    w->buf = NULL;
    w->tab = NULL;
    return SLS_ERR_NO_MEMORY;
  }
  fmt_tab_init(w->tab);
  return SLS_OK;
}

static void wb_flush(wbuf_t *w)
{
  if (w->n && fwrite(w->buf, 1, w->n, w->f) != w->n)
    w->err = 1;
  w->n = 0;
}

/* Flushes and frees; 0 when every write went through. */
static int wb_close(wbuf_t *w)
{
  if (w->buf)
    wb_flush(w);
  free(w->buf);
  free(w->tab);
  w->buf = NULL;
  w->tab = NULL;
  return !w->err;
}

static char *wb_room(wbuf_t *w)
{
  if (w->cap - w->n < WB_LINE)
    wb_flush(w);
  return w->buf + w->n;
}

static void wb_puts(wbuf_t *w, const char *s)
{
  size_t len = strlen(s);
  if (len >= WB_LINE) {
    wb_flush(w);
    if (fwrite(s, 1, len, w->f) != len)
      w->err = 1;
    return;
  }
  memcpy(wb_room(w), s, len);
  w->n += len;
}

static void wb_printf(wbuf_t *w, const char *fmt, ...)
#if defined(__GNUC__)
  __attribute__((format(printf, 2, 3)))
#endif
  ;
static void wb_printf(wbuf_t *w, const char *fmt, ...)
{
  va_list ap;
  int k;
  char *o = wb_room(w);
  va_start(ap, fmt);
  k = vsnprintf(o, WB_LINE, fmt, ap);
  va_end(ap);
  if (k < 0 || k >= WB_LINE)
    w->err = 1; /* only fixed headers come here; never truncated */
  else
    w->n += (size_t)k;
}

/* n values of a, "<sep>" after each: the numbers of one line. */
static void wb_doubles(wbuf_t *w, const double *a, size_t n, const char *sep)
{
  char *o = wb_room(w), *s = o;
  size_t i;
  for (i = 0; i < n; i++) {
    s += fmt_double(s, a[i], w->tab);
    *s++ = i + 1 < n ? sep[0] : '\n';
  }
  w->n += (size_t)(s - o);
}

/* ---- the long sections, formatted by several threads ----------------
 * A section is n lines, line i written by fn(ctx, i, out) (at most maxlen
 * bytes).  Lines go in rounds of nthr blocks of WB_BLOCK lines: block t of
 * a round is formatted by thread t (t = 0 the caller) into its own buffer,
 * then the blocks are written in order, so the file is the same as one
 * thread's.  Where threads cannot be had, the caller formats every block. */
typedef size_t (*wb_line_fn)(const void *ctx, size_t i, char *out, const fmt_tab_t *t);

#define WB_BLOCK ((size_t)16384)
#define WB_MAXTHR 8

typedef struct wb_job {
  wb_line_fn fn;
  const void *ctx;
  const fmt_tab_t *tab;
  size_t i0, i1, len;
  char *buf;
} wb_job_t;

static void *wb_job_run(void *arg)
{
  wb_job_t *j = arg;
  size_t i;
  char *s = j->buf;
  for (i = j->i0; i < j->i1; i++)
    s += j->fn(j->ctx, i, s, j->tab);
  j->len = (size_t)(s - j->buf);
  return NULL;
}

static int wb_threads(void)
{
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n < 1 ? 1 : n > WB_MAXTHR ? WB_MAXTHR : (int)n;
}

static void wb_lines(wbuf_t *w, size_t n, size_t maxlen, wb_line_fn fn, const void *ctx)
{
  wb_job_t job[WB_MAXTHR];
  pthread_t tid[WB_MAXTHR];
  int started[WB_MAXTHR];
  int nthr = n > WB_BLOCK ? wb_threads() : 1, t;
  size_t i0;
  char *bufs = NULL;
  if (nthr > 1 && !(bufs = malloc((size_t)nthr * WB_BLOCK * maxlen)))
    nthr = 1;
  if (nthr == 1) {
    size_t i;
    for (i = 0; i < n; i++) {
      char *o = wb_room(w);
      w->n += fn(ctx, i, o, w->tab);
    }
    return;
  }
  wb_flush(w);
  for (i0 = 0; i0 < n; i0 += (size_t)nthr * WB_BLOCK) {
    for (t = 0; t < nthr; t++) {
      size_t a = i0 + (size_t)t * WB_BLOCK, b = a + WB_BLOCK;
      job[t].fn = fn;
      job[t].ctx = ctx;
      job[t].tab = w->tab;
      job[t].i0 = a < n ? a : n;
      job[t].i1 = b < n ? b : n;
      job[t].buf = bufs + (size_t)t * WB_BLOCK * maxlen;
      job[t].len = 0;
      started[t] = t > 0 && job[t].i1 > job[t].i0 && pthread_create(&tid[t], NULL, wb_job_run, &job[t]) == 0;
    }
    for (t = 0; t < nthr; t++)
      if (!started[t])
        wb_job_run(&job[t]);
    for (t = 0; t < nthr; t++) {
      if (started[t])
        pthread_join(tid[t], NULL);
      if (job[t].len && fwrite(job[t].buf, 1, job[t].len, w->f) != job[t].len)
        w->err = 1;
    }
  }
  free(bufs);
}

/* The lines of every section. */
static size_t line_xyz(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  const double *p = (const double *)ctx + 3 * i;
  char *s = o;
  s += fmt_double(s, p[0], t);
  *s++ = ' ';
  s += fmt_double(s, p[1], t);
  *s++ = ' ';
  s += fmt_double(s, p[2], t);
  *s++ = '\n';
  return (size_t)(s - o);
}

static size_t line_real(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  size_t k = fmt_double(o, ((const double *)ctx)[i], t);
  o[k] = '\n';
  return k + 1;
}

static size_t line_tag(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  size_t k = fmt_u64(o, (uint64_t)(i + 1));
  (void)ctx, (void)t;
  o[k] = '\n';
  return k + 1;
}

static size_t line_offset(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  size_t k = fmt_u64(o, (uint64_t)(8 * (i + 1)));
  (void)ctx, (void)t;
  o[k] = '\n';
  return k + 1;
}

/* The 8 indices of hex i (+ add), after lead (a fixed prefix) or after the
 * tag i + 1 (tagged). */
typedef struct hexline {
  const size_t *hex;
  size_t add;
  const char *lead;
  int tagged;
} hexline_t;

static size_t line_hex(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  const hexline_t *c = ctx;
  const size_t *h = c->hex + 8 * i;
  char *s = o;
  int k;
  (void)t;
  if (c->lead) {
    size_t len = strlen(c->lead);
    memcpy(s, c->lead, len);
    s += len;
  }
  if (c->tagged) {
    s += fmt_u64(s, (uint64_t)(i + 1));
    *s++ = ' ';
  }
  for (k = 0; k < 8; k++) {
    s += fmt_u64(s, (uint64_t)(h[k] + c->add));
    *s++ = k < 7 ? ' ' : '\n';
  }
  return (size_t)(s - o);
}

static size_t line_tagged_real(const void *ctx, size_t i, char *o, const fmt_tab_t *t)
{
  char *s = o;
  s += fmt_u64(s, (uint64_t)(i + 1));
  *s++ = ' ';
  s += fmt_double(s, ((const double *)ctx)[i], t);
  *s++ = '\n';
  return (size_t)(s - o);
}

/* longest lines: 3 doubles (3 x 25 + 3); a hex: lead + tag + 8 x 20 + 9 */
#define WB_LINE_XYZ 80
#define WB_LINE_HEX 220
#define WB_LINE_ONE 48

/* Ends a writer: the buffer, then the atomic file (renamed when ok). */
static sls_status_t wb_finish(wbuf_t *w, sls_atomic_file_t *a, sls_status_t st, sls_log_fn log, void *user)
{
  int ok = wb_close(w) && st == SLS_OK;
  sls_status_t cst = sls_atomic_close(a, ok, log, user);
  if (st != SLS_OK)
    return st;
  return cst;
}

static void vtk_scalars(wbuf_t *w, const char *name, const double *a, size_t n)
{
  wb_printf(w, "SCALARS %s double 1\nLOOKUP_TABLE default\n", name);
  wb_lines(w, n, WB_LINE_ONE, line_real, a);
}

/* The temp file and its buffer, as every writer starts (on failure nothing
 * is left behind). */
static sls_status_t writer_open(const char *path, sls_atomic_file_t *a, wbuf_t *w, sls_log_fn log, void *user)
{
  sls_status_t st = sls_atomic_open(a, path, log, user);
  if (st != SLS_OK)
    return st;
  if ((st = wb_open(w, a->f)) != SLS_OK)
    return wb_finish(w, a, st, log, user);
  return SLS_OK;
}

sls_status_t sls_hexmesh_write_vtk(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  if ((st = writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  wb_puts(&w, "# vtk DataFile Version 4.2\nsweepls hexahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  wb_printf(&w, "POINTS %zu double\n", m->nnodes);
  wb_lines(&w, m->nnodes, WB_LINE_XYZ, line_xyz, m->nodes);
  wb_printf(&w, "CELLS %zu %zu\n", m->nhex, 9 * m->nhex);
  {
    hexline_t hl = {m->hex, 0, "8 ", 0};
    wb_lines(&w, m->nhex, WB_LINE_HEX, line_hex, &hl);
  }
  wb_printf(&w, "CELL_TYPES %zu\n", m->nhex);
  for (i = 0; i < m->nhex; i++)
    wb_puts(&w, "12\n");
  if (m->f_shape || m->shape) {
    wb_printf(&w, "CELL_DATA %zu\n", m->nhex);
    if (m->f_shape)
      vtk_scalars(&w, "f_shape", m->f_shape, m->nhex);
    if (m->shape)
      vtk_scalars(&w, "shape", m->shape, m->nhex);
  }
  return wb_finish(&w, &a, SLS_OK, log, log_user);
}

static void vtu_array(wbuf_t *w, const char *name, const double *a, size_t n)
{
  wb_printf(w, "        <DataArray type=\"Float64\" Name=\"%s\" format=\"ascii\">\n", name);
  wb_lines(w, n, WB_LINE_ONE, line_real, a);
  wb_puts(w, "        </DataArray>\n");
}

sls_status_t sls_hexmesh_write_vtu(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  if ((st = writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  wb_puts(&w, "<?xml version=\"1.0\"?>\n"
              "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
              "  <UnstructuredGrid>\n");
  wb_printf(&w, "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", m->nnodes, m->nhex);
  wb_puts(&w, "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  wb_lines(&w, m->nnodes, WB_LINE_XYZ, line_xyz, m->nodes);
  wb_puts(&w, "        </DataArray>\n      </Points>\n      <Cells>\n"
              "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  {
    hexline_t hl = {m->hex, 0, NULL, 0};
    wb_lines(&w, m->nhex, WB_LINE_HEX, line_hex, &hl);
  }
  wb_puts(&w, "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  wb_lines(&w, m->nhex, WB_LINE_ONE, line_offset, NULL);
  wb_puts(&w, "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  for (i = 0; i < m->nhex; i++)
    wb_puts(&w, "12\n");
  wb_puts(&w, "        </DataArray>\n      </Cells>\n");
  if (m->f_shape || m->shape) {
    wb_printf(&w, "      <CellData Scalars=\"%s\">\n", m->f_shape ? "f_shape" : "shape");
    if (m->f_shape)
      vtu_array(&w, "f_shape", m->f_shape, m->nhex);
    if (m->shape)
      vtu_array(&w, "shape", m->shape, m->nhex);
    wb_puts(&w, "      </CellData>\n");
  }
  wb_puts(&w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
  return wb_finish(&w, &a, SLS_OK, log, log_user);
}

static void msh_data(wbuf_t *w, const char *name, const double *a, size_t n)
{
  wb_printf(w, "$ElementData\n1\n\"%s\"\n1\n0\n3\n0\n1\n%zu\n", name, n);
  wb_lines(w, n, WB_LINE_ONE, line_tagged_real, a);
  wb_puts(w, "$EndElementData\n");
}

sls_status_t sls_hexmesh_write_msh(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  for (i = 0; i < 3 * m->nnodes; i++) {
    if (i < 3 || m->nodes[i] < lo[i % 3])
      lo[i % 3] = m->nodes[i];
    if (i < 3 || m->nodes[i] > hi[i % 3])
      hi[i % 3] = m->nodes[i];
  }
  if ((st = writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  wb_puts(&w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n1 ");
  {
    double box[6] = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
    wb_doubles(&w, box, 6, " ");
    w.n--; /* the line goes on */
  }
  wb_puts(&w, " 0 0\n$EndEntities\n");
  wb_printf(&w, "$Nodes\n1 %zu %zu %zu\n3 1 0 %zu\n", m->nnodes, m->nnodes ? (size_t)1 : (size_t)0, m->nnodes,
            m->nnodes);
  wb_lines(&w, m->nnodes, WB_LINE_ONE, line_tag, NULL);
  wb_lines(&w, m->nnodes, WB_LINE_XYZ, line_xyz, m->nodes);
  wb_puts(&w, "$EndNodes\n");
  wb_printf(&w, "$Elements\n1 %zu %zu %zu\n3 1 5 %zu\n", m->nhex, m->nhex ? (size_t)1 : (size_t)0, m->nhex,
            m->nhex);
  {
    hexline_t hl = {m->hex, 1, NULL, 1};
    wb_lines(&w, m->nhex, WB_LINE_HEX, line_hex, &hl);
  }
  wb_puts(&w, "$EndElements\n");
  if (m->f_shape)
    msh_data(&w, "f_shape", m->f_shape, m->nhex);
  if (m->shape)
    msh_data(&w, "shape", m->shape, m->nhex);
  return wb_finish(&w, &a, SLS_OK, log, log_user);
}

sls_status_t sls_hexmesh_write(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  char ext[16];
  if (!path)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_path_ext(path, ext, sizeof ext);
  if (!strcmp(ext, ".vtk"))
    return sls_hexmesh_write_vtk(path, m, log, log_user);
  if (!strcmp(ext, ".vtu"))
    return sls_hexmesh_write_vtu(path, m, log, log_user);
  if (!strcmp(ext, ".msh"))
    return sls_hexmesh_write_msh(path, m, log, log_user);
  sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: unknown mesh format '%s' (use .vtk, .vtu or .msh)", path, ext);
  return SLS_ERR_UNSUPPORTED;
}

/* ---- readers ------------------------------------------------------- */

typedef struct mreader {
  sls_reader_t r;
  sls_log_fn log;
  void *user;
  /* growing result */
  double *nodes;
  size_t nn, cap_n;
  size_t *hex;
  size_t nh, cap_h;
  size_t *hex_line; /* line of each hex (msh: to report unknown node tags) */
  size_t cap_hl;
  size_t skipped;   /* cells that are not hexes */
} mreader_t;

#define RERR(R, ...)                                                                                \
  do {                                                                                              \
    char m_[768];                                                                                   \
    snprintf(m_, sizeof m_, __VA_ARGS__);                                                           \
    sls_io_logf((R)->log, (R)->user, SLS_LOG_ERROR, "%s:%zu: %s", (R)->r.name, (R)->r.line, m_);    \
  } while (0)

static sls_status_t tok_size(mreader_t *m, const char *what, size_t *out)
{
  char *t = sls_reader_token(&m->r);
  if (!t) {
    RERR(m, "end of file where %s was expected", what);
    return SLS_ERR_PARSE;
  }
  if (!sls_parse_size(t, out)) {
    RERR(m, "'%s' is not a valid %s", t, what);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

static sls_status_t tok_double(mreader_t *m, const char *what, double *out)
{
  char *t = sls_reader_token(&m->r);
  if (!t) {
    RERR(m, "end of file where %s was expected", what);
    return SLS_ERR_PARSE;
  }
  if (!sls_parse_double(t, out) || !isfinite(*out)) {
    RERR(m, "'%s' is not a valid %s", t, what);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

static sls_status_t add_node(mreader_t *m, const double p[3])
{
  if (sls_grow((void **)&m->nodes, &m->cap_n, 3 * (m->nn + 1), sizeof(double)))
    return SLS_ERR_NO_MEMORY;
  memcpy(m->nodes + 3 * m->nn, p, 3 * sizeof(double));
  m->nn++;
  return SLS_OK;
}

static sls_status_t add_hex(mreader_t *m, const size_t h[8])
{
  if (sls_grow((void **)&m->hex, &m->cap_h, 8 * (m->nh + 1), sizeof(size_t)) ||
      sls_grow((void **)&m->hex_line, &m->cap_hl, m->nh + 1, sizeof(size_t)))
    return SLS_ERR_NO_MEMORY;
  memcpy(m->hex + 8 * m->nh, h, 8 * sizeof(size_t));
  m->hex_line[m->nh] = m->r.line;
  m->nh++;
  return SLS_OK;
}

static sls_status_t finish(mreader_t *m, sls_hexmesh_t **out)
{
  sls_hexmesh_t *h = calloc(1, sizeof *h);
  if (!h)
    return SLS_ERR_NO_MEMORY;
  h->nnodes = m->nn;
  h->nhex = m->nh;
  h->nodes = m->nodes ? m->nodes : calloc(3, sizeof(double));
  h->hex = m->hex ? m->hex : calloc(8, sizeof(size_t));
  m->nodes = NULL;
  m->hex = NULL;
  if (!h->nodes || !h->hex) {
    sls_hexmesh_destroy(h);
    return SLS_ERR_NO_MEMORY;
  }
  if (m->skipped)
    sls_io_logf(m->log, m->user, SLS_LOG_INFO, "%s: skipped %zu cells that are not hexahedra", m->r.name,
                m->skipped);
  *out = h;
  return SLS_OK;
}

static void mreader_free(mreader_t *m)
{
  sls_reader_free(&m->r);
  free(m->nodes);
  free(m->hex);
  free(m->hex_line);
}

static int tok_is(const char *t, const char *k) { return t && !strcmp(t, k); }

/* Skip a legacy VTK FIELD block: "FIELD name n", then n arrays
 * "name ncomp ntuples type" with ncomp*ntuples values. */
static sls_status_t vtk_skip_field(mreader_t *m)
{
  size_t n, i, nc, nt, k;
  sls_status_t st;
  if (!sls_reader_token(&m->r))
    return SLS_ERR_PARSE;
  if ((st = tok_size(m, "FIELD array count", &n)) != SLS_OK)
    return st;
  for (i = 0; i < n; i++) {
    if (!sls_reader_token(&m->r)) {
      RERR(m, "end of file inside FIELD");
      return SLS_ERR_PARSE;
    }
    if ((st = tok_size(m, "component count", &nc)) != SLS_OK || (st = tok_size(m, "tuple count", &nt)) != SLS_OK)
      return st;
    if (!sls_reader_token(&m->r)) {
      RERR(m, "end of file inside FIELD");
      return SLS_ERR_PARSE;
    }
    for (k = 0; k < nc * nt; k++)
      if (!sls_reader_token(&m->r)) {
        RERR(m, "end of file inside FIELD");
        return SLS_ERR_PARSE;
      }
  }
  return SLS_OK;
}

sls_status_t sls_hexmesh_read_vtk_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out)
{
  sls_status_t st = SLS_OK;
  mreader_t m;
  size_t *off = NULL, *conn = NULL, noff = 0, cap_off = 0, nconn = 0, cap_conn = 0, ncells = 0, i, k;
  int have_points = 0, have_cells = 0, have_types = 0;
  char *t, *pending = NULL; /* a keyword read ahead (after an empty CELLS block) */

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  memset(&m, 0, sizeof m);
  if (!path)
    path = "<input>";
  sls_reader_init(&m.r, f, path);
  m.log = log;
  m.user = log_user;
  if (!sls_reader_line(&m.r) || strncmp(m.r.buf, "# vtk DataFile Version", 22) != 0) {
    RERR(&m, "not a legacy VTK file (no '# vtk DataFile Version' header)");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  if (!sls_reader_line(&m.r)) { /* title */
    RERR(&m, "end of file after the header");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  sls_reader_skip_line(&m.r);
  t = sls_reader_token(&m.r);
  if (!tok_is(t, "ASCII")) {
    RERR(&m, "only ASCII legacy VTK is read (found '%s')", t ? t : "end of file");
    st = t ? SLS_ERR_UNSUPPORTED : SLS_ERR_PARSE;
    goto cleanup;
  }
  t = sls_reader_token(&m.r);
  if (!tok_is(t, "DATASET") || !tok_is(sls_reader_token(&m.r), "UNSTRUCTURED_GRID")) {
    RERR(&m, "expected 'DATASET UNSTRUCTURED_GRID'");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  while (!(have_points && have_cells && have_types) &&
         (t = pending ? pending : sls_reader_token(&m.r)) != NULL) {
    pending = NULL;
    if (tok_is(t, "POINTS")) {
      size_t n;
      if ((st = tok_size(&m, "point count", &n)) != SLS_OK)
        goto cleanup;
      sls_reader_token(&m.r); /* data type: read as double whatever it is */
      for (i = 0; i < n; i++) {
        double p[3];
        for (k = 0; k < 3; k++)
          if ((st = tok_double(&m, "point coordinate", &p[k])) != SLS_OK)
            goto cleanup;
        if ((st = add_node(&m, p)) != SLS_OK)
          goto cleanup;
      }
      have_points = 1;
    } else if (tok_is(t, "CELLS")) {
      size_t a, b;
      if ((st = tok_size(&m, "cell count", &a)) != SLS_OK || (st = tok_size(&m, "cell size", &b)) != SLS_OK)
        goto cleanup;
      t = sls_reader_token(&m.r);
      if (tok_is(t, "OFFSETS")) { /* VTK 5.x: a offsets, then b connectivity entries */
        sls_reader_token(&m.r);    /* type */
        for (i = 0; i < a; i++) {
          if (sls_grow((void **)&off, &cap_off, i + 1, sizeof *off)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          if ((st = tok_size(&m, "offset", &off[i])) != SLS_OK)
            goto cleanup;
          if (i > 0 && off[i] < off[i - 1]) {
            RERR(&m, "offsets decrease");
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
        }
        noff = a;
        t = sls_reader_token(&m.r);
        if (!tok_is(t, "CONNECTIVITY")) {
          RERR(&m, "expected CONNECTIVITY after the offsets, got '%s'", t ? t : "end of file");
          st = SLS_ERR_PARSE;
          goto cleanup;
        }
        sls_reader_token(&m.r);
        for (i = 0; i < b; i++) {
          if (sls_grow((void **)&conn, &cap_conn, i + 1, sizeof *conn)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          if ((st = tok_size(&m, "point index", &conn[i])) != SLS_OK)
            goto cleanup;
        }
        nconn = b;
        if (noff == 0 || off[0] != 0 || off[noff - 1] != nconn) {
          RERR(&m, "offsets do not match the connectivity (%zu entries)", nconn);
          st = SLS_ERR_PARSE;
          goto cleanup;
        }
        ncells = noff - 1;
      } else { /* classic: a cells, "k i1 .. ik" each, the first token already read */
        if (a == 0)
          pending = t;
        for (i = 0; i < a; i++) {
          size_t kk;
          if (i > 0)
            t = sls_reader_token(&m.r);
          if (!t || !sls_parse_size(t, &kk)) {
            RERR(&m, "cell %zu: expected a point count, got '%s'", i, t ? t : "end of file");
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
          if (sls_grow((void **)&off, &cap_off, i + 2, sizeof *off)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          off[i] = nconn;
          for (k = 0; k < kk; k++) { /* grown per index read, never from the count */
            if (sls_grow((void **)&conn, &cap_conn, nconn + 1, sizeof *conn)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            if ((st = tok_size(&m, "point index", &conn[nconn++])) != SLS_OK)
              goto cleanup;
          }
        }
        if (sls_grow((void **)&off, &cap_off, a + 1, sizeof *off)) {
          st = SLS_ERR_NO_MEMORY;
          goto cleanup;
        }
        off[a] = nconn;
        noff = a + 1;
        ncells = a;
      }
      have_cells = 1;
    } else if (tok_is(t, "CELL_TYPES")) {
      size_t n;
      if (!have_cells || !have_points) {
        RERR(&m, "CELL_TYPES before POINTS and CELLS");
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      if ((st = tok_size(&m, "cell count", &n)) != SLS_OK)
        goto cleanup;
      if (n != ncells) {
        RERR(&m, "CELL_TYPES has %zu cells, CELLS %zu", n, ncells);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      for (i = 0; i < n; i++) {
        size_t type, h[8], len = off[i + 1] - off[i];
        if ((st = tok_size(&m, "cell type", &type)) != SLS_OK)
          goto cleanup;
        if ((type != 12 && type != 11) || len != 8) {
          m.skipped++;
          continue;
        }
        for (k = 0; k < 8; k++) {
          h[k] = conn[off[i] + k];
          if (h[k] >= m.nn) {
            RERR(&m, "cell %zu uses point %zu, but there are %zu points", i, h[k], m.nn);
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
        }
        if (type == 11) { /* voxel: swap to hexahedron order */
          size_t s;
          s = h[2], h[2] = h[3], h[3] = s;
          s = h[6], h[6] = h[7], h[7] = s;
        }
        if ((st = add_hex(&m, h)) != SLS_OK)
          goto cleanup;
      }
      have_types = 1;
    } else if (tok_is(t, "FIELD")) {
      if ((st = vtk_skip_field(&m)) != SLS_OK)
        goto cleanup;
    } else if (tok_is(t, "METADATA")) { /* runs to the next blank line */
      sls_reader_skip_line(&m.r);
      while (sls_reader_line(&m.r)) {
        char *s = m.r.buf;
        while (*s == ' ' || *s == '\t')
          s++;
        if (!*s)
          break;
      }
      sls_reader_skip_line(&m.r);
    } else if (tok_is(t, "POINT_DATA") || tok_is(t, "CELL_DATA")) {
      if (!have_cells || !have_points) {
        RERR(&m, "%s before POINTS and CELLS", t);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      break; /* attributes are not read */
    } else {
      RERR(&m, "unexpected '%s' in an unstructured grid", t);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  }
  if (m.r.oom) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if (!have_points || !have_cells || !have_types) {
    RERR(&m, "end of file: missing %s", !have_points ? "POINTS" : !have_cells ? "CELLS" : "CELL_TYPES");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  st = finish(&m, out);
cleanup:
  free(off);
  free(conn);
  mreader_free(&m);
  return st;
}

typedef sls_status_t (*stream_reader_fn)(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out);

/* Opens path and hands it to a stream reader (the readers' one file front end). */
static sls_status_t read_path(const char *path, stream_reader_fn rd, sls_log_fn log, void *log_user,
                              sls_hexmesh_t **out)
{
  sls_status_t st;
  FILE *f;
  if (!path || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  f = fopen(path, "rb");
  if (!f) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  st = rd(f, path, log, log_user, out);
  fclose(f);
  return st;
}

sls_status_t sls_hexmesh_read_vtk(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  return read_path(path, sls_hexmesh_read_vtk_stream, log, log_user, out);
}

typedef struct tagidx {
  long long tag;
  size_t idx;
} tagidx_t;

static int cmp_tag(const void *a, const void *b)
{
  long long x = ((const tagidx_t *)a)->tag, y = ((const tagidx_t *)b)->tag;
  return x < y ? -1 : x > y;
}

/* Skip a $Section up to its $EndSection. */
static sls_status_t msh_skip_section(mreader_t *m, const char *name)
{
  char end[128];
  char *t;
  size_t start = m->r.line;
  snprintf(end, sizeof end, "$End%s", name + 1);
  while ((t = sls_reader_token(&m->r)) != NULL)
    if (!strcmp(t, end))
      return SLS_OK;
  /* name points into the reader's line buffer, which later lines reuse:
   * the message names the section through end[] instead. */
  RERR(m, "end of file: section $%s (line %zu) has no %s", end + 4, start, end);
  return SLS_ERR_PARSE;
}

static sls_status_t msh_expect(mreader_t *m, const char *what)
{
  char *t = sls_reader_token(&m->r);
  if (!tok_is(t, what)) {
    RERR(m, "expected %s, got '%s'", what, t ? t : "end of file");
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

sls_status_t sls_hexmesh_read_msh_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out)
{
  sls_status_t st = SLS_OK;
  mreader_t m;
  tagidx_t *tags = NULL;
  size_t ntags = 0, cap_tags = 0, i, k, j;
  long long *etags = NULL; /* node tags of hexes, resolved at the end */
  size_t cap_et = 0, net = 0;
  int v4 = 0, have_nodes = 0, have_elems = 0;
  double version = 0;
  char *t;

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  memset(&m, 0, sizeof m);
  if (!path)
    path = "<input>";
  sls_reader_init(&m.r, f, path);
  m.log = log;
  m.user = log_user;
  if ((st = msh_expect(&m, "$MeshFormat")) != SLS_OK)
    goto cleanup;
  {
    size_t ft;
    if ((st = tok_double(&m, "format version", &version)) != SLS_OK || (st = tok_size(&m, "file type", &ft)) != SLS_OK)
      goto cleanup;
    if (ft != 0) {
      RERR(&m, "binary .msh files are not read");
      st = SLS_ERR_UNSUPPORTED;
      goto cleanup;
    }
    if (!(version >= 2.0 && version < 3.0) && !(version >= 4.1 && version < 5.0)) {
      RERR(&m, "gmsh format %g is not read (4.1 and 2.2 are)", version);
      st = SLS_ERR_UNSUPPORTED;
      goto cleanup;
    }
    v4 = version >= 4.0;
    sls_reader_skip_line(&m.r);
    if ((st = msh_expect(&m, "$EndMeshFormat")) != SLS_OK)
      goto cleanup;
  }
  while ((t = sls_reader_token(&m.r)) != NULL) {
    if (tok_is(t, "$Nodes")) {
      size_t nblocks = 1, nb, n;
      if (v4) {
        size_t dummy;
        if ((st = tok_size(&m, "entity block count", &nblocks)) != SLS_OK ||
            (st = tok_size(&m, "node count", &dummy)) != SLS_OK)
          goto cleanup;
        sls_reader_skip_line(&m.r); /* min and max tags */
      }
      for (nb = 0; nb < nblocks; nb++) {
        size_t param = 0, start;
        if (v4) {
          size_t dim, etag;
          if ((st = tok_size(&m, "entity dimension", &dim)) != SLS_OK ||
              (st = tok_size(&m, "entity tag", &etag)) != SLS_OK ||
              (st = tok_size(&m, "parametric flag", &param)) != SLS_OK ||
              (st = tok_size(&m, "node count", &n)) != SLS_OK)
            goto cleanup;
          start = ntags;
          for (i = 0; i < n; i++) {
            long long tg;
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &tg)) {
              RERR(&m, "expected a node tag, got '%s'", t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
            if (sls_grow((void **)&tags, &cap_tags, ntags + 1, sizeof *tags)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            tags[ntags].tag = tg;
            tags[ntags].idx = m.nn + (ntags - start);
            ntags++;
          }
          for (i = 0; i < n; i++) {
            double p[3];
            for (k = 0; k < 3; k++)
              if ((st = tok_double(&m, "node coordinate", &p[k])) != SLS_OK)
                goto cleanup;
            sls_reader_skip_line(&m.r); /* parametric coordinates, if any */
            if ((st = add_node(&m, p)) != SLS_OK)
              goto cleanup;
          }
        } else {
          if ((st = tok_size(&m, "node count", &n)) != SLS_OK)
            goto cleanup;
          for (i = 0; i < n; i++) {
            long long tg;
            double p[3];
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &tg)) {
              RERR(&m, "expected a node tag, got '%s'", t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
            for (k = 0; k < 3; k++)
              if ((st = tok_double(&m, "node coordinate", &p[k])) != SLS_OK)
                goto cleanup;
            if (sls_grow((void **)&tags, &cap_tags, ntags + 1, sizeof *tags)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            tags[ntags].tag = tg;
            tags[ntags].idx = m.nn;
            ntags++;
            if ((st = add_node(&m, p)) != SLS_OK)
              goto cleanup;
          }
        }
      }
      if ((st = msh_expect(&m, "$EndNodes")) != SLS_OK)
        goto cleanup;
      have_nodes = 1;
    } else if (tok_is(t, "$Elements")) {
      size_t nblocks = 1, nb, n, type = 0;
      if (v4) {
        size_t dummy;
        if ((st = tok_size(&m, "entity block count", &nblocks)) != SLS_OK ||
            (st = tok_size(&m, "element count", &dummy)) != SLS_OK)
          goto cleanup;
        sls_reader_skip_line(&m.r);
      }
      for (nb = 0; nb < nblocks; nb++) {
        if (v4) {
          size_t dim, etag;
          if ((st = tok_size(&m, "entity dimension", &dim)) != SLS_OK ||
              (st = tok_size(&m, "entity tag", &etag)) != SLS_OK ||
              (st = tok_size(&m, "element type", &type)) != SLS_OK ||
              (st = tok_size(&m, "element count", &n)) != SLS_OK)
            goto cleanup;
        } else if ((st = tok_size(&m, "element count", &n)) != SLS_OK)
          goto cleanup;
        for (i = 0; i < n; i++) {
          size_t h[8] = {0}, etag;
          if ((st = tok_size(&m, "element tag", &etag)) != SLS_OK)
            goto cleanup;
          if (!v4) {
            size_t nt;
            if ((st = tok_size(&m, "element type", &type)) != SLS_OK || (st = tok_size(&m, "tag count", &nt)) != SLS_OK)
              goto cleanup;
            if (type == 5)
              for (k = 0; k < nt; k++)
                if (!sls_reader_token(&m.r)) {
                  RERR(&m, "end of file in an element");
                  st = SLS_ERR_PARSE;
                  goto cleanup;
                }
          }
          if (type != 5) {
            m.skipped++;
            sls_reader_skip_line(&m.r);
            continue;
          }
          if (sls_grow((void **)&etags, &cap_et, net + 8, sizeof *etags)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          for (k = 0; k < 8; k++) {
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &etags[net + k])) {
              RERR(&m, "element %zu: expected a node tag, got '%s'", etag, t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
          }
          net += 8;
          if ((st = add_hex(&m, h)) != SLS_OK)
            goto cleanup;
          sls_reader_skip_line(&m.r);
        }
      }
      if ((st = msh_expect(&m, "$EndElements")) != SLS_OK)
        goto cleanup;
      have_elems = 1;
    } else if (t[0] == '$') {
      if ((st = msh_skip_section(&m, t)) != SLS_OK)
        goto cleanup;
    } else {
      RERR(&m, "unexpected '%s' between sections", t);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  }
  if (m.r.oom) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if (!have_nodes || !have_elems) {
    RERR(&m, "end of file: no %s section", have_nodes ? "$Elements" : "$Nodes");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  /* node tags -> indices */
  if (ntags)
    qsort(tags, ntags, sizeof *tags, cmp_tag);
  for (i = 1; i < ntags; i++)
    if (tags[i].tag == tags[i - 1].tag) {
      sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: node tag %lld appears twice", path, tags[i].tag);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  for (j = 0; j < m.nh; j++)
    for (k = 0; k < 8; k++) {
      tagidx_t key, *hit;
      key.tag = etags[8 * j + k];
      key.idx = 0;
      hit = ntags ? bsearch(&key, tags, ntags, sizeof *tags, cmp_tag) : NULL;
      if (!hit) {
        sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s:%zu: element uses node tag %lld, which no node has", path,
                    m.hex_line[j], key.tag);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      m.hex[8 * j + k] = hit->idx;
    }
  st = finish(&m, out);
cleanup:
  free(tags);
  free(etags);
  mreader_free(&m);
  return st;
}

sls_status_t sls_hexmesh_read_msh(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  return read_path(path, sls_hexmesh_read_msh_stream, log, log_user, out);
}

sls_status_t sls_hexmesh_read(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  char ext[16];
  if (!path)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_path_ext(path, ext, sizeof ext);
  if (!strcmp(ext, ".vtk"))
    return sls_hexmesh_read_vtk(path, log, log_user, out);
  if (!strcmp(ext, ".msh"))
    return sls_hexmesh_read_msh(path, log, log_user, out);
  sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: unknown mesh format '%s' (read: .vtk, .msh)", path, ext);
  return SLS_ERR_UNSUPPORTED;
}
