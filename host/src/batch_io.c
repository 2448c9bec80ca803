/* Reader and writer of the sweepls text batch format (see batch_io.h). */
#include <sweepls/batch_io.h>
#include <sweepls/jsonl.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define MAX_TOKENS 8
#define FILE_CHUNK 65536

typedef struct reader {
  FILE *f;              /* NULL when reading memory */
  const char *data;     /* the bytes: mem, or buf when reading a stream */
  char *buf;            /* stream buffer */
  size_t cap, len, pos; /* buffer capacity, bytes held, read position */
  int eof;
  char *line; /* copy of the current line, cut into tokens */
  unsigned long long lineno;
  const char *fname;
  char *err;
  size_t errlen;
  char *tok[MAX_TOKENS];
  int ntok; /* number of tokens on the line (may exceed MAX_TOKENS) */
} reader_t;

static sls_status_t fail(reader_t *r, sls_status_t st, const char *fmt, ...)
{
  va_list ap;
  int n;
  if (r->err && r->errlen) {
    n = snprintf(r->err, r->errlen, "%s:%llu: ", r->fname, r->lineno ? r->lineno : 1ULL);
    if (n >= 0 && (size_t)n < r->errlen) {
      va_start(ap, fmt);
      vsnprintf(r->err + n, r->errlen - (size_t)n, fmt, ap);
      va_end(ap);
    }
  }
  return st;
}

/* Refill the stream buffer: keeps the unread bytes, appends up to a chunk. */
static sls_status_t refill(reader_t *r)
{
  size_t got;
  if (r->pos > 0) {
    memmove(r->buf, r->buf + r->pos, r->len - r->pos);
    r->len -= r->pos;
    r->pos = 0;
  }
  got = fread(r->buf + r->len, 1, r->cap - r->len, r->f);
  r->len += got;
  r->data = r->buf;
  if (got == 0) {
    if (ferror(r->f))
      return fail(r, SLS_ERR_IO, "read error: %s", strerror(errno));
    r->eof = 1;
  }
  return SLS_OK;
}

/* Next line into r->line, cut into tokens (comments removed).
 * *got = 0 at the end of the input. */
static sls_status_t next_raw_line(reader_t *r, int *got)
{
  const char *start, *nl;
  size_t n;
  sls_status_t st;
  *got = 0;
  for (;;) {
    nl = memchr(r->data + r->pos, '\n', r->len - r->pos);
    if (nl || r->eof)
      break;
    if (r->len - r->pos > SLS_BATCH_MAX_LINE) {
      r->lineno++;
      return fail(r, SLS_ERR_PARSE, "line longer than %d bytes", SLS_BATCH_MAX_LINE);
    }
    if ((st = refill(r)) != SLS_OK)
      return st;
  }
  if (!nl && r->pos == r->len)
    return SLS_OK;
  start = r->data + r->pos;
  n = nl ? (size_t)(nl - start) : r->len - r->pos;
  r->pos += n + (nl ? 1 : 0);
  r->lineno++;
  if (n > SLS_BATCH_MAX_LINE)
    return fail(r, SLS_ERR_PARSE, "line longer than %d bytes", SLS_BATCH_MAX_LINE);
  if (memchr(start, '\0', n))
    return fail(r, SLS_ERR_PARSE, "unexpected NUL byte (not a text batch file?)");
  memcpy(r->line, start, n);
  r->line[n] = '\0';
  *got = 1;
  return SLS_OK;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

static void tokenize(reader_t *r)
{
  char *p = r->line, *hash = strchr(p, '#');
  if (hash)
    *hash = '\0';
  r->ntok = 0;
  for (;;) {
    while (is_space(*p))
      p++;
    if (!*p)
      break;
    if (r->ntok < MAX_TOKENS)
      r->tok[r->ntok] = p;
    r->ntok++;
    while (*p && !is_space(*p))
      p++;
    if (*p)
      *p++ = '\0';
  }
}

/* Next line with at least one token. */
static sls_status_t next_line(reader_t *r, int *got)
{
  sls_status_t st;
  for (;;) {
    if ((st = next_raw_line(r, got)) != SLS_OK || !*got)
      return st;
    tokenize(r);
    if (r->ntok > 0)
      return SLS_OK;
  }
}

static int parse_number(const char *s, double *out)
{
  char *end;
  errno = 0;
  *out = strtod(s, &end);
  return end != s && *end == '\0';
}

static int is_keyword(const char *s)
{
  return !strcmp(s, "problem") || !strcmp(s, "loop") || !strcmp(s, "inner") || !strcmp(s, "user") || !strcmp(s, "end");
}

/* A decimal count in [0, SLS_BATCH_MAX_COUNT]. */
static sls_status_t parse_count(reader_t *r, const char *what, size_t *out)
{
  const char *s;
  unsigned long long v = 0;
  if (r->ntok != 2)
    return fail(r, SLS_ERR_PARSE, "expected '%s', got %d token%s", what, r->ntok, r->ntok == 1 ? "" : "s");
  s = r->tok[1];
  if (*s == '-' || *s == '+')
    return fail(r, SLS_ERR_PARSE, "expected a non-negative decimal count in '%s', got '%s'", what, s);
  for (; *s; s++) {
    if (*s < '0' || *s > '9')
      return fail(r, SLS_ERR_PARSE, "expected a decimal count in '%s', got '%s'", what, r->tok[1]);
    v = v * 10 + (unsigned long long)(*s - '0');
    if (v > SLS_BATCH_MAX_COUNT)
      return fail(r, SLS_ERR_PARSE, "count '%s' is larger than the limit %llu", r->tok[1], SLS_BATCH_MAX_COUNT);
  }
  *out = (size_t)v;
  return SLS_OK;
}

/* Read one data line of n numbers into v.  ctx says what it is for. */
static sls_status_t read_data(reader_t *r, int n, const char *fields, double *v, const char *ctx)
{
  int got, i;
  sls_status_t st = next_line(r, &got);
  if (st != SLS_OK)
    return st;
  if (!got)
    return fail(r, SLS_ERR_PARSE, "unexpected end of file: expected %s (%s)", ctx, fields);
  if (is_keyword(r->tok[0]))
    return fail(r, SLS_ERR_PARSE, "expected %s (%s), got '%s': fewer data lines than the count says", ctx, fields,
                r->tok[0]);
  if (r->ntok != n)
    return fail(r, SLS_ERR_PARSE, "expected %d numbers (%s) for %s, got %d token%s", n, fields, ctx, r->ntok,
                r->ntok == 1 ? "" : "s");
  for (i = 0; i < n; i++)
    if (!parse_number(r->tok[i], &v[i]))
      return fail(r, SLS_ERR_PARSE, "expected a number, got '%s' (%s)", r->tok[i], ctx);
  return SLS_OK;
}

static sls_status_t parse(reader_t *r, unsigned flags, sls_batch_t *b)
{
  sls_status_t st;
  int got, seen_inner, seen_user;
  char name[SLS_BATCH_MAX_NAME + 1], ctx[SLS_BATCH_MAX_NAME + 96];
  size_t k, i, nloop;
  unsigned long long start_line;
  double v[6];
  const char *ex_body = "'loop K', 'inner Q', 'user ux uy uz vx vy vz' or 'end'";

  if ((st = next_line(r, &got)) != SLS_OK)
    return st;
  if (!got)
    return fail(r, SLS_ERR_PARSE, "expected '%s %d', got an empty file", SLS_BATCH_FORMAT_MAGIC,
                SLS_BATCH_FORMAT_VERSION);
  if (strcmp(r->tok[0], SLS_BATCH_FORMAT_MAGIC) != 0)
    return fail(r, SLS_ERR_PARSE, "expected '%s %d' (the format's first line), got '%s'", SLS_BATCH_FORMAT_MAGIC,
                SLS_BATCH_FORMAT_VERSION, r->tok[0]);
  if (r->ntok != 2 || strcmp(r->tok[1], "1") != 0)
    return fail(r, SLS_ERR_PARSE, "expected '%s %d': unsupported format version '%s'", SLS_BATCH_FORMAT_MAGIC,
                SLS_BATCH_FORMAT_VERSION, r->ntok > 1 ? r->tok[1] : "");

  for (;;) {
    if ((st = next_line(r, &got)) != SLS_OK)
      return st;
    if (!got)
      return SLS_OK;
    if (strcmp(r->tok[0], "problem") != 0)
      return fail(r, SLS_ERR_PARSE, "expected 'problem NAME', got '%s'", r->tok[0]);
    if (r->ntok != 2)
      return fail(r, SLS_ERR_PARSE, "expected 'problem NAME' with NAME one token, got %d tokens", r->ntok);
    if (strlen(r->tok[1]) > SLS_BATCH_MAX_NAME)
      return fail(r, SLS_ERR_PARSE, "expected a problem name of at most %d bytes", SLS_BATCH_MAX_NAME);
    for (i = 0; r->tok[1][i]; i++)
      if ((unsigned char)r->tok[1][i] < 0x20 || r->tok[1][i] == 0x7f)
        return fail(r, SLS_ERR_PARSE, "expected a problem name without control characters");
    strcpy(name, r->tok[1]);
    if ((st = sls_batch_begin_problem(b, name)) != SLS_OK)
      return fail(r, st, "out of memory");
    start_line = r->lineno;
    seen_inner = seen_user = 0;
    nloop = 0;
    for (;;) {
      if ((st = next_line(r, &got)) != SLS_OK)
        return st;
      if (!got)
        return fail(r, SLS_ERR_PARSE, "unexpected end of file: expected %s in problem '%s' (line %llu)", ex_body, name,
                    start_line);
      if (!strcmp(r->tok[0], "loop")) {
        if ((st = parse_count(r, "loop K", &k)) != SLS_OK)
          return st;
        nloop++;
        if ((st = sls_batch_begin_loop(b)) != SLS_OK)
          return fail(r, st, "out of memory");
        for (i = 0; i < k; i++) {
          snprintf(ctx, sizeof ctx, "pair %zu of %zu of loop %zu of problem '%s'", i + 1, k, nloop, name);
          if ((st = read_data(r, 6, "sx sy sz tx ty tz", v, ctx)) != SLS_OK)
            return st;
          if ((st = sls_batch_add_pair(b, v, v + 3)) != SLS_OK)
            return fail(r, st, "out of memory");
        }
      } else if (!strcmp(r->tok[0], "inner")) {
        if (seen_inner)
          return fail(r, SLS_ERR_PARSE, "expected one 'inner Q' line in problem '%s', got a second", name);
        seen_inner = 1;
        if ((st = parse_count(r, "inner Q", &k)) != SLS_OK)
          return st;
        for (i = 0; i < k; i++) {
          snprintf(ctx, sizeof ctx, "inner point %zu of %zu of problem '%s'", i + 1, k, name);
          if ((st = read_data(r, 3, "zx zy zz", v, ctx)) != SLS_OK)
            return st;
          if ((st = sls_batch_add_inner(b, v)) != SLS_OK)
            return fail(r, st, "out of memory");
        }
      } else if (!strcmp(r->tok[0], "user")) {
        if (seen_user)
          return fail(r, SLS_ERR_PARSE, "expected one 'user' line in problem '%s', got a second", name);
        seen_user = 1;
        if (r->ntok != 7)
          return fail(r, SLS_ERR_PARSE, "expected 'user ux uy uz vx vy vz' (6 numbers), got %d", r->ntok - 1);
        for (i = 0; i < 6; i++)
          if (!parse_number(r->tok[i + 1], &v[i]))
            return fail(r, SLS_ERR_PARSE, "expected a number in 'user', got '%s'", r->tok[i + 1]);
        if ((st = sls_batch_set_user_u(b, v, v + 3)) != SLS_OK)
          return fail(r, st, "cannot store the user line");
      } else if (!strcmp(r->tok[0], "end")) {
        if (r->ntok != 1)
          return fail(r, SLS_ERR_PARSE, "expected nothing after 'end', got '%s'", r->tok[1]);
        if ((flags & SLS_BATCH_READ_REQUIRE_USER) && !seen_user)
          return fail(r, SLS_ERR_PARSE,
                      "expected a 'user ux uy uz vx vy vz' line in problem '%s' (the H-user "
                      "functional needs one in every problem)",
                      name);
        break;
      } else {
        double dummy;
        return fail(r, SLS_ERR_PARSE, "expected %s in problem '%s', got '%s'%s", ex_body, name, r->tok[0],
                    parse_number(r->tok[0], &dummy) ? ": more data lines than the count says" : "");
      }
    }
  }
}

static sls_status_t read_any(reader_t *r, unsigned flags, sls_batch_t **out)
{
  sls_batch_t *b = NULL;
  sls_status_t st;
  if (r->err && r->errlen)
    r->err[0] = '\0';
  r->line = malloc(SLS_BATCH_MAX_LINE + 1);
  if (!r->line) {
    st = fail(r, SLS_ERR_NO_MEMORY, "out of memory");
    goto cleanup;
  }
  if ((st = sls_batch_new(&b)) != SLS_OK) {
    fail(r, st, "out of memory");
    goto cleanup;
  }
  st = parse(r, flags, b);
cleanup:
  free(r->line);
  r->line = NULL;
  if (st != SLS_OK) {
    sls_batch_destroy(b);
    b = NULL;
  }
  *out = b;
  return st;
}

sls_status_t sls_batch_read_memory(const char *data, size_t len, const char *filename, unsigned flags,
                                   sls_batch_t **out, char *err, size_t errlen)
{
  reader_t r;
  if (!out || (len && !data))
    return SLS_ERR_INVALID_ARGUMENT;
  memset(&r, 0, sizeof r);
  r.data = len ? data : "";
  r.len = len;
  r.eof = 1;
  r.fname = filename ? filename : "<input>";
  r.err = err;
  r.errlen = errlen;
  return read_any(&r, flags, out);
}

sls_status_t sls_batch_read_file(FILE *f, const char *filename, unsigned flags, sls_batch_t **out, char *err,
                                 size_t errlen)
{
  reader_t r;
  sls_status_t st;
  if (!out || !f)
    return SLS_ERR_INVALID_ARGUMENT;
  memset(&r, 0, sizeof r);
  r.f = f;
  r.fname = filename ? filename : "<input>";
  r.err = err;
  r.errlen = errlen;
  r.cap = SLS_BATCH_MAX_LINE + 2 + FILE_CHUNK;
  r.buf = malloc(r.cap);
  if (!r.buf) {
    *out = NULL;
    return fail(&r, SLS_ERR_NO_MEMORY, "out of memory");
  }
  r.data = r.buf;
  st = read_any(&r, flags, out);
  free(r.buf);
  return st;
}

sls_status_t sls_batch_read_path(const char *path, unsigned flags, sls_batch_t **out, char *err, size_t errlen)
{
  FILE *f;
  sls_status_t st;
  if (!path || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!strcmp(path, "-"))
    return sls_batch_read_file(stdin, "<stdin>", flags, out, err, errlen);
  f = fopen(path, "rb");
  if (!f) {
    if (err && errlen)
      snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
    return SLS_ERR_IO;
  }
  st = sls_batch_read_file(f, path, flags, out, err, errlen);
  fclose(f);
  return st;
}

static void put_num(FILE *f, double x)
{
  char buf[SLS_JSONL_DOUBLE_BUF];
  if (isnan(x))
    fputs("nan", f);
  else if (isinf(x))
    fputs(x > 0 ? "inf" : "-inf", f);
  else {
    sls_jsonl_format_double(x, buf);
    fputs(buf, f);
  }
}

static int name_ok(const char *s)
{
  if (!s || !*s || strlen(s) > SLS_BATCH_MAX_NAME)
    return 0;
  for (; *s; s++)
    if ((unsigned char)*s <= 0x20 || *s == 0x7f || *s == '#')
      return 0;
  return 1;
}

sls_status_t sls_batch_write_file(FILE *f, const sls_batch_t *b, int with_user)
{
  sls_batch_view_t v;
  size_t p, l, i, j;
  if (!f || !b)
    return SLS_ERR_INVALID_ARGUMENT;
  v = sls_batch_view(b);
  for (p = 0; p < v.nproblems; p++)
    if (!name_ok(sls_batch_name(b, p)))
      return SLS_ERR_INVALID_ARGUMENT;
  fprintf(f, "%s %d\n", SLS_BATCH_FORMAT_MAGIC, SLS_BATCH_FORMAT_VERSION);
  for (p = 0; p < v.nproblems; p++) {
    fprintf(f, "problem %s\n", sls_batch_name(b, p));
    for (l = v.loop_ptr[p]; l < v.loop_ptr[p + 1]; l++) {
      fprintf(f, "loop %zu\n", v.pair_ptr[l + 1] - v.pair_ptr[l]);
      for (i = v.pair_ptr[l]; i < v.pair_ptr[l + 1]; i++) {
        for (j = 0; j < 6; j++) {
          if (j)
            fputs(j == 3 ? "  " : " ", f);
          put_num(f, j < 3 ? v.x[3 * i + j] : v.y[3 * i + j - 3]);
        }
        fputc('\n', f);
      }
    }
    if (v.inner_ptr[p + 1] > v.inner_ptr[p]) {
      fprintf(f, "inner %zu\n", v.inner_ptr[p + 1] - v.inner_ptr[p]);
      for (i = v.inner_ptr[p]; i < v.inner_ptr[p + 1]; i++) {
        for (j = 0; j < 3; j++) {
          if (j)
            fputc(' ', f);
          put_num(f, v.z[3 * i + j]);
        }
        fputc('\n', f);
      }
    }
    if (with_user && v.u) {
      fputs("user", f);
      for (j = 0; j < 6; j++) {
        fputc(' ', f);
        put_num(f, v.u[6 * p + j]);
      }
      fputc('\n', f);
    }
    fputs("end\n", f);
  }
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}
