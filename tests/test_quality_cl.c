/* kernels/quality.cl against the scalar reference, on random perturbed hexes.
 *
 * Tolerances: double |d| <= 1e-12 (both compute the same closed forms in
 * double with a different operation order; values are O(1) and the
 * rounding of 8 cube roots and sums is ~1e-15).  Float |d| <= 2e-4 for hexes
 * whose reference shape is above 0.05 (relative rounding ~6e-8 in
 * coordinates, amplified by at most ~1/shape in alpha); near-inverted ones
 * only have to agree on being inverted when the reference is exactly 0 and
 * comfortably so (every corner's relative volume < -1e-3).
 */
#define _POSIX_C_SOURCE 200112L /* setenv */
#include <sweepls/quality_cl.h>

#include "sls_test.h"

static double urand(unsigned *s)
{
  *s = *s * 1664525u + 1013904223u;
  return (double)(*s >> 8) / 16777216.0;
}

int main(void)
{
  static const double cube[24] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  enum { NH = 4000 };
  sls_opencl_t *cl = NULL;
  sls_quality_cl_t *q = NULL;
  double *nodes = NULL, *fr = NULL, *sr = NULL, *fc = NULL, *sc = NULL;
  size_t *hex = NULL, e, nnodes = 8 * NH;
  unsigned seed = 777u;
  int k, prec;
  sls_status_t st;

  st = sls_opencl_new_auto(-1, sls_test_log, NULL, &cl);
  if (st == SLS_ERR_NO_PLATFORM) {
    fprintf(stderr, "no OpenCL device: skipping\n");
    return SLS_TEST_SKIP;
  }
  if (st != SLS_OK) {
    fprintf(stderr, "OpenCL set-up failed: %s\n", sls_status_string(st));
    return 1;
  }
  nodes = malloc(3 * nnodes * sizeof *nodes);
  hex = malloc(8 * NH * sizeof *hex);
  fr = malloc(NH * sizeof *fr), sr = malloc(NH * sizeof *sr);
  fc = malloc(NH * sizeof *fc), sc = malloc(NH * sizeof *sc);
  if (!nodes || !hex || !fr || !sr || !fc || !sc)
    return 1;
  /* hexes: unit cubes with perturbations growing with e (so some are
   * inverted), scaled by 10^[-3, 3] and shifted; hex e uses nodes of hex
   * NH-1-e, reversed, to exercise the indexing */
  for (e = 0; e < NH; e++) {
    double amp = 1.2 * (double)e / NH, scale = pow(10.0, 6.0 * urand(&seed) - 3.0);
    double sh[3] = {100 * urand(&seed), -50 * urand(&seed), 3 * urand(&seed)};
    size_t base = 8 * (NH - 1 - e);
    for (k = 0; k < 8; k++) {
      int i;
      for (i = 0; i < 3; i++)
        nodes[3 * (base + 7 - k) + i] = scale * (cube[3 * k + i] + amp * (urand(&seed) - 0.5)) + sh[i] * scale;
      hex[8 * e + k] = base + 7 - k;
    }
  }
  /* two special elements: all nodes equal, and a flat one */
  for (k = 0; k < 8; k++) {
    int i;
    for (i = 0; i < 3; i++)
      nodes[3 * hex[8 * 0 + k] + i] = 1.0;
    nodes[3 * hex[8 * 1 + k] + 2] = 0.0;
  }
  CHECK(sls_hex_quality_reference(nodes, nnodes, hex, NH, fr, sr) == SLS_OK, "reference");
  /* pass 0: double; 1: float; 2: double under a 64 KiB device memory cap,
   * so the work goes in chunks that each carry only their own nodes */
  for (prec = 0; prec < 3; prec++) {
    sls_precision_t want = prec == 1 ? SLS_PRECISION_FLOAT : SLS_PRECISION_DOUBLE;
    if (prec == 2)
      setenv("SWEEPLS_DEVICE_MEM_CAP", "65536", 1);
    size_t ninv = 0, checked = 0;
    st = sls_quality_cl_new(cl, want, sls_test_log, NULL, &q);
    CHECK(st == SLS_OK, "build %s", sls_status_string(st));
    if (st != SLS_OK)
      break;
    if (sls_quality_cl_precision(q) != want) {
      fprintf(stderr, "device lacks fp64: double comparison skipped\n");
      sls_quality_cl_destroy(q);
      q = NULL;
      continue;
    }
    st = sls_quality_cl_run(q, nodes, nnodes, hex, NH, fc, sc);
    CHECK(st == SLS_OK, "run %s", sls_status_string(st));
    for (e = 0; e < NH; e++) {
      ninv += fr[e] == 0.0;
      if (want == SLS_PRECISION_DOUBLE) {
        CHECK(sls_close(fc[e], fr[e], 1e-12, 0) && sls_close(sc[e], sr[e], 1e-12, 0),
              "double hex %zu: f %.17g vs %.17g, shape %.17g vs %.17g", e, fc[e], fr[e], sc[e], sr[e]);
        checked++;
      } else if (sr[e] > 0.05) {
        CHECK(sls_close(fc[e], fr[e], 2e-4, 0) && sls_close(sc[e], sr[e], 2e-4, 0),
              "float hex %zu: f %.9g vs %.9g, shape %.9g vs %.9g", e, fc[e], fr[e], sc[e], sr[e]);
        checked++;
      }
    }
    CHECK(fc[0] == 0.0 && sc[0] == 0.0 && fc[1] == 0.0 && sc[1] == 0.0, "degenerate hexes %g %g %g %g", fc[0], sc[0],
          fc[1], sc[1]);
    /* the test means something only if it saw both kinds */
    CHECK(ninv > 10 && ninv < NH / 2, "%zu inverted of %d", ninv, NH);
    printf("%s: %zu hexes compared, %zu inverted in the reference\n",
           prec == 1       ? "float"
               : prec == 2 ? "double, chunked"
                           : "double",
           checked, ninv);
    /* bad index is refused */
    hex[5] = nnodes;
    CHECK(sls_quality_cl_run(q, nodes, nnodes, hex, NH, fc, sc) == SLS_ERR_INVALID_ARGUMENT, "bad index");
    hex[5] = 8 * (NH - 1) + 2;
    sls_quality_cl_destroy(q);
    q = NULL;
  }
  free(nodes), free(hex), free(fr), free(sr), free(fc), free(sc);
  sls_opencl_destroy(cl);
  return sls_test_report("test_quality_cl");
}
