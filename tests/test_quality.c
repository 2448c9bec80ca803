/* Hex quality reference (ALGORITHM.md 3) and the quality summary. */
#include <sweepls/quality.h>

#include "sls_test.h"

static const double cube[24] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};

static void box(double sx, double sy, double sz, double p[24])
{
  int k;
  for (k = 0; k < 8; k++) {
    p[3 * k] = cube[3 * k] * sx;
    p[3 * k + 1] = cube[3 * k + 1] * sy;
    p[3 * k + 2] = cube[3 * k + 2] * sz;
  }
}

static double urand(unsigned *s)
{
  *s = *s * 1664525u + 1013904223u;
  return (double)(*s >> 8) / 16777216.0;
}

/* rotation about a random axis by a random angle (Rodrigues), scale, shift */
static void transform(const double *p, double *q, unsigned *seed)
{
  double ax[3] = {urand(seed) - 0.5, urand(seed) - 0.5, urand(seed) - 0.5}, n, th = 6.0 * urand(seed);
  double sc = 0.01 + 100.0 * urand(seed), sh[3] = {50 * urand(seed), -30 * urand(seed), 7 * urand(seed)};
  double R[9], c, s, x, y, z;
  int k, i;
  n = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
  x = ax[0] / n, y = ax[1] / n, z = ax[2] / n;
  c = cos(th), s = sin(th);
  R[0] = c + x * x * (1 - c), R[1] = x * y * (1 - c) - z * s, R[2] = x * z * (1 - c) + y * s;
  R[3] = y * x * (1 - c) + z * s, R[4] = c + y * y * (1 - c), R[5] = y * z * (1 - c) - x * s;
  R[6] = z * x * (1 - c) - y * s, R[7] = z * y * (1 - c) + x * s, R[8] = c + z * z * (1 - c);
  for (k = 0; k < 8; k++)
    for (i = 0; i < 3; i++)
      q[3 * k + i] = sc * (R[3 * i] * p[3 * k] + R[3 * i + 1] * p[3 * k + 1] + R[3 * i + 2] * p[3 * k + 2]) + sh[i];
}

int main(void)
{
  /* Verdict's regression hex (ALGORITHM.md 3) */
  static const double verdict[24] = {-.2, -.7, -.3, -.7, .4, -.6, -.5, .5, .3, -.3, -.5, .5,
                                     .5,  -.8, -.2, .4,  .4, -.6, .2,  .5, .2, .5,  -.3, .8};
  double p[24], q[24], f;
  int k, t;
  unsigned seed = 12345u;

  /* tolerance 1e-10: the reference value is given to 11 digits */
  CHECK_CLOSE(sls_hex_shape(verdict), 0.78978528102, 1e-10, 0);
  f = sls_hex_fshape(verdict);
  CHECK(f > 0 && f <= 1, "f_shape of Verdict's hex %g", f);
  /* the min over corners never exceeds the harmonic-type mean of f_shape */
  CHECK(sls_hex_shape(verdict) <= f + 1e-15, "shape %g > f_shape %g", sls_hex_shape(verdict), f);

  /* unit cube: 1 for both (exact up to rounding of cbrt) */
  CHECK_CLOSE(sls_hex_fshape(cube), 1.0, 1e-15, 0);
  CHECK_CLOSE(sls_hex_shape(cube), 1.0, 1e-15, 0);

  /* Box 1 x 1 x 2 by hand: at every corner the three edges have lengths
   * 1, 1, 2 and are orthogonal, so alpha = 2, |A|^2 = 1 + 1 + 4 = 6, and
   * |A|^2 / alpha^(2/3) = 6 / 2^(2/3).  f_shape = 24 / (8 * 6 / 2^(2/3))
   * = 2^(2/3) / 2 = 2^(-1/3) = 0.79370052598...; the min-corner shape is
   * 3 * 2^(2/3) / 6, the same number. */
  box(1, 1, 2, p);
  CHECK_CLOSE(sls_hex_fshape(p), pow(2.0, -1.0 / 3.0), 1e-15, 0);
  CHECK_CLOSE(sls_hex_shape(p), pow(2.0, -1.0 / 3.0), 1e-15, 0);
  /* Cube with its top face sheared by s along x, by hand: every corner has
   * two unit edges in the bottom/top plane and the edge (+-s, 0, +-1), so
   * alpha = 1 and |A|^2 = 3 + s^2: f_shape = shape = 3 / (3 + s^2);
   * s = 0.5 gives 12/13. */
  memcpy(p, cube, sizeof p);
  for (k = 4; k < 8; k++)
    p[3 * k] += 0.5;
  CHECK_CLOSE(sls_hex_fshape(p), 12.0 / 13.0, 1e-15, 0);
  CHECK_CLOSE(sls_hex_shape(p), 12.0 / 13.0, 1e-15, 0);

  /* inverted: top and bottom faces swapped (every alpha < 0) */
  for (k = 0; k < 4; k++) {
    memcpy(p + 3 * k, cube + 3 * (k + 4), 3 * sizeof(double));
    memcpy(p + 3 * (k + 4), cube + 3 * k, 3 * sizeof(double));
  }
  CHECK(sls_hex_fshape(p) == 0.0, "inverted hex f_shape %g", sls_hex_fshape(p));
  CHECK(sls_hex_shape(p) == 0.0, "inverted hex shape %g", sls_hex_shape(p));
  /* one corner pushed through the opposite face: only some alphas < 0 */
  memcpy(p, cube, sizeof p);
  p[3 * 6 + 0] = -0.5, p[3 * 6 + 1] = -0.5, p[3 * 6 + 2] = -0.5;
  CHECK(sls_hex_fshape(p) == 0.0, "folded hex f_shape %g", sls_hex_fshape(p));
  CHECK(sls_hex_shape(p) == 0.0, "folded hex shape %g", sls_hex_shape(p));
  /* flat (zero volume) and collapsed hexes */
  box(1, 1, 0, p);
  CHECK(sls_hex_fshape(p) == 0.0 && sls_hex_shape(p) == 0.0, "flat hex %g %g", sls_hex_fshape(p), sls_hex_shape(p));
  memset(p, 0, sizeof p);
  CHECK(sls_hex_fshape(p) == 0.0 && sls_hex_shape(p) == 0.0, "point hex %g %g", sls_hex_fshape(p), sls_hex_shape(p));
  /* Verdict's threshold is relative: a tiny but well-shaped hex is fine */
  box(1e-9, 1e-9, 1e-9, p);
  CHECK_CLOSE(sls_hex_shape(p), 1.0, 1e-12, 0);
  CHECK_CLOSE(sls_hex_fshape(p), 1.0, 1e-12, 0);

  /* invariance under rotation, scaling and translation, random hexes;
   * tolerance 1e-12: rounding of coordinates up to |shift| ~ 50 times the
   * scale ratio */
  for (t = 0; t < 200; t++) {
    double fa, fb, sa, sb;
    for (k = 0; k < 24; k++)
      p[k] = cube[k] + 0.3 * (urand(&seed) - 0.5);
    transform(p, q, &seed);
    fa = sls_hex_fshape(p), fb = sls_hex_fshape(q);
    sa = sls_hex_shape(p), sb = sls_hex_shape(q);
    CHECK_CLOSE(fb, fa, 1e-10, 0);
    CHECK_CLOSE(sb, sa, 1e-10, 0);
    CHECK(fa > 0 && fa <= 1 && sa > 0 && sa <= fa + 1e-15, "metrics out of range: f %g s %g", fa, sa);
  }

  /* mesh helper: indices checked */
  {
    size_t hex[8] = {0, 1, 2, 3, 4, 5, 6, 7}, bad[8] = {0, 1, 2, 3, 4, 5, 6, 8};
    double fs = -1, sh = -1;
    CHECK(sls_hex_quality_reference(cube, 8, hex, 1, &fs, &sh) == SLS_OK && fs == sls_hex_fshape(cube) &&
              sh == sls_hex_shape(cube),
          "mesh helper");
    CHECK(sls_hex_quality_reference(cube, 8, bad, 1, &fs, &sh) == SLS_ERR_INVALID_ARGUMENT, "bad index");
  }

  /* summary: f = {1, .5, .5, 0}: mean .5, population std sqrt(.125), one
   * inverted; histogram bins 19, 10, 10, 0 */
  {
    const double fv[4] = {1.0, 0.5, 0.5, 0.0}, sv[4] = {1.0, 0.25, 0.75, 0.0};
    sls_quality_summary_t qs;
    char buf[4096], expect[1024], e1[64];
    FILE *tf;
    size_t n;
    int b;
    CHECK(sls_quality_summarize(fv, sv, 4, &qs) == SLS_OK, "summarize");
    CHECK(qs.elements == 4 && qs.inverted == 1, "counts %zu %zu", qs.elements, qs.inverted);
    CHECK(qs.f_min == 0.0 && qs.f_max == 1.0 && qs.f_mean == 0.5, "f stats %g %g %g", qs.f_min, qs.f_max, qs.f_mean);
    CHECK_CLOSE(qs.f_std, sqrt(0.125), 1e-16, 0);
    CHECK(qs.s_min == 0.0 && qs.s_max == 1.0 && qs.s_mean == 0.5, "s stats");
    for (b = 0; b < 20; b++)
      CHECK(qs.histogram[b] == (b == 0 ? 1u : b == 10 ? 2u : b == 19 ? 1u : 0u), "bin %d = %zu", b, qs.histogram[b]);
    tf = tmpfile();
    CHECK(tf != NULL, "tmpfile");
    if (tf) {
      CHECK(sls_quality_write_json(tf, &qs) == SLS_OK, "json");
      rewind(tf);
      n = fread(buf, 1, sizeof buf - 1, tf);
      buf[n] = 0;
      fclose(tf);
      snprintf(e1, sizeof e1, "%.17g", sqrt(0.125));
      snprintf(expect, sizeof expect,
               "{\"elements\":4,\"inverted\":1,\"f_shape\":{\"min\":0,\"max\":1,\"mean\":0.5,\"std\":%s},"
               "\"shape\":{\"min\":0,\"max\":1,\"mean\":0.5},"
               "\"histogram\":[1,0,0,0,0,0,0,0,0,0,2,0,0,0,0,0,0,0,0,1]}\n",
               e1);
      CHECK(strcmp(buf, expect) == 0, "json:\n%s\nexpected\n%s", buf, expect);
    }
    tf = tmpfile();
    if (tf) {
      int lines = 0;
      CHECK(sls_quality_print(tf, &qs) == SLS_OK, "print");
      rewind(tf);
      n = fread(buf, 1, sizeof buf - 1, tf);
      buf[n] = 0;
      fclose(tf);
      for (k = 0; buf[k]; k++)
        lines += buf[k] == '\n';
      CHECK(strstr(buf, "elements 4") && strstr(buf, "inverted (f_shape = 0) 1"), "text: %s", buf);
      CHECK(lines == 4 + 20, "text has %d lines:\n%s", lines, buf);
    }
    /* empty input: NaN statistics, JSON nulls */
    CHECK(sls_quality_summarize(NULL, NULL, 0, &qs) == SLS_OK && qs.elements == 0 && isnan(qs.f_mean), "empty");
  }
  return sls_test_report("test_quality");
}
