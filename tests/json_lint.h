/* A small strict JSON (RFC 8259) validator for the tests: checks that a
 * line is exactly one JSON value, and collects the numbers it holds, in
 * order, so that tests can compare them bit for bit. */
#ifndef SLS_JSON_LINT_H
#define SLS_JSON_LINT_H

#include <stdlib.h>
#include <string.h>

typedef struct json_lint {
  const char *p, *end;
  const char *err; /* NULL when valid */
  double *nums;    /* optional: numbers found, in order */
  size_t nnum, cap;
  int depth;
} json_lint_t;

static int jl_value(json_lint_t *j);

static void jl_ws(json_lint_t *j)
{
  while (j->p < j->end && (*j->p == ' ' || *j->p == '\t' || *j->p == '\n' || *j->p == '\r'))
    j->p++;
}

static int jl_fail(json_lint_t *j, const char *why)
{
  if (!j->err)
    j->err = why;
  return 0;
}

static int jl_lit(json_lint_t *j, const char *s)
{
  size_t n = strlen(s);
  if ((size_t)(j->end - j->p) < n || memcmp(j->p, s, n) != 0)
    return jl_fail(j, "bad literal");
  j->p += n;
  return 1;
}

static int jl_hex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

static int jl_string(json_lint_t *j)
{
  int k;
  if (j->p >= j->end || *j->p != '"')
    return jl_fail(j, "expected a string");
  j->p++;
  while (j->p < j->end && *j->p != '"') {
    unsigned char c = (unsigned char)*j->p;
    if (c < 0x20)
      return jl_fail(j, "raw control character in a string");
    if (c == '\\') {
      j->p++;
      if (j->p >= j->end)
        return jl_fail(j, "truncated escape");
      if (*j->p == 'u') {
        for (k = 1; k <= 4; k++)
          if (j->p + k >= j->end || !jl_hex(j->p[k]))
            return jl_fail(j, "bad \\u escape");
        j->p += 5;
        continue;
      }
      if (!strchr("\"\\/bfnrt", *j->p))
        return jl_fail(j, "bad escape");
    }
    j->p++;
  }
  if (j->p >= j->end)
    return jl_fail(j, "unterminated string");
  j->p++;
  return 1;
}

static int jl_number(json_lint_t *j)
{
  const char *s = j->p;
  char buf[64];
  if (j->p < j->end && *j->p == '-')
    j->p++;
  if (j->p < j->end && *j->p == '0')
    j->p++;
  else if (j->p < j->end && *j->p >= '1' && *j->p <= '9')
    while (j->p < j->end && *j->p >= '0' && *j->p <= '9')
      j->p++;
  else
    return jl_fail(j, "bad number");
  if (j->p < j->end && *j->p == '.') {
    j->p++;
    if (!(j->p < j->end && *j->p >= '0' && *j->p <= '9'))
      return jl_fail(j, "bad fraction");
    while (j->p < j->end && *j->p >= '0' && *j->p <= '9')
      j->p++;
  }
  if (j->p < j->end && (*j->p == 'e' || *j->p == 'E')) {
    j->p++;
    if (j->p < j->end && (*j->p == '+' || *j->p == '-'))
      j->p++;
    if (!(j->p < j->end && *j->p >= '0' && *j->p <= '9'))
      return jl_fail(j, "bad exponent");
    while (j->p < j->end && *j->p >= '0' && *j->p <= '9')
      j->p++;
  }
  if (j->nums) {
    size_t n = (size_t)(j->p - s);
    if (n >= sizeof buf || j->nnum >= j->cap)
      return jl_fail(j, "number too long or too many numbers");
    memcpy(buf, s, n);
    buf[n] = '\0';
    j->nums[j->nnum++] = strtod(buf, NULL);
  }
  return 1;
}

static int jl_value(json_lint_t *j)
{
  int first;
  jl_ws(j);
  if (j->p >= j->end)
    return jl_fail(j, "expected a value");
  if (++j->depth > 64)
    return jl_fail(j, "too deep");
  switch (*j->p) {
  case '{':
    j->p++;
    jl_ws(j);
    first = 1;
    while (j->p < j->end && *j->p != '}') {
      if (!first) {
        if (*j->p != ',')
          return jl_fail(j, "expected , or }");
        j->p++;
        jl_ws(j);
      }
      first = 0;
      if (!jl_string(j))
        return 0;
      jl_ws(j);
      if (j->p >= j->end || *j->p != ':')
        return jl_fail(j, "expected :");
      j->p++;
      if (!jl_value(j))
        return 0;
      jl_ws(j);
    }
    if (j->p >= j->end)
      return jl_fail(j, "unterminated object");
    j->p++;
    break;
  case '[':
    j->p++;
    jl_ws(j);
    first = 1;
    while (j->p < j->end && *j->p != ']') {
      if (!first) {
        if (*j->p != ',')
          return jl_fail(j, "expected , or ]");
        j->p++;
      }
      first = 0;
      if (!jl_value(j))
        return 0;
      jl_ws(j);
    }
    if (j->p >= j->end)
      return jl_fail(j, "unterminated array");
    j->p++;
    break;
  case '"':
    if (!jl_string(j))
      return 0;
    break;
  case 't':
    if (!jl_lit(j, "true"))
      return 0;
    break;
  case 'f':
    if (!jl_lit(j, "false"))
      return 0;
    break;
  case 'n':
    if (!jl_lit(j, "null"))
      return 0;
    break;
  default:
    if (!jl_number(j))
      return 0;
  }
  j->depth--;
  return 1;
}

/* 1 when [s, s+n) is exactly one JSON object (whitespace around allowed).
 * nums (capacity cap) may be NULL. */
static int json_lint_object(const char *s, size_t n, double *nums, size_t cap, size_t *nnum, const char **err)
{
  json_lint_t j;
  memset(&j, 0, sizeof j);
  j.p = s;
  j.end = s + n;
  j.nums = nums;
  j.cap = cap;
  jl_ws(&j);
  if (j.p >= j.end || *j.p != '{')
    jl_fail(&j, "expected an object");
  else if (jl_value(&j)) {
    jl_ws(&j);
    if (j.p != j.end)
      jl_fail(&j, "trailing characters");
  }
  if (nnum)
    *nnum = j.nnum;
  if (err)
    *err = j.err;
  return j.err == NULL;
}

#endif
