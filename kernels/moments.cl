/* Per-problem reduction: centroids, centred moments, pseudo-areas, scales,
 * and the input checks that give too_few_points / bad_value.
 *
 * One work-item per problem, looping over its pairs.  The host passes the
 * numeric values of the status, case and functional enums with -D so that
 * kernels and sweepls.h cannot drift apart; the defaults below are only for
 * compiling the file on its own. */

#ifndef SLS_ST_OK
#define SLS_ST_OK 0
#define SLS_ST_TOO_FEW_POINTS 1
#define SLS_ST_BAD_VALUE 2
#define SLS_ST_DEGENERATE 3
#define SLS_ST_NO_PSEUDO_NORMAL 4
#define SLS_ST_NO_ORIENTATION 5
#define SLS_ST_SINGULAR 6
#define SLS_CASE_NONE 0
#define SLS_CASE_3A 1
#define SLS_CASE_3B 2
#define SLS_CASE_3C 3
#define SLS_CASE_F 4
#define SLS_CASE_G 5
#define SLS_CASE_H_USER 6
#define SLS_FN_H 0
#define SLS_FN_F 1
#define SLS_FN_G 2
#define SLS_FN_H_USER 3
#endif

/* Layout of the moments record of one problem (host/src/opencl.c mirrors it):
 * cX 0-2, cY 3-5, Sxx 6-11 (00 01 02 11 12 22), Syx 12-20 (row-major,
 * Syx[r][c] = sum yh_r xh_c), aX 21-23, aY 24-26, sX 27, sY 28, m 29. */
#define SLS_MOM_STRIDE 32
/* Map record: A 0-8 (row-major), p 9-11, q 12-14 with phi(z) = A (z - p) + q,
 * uX 15-17, uY 18-20, sigma 21-23, rms 24. */
#define SLS_MAP_STRIDE 28

__kernel void sls_moments(const uint nprob, __global const uint *prob_loop,
                          __global const uint *loop_pair, __global const uint *prob_inner,
                          __global const real_t *x, __global const real_t *y,
                          __global const real_t *z, __global real_t *mom, __global int *status)
{
  const uint p = get_global_id(0);
  uint l, i, lb, le, ib, ie, m;
  int st = SLS_ST_OK, fin = 1;
  real_t ox0 = 0, ox1 = 0, ox2 = 0, oy0 = 0, oy1 = 0, oy2 = 0;
  real_t sx0 = 0, sx1 = 0, sx2 = 0, sy0 = 0, sy1 = 0, sy2 = 0, inv_m;
  real_t xx00 = 0, xx01 = 0, xx02 = 0, xx11 = 0, xx12 = 0, xx22 = 0;
  real_t yx00 = 0, yx01 = 0, yx02 = 0, yx10 = 0, yx11 = 0, yx12 = 0, yx20 = 0, yx21 = 0, yx22 = 0;
  real_t ax0 = 0, ax1 = 0, ax2 = 0, ay0 = 0, ay1 = 0, ay2 = 0, qx = 0, qy = 0;
  __global real_t *M;

  if (p >= nprob)
    return;
  lb = prob_loop[p];
  le = prob_loop[p + 1];
  ib = loop_pair[lb];
  ie = loop_pair[le];
  m = ie - ib;
  if (m < 3 || le == lb)
    st = SLS_ST_TOO_FEW_POINTS;
  for (l = lb; l < le; l++)
    if (loop_pair[l + 1] - loop_pair[l] < 3)
      st = SLS_ST_TOO_FEW_POINTS;

  /* Pass 1: centroids as (first point) + mean of offsets from it, so a large
   * common offset cancels exactly in each difference and costs nothing. */
  if (m > 0) {
    ox0 = x[3 * ib]; ox1 = x[3 * ib + 1]; ox2 = x[3 * ib + 2];
    oy0 = y[3 * ib]; oy1 = y[3 * ib + 1]; oy2 = y[3 * ib + 2];
  }
  for (i = ib; i < ie; i++) {
    const real_t a0 = x[3 * i], a1 = x[3 * i + 1], a2 = x[3 * i + 2];
    const real_t b0 = y[3 * i], b1 = y[3 * i + 1], b2 = y[3 * i + 2];
    fin &= isfinite(a0) & isfinite(a1) & isfinite(a2) & isfinite(b0) & isfinite(b1) & isfinite(b2);
    sx0 += a0 - ox0; sx1 += a1 - ox1; sx2 += a2 - ox2;
    sy0 += b0 - oy0; sy1 += b1 - oy1; sy2 += b2 - oy2;
  }
  for (i = prob_inner[p]; i < prob_inner[p + 1]; i++)
    fin &= isfinite(z[3 * i]) & isfinite(z[3 * i + 1]) & isfinite(z[3 * i + 2]);
  if (!fin && st == SLS_ST_OK)
    st = SLS_ST_BAD_VALUE;
  inv_m = m > 0 ? (real_t)1 / (real_t)m : (real_t)0;
  sx0 *= inv_m; sx1 *= inv_m; sx2 *= inv_m;
  sy0 *= inv_m; sy1 *= inv_m; sy2 *= inv_m;

  /* Pass 2: centred points (x_i - first) - (cX - first); the pseudo-area of
   * each loop is sum xh_{i-1} x xh_i with wrap-around, which is the paper's
   * sum xh_i x xh_{i+1} reordered. */
  for (l = lb; l < le; l++) {
    const uint s = loop_pair[l], e = loop_pair[l + 1];
    real_t px0 = 0, px1 = 0, px2 = 0, py0 = 0, py1 = 0, py2 = 0;
    if (e > s) {
      px0 = (x[3 * (e - 1)] - ox0) - sx0;
      px1 = (x[3 * (e - 1) + 1] - ox1) - sx1;
      px2 = (x[3 * (e - 1) + 2] - ox2) - sx2;
      py0 = (y[3 * (e - 1)] - oy0) - sy0;
      py1 = (y[3 * (e - 1) + 1] - oy1) - sy1;
      py2 = (y[3 * (e - 1) + 2] - oy2) - sy2;
    }
    for (i = s; i < e; i++) {
      const real_t h0 = (x[3 * i] - ox0) - sx0;
      const real_t h1 = (x[3 * i + 1] - ox1) - sx1;
      const real_t h2 = (x[3 * i + 2] - ox2) - sx2;
      const real_t g0 = (y[3 * i] - oy0) - sy0;
      const real_t g1 = (y[3 * i + 1] - oy1) - sy1;
      const real_t g2 = (y[3 * i + 2] - oy2) - sy2;
      xx00 += h0 * h0; xx01 += h0 * h1; xx02 += h0 * h2;
      xx11 += h1 * h1; xx12 += h1 * h2; xx22 += h2 * h2;
      yx00 += g0 * h0; yx01 += g0 * h1; yx02 += g0 * h2;
      yx10 += g1 * h0; yx11 += g1 * h1; yx12 += g1 * h2;
      yx20 += g2 * h0; yx21 += g2 * h1; yx22 += g2 * h2;
      ax0 += px1 * h2 - px2 * h1;
      ax1 += px2 * h0 - px0 * h2;
      ax2 += px0 * h1 - px1 * h0;
      ay0 += py1 * g2 - py2 * g1;
      ay1 += py2 * g0 - py0 * g2;
      ay2 += py0 * g1 - py1 * g0;
      qy += g0 * g0 + g1 * g1 + g2 * g2;
      px0 = h0; px1 = h1; px2 = h2;
      py0 = g0; py1 = g1; py2 = g2;
    }
  }
  qx = (xx00 + xx11 + xx22) * inv_m;
  qy *= inv_m;

  M = mom + (size_t)SLS_MOM_STRIDE * p;
  M[0] = ox0 + sx0; M[1] = ox1 + sx1; M[2] = ox2 + sx2;
  M[3] = oy0 + sy0; M[4] = oy1 + sy1; M[5] = oy2 + sy2;
  M[6] = xx00; M[7] = xx01; M[8] = xx02; M[9] = xx11; M[10] = xx12; M[11] = xx22;
  M[12] = yx00; M[13] = yx01; M[14] = yx02;
  M[15] = yx10; M[16] = yx11; M[17] = yx12;
  M[18] = yx20; M[19] = yx21; M[20] = yx22;
  M[21] = ax0; M[22] = ax1; M[23] = ax2;
  M[24] = ay0; M[25] = ay1; M[26] = ay2;
  M[27] = qx; M[28] = qy; M[29] = (real_t)m;
  M[30] = 0; M[31] = 0; /* padding */
  status[p] = st;
}
