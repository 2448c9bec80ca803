/* The text batch reader and writer: what the format accepts, and that every
 * kind of bad input is refused with the right line number.  Run with the
 * address space capped (when not under a sanitizer) so that a count that
 * promises a billion points cannot be preallocated. */
#if !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 200809L
#endif
#include <sweepls/batch_io.h>

#include "sls_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define SWEEPLS_NO_RLIMIT 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SWEEPLS_NO_RLIMIT 1
#endif

/* CHECK and its failure count come from sls_test.h */
#define failures sls_test_failures

static sls_batch_t *parse_ok(const char *text, unsigned flags)
{
  sls_batch_t *b = NULL;
  char err[512] = "";
  sls_status_t st = sls_batch_read_memory(text, strlen(text), "mem", flags, &b, err, sizeof err);
  CHECK(st == SLS_OK && b, "expected success, got %s: %s", sls_status_string(st), err);
  return b;
}

/* Parses text from memory and from a stream; both must fail with SLS_ERR_PARSE
 * and a message that starts with "t.batch:LINE: " and contains want. */
static void parse_bad(const char *text, unsigned line, const char *want)
{
  sls_batch_t *b = NULL;
  char err[512] = "", prefix[64];
  int pass;
  snprintf(prefix, sizeof prefix, "t.batch:%u: ", line);
  for (pass = 0; pass < 2; pass++) {
    sls_status_t st;
    if (pass == 0) {
      st = sls_batch_read_memory(text, strlen(text), "t.batch", 0, &b, err, sizeof err);
    } else {
      FILE *f = tmpfile();
      if (!f) {
        CHECK(0, "tmpfile failed");
        return;
      }
      fwrite(text, 1, strlen(text), f);
      rewind(f);
      st = sls_batch_read_file(f, "t.batch", 0, &b, err, sizeof err);
      fclose(f);
    }
    CHECK(st == SLS_ERR_PARSE, "[%s] expected parse_error, got %s (%s) for:\n%s", pass ? "file" : "memory",
          sls_status_string(st), err, text);
    CHECK(b == NULL, "no batch on failure");
    CHECK(strncmp(err, prefix, strlen(prefix)) == 0, "[%s] message '%s' should start with '%s'",
          pass ? "file" : "memory", err, prefix);
    CHECK(strstr(err, want) != NULL, "[%s] message '%s' should contain '%s'", pass ? "file" : "memory", err, want);
    sls_batch_destroy(b);
    b = NULL;
  }
}

static const char *good = "# a comment before the header\n"
                          "\n"
                          "sweepls-batch 1   # trailing comment\n"
                          "problem sq\r\n"
                          "loop 4\n"
                          "0 0 0  0 0 1\n"
                          "1 0 0  1 0 1\n"
                          "   # a comment between data lines\n"
                          "\n"
                          "1 1 0  1 1 1\n"
                          "0 1 0  0 1 1 # data line with a comment\n"
                          "loop 3\n"
                          "0.25 0.25 0  0.25 0.25 1\n"
                          "0.5 0.75 0   0.5 0.75 1\n"
                          "0.75 0.25 0  0.75 0.25 1\n"
                          "inner 2\n"
                          "0.1 0.2 0\n"
                          "1e-3 -0x1p-2 0\n"
                          "end\n"
                          "problem no-inner\n"
                          "\tloop 3\n"
                          "1 2 3 4 5 6\n"
                          "7 8 9 10 11 12\n"
                          "nan inf -inf 1e400 -0 5e-324\n"
                          "user 0 0 1  0 0 -1\n"
                          "end";

static void test_accepts(void)
{
  sls_batch_t *b = parse_ok(good, 0);
  sls_batch_view_t v;
  if (!b)
    return;
  v = sls_batch_view(b);
  CHECK(v.nproblems == 2, "%zu problems", v.nproblems);
  CHECK(!strcmp(sls_batch_name(b, 0), "sq") && !strcmp(sls_batch_name(b, 1), "no-inner"), "names '%s' '%s'",
        sls_batch_name(b, 0), sls_batch_name(b, 1));
  CHECK(v.loop_ptr[1] == 2 && v.loop_ptr[2] == 3, "loops %zu %zu", v.loop_ptr[1], v.loop_ptr[2]);
  CHECK(v.pair_ptr[1] == 4 && v.pair_ptr[2] == 7 && v.pair_ptr[3] == 10, "pairs %zu %zu %zu", v.pair_ptr[1],
        v.pair_ptr[2], v.pair_ptr[3]);
  CHECK(v.inner_ptr[1] == 2 && v.inner_ptr[2] == 2, "inner %zu %zu", v.inner_ptr[1], v.inner_ptr[2]);
  CHECK(v.x[3 * 5 + 1] == 0.75 && v.y[3 * 5 + 2] == 1.0, "values of pair 5");
  CHECK(v.z[3 * 1 + 0] == 1e-3 && v.z[3 * 1 + 1] == -0.25, "hex float in inner");
  CHECK(v.x[3 * 7] == 1 && v.y[3 * 8 + 2] == 12, "problem 2 values");
  CHECK(isnan(v.x[3 * 9]) && isinf(v.x[3 * 9 + 1]) && v.x[3 * 9 + 2] < 0, "nan/inf parse");
  CHECK(isinf(v.y[3 * 9]) && v.y[3 * 9 + 1] == 0 && signbit(v.y[3 * 9 + 1]), "1e400, -0");
  CHECK(v.y[3 * 9 + 2] > 0 && v.y[3 * 9 + 2] < 1e-300, "denormal");
  CHECK(v.u && v.u[6 * 1 + 2] == 1 && v.u[6 * 1 + 5] == -1, "user line");
  sls_batch_destroy(b);

  /* empty batch: just the header */
  b = parse_ok("sweepls-batch 1\n", 0);
  CHECK(b && sls_batch_nproblems(b) == 0, "empty batch");
  sls_batch_destroy(b);
  /* a problem with no loops at all is the library's business (too_few_points) */
  b = parse_ok("sweepls-batch 1\nproblem a\nloop 0\nend\nproblem b\nend\n", 0);
  CHECK(b && sls_batch_nproblems(b) == 2, "problems without points");
  sls_batch_destroy(b);
  /* H-user: every problem has its user line */
  b = parse_ok("sweepls-batch 1\nproblem a\nuser 1 0 0 1 0 0\nloop 0\nend\n", SLS_BATCH_READ_REQUIRE_USER);
  sls_batch_destroy(b);
}

static void test_rejects(void)
{
  char *big;
  size_t n;
  parse_bad("", 1, "expected 'sweepls-batch 1', got an empty file");
  parse_bad("# only a comment\n\n", 2, "got an empty file");
  parse_bad("sweepls-batc 1\n", 1, "expected 'sweepls-batch 1'");
  parse_bad("\nsweepls-batch 2\n", 2, "unsupported format version '2'");
  parse_bad("sweepls-batch\n", 1, "unsupported format version ''");
  parse_bad("sweepls-batch 1\nloop 3\n", 2, "expected 'problem NAME', got 'loop'");
  parse_bad("sweepls-batch 1\nproblem a b\nend\n", 2, "NAME one token");
  parse_bad("sweepls-batch 1\nproblem\nend\n", 2, "expected 'problem NAME'");
  /* truncated inside a loop and inside a problem */
  parse_bad("sweepls-batch 1\nproblem a\nloop 3\n0 0 0 0 0 1\n1 0 0 1 0 1\n", 5,
            "unexpected end of file: expected pair 3 of 3 of loop 1 of problem 'a'");
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 0 0 0 1\n", 4, "unexpected end of file: expected 'loop K'");
  parse_bad("sweepls-batch 1\nproblem a\ninner 2\n0 0 0\n", 4, "expected inner point 2 of 2 of problem 'a'");
  /* count mismatches */
  parse_bad("sweepls-batch 1\nproblem a\nloop 4\n0 0 0 0 0 1\n1 0 0 1 0 1\n1 1 0 1 1 1\nend\n", 7,
            "fewer data lines than the count says");
  parse_bad("sweepls-batch 1\nproblem a\nloop 2\n0 0 0 0 0 1\n1 0 0 1 0 1\n1 1 0 1 1 1\nend\n", 6,
            "more data lines than the count says");
  /* counts */
  parse_bad("sweepls-batch 1\nproblem a\nloop -3\n", 3, "non-negative");
  parse_bad("sweepls-batch 1\nproblem a\nloop 3.5\n", 3, "expected a decimal count");
  parse_bad("sweepls-batch 1\nproblem a\nloop\n", 3, "expected 'loop K'");
  parse_bad("sweepls-batch 1\nproblem a\nloop 3 4\n", 3, "expected 'loop K'");
  parse_bad("sweepls-batch 1\nproblem a\nloop 10000000000\n", 3, "larger than the limit");
  parse_bad("sweepls-batch 1\nproblem a\ninner 99999999999999999999999\n", 3, "larger than the limit");
  /* huge but allowed: must fail at the end of the data, not allocate it */
  parse_bad("sweepls-batch 1\nproblem a\nloop 999999999\n0 0 0 0 0 1\n1 0 0 1 0 1\n", 5,
            "unexpected end of file: expected pair 3 of 999999999");
  parse_bad("sweepls-batch 1\nproblem a\ninner 999999999\n0 0 0\n", 4, "expected inner point 2 of 999999999");
  /* numbers */
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 x 0 0 1\n", 4, "expected a number, got 'x'");
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 1.5.2 0 0 1\n", 4, "got '1.5.2'");
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 0 0 0\n", 4, "expected 6 numbers");
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 0 0 0 1 2\n", 4, "got 7 tokens");
  parse_bad("sweepls-batch 1\nproblem a\ninner 1\n0 0\n", 4, "expected 3 numbers");
  /* structure */
  parse_bad("sweepls-batch 1\nproblem a\nloop 1\n0 0 0 0 0 1\nproblem b\nend\n", 5,
            "expected 'loop K', 'inner Q', 'user ux uy uz vx vy vz' or 'end' in problem 'a', got "
            "'problem'");
  parse_bad("sweepls-batch 1\nproblem a\nend now\n", 3, "expected nothing after 'end'");
  parse_bad("sweepls-batch 1\nproblem a\ninner 0\ninner 0\nend\n", 4, "got a second");
  parse_bad("sweepls-batch 1\nproblem a\nuser 0 0 1 0 0\nend\n", 3, "(6 numbers), got 5");
  parse_bad("sweepls-batch 1\nproblem a\nuser 0 0 1 0 0 q\nend\n", 3, "got 'q'");
  parse_bad("sweepls-batch 1\nproblem a\nfoo\nend\n", 3, "got 'foo'");
  parse_bad("sweepls-batch 1\nproblem a\nend\nend\n", 4, "expected 'problem NAME', got 'end'");
  parse_bad("sweepls-batch 1\nproblem a\x01z\nend\n", 2, "control characters");
  {
    /* H-user needs a user line in every problem: the error names the end line */
    sls_batch_t *b = NULL;
    char err[512] = "";
    const char *t = "sweepls-batch 1\nproblem a\nuser 0 0 1 0 0 1\nend\nproblem b\nloop 0\nend\n";
    sls_status_t st = sls_batch_read_memory(t, strlen(t), "t.batch", SLS_BATCH_READ_REQUIRE_USER, &b, err, sizeof err);
    CHECK(st == SLS_ERR_PARSE && !b, "H-user without user line: %s", sls_status_string(st));
    CHECK(strstr(err, "t.batch:7: ") == err && strstr(err, "problem 'b'"), "message '%s'", err);
  }
  {
    /* NUL byte */
    static const char t[] = "sweepls-batch 1\nproblem a\0b\nend\n";
    sls_batch_t *b = NULL;
    char err[512] = "";
    sls_status_t st = sls_batch_read_memory(t, sizeof t - 1, "t.batch", 0, &b, err, sizeof err);
    CHECK(st == SLS_ERR_PARSE && strstr(err, "t.batch:2: ") && strstr(err, "NUL"), "NUL: %s", err);
  }
  /* a line over the limit */
  n = SLS_BATCH_MAX_LINE + 100;
  big = malloc(n + 64);
  if (big) {
    strcpy(big, "sweepls-batch 1\nproblem ");
    memset(big + strlen(big), 'a', n);
    strcpy(big + 24 + n, "\nend\n");
    parse_bad(big, 2, "line longer than");
    free(big);
  }
  /* a missing file */
  {
    sls_batch_t *b = NULL;
    char err[512] = "";
    sls_status_t st = sls_batch_read_path("/nonexistent/dir/x.batch", 0, &b, err, sizeof err);
    CHECK(st == SLS_ERR_IO && strstr(err, "/nonexistent/dir/x.batch: cannot open"), "%s", err);
  }
}

/* Writing a batch and reading it back gives the same bits. */
static void test_roundtrip(void)
{
  sls_batch_t *a = parse_ok(good, 0), *b = NULL;
  sls_batch_view_t va, vb;
  FILE *f = tmpfile();
  char err[512] = "";
  size_t n;
  sls_status_t st;
  if (!a || !f) {
    CHECK(0, "setup");
    goto cleanup;
  }
  CHECK(sls_batch_write_file(f, a, 1) == SLS_OK, "write");
  rewind(f);
  st = sls_batch_read_file(f, "rt", 0, &b, err, sizeof err);
  CHECK(st == SLS_OK, "re-read: %s", err);
  if (st != SLS_OK)
    goto cleanup;
  va = sls_batch_view(a);
  vb = sls_batch_view(b);
  n = sls_batch_view_npairs(&va);
  CHECK(va.nproblems == vb.nproblems && n == sls_batch_view_npairs(&vb) &&
            sls_batch_view_ninner(&va) == sls_batch_view_ninner(&vb),
        "sizes");
  CHECK(!memcmp(va.loop_ptr, vb.loop_ptr, (va.nproblems + 1) * sizeof(size_t)) &&
            !memcmp(va.pair_ptr, vb.pair_ptr, (va.loop_ptr[va.nproblems] + 1) * sizeof(size_t)),
        "offsets");
  CHECK(!memcmp(va.x, vb.x, 3 * n * sizeof(double)) && !memcmp(va.y, vb.y, 3 * n * sizeof(double)),
        "pairs bitwise (NaN payloads aside, they are the default NaN here)");
  CHECK(!memcmp(va.z, vb.z, 3 * sls_batch_view_ninner(&va) * sizeof(double)), "inner bitwise");
  CHECK(vb.u && !memcmp(va.u, vb.u, 6 * va.nproblems * sizeof(double)), "user bitwise");
  CHECK(!strcmp(sls_batch_name(b, 1), "no-inner"), "names");
cleanup:
  if (f)
    fclose(f);
  sls_batch_destroy(a);
  sls_batch_destroy(b);
}

/* A stream larger than the reader's buffer, with many problems. */
static void test_large_stream(void)
{
  FILE *f = tmpfile();
  sls_batch_t *b = NULL;
  char err[512] = "";
  size_t p, k, np = 3000;
  sls_status_t st;
  if (!f) {
    CHECK(0, "tmpfile");
    return;
  }
  fputs("sweepls-batch 1\n", f);
  for (p = 0; p < np; p++) {
    fprintf(f, "problem p%zu\nloop 8\n", p);
    for (k = 0; k < 8; k++)
      fprintf(f, "%zu.5 %zu 0.125  %zu -1e-7 3\n", k, p, k + p);
    fputs("end\n", f);
  }
  fputs("problem last\nloop 1\n1 2 3 4 5\n", f); /* error far into the stream */
  rewind(f);
  st = sls_batch_read_file(f, "big", 0, &b, err, sizeof err);
  CHECK(st == SLS_ERR_PARSE, "large stream error: %s", sls_status_string(st));
  {
    char want[64];
    snprintf(want, sizeof want, "big:%zu: ", 1 + np * 11 + 3);
    CHECK(strstr(err, want) == err, "message '%s' should start with '%s'", err, want);
  }
  fclose(f);
}

int main(void)
{
#if !defined(SWEEPLS_NO_RLIMIT)
  /* 1 GiB of address space: a reader that trusted 'loop 999999999' and
   * preallocated 48 GB of pairs would fail here with no_memory. */
  struct rlimit rl;
  rl.rlim_cur = rl.rlim_max = (rlim_t)1 << 30;
  if (setrlimit(RLIMIT_AS, &rl) != 0)
    fprintf(stderr, "note: setrlimit failed; running without the memory cap\n");
#endif
  test_accepts();
  test_rejects();
  test_roundtrip();
  test_large_stream();
  if (failures) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("test_batch_io: all checks passed\n");
  return 0;
}
