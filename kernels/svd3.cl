/* The 3x3 SVD the kernels use (sls_svd3_of): the exact Jacobi route of
 * linalg3.cl in double, and in float the route below.
 *
 * 3x3 SVD for single precision, in the style of McAdams et al. (2011,
 * "Computing the singular value decomposition of 3x3 matrices with minimal
 * branching and elementary floating point operations"): the eigenvectors
 * of A^T A by a fixed number of Jacobi sweeps whose rotations are
 * approximate Givens rotations from one reciprocal square root each, then
 * B = A V with its columns sorted by norm, and a Givens QR of B, B = U R:
 * U is orthogonal by construction, the singular values are the diagonal
 * of R.  No branches (selects only), no divisions, no trigonometry; one
 * matrix per work-item on named scalars, so that PoCL vectorises across
 * work-items and a GPU runs it without divergence.  Measured accuracy
 * against the double route: docs/ALGORITHM.md, section 1 (svd3).  Used in
 * float only; the double programs keep the exact Jacobi of linalg3.cl. */

/* Sweeps: 2 with approximate rotations, then 2 with exact ones (the
 * approximate ones alone converge linearly and need 6 sweeps for this
 * accuracy, and 6 unrolled sweeps overflow the 32 KB instruction cache of
 * the CPU PoCL runs on: 240 ns per SVD instead of 58). */
#define SLS_FJ_SWEEPS 2
#define SLS_FJ_EXACT_SWEEPS 2
/* tan^2(pi/8) = 3 - 2 sqrt 2: beyond this the half-angle is clamped to pi/8 */
#define SLS_TAN2_PI8 0.17157287525381
#define SLS_COS_PI8 0.92387953251129
#define SLS_SIN_PI8 0.38268343236509
/* Givens of two entries whose squares sum below this: the identity */
#define SLS_FG_TINY 1e-30f

typedef struct sls_svd3 {
  real_t s0, s1, s2; /* descending, >= 0 */
  real_t u00, u01, u02, u10, u11, u12, u20, u21, u22;
  real_t v00, v01, v02, v10, v11, v12, v20, v21, v22;
} sls_svd3_t;

/* 1/sqrt(x), x raised to a tiny positive value first.  In float from the
 * bit pattern (the exponent halved, negated; error < 3.5e-2) and three
 * Newton steps r += r (1 - x r^2) / 2, which square the error (< 2e-7,
 * that is about float's rounding): multiply-adds only, where PoCL turns
 * rsqrt and native_rsqrt into a square root and a division, the two
 * slowest instructions there are. */
__attribute__((always_inline)) inline real_t sls_rsqrt(real_t x)
{
  x = fmax(x, (real_t)SLS_FG_TINY);
#ifdef SLS_DOUBLE
  return (real_t)1 / sqrt(x);
#else
  float r = as_float(0x5F375A86u - (as_uint(x) >> 1));
  r += r * (0.5f - 0.5f * x * r * r);
  r += r * (0.5f - 0.5f * x * r * r);
  r += r * (0.5f - 0.5f * x * r * r);
  return r;
#endif
}

/* One approximate Jacobi rotation in the (p, q) plane of the symmetric S
 * (app, aqq, apq; arp, arq the third row r against p and q) and of the
 * columns p, q of V.  The half-angle (ch, sh) ~ (2 (app - aqq), apq) gives
 * the rotation angle tan 2 theta ~ 2 apq / (app - aqq) to first order;
 * beyond pi/8 it is clamped to pi/8 (a quarter turn, the largest Jacobi
 * rotation).  The sweeps converge as Jacobi's do. */
__attribute__((always_inline)) inline void sls_fjrot(real_t *app, real_t *aqq, real_t *apq, real_t *arp, real_t *arq,
                                                     real_t *v0p, real_t *v1p, real_t *v2p, real_t *v0q, real_t *v1q,
                                                     real_t *v2q)
{
  const real_t ch0 = 2 * (*app - *aqq), sh0 = *apq, n2 = ch0 * ch0 + sh0 * sh0;
  const int clamp = sh0 * sh0 > (real_t)SLS_TAN2_PI8 * ch0 * ch0, none = n2 < (real_t)SLS_FG_TINY;
  const real_t w = sls_rsqrt(n2);
  /* none: a diagonal block with equal entries needs no rotation */
  const real_t ch = clamp ? (real_t)SLS_COS_PI8 : none ? (real_t)1 : w * ch0;
  const real_t sh = clamp ? (real_t)SLS_SIN_PI8 : none ? (real_t)0 : w * sh0;
  const real_t c = ch * ch - sh * sh, s = 2 * ch * sh;
  const real_t p = *app, q = *aqq, pq = *apq, rp = *arp, rq = *arq;
  real_t x;
  *app = c * c * p + 2 * c * s * pq + s * s * q;
  *aqq = s * s * p - 2 * c * s * pq + c * c * q;
  *apq = (c * c - s * s) * pq + c * s * (q - p);
  *arp = c * rp + s * rq;
  *arq = c * rq - s * rp;
  x = *v0p;
  *v0p = c * x + s * *v0q;
  *v0q = c * *v0q - s * x;
  x = *v1p;
  *v1p = c * x + s * *v1q;
  *v1q = c * *v1q - s * x;
  x = *v2p;
  *v2p = c * x + s * *v2q;
  *v2q = c * *v2q - s * x;
}

/* The same rotation with the exact Jacobi angle (the smaller root of
 * tan 2 theta = 2 apq / (app - aqq), t = tan theta), from three reciprocal
 * square roots and no division: 1/(|d| + r) = rsqrt(|d| + r)^2. */
__attribute__((always_inline)) inline void sls_fjrot_exact(real_t *app, real_t *aqq, real_t *apq, real_t *arp,
                                                           real_t *arq, real_t *v0p, real_t *v1p, real_t *v2p,
                                                           real_t *v0q, real_t *v1q, real_t *v2q)
{
  const real_t d = *app - *aqq, pq = *apq, n2 = d * d + 4 * pq * pq;
  const real_t r = n2 * sls_rsqrt(n2), den = SLS_ABS(d) + r, rd = sls_rsqrt(den);
  const real_t t = den > (real_t)SLS_FG_TINY ? 2 * pq * (d < 0 ? (real_t)-1 : (real_t)1) * rd * rd : (real_t)0;
  const real_t c = sls_rsqrt(1 + t * t), s = t * c;
  const real_t p = *app, q = *aqq, rp = *arp, rq = *arq;
  real_t x;
  *app = p + t * pq;
  *aqq = q - t * pq;
  *apq = 0;
  *arp = c * rp + s * rq;
  *arq = c * rq - s * rp;
  x = *v0p;
  *v0p = c * x + s * *v0q;
  *v0q = c * *v0q - s * x;
  x = *v1p;
  *v1p = c * x + s * *v1q;
  *v1q = c * *v1q - s * x;
  x = *v2p;
  *v2p = c * x + s * *v2q;
  *v2q = c * *v2q - s * x;
}

/* (a, b) <- (b, -a) when sw: a swap that keeps a rotation a rotation. */
__attribute__((always_inline)) inline void sls_cswap(const int sw, real_t *a, real_t *b)
{
  const real_t t = *a;
  *a = sw ? *b : t;
  *b = sw ? -t : *b;
}

/* Swap columns p and q of B and V when column q of B is the longer, and
 * negate the new column q so that V stays a rotation (B = A V holds). */
__attribute__((always_inline)) inline void sls_fsort(real_t *np, real_t *nq, real_t *b0p, real_t *b1p, real_t *b2p,
                                                     real_t *b0q, real_t *b1q, real_t *b2q, real_t *v0p, real_t *v1p,
                                                     real_t *v2p, real_t *v0q, real_t *v1q, real_t *v2q)
{
  const int sw = *np < *nq;
  real_t t;
  sls_cswap(sw, b0p, b0q);
  sls_cswap(sw, b1p, b1q);
  sls_cswap(sw, b2p, b2q);
  sls_cswap(sw, v0p, v0q);
  sls_cswap(sw, v1p, v1q);
  sls_cswap(sw, v2p, v2q);
  t = *np;
  *np = sw ? *nq : t;
  *nq = sw ? t : *nq;
}

/* One Givens rotation of rows p, q of B that zeroes bqk (bpk the pivot,
 * the other two columns' entries alongside), accumulated into the columns
 * p, q of U (U <- U G^T). */
__attribute__((always_inline)) inline void sls_fgivens(real_t *bpk, real_t *bqk, real_t *bp1, real_t *bq1, real_t *bp2,
                                                       real_t *bq2, real_t *u0p, real_t *u1p, real_t *u2p, real_t *u0q,
                                                       real_t *u1q, real_t *u2q)
{
  const real_t a = *bpk, b = *bqk, n2 = a * a + b * b;
  const int tiny = n2 < (real_t)SLS_FG_TINY;
  const real_t r = sls_rsqrt(n2);
  const real_t c = tiny ? (real_t)1 : a * r, s = tiny ? (real_t)0 : b * r;
  real_t x;
  *bpk = c * a + s * b;
  *bqk = c * b - s * a;
  x = *bp1;
  *bp1 = c * x + s * *bq1;
  *bq1 = c * *bq1 - s * x;
  x = *bp2;
  *bp2 = c * x + s * *bq2;
  *bq2 = c * *bq2 - s * x;
  x = *u0p;
  *u0p = c * x + s * *u0q;
  *u0q = c * *u0q - s * x;
  x = *u1p;
  *u1p = c * x + s * *u1q;
  *u1q = c * *u1q - s * x;
  x = *u2p;
  *u2p = c * x + s * *u2q;
  *u2q = c * *u2q - s * x;
}

/* V's columns made orthonormal again (Gram-Schmidt on the first two, the
 * third their cross product): each rotation's (c, s) is normalised to
 * about 1e-7 only, and over the sweeps that drift would add up. */
__attribute__((always_inline)) inline void sls_orthonormalize(real_t *a0, real_t *a1, real_t *a2, real_t *b0,
                                                              real_t *b1, real_t *b2, real_t *c0, real_t *c1,
                                                              real_t *c2)
{
  real_t r = sls_rsqrt(*a0 * *a0 + *a1 * *a1 + *a2 * *a2), d;
  *a0 *= r;
  *a1 *= r;
  *a2 *= r;
  d = *a0 * *b0 + *a1 * *b1 + *a2 * *b2;
  *b0 -= d * *a0;
  *b1 -= d * *a1;
  *b2 -= d * *a2;
  r = sls_rsqrt(*b0 * *b0 + *b1 * *b1 + *b2 * *b2);
  *b0 *= r;
  *b1 *= r;
  *b2 *= r;
  *c0 = *a1 * *b2 - *a2 * *b1;
  *c1 = *a2 * *b0 - *a0 * *b2;
  *c2 = *a0 * *b1 - *a1 * *b0;
}

__attribute__((always_inline)) inline sls_svd3_t sls_svd3_fast(real_t a00, real_t a01, real_t a02, real_t a10,
                                                               real_t a11, real_t a12, real_t a20, real_t a21,
                                                               real_t a22)
{
  sls_svd3_t o;
  /* A scaled to unit Frobenius norm: A^T A then neither overflows nor
   * underflows in float */
  const real_t fr =
      a00 * a00 + a01 * a01 + a02 * a02 + a10 * a10 + a11 * a11 + a12 * a12 + a20 * a20 + a21 * a21 + a22 * a22;
  const real_t f = fr > (real_t)0 ? sls_rsqrt(fr) : (real_t)1, fi = fr > (real_t)0 ? fr * f : (real_t)0;
  const real_t b00 = a00 * f, b01 = a01 * f, b02 = a02 * f, b10 = a10 * f, b11 = a11 * f, b12 = a12 * f;
  const real_t b20 = a20 * f, b21 = a21 * f, b22 = a22 * f;
  real_t s00 = b00 * b00 + b10 * b10 + b20 * b20, s01 = b00 * b01 + b10 * b11 + b20 * b21;
  real_t s02 = b00 * b02 + b10 * b12 + b20 * b22, s11 = b01 * b01 + b11 * b11 + b21 * b21;
  real_t s12 = b01 * b02 + b11 * b12 + b21 * b22, s22 = b02 * b02 + b12 * b12 + b22 * b22;
  real_t c00, c01, c02, c10, c11, c12, c20, c21, c22, n0, n1, n2;
  o.v00 = 1, o.v01 = 0, o.v02 = 0, o.v10 = 0, o.v11 = 1, o.v12 = 0, o.v20 = 0, o.v21 = 0, o.v22 = 1;
#pragma unroll
  for (int k = 0; k < SLS_FJ_SWEEPS; k++) {
    /* planes (0, 1), (0, 2), (1, 2); the third row r's entries against p, q */
    sls_fjrot(&s00, &s11, &s01, &s02, &s12, &o.v00, &o.v10, &o.v20, &o.v01, &o.v11, &o.v21);
    sls_fjrot(&s00, &s22, &s02, &s01, &s12, &o.v00, &o.v10, &o.v20, &o.v02, &o.v12, &o.v22);
    sls_fjrot(&s11, &s22, &s12, &s01, &s02, &o.v01, &o.v11, &o.v21, &o.v02, &o.v12, &o.v22);
  }
#pragma unroll
  for (int k = 0; k < SLS_FJ_EXACT_SWEEPS; k++) {
    sls_fjrot_exact(&s00, &s11, &s01, &s02, &s12, &o.v00, &o.v10, &o.v20, &o.v01, &o.v11, &o.v21);
    sls_fjrot_exact(&s00, &s22, &s02, &s01, &s12, &o.v00, &o.v10, &o.v20, &o.v02, &o.v12, &o.v22);
    sls_fjrot_exact(&s11, &s22, &s12, &s01, &s02, &o.v01, &o.v11, &o.v21, &o.v02, &o.v12, &o.v22);
  }
  sls_orthonormalize(&o.v00, &o.v10, &o.v20, &o.v01, &o.v11, &o.v21, &o.v02, &o.v12, &o.v22);
  /* B = A V (scaled), columns sorted by length */
  c00 = b00 * o.v00 + b01 * o.v10 + b02 * o.v20;
  c10 = b10 * o.v00 + b11 * o.v10 + b12 * o.v20;
  c20 = b20 * o.v00 + b21 * o.v10 + b22 * o.v20;
  c01 = b00 * o.v01 + b01 * o.v11 + b02 * o.v21;
  c11 = b10 * o.v01 + b11 * o.v11 + b12 * o.v21;
  c21 = b20 * o.v01 + b21 * o.v11 + b22 * o.v21;
  c02 = b00 * o.v02 + b01 * o.v12 + b02 * o.v22;
  c12 = b10 * o.v02 + b11 * o.v12 + b12 * o.v22;
  c22 = b20 * o.v02 + b21 * o.v12 + b22 * o.v22;
  n0 = c00 * c00 + c10 * c10 + c20 * c20;
  n1 = c01 * c01 + c11 * c11 + c21 * c21;
  n2 = c02 * c02 + c12 * c12 + c22 * c22;
  sls_fsort(&n0, &n1, &c00, &c10, &c20, &c01, &c11, &c21, &o.v00, &o.v10, &o.v20, &o.v01, &o.v11, &o.v21);
  sls_fsort(&n0, &n2, &c00, &c10, &c20, &c02, &c12, &c22, &o.v00, &o.v10, &o.v20, &o.v02, &o.v12, &o.v22);
  sls_fsort(&n1, &n2, &c01, &c11, &c21, &c02, &c12, &c22, &o.v01, &o.v11, &o.v21, &o.v02, &o.v12, &o.v22);
  /* QR by Givens: rows (0, 1) and (0, 2) on column 0, rows (1, 2) on column 1 */
  o.u00 = 1, o.u01 = 0, o.u02 = 0, o.u10 = 0, o.u11 = 1, o.u12 = 0, o.u20 = 0, o.u21 = 0, o.u22 = 1;
  sls_fgivens(&c00, &c10, &c01, &c11, &c02, &c12, &o.u00, &o.u10, &o.u20, &o.u01, &o.u11, &o.u21);
  sls_fgivens(&c00, &c20, &c01, &c21, &c02, &c22, &o.u00, &o.u10, &o.u20, &o.u02, &o.u12, &o.u22);
  sls_fgivens(&c11, &c21, &c10, &c20, &c12, &c22, &o.u01, &o.u11, &o.u21, &o.u02, &o.u12, &o.u22);
  /* R's diagonal, made non-negative with U's columns; back to A's scale */
  o.s0 = SLS_ABS(c00) * fi;
  o.s1 = SLS_ABS(c11) * fi;
  o.s2 = SLS_ABS(c22) * fi;
  o.u00 = c00 < 0 ? -o.u00 : o.u00, o.u10 = c00 < 0 ? -o.u10 : o.u10, o.u20 = c00 < 0 ? -o.u20 : o.u20;
  o.u01 = c11 < 0 ? -o.u01 : o.u01, o.u11 = c11 < 0 ? -o.u11 : o.u11, o.u21 = c11 < 0 ? -o.u21 : o.u21;
  o.u02 = c22 < 0 ? -o.u02 : o.u02, o.u12 = c22 < 0 ? -o.u12 : o.u12, o.u22 = c22 < 0 ? -o.u22 : o.u22;
  /* ties that rounding put out of order, as in the exact route */
  o.s1 = fmin(o.s1, o.s0);
  o.s2 = fmin(o.s2, o.s1);
  return o;
}

/* The route of the precision: exact Jacobi in double (SLS_SVD3), the
 * approximate one above in float. */
__attribute__((always_inline)) inline sls_svd3_t sls_svd3_of(real_t a00, real_t a01, real_t a02, real_t a10, real_t a11,
                                                             real_t a12, real_t a20, real_t a21, real_t a22)
{
#ifdef SLS_DOUBLE
  sls_svd3_t o;
  SLS_SVD3(a00, a01, a02, a10, a11, a12, a20, a21, a22, o.s0, o.s1, o.s2, o.u00, o.u01, o.u02, o.u10, o.u11, o.u12,
           o.u20, o.u21, o.u22, o.v00, o.v01, o.v02, o.v10, o.v11, o.v12, o.v20, o.v21, o.v22);
  return o;
#else
  return sls_svd3_fast(a00, a01, a02, a10, a11, a12, a20, a21, a22);
#endif
}

/* Standalone batched 3x3 SVD (for the bench and for tests) of n matrices.
 * Every array is plane by plane (structure of arrays): entry (r, c) of
 * matrix i is a[(3 r + c) n + i], likewise U in u and V in v, and singular
 * value k (descending) is s[k n + i].  Consecutive entries of one matrix
 * would be packed by LLVM's SLP vectoriser into short vectors, and then the
 * loop vectoriser that PoCL relies on across work-items gives up ("instruction
 * return type cannot be vectorized"); planes also make every access
 * unit-stride across work-items. */
__kernel void sls_svd3(const uint n, __global const real_t *a, __global real_t *s, __global real_t *u,
                       __global real_t *v)
{
  /* padded work-items redo the last matrix and store the same values:
   * a clamp instead of an early return keeps the kernel one basic block */
  const uint i = min((uint)get_global_id(0), n - 1);
  const sls_svd3_t o =
      sls_svd3_of(a[i], a[(size_t)n + i], a[(size_t)2 * n + i], a[(size_t)3 * n + i], a[(size_t)4 * n + i],
                  a[(size_t)5 * n + i], a[(size_t)6 * n + i], a[(size_t)7 * n + i], a[(size_t)8 * n + i]);
  s[i] = o.s0;
  s[(size_t)n + i] = o.s1;
  s[(size_t)2 * n + i] = o.s2;
  u[i] = o.u00;
  u[(size_t)n + i] = o.u01;
  u[(size_t)2 * n + i] = o.u02;
  u[(size_t)3 * n + i] = o.u10;
  u[(size_t)4 * n + i] = o.u11;
  u[(size_t)5 * n + i] = o.u12;
  u[(size_t)6 * n + i] = o.u20;
  u[(size_t)7 * n + i] = o.u21;
  u[(size_t)8 * n + i] = o.u22;
  v[i] = o.v00;
  v[(size_t)n + i] = o.v01;
  v[(size_t)2 * n + i] = o.v02;
  v[(size_t)3 * n + i] = o.v10;
  v[(size_t)4 * n + i] = o.v11;
  v[(size_t)5 * n + i] = o.v12;
  v[(size_t)6 * n + i] = o.v20;
  v[(size_t)7 * n + i] = o.v21;
  v[(size_t)8 * n + i] = o.v22;
}
