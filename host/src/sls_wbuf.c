/* The writers' output path (sls_wbuf.h): number formatting, the buffer,
 * the threaded sections. */
#define _GNU_SOURCE /* sysconf, sched_getaffinity */
#include "sls_wbuf.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

/* Every number goes through a 1 MiB buffer and the formatters below, not
 * through printf: %.17g through printf was a quarter of a 1 M-hex sweep. */

/* Powers of ten 10^p, p in [SLS_P10_MIN, SLS_P10_MAX], as long double (x87:
 * 64-bit significand).  p >= 0: correctly rounded from the exact integer;
 * p < 0: 1 / 10^-p, within 1 ulp. */
#define SLS_P10_MIN (-300)
#define SLS_P10_MAX 345

typedef struct sls_fmt_tab {
  long double p10[SLS_P10_MAX - SLS_P10_MIN + 1];
  /* the same as m * 2^b, m in [2^63, 2^64): the hot path multiplies in
   * integers */
  uint64_t m[SLS_P10_MAX - SLS_P10_MIN + 1];
  int b[SLS_P10_MAX - SLS_P10_MIN + 1];
} sls_fmt_tab_t;

static void fmt_tab_init(sls_fmt_tab_t *t)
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
size_t sls_fmt_u64(char *o, uint64_t v)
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
static uint64_t fmt_scaled(uint64_t mx, int ex, int p, const sls_fmt_tab_t *t)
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
size_t sls_fmt_double(char *o, double x, const sls_fmt_tab_t *t)
{
  static const uint64_t e16 = 10000000000000000ull, e17 = 100000000000000000ull;
  char dig[20], *s = o;
  uint64_t bits, D;
  int e2, E, nd, i, ex;
  uint64_t mx;
#if LDBL_MANT_DIG < 64 || !defined(__SIZEOF_INT128__)
  /* no 64-bit long double or 128-bit integers: the error bound above
   * does not hold */
  (void)t, (void)e16, (void)e17, (void)dig, (void)D, (void)e2, (void)E, (void)nd, (void)i, (void)ex, (void)mx,
      (void)bits;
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
    s += sls_fmt_u64(s, (uint64_t)ae);
  }
  return (size_t)(s - o);
#endif
}

#define WB_CAP ((size_t)1 << 20)

sls_status_t sls_wb_open(sls_wbuf_t *w, FILE *f)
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

void sls_wb_flush(sls_wbuf_t *w)
{
  if (w->n && fwrite(w->buf, 1, w->n, w->f) != w->n)
    w->err = 1;
  w->n = 0;
}

/* Flushes and frees; 0 when every write went through. */
int sls_wb_close(sls_wbuf_t *w)
{
  if (w->buf)
    sls_wb_flush(w);
  free(w->buf);
  free(w->tab);
  w->buf = NULL;
  w->tab = NULL;
  return !w->err;
}

char *sls_wb_room(sls_wbuf_t *w)
{
  if (w->cap - w->n < SLS_WB_LINE)
    sls_wb_flush(w);
  return w->buf + w->n;
}

void sls_wb_puts(sls_wbuf_t *w, const char *s)
{
  size_t len = strlen(s);
  if (len >= SLS_WB_LINE) {
    sls_wb_flush(w);
    if (fwrite(s, 1, len, w->f) != len)
      w->err = 1;
    return;
  }
  memcpy(sls_wb_room(w), s, len);
  w->n += len;
}

void sls_wb_printf(sls_wbuf_t *w, const char *fmt, ...)
{
  va_list ap;
  int k;
  char *o = sls_wb_room(w);
  va_start(ap, fmt);
  k = vsnprintf(o, SLS_WB_LINE, fmt, ap);
  va_end(ap);
  if (k < 0 || k >= SLS_WB_LINE)
    w->err = 1; /* only fixed headers come here; never truncated */
  else
    w->n += (size_t)k;
}

/* n values of a, "<sep>" after each: the numbers of one line. */
void sls_wb_doubles(sls_wbuf_t *w, const double *a, size_t n, const char *sep)
{
  char *o = sls_wb_room(w), *s = o;
  size_t i;
  for (i = 0; i < n; i++) {
    s += sls_fmt_double(s, a[i], w->tab);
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

#define WB_BLOCK ((size_t)16384)
#define WB_MAXTHR 8

typedef struct wb_job {
  sls_wb_line_fn fn;
  const void *ctx;
  const sls_fmt_tab_t *tab;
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

/* The cores this process may run on (an MPI rank bound to one core formats
 * alone), at most WB_MAXTHR. */
static int wb_threads(void)
{
  long n = sysconf(_SC_NPROCESSORS_ONLN);
#if defined(__linux__) && defined(CPU_COUNT)
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
    n = CPU_COUNT(&set);
#endif
  return n < 1 ? 1 : n > WB_MAXTHR ? WB_MAXTHR : (int)n;
}

void sls_wb_lines(sls_wbuf_t *w, size_t n, size_t maxlen, sls_wb_line_fn fn, const void *ctx)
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
      char *o = sls_wb_room(w);
      w->n += fn(ctx, i, o, w->tab);
    }
    return;
  }
  sls_wb_flush(w);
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
size_t sls_line_xyz(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const double *p = (const double *)ctx + 3 * i;
  char *s = o;
  s += sls_fmt_double(s, p[0], t);
  *s++ = ' ';
  s += sls_fmt_double(s, p[1], t);
  *s++ = ' ';
  s += sls_fmt_double(s, p[2], t);
  *s++ = '\n';
  return (size_t)(s - o);
}

size_t sls_line_real(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  size_t k = sls_fmt_double(o, ((const double *)ctx)[i], t);
  o[k] = '\n';
  return k + 1;
}

size_t sls_line_int(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  int v = ((const int *)ctx)[i];
  size_t k = 0;
  (void)t;
  if (v < 0)
    o[k++] = '-';
  k += sls_fmt_u64(o + k, v < 0 ? (uint64_t)(-(long long)v) : (uint64_t)v);
  o[k] = '\n';
  return k + 1;
}

size_t sls_line_tag(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  size_t tag0 = ctx ? *(const size_t *)ctx : 0;
  size_t k = sls_fmt_u64(o, (uint64_t)(tag0 + i + 1));
  (void)t;
  o[k] = '\n';
  return k + 1;
}

size_t sls_line_offset(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  size_t k = sls_fmt_u64(o, (uint64_t)(8 * (i + 1)));
  (void)ctx, (void)t;
  o[k] = '\n';
  return k + 1;
}

size_t sls_put_hex(char *o, const sls_hexline_t *c, size_t i, const size_t *h)
{
  char *s = o;
  int k;
  if (c->lead) {
    size_t len = strlen(c->lead);
    memcpy(s, c->lead, len);
    s += len;
  }
  if (c->tagged) {
    s += sls_fmt_u64(s, (uint64_t)(c->tag0 + i + 1));
    *s++ = ' ';
  }
  for (k = 0; k < 8; k++) {
    s += sls_fmt_u64(s, (uint64_t)(h[k] + c->add));
    *s++ = k < 7 ? ' ' : '\n';
  }
  return (size_t)(s - o);
}

size_t sls_line_hex(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const sls_hexline_t *c = ctx;
  (void)t;
  return sls_put_hex(o, c, i, c->hex + 8 * i);
}

size_t sls_line_tagged_real(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const sls_reals_t *c = ctx;
  char *s = o;
  s += sls_fmt_u64(s, (uint64_t)(c->tag0 + i + 1));
  *s++ = ' ';
  s += sls_fmt_double(s, c->a[i], t);
  *s++ = '\n';
  return (size_t)(s - o);
}

/* Ends a writer: the buffer, then the atomic file (renamed when ok). */
sls_status_t sls_wb_finish(sls_wbuf_t *w, sls_atomic_file_t *a, sls_status_t st, sls_log_fn log, void *user)
{
  int ok = sls_wb_close(w) && st == SLS_OK;
  sls_status_t cst = sls_atomic_close(a, ok, log, user);
  if (st != SLS_OK)
    return st;
  return cst;
}

/* The temp file and its buffer, as every writer starts (on failure nothing
 * is left behind). */
sls_status_t sls_writer_open(const char *path, sls_atomic_file_t *a, sls_wbuf_t *w, sls_log_fn log, void *user)
{
  sls_status_t st = sls_atomic_open(a, path, log, user);
  if (st != SLS_OK)
    return st;
  if ((st = sls_wb_open(w, a->f)) != SLS_OK)
    return sls_wb_finish(w, a, st, log, user);
  return SLS_OK;
}
