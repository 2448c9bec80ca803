/* JSON Lines writer for projection results. */
#include <sweepls/jsonl.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

int sls_jsonl_format_double(double x, char *buf)
{
  int prec, n = 0;
  if (!isfinite(x)) {
    memcpy(buf, "null", 5);
    return 4;
  }
  /* %.17g always round-trips; shorter forms are tried first so that
   * 0.1 prints as 0.1, not 0.10000000000000001. */
  for (prec = 15; prec <= 17; prec++) {
    n = snprintf(buf, SLS_JSONL_DOUBLE_BUF, "%.*g", prec, x);
    if (prec == 17 || strtod(buf, NULL) == x)
      break;
  }
  /* strtod(-0) == 0 too, but "%.15g" of -0.0 already keeps the sign. */
  return n;
}

/* Length of the valid UTF-8 sequence starting at s, or 0 when invalid. */
static size_t utf8_len(const unsigned char *s)
{
  size_t n, i;
  unsigned cp;
  if (s[0] < 0x80)
    return 1;
  if (s[0] >= 0xc2 && s[0] <= 0xdf) {
    n = 2;
    cp = s[0] & 0x1fu;
  } else if (s[0] >= 0xe0 && s[0] <= 0xef) {
    n = 3;
    cp = s[0] & 0x0fu;
  } else if (s[0] >= 0xf0 && s[0] <= 0xf4) {
    n = 4;
    cp = s[0] & 0x07u;
  } else {
    return 0;
  }
  for (i = 1; i < n; i++) {
    if ((s[i] & 0xc0u) != 0x80u)
      return 0;
    cp = (cp << 6) | (s[i] & 0x3fu);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10ffff)) || (cp >= 0xd800 && cp <= 0xdfff))
    return 0;
  return n;
}

sls_status_t sls_jsonl_write_string(FILE *f, const char *s)
{
  const unsigned char *p = (const unsigned char *)(s ? s : "");
  size_t n;
  if (!f)
    return SLS_ERR_INVALID_ARGUMENT;
  fputc('"', f);
  while (*p) {
    switch (*p) {
    case '"':
      fputs("\\\"", f);
      p++;
      continue;
    case '\\':
      fputs("\\\\", f);
      p++;
      continue;
    case '\n':
      fputs("\\n", f);
      p++;
      continue;
    case '\r':
      fputs("\\r", f);
      p++;
      continue;
    case '\t':
      fputs("\\t", f);
      p++;
      continue;
    case '\b':
      fputs("\\b", f);
      p++;
      continue;
    case '\f':
      fputs("\\f", f);
      p++;
      continue;
    default: break;
    }
    if (*p < 0x20 || *p == 0x7f) {
      fprintf(f, "\\u%04x", (unsigned)*p);
      p++;
      continue;
    }
    n = utf8_len(p);
    if (n == 0) {
      fputs("\\ufffd", f);
      p++;
      continue;
    }
    fwrite(p, 1, n, f);
    p += n;
  }
  fputc('"', f);
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}

const char *sls_jsonl_status_message(sls_status_t s)
{
  switch (s) {
  case SLS_OK: return "ok";
  case SLS_TOO_FEW_POINTS: return "fewer than 3 point pairs, or a loop with fewer than 3 points";
  case SLS_BAD_VALUE: return "NaN or Inf in the problem's data";
  case SLS_DEGENERATE: return "rank of A_F is at most 1 (Table 1, case 3c): no map";
  case SLS_NO_PSEUDO_NORMAL: return "pseudo-area is zero at the loop's scale: no pseudo-normal";
  case SLS_NO_ORIENTATION: return "case 3b orientation undefined: |uX.nX| or |uY.nY| is below 1e-3";
  case SLS_SINGULAR:
    return "the normal matrix is singular (G: X planar with cY - cX in its plane or cY = cX; "
           "H-user: uX in the plane of a planar X)";
  default: return sls_status_string(s);
  }
}

static void put_double(FILE *f, double x)
{
  char buf[SLS_JSONL_DOUBLE_BUF];
  sls_jsonl_format_double(x, buf);
  fputs(buf, f);
}

static void put_vec(FILE *f, const char *key, const double *v, size_t n)
{
  size_t i;
  if (key)
    fprintf(f, ",\"%s\":", key);
  fputc('[', f);
  for (i = 0; i < n; i++) {
    if (i)
      fputc(',', f);
    put_double(f, v[i]);
  }
  fputc(']', f);
}

sls_status_t sls_jsonl_write_result(FILE *f, const char *name, const sls_result_t *r, const double *inner,
                                    size_t ninner)
{
  size_t i;
  if (!f || !r || (ninner && !inner))
    return SLS_ERR_INVALID_ARGUMENT;
  fputs("{\"problem\":", f);
  sls_jsonl_write_string(f, name);
  fputs(",\"status\":", f);
  sls_jsonl_write_string(f, sls_status_string(r->status));
  if (r->kase != SLS_CASE_NONE) {
    fputs(",\"case\":", f);
    sls_jsonl_write_string(f, sls_case_string(r->kase));
  }
  if (r->status != SLS_OK) {
    fputs(",\"message\":", f);
    sls_jsonl_write_string(f, sls_jsonl_status_message(r->status));
    fputs("}\n", f);
    return ferror(f) ? SLS_ERR_IO : SLS_OK;
  }
  fputs(",\"A\":[", f);
  for (i = 0; i < 3; i++) {
    if (i)
      fputc(',', f);
    put_vec(f, NULL, r->A + 3 * i, 3);
  }
  fputc(']', f);
  put_vec(f, "t", r->t, 3);
  put_vec(f, "cX", r->cX, 3);
  put_vec(f, "cY", r->cY, 3);
  if (r->kase == SLS_CASE_F || r->kase == SLS_CASE_G) {
    fputs(",\"uX\":null,\"uY\":null", f);
  } else {
    put_vec(f, "uX", r->uX, 3);
    put_vec(f, "uY", r->uY, 3);
  }
  put_vec(f, "sigma", r->sigma, 3);
  fputs(",\"rms\":", f);
  put_double(f, r->rms);
  fputs(",\"inner\":[", f);
  for (i = 0; i < ninner; i++) {
    if (i)
      fputc(',', f);
    put_vec(f, NULL, inner + 3 * i, 3);
  }
  fputs("]}\n", f);
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}

sls_status_t sls_jsonl_write_batch(FILE *f, const sls_batch_t *b, const sls_result_t *results, const double *mapped)
{
  sls_batch_view_t v;
  size_t p;
  sls_status_t st = SLS_OK;
  if (!f || !b || (sls_batch_nproblems(b) && !results))
    return SLS_ERR_INVALID_ARGUMENT;
  v = sls_batch_view(b);
  if (sls_batch_view_ninner(&v) && !mapped)
    return SLS_ERR_INVALID_ARGUMENT;
  for (p = 0; p < v.nproblems && st == SLS_OK; p++) {
    size_t i0 = v.inner_ptr[p], q = v.inner_ptr[p + 1] - i0;
    st = sls_jsonl_write_result(f, sls_batch_name(b, p), &results[p], q ? mapped + 3 * i0 : NULL, q);
  }
  return st;
}
