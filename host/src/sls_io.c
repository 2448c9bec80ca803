/* Internal I/O helpers: logging, line reader / tokenizer, atomic files. */
#include "sls_io.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void sls_io_logf(sls_log_fn log, void *user, sls_log_level_t level, const char *fmt, ...)
{
  char msg[1024];
  va_list ap;
  if (!log)
    return;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  log(user, level, msg);
}

void sls_reader_init(sls_reader_t *r, FILE *f, const char *name)
{
  memset(r, 0, sizeof *r);
  r->f = f;
  r->name = name ? name : "<stream>";
}

void sls_reader_free(sls_reader_t *r)
{
  free(r->buf);
  r->buf = NULL;
  r->cap = 0;
  r->pos = NULL;
}

int sls_reader_line(sls_reader_t *r)
{
  size_t len = 0;
  int c;
  if (r->eof)
    return 0;
  if (!r->buf) {
    r->cap = 256;
    r->buf = malloc(r->cap);
    if (!r->buf) {
      r->oom = 1;
      r->eof = 1;
      return 0;
    }
  }
  c = getc(r->f);
  if (c == EOF) {
    r->eof = 1;
    r->buf[0] = '\0';
    r->pos = r->buf;
    return 0;
  }
  while (c != EOF && c != '\n') {
    if (len + 2 > r->cap) {
      char *nb;
      if (r->cap > (SIZE_MAX / 2)) {
        r->oom = 1;
        r->eof = 1;
        return 0;
      }
      nb = realloc(r->buf, r->cap * 2);
      if (!nb) {
        r->oom = 1;
        r->eof = 1;
        return 0;
      }
      r->buf = nb;
      r->cap *= 2;
    }
    r->buf[len++] = (char)c;
    c = getc(r->f);
  }
  if (len > 0 && r->buf[len - 1] == '\r')
    len--;
  r->buf[len] = '\0';
  r->line++;
  r->pos = r->buf;
  return 1;
}

int sls_reader_content_line(sls_reader_t *r, int hash_comments, char **text)
{
  while (sls_reader_line(r)) {
    char *s = r->buf, *e;
    if (hash_comments) {
      char *h = strchr(s, '#');
      if (h)
        *h = '\0';
    }
    while (*s && isspace((unsigned char)*s))
      s++;
    if (!*s)
      continue;
    e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
      *--e = '\0';
    *text = s;
    r->pos = s + strlen(s);
    return 1;
  }
  return 0;
}

char *sls_reader_token(sls_reader_t *r)
{
  for (;;) {
    char *s = r->pos, *t;
    if (s) {
      while (*s && isspace((unsigned char)*s))
        s++;
      if (*s) {
        t = s;
        while (*s && !isspace((unsigned char)*s))
          s++;
        if (*s)
          *s++ = '\0';
        r->pos = s;
        return t;
      }
    }
    if (!sls_reader_line(r))
      return NULL;
  }
}

void sls_reader_skip_line(sls_reader_t *r)
{
  if (r->buf)
    r->pos = r->buf + strlen(r->buf);
}

int sls_parse_double(const char *s, double *out)
{
  char *end;
  double v;
  if (!s || !*s)
    return 0;
  errno = 0;
  v = strtod(s, &end);
  if (end == s || *end)
    return 0;
  *out = v;
  return 1;
}

int sls_parse_long(const char *s, long long *out)
{
  char *end;
  long long v;
  if (!s || !*s)
    return 0;
  errno = 0;
  v = strtoll(s, &end, 10);
  if (end == s || *end || errno == ERANGE)
    return 0;
  *out = v;
  return 1;
}

int sls_parse_size(const char *s, size_t *out)
{
  long long v;
  if (!sls_parse_long(s, &v) || v < 0)
    return 0;
  if ((unsigned long long)v > (unsigned long long)SIZE_MAX)
    return 0;
  *out = (size_t)v;
  return 1;
}

int sls_grow(void **arr, size_t *cap, size_t need, size_t elem)
{
  size_t ncap;
  void *p;
  if (need <= *cap)
    return 0;
  ncap = *cap ? *cap : 64;
  while (ncap < need) {
    if (ncap > SIZE_MAX / 2 / elem)
      return -1;
    ncap *= 2;
  }
  p = realloc(*arr, ncap * elem);
  if (!p)
    return -1;
  *arr = p;
  *cap = ncap;
  return 0;
}

sls_status_t sls_atomic_open(sls_atomic_file_t *a, const char *path, sls_log_fn log, void *user)
{
  size_t n;
  int k;
  memset(a, 0, sizeof *a);
  if (!path || !*path)
    return SLS_ERR_INVALID_ARGUMENT;
  n = strlen(path);
  a->path = malloc(n + 1);
  a->tmp = malloc(n + 32);
  if (!a->path || !a->tmp) {
    free(a->path);
    free(a->tmp);
    a->path = a->tmp = NULL;
    return SLS_ERR_NO_MEMORY;
  }
  memcpy(a->path, path, n + 1);
  /* "wx" (C11) refuses an existing file, so two writers never share a temp. */
  for (k = 0; k < 1000 && !a->f; k++) {
    snprintf(a->tmp, n + 32, "%s.sls-tmp%d", path, k);
    a->f = fopen(a->tmp, "wx");
  }
  if (!a->f) {
    sls_io_logf(log, user, SLS_LOG_ERROR, "%s: cannot create a temporary file next to it: %s", path, strerror(errno));
    free(a->path);
    free(a->tmp);
    a->path = a->tmp = NULL;
    return SLS_ERR_IO;
  }
  return SLS_OK;
}

sls_status_t sls_atomic_close(sls_atomic_file_t *a, int ok, sls_log_fn log, void *user)
{
  sls_status_t st = SLS_OK;
  if (!a->f)
    return SLS_ERR_INVALID_ARGUMENT;
  if (ok && (ferror(a->f) || fflush(a->f) != 0)) {
    sls_io_logf(log, user, SLS_LOG_ERROR, "%s: write failed: %s", a->path, strerror(errno));
    ok = 0;
  }
  if (fclose(a->f) != 0 && ok) {
    sls_io_logf(log, user, SLS_LOG_ERROR, "%s: write failed: %s", a->path, strerror(errno));
    ok = 0;
  }
  a->f = NULL;
  if (ok && rename(a->tmp, a->path) != 0) {
    sls_io_logf(log, user, SLS_LOG_ERROR, "%s: cannot rename %s onto it: %s", a->path, a->tmp, strerror(errno));
    ok = 0;
  }
  if (!ok) {
    remove(a->tmp);
    st = SLS_ERR_IO;
  }
  free(a->tmp);
  free(a->path);
  a->tmp = a->path = NULL;
  return st;
}

void sls_path_ext(const char *path, char *out, size_t cap)
{
  const char *dot = strrchr(path, '.');
  const char *slash = strrchr(path, '/');
  size_t i = 0;
  if (cap == 0)
    return;
  out[0] = '\0';
  if (!dot || (slash && dot < slash))
    return;
  for (; dot[i] && i + 1 < cap; i++)
    out[i] = (char)tolower((unsigned char)dot[i]);
  out[i] = '\0';
}
