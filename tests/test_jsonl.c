/* The JSON Lines writer: every double reads back to the same bits, lines
 * are valid JSON, names are escaped, non-finite values never appear as bare
 * tokens, and the per-status layout follows the spec. */
#include <sweepls/jsonl.h>

#include "sls_test.h"

#include "json_lint.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* CHECK and its failure count come from sls_test.h */
#define failures sls_test_failures

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static uint64_t rng_state = 0x9e3779b97f4a7c15ULL;
static uint64_t rng(void)
{
  /* splitmix64 */
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static void check_one_double(double x)
{
  char buf[SLS_JSONL_DOUBLE_BUF + 8];
  char line[64];
  double back;
  const char *err;
  int n = sls_jsonl_format_double(x, buf);
  CHECK(n > 0 && n < SLS_JSONL_DOUBLE_BUF && (size_t)n == strlen(buf), "length %d", n);
  back = strtod(buf, NULL);
  CHECK(same_bits(back, x), "%a printed as '%s' reads back as %a", x, buf, back);
  snprintf(line, sizeof line, "{\"v\":%s}", buf);
  CHECK(json_lint_object(line, strlen(line), NULL, 0, NULL, &err), "'%s' is not JSON: %s", buf, err);
}

static void test_doubles(void)
{
  static const double special[] = {0.0,
                                   1.0,
                                   -1.0,
                                   0.1,
                                   1.0 / 3.0,
                                   2.0 / 3.0,
                                   1e-300,
                                   1e300,
                                   DBL_MAX,
                                   -DBL_MAX,
                                   DBL_MIN,
                                   5e-324,
                                   -5e-324,
                                   1e21,
                                   1e22,
                                   123456789012345678.0,
                                   3.141592653589793,
                                   1e-7,
                                   1e15,
                                   1e16,
                                   9007199254740993.0,
                                   0.30000000000000004,
                                   100.0,
                                   1e6 + 0.1};
  char buf[SLS_JSONL_DOUBLE_BUF];
  size_t i;
  double x;
  uint64_t bits;
  for (i = 0; i < sizeof special / sizeof special[0]; i++)
    check_one_double(special[i]);
  /* -0 keeps its sign */
  sls_jsonl_format_double(-0.0, buf);
  CHECK(!strcmp(buf, "-0"), "-0 printed as '%s'", buf);
  /* shortest form for simple values */
  sls_jsonl_format_double(0.1, buf);
  CHECK(!strcmp(buf, "0.10000000000000001") || !strcmp(buf, "0.1"), "0.1 printed as '%s'", buf);
  CHECK(!strcmp(buf, "0.1"), "0.1 should print as 0.1, got '%s'", buf);
  /* random bit patterns over the whole finite range, and random values in [0,1) */
  for (i = 0; i < 200000; i++) {
    bits = rng();
    memcpy(&x, &bits, sizeof x);
    if (!isfinite(x))
      continue;
    check_one_double(x);
    check_one_double((double)(rng() >> 11) * 0x1p-53);
  }
  /* non-finite: null */
  CHECK(sls_jsonl_format_double(NAN, buf) == 4 && !strcmp(buf, "null"), "NaN -> '%s'", buf);
  sls_jsonl_format_double(INFINITY, buf);
  CHECK(!strcmp(buf, "null"), "Inf -> '%s'", buf);
  sls_jsonl_format_double(-INFINITY, buf);
  CHECK(!strcmp(buf, "null"), "-Inf -> '%s'", buf);
}

/* Writes one result line into a string (malloc'ed). */
static char *line_of(const char *name, const sls_result_t *r, const double *inner, size_t q)
{
  FILE *f = tmpfile();
  long n;
  char *s;
  if (!f)
    return NULL;
  CHECK(sls_jsonl_write_result(f, name, r, inner, q) == SLS_OK, "write_result");
  n = ftell(f);
  rewind(f);
  s = calloc((size_t)n + 1, 1);
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
    free(s);
    s = NULL;
  }
  fclose(f);
  return s;
}

static void fill(sls_result_t *r)
{
  int i;
  memset(r, 0, sizeof *r);
  r->status = SLS_OK;
  r->kase = SLS_CASE_3A;
  for (i = 0; i < 9; i++)
    r->A[i] = (i + 1) / 7.0 * (i % 2 ? -1 : 1);
  for (i = 0; i < 3; i++) {
    r->t[i] = 1e6 + i / 3.0;
    r->cX[i] = -1e-300 * (i + 1);
    r->cY[i] = 5e-324 * (i + 1);
    r->uX[i] = sqrt(i + 2.0);
    r->uY[i] = -sqrt(i + 5.0);
    r->sigma[i] = DBL_MAX / (i + 1);
  }
  r->rms = 0.1 + 0.2;
}

static void test_lines(void)
{
  sls_result_t r;
  double inner[6] = {1.0 / 3, -2.0 / 3, 1e-17, 4e300, -0.0, 7};
  double nums[64], want[64];
  size_t nn, k = 0, i;
  const char *err;
  char *s;

  /* ok, case 3a: all numbers, in order, bitwise */
  fill(&r);
  s = line_of("p0", &r, inner, 2);
  CHECK(s != NULL, "line");
  if (!s)
    return;
  CHECK(s[strlen(s) - 1] == '\n' && strchr(s, '\n') == s + strlen(s) - 1, "one line: '%s'", s);
  CHECK(json_lint_object(s, strlen(s) - 1, nums, 64, &nn, &err), "not JSON (%s): %s", err, s);
  for (i = 0; i < 9; i++)
    want[k++] = r.A[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.t[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.cX[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.cY[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.uX[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.uY[i];
  for (i = 0; i < 3; i++)
    want[k++] = r.sigma[i];
  want[k++] = r.rms;
  for (i = 0; i < 6; i++)
    want[k++] = inner[i];
  CHECK(nn == k, "%zu numbers, expected %zu", nn, k);
  for (i = 0; i < k && i < nn; i++)
    CHECK(same_bits(nums[i], want[i]), "number %zu: %a, expected %a", i, nums[i], want[i]);
  CHECK(!strncmp(s, "{\"problem\":\"p0\",\"status\":\"ok\",\"case\":\"3a\",\"A\":[[", 48), "key order: %s", s);
  CHECK(strstr(s, "],\"t\":[") && strstr(s, "],\"cX\":[") && strstr(s, "],\"cY\":[") && strstr(s, "],\"uX\":[") &&
            strstr(s, "],\"uY\":[") && strstr(s, "],\"sigma\":[") && strstr(s, "],\"rms\":") &&
            strstr(s, ",\"inner\":[["),
        "keys: %s", s);
  free(s);

  /* no inner points: "inner":[] */
  s = line_of("p", &r, NULL, 0);
  CHECK(s && strstr(s, "\"inner\":[]}\n"), "empty inner: %s", s ? s : "");
  free(s);

  /* F and G: uX, uY are null */
  r.kase = SLS_CASE_F;
  s = line_of("f", &r, NULL, 0);
  CHECK(s && strstr(s, "\"case\":\"F\"") && strstr(s, ",\"uX\":null,\"uY\":null,"), "F: %s", s ? s : "");
  CHECK(s && json_lint_object(s, strlen(s) - 1, NULL, 0, NULL, &err), "F line JSON: %s", err);
  free(s);
  r.kase = SLS_CASE_G;
  s = line_of("g", &r, NULL, 0);
  CHECK(s && strstr(s, ",\"uX\":null,\"uY\":null,"), "G: %s", s ? s : "");
  free(s);
  r.kase = SLS_CASE_H_USER;
  s = line_of("hu", &r, NULL, 0);
  CHECK(s && strstr(s, "\"case\":\"H-user\"") && !strstr(s, "null"), "H-user: %s", s ? s : "");
  free(s);

  /* non-finite in an ok result: null, never a bare token */
  fill(&r);
  r.A[4] = NAN;
  r.rms = INFINITY;
  inner[1] = -INFINITY;
  s = line_of("nf", &r, inner, 2);
  CHECK(s && json_lint_object(s, strlen(s) - 1, NULL, 0, NULL, &err), "JSON with NaN: %s", err);
  CHECK(s && !strstr(s, "nan") && !strstr(s, "inf") && !strstr(s, "NaN") && !strstr(s, "Inf"), "%s", s ? s : "");
  CHECK(s && strstr(s, "\"rms\":null"), "rms null: %s", s ? s : "");
  free(s);

  /* every non-ok status: status + message, no map fields */
  for (i = SLS_TOO_FEW_POINTS; i <= SLS_SINGULAR; i++) {
    fill(&r);
    r.status = (sls_status_t)i;
    r.kase = i == SLS_DEGENERATE ? SLS_CASE_3C : SLS_CASE_NONE;
    s = line_of("bad", &r, inner, 2);
    CHECK(s && json_lint_object(s, strlen(s) - 1, NULL, 0, NULL, &err), "JSON: %s", err);
    if (!s)
      continue;
    {
      char want_status[64];
      snprintf(want_status, sizeof want_status, "\"status\":\"%s\"", sls_status_string((sls_status_t)i));
      CHECK(strstr(s, want_status) != NULL, "%s in %s", want_status, s);
    }
    CHECK(strstr(s, "\"message\":\"") != NULL, "message: %s", s);
    CHECK(!strstr(s, "\"A\"") && !strstr(s, "\"t\"") && !strstr(s, "\"inner\"") && !strstr(s, "\"rms\"") &&
              !strstr(s, "\"sigma\""),
          "no map fields: %s", s);
    CHECK((i == SLS_DEGENERATE) == (strstr(s, "\"case\":\"3c\"") != NULL), "3c case: %s", s);
    free(s);
  }
}

static void test_names(void)
{
  sls_result_t r;
  char *s;
  const char *err;
  fill(&r);
  r.status = SLS_BAD_VALUE;
  s = line_of("a\"b\\c\nd\te\x01\x7f/\xc3\xa9\xff\xe2\x82", &r, NULL, 0);
  CHECK(s && json_lint_object(s, strlen(s) - 1, NULL, 0, NULL, &err), "JSON: %s", s ? err : "");
  CHECK(s && !strncmp(s, "{\"problem\":\"a\\\"b\\\\c\\nd\\te\\u0001\\u007f/\xc3\xa9\\ufffd\\ufffd\\ufffd\",", 60),
        "escaped: %s", s ? s : "");
  free(s);
  /* an overlong encoding and a surrogate are not valid UTF-8 either */
  s = line_of("\xc0\xaf\xed\xa0\x80", &r, NULL, 0);
  CHECK(s && !strncmp(s, "{\"problem\":\"\\ufffd\\ufffd\\ufffd\\ufffd\\ufffd\"", 42), "%s", s ? s : "");
  free(s);
  s = line_of("\xf0\x9f\x98\x80", &r, NULL, 0);
  CHECK(s && !strncmp(s, "{\"problem\":\"\xf0\x9f\x98\x80\"", 16), "4-byte UTF-8 kept: %s", s ? s : "");
  free(s);
}

int main(void)
{
  test_doubles();
  test_lines();
  test_names();
  if (failures) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("test_jsonl: all checks passed\n");
  return 0;
}
