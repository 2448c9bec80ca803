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

/* Per-problem records are stored plane by plane (structure of arrays):
 * field k of problem p is at [k * stride + p], stride = the chunk's padded
 * problem count.  Planes keep the solve kernel's loads and stores
 * unit-stride across work-items, and keep LLVM's SLP vectoriser from
 * packing one work-item's consecutive fields into short vectors (which
 * would stop the loop vectoriser PoCL relies on).
 * Moments fields (host/src/opencl.c mirrors them): cX 0-2, cY 3-5,
 * Sxx 6-11 (00 01 02 11 12 22), Syx 12-20 (row-major, Syx[r][c] =
 * sum yh_r xh_c), aX 21-23, aY 24-26, sX 27, sY 28, m 29. */
#define SLS_MOM_FIELDS 30

#ifdef SLS_DOUBLE
typedef double8 real8_t;
#else
typedef float8 real8_t;
#endif
/* Map fields: A 0-8 (row-major), p 9-11, q 12-14 with phi(z) = A (z - p) + q,
 * uX 15-17, uY 18-20, sigma 21-23, rms 24. */
#define SLS_MAP_FIELDS 25

__kernel void sls_moments(const uint nprob, const uint stride, __global const uint *prob_loop,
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
  {
    /* The inner points are only checked here, and they are most of the
     * bytes: scan them as one contiguous run, 8 values per vector load.
     * v - v is 0 for a finite v and NaN for NaN or Inf (no fast-math, so it
     * is not folded), so the sum is 0 exactly when every value is finite. */
    __global const real_t *zp = z + 3 * (size_t)prob_inner[p];
    const uint nz = 3 * (prob_inner[p + 1] - prob_inner[p]);
    real8_t acc8 = (real8_t)0;
    real_t acc = 0;
    uint j = 0;
    for (; j + 8 <= nz; j += 8) {
      const real8_t v = vload8(0, zp + j);
      acc8 += v - v;
    }
    for (; j < nz; j++)
      acc += zp[j] - zp[j];
    acc += acc8.s0 + acc8.s1 + acc8.s2 + acc8.s3 + acc8.s4 + acc8.s5 + acc8.s6 + acc8.s7;
    fin &= acc == (real_t)0;
  }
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

  M = mom + p;
  M[(size_t)0 * stride] = ox0 + sx0;
  M[(size_t)1 * stride] = ox1 + sx1;
  M[(size_t)2 * stride] = ox2 + sx2;
  M[(size_t)3 * stride] = oy0 + sy0;
  M[(size_t)4 * stride] = oy1 + sy1;
  M[(size_t)5 * stride] = oy2 + sy2;
  M[(size_t)6 * stride] = xx00;
  M[(size_t)7 * stride] = xx01;
  M[(size_t)8 * stride] = xx02;
  M[(size_t)9 * stride] = xx11;
  M[(size_t)10 * stride] = xx12;
  M[(size_t)11 * stride] = xx22;
  M[(size_t)12 * stride] = yx00;
  M[(size_t)13 * stride] = yx01;
  M[(size_t)14 * stride] = yx02;
  M[(size_t)15 * stride] = yx10;
  M[(size_t)16 * stride] = yx11;
  M[(size_t)17 * stride] = yx12;
  M[(size_t)18 * stride] = yx20;
  M[(size_t)19 * stride] = yx21;
  M[(size_t)20 * stride] = yx22;
  M[(size_t)21 * stride] = ax0;
  M[(size_t)22 * stride] = ax1;
  M[(size_t)23 * stride] = ax2;
  M[(size_t)24 * stride] = ay0;
  M[(size_t)25 * stride] = ay1;
  M[(size_t)26 * stride] = ay2;
  M[(size_t)27 * stride] = qx;
  M[(size_t)28 * stride] = qy;
  M[(size_t)29 * stride] = (real_t)m;
  status[p] = st;
}
