/* Per-problem solve: from the moments record to the map record (Table 1 of
 * the paper for H, and the F, G and H-user variants).  One work-item per
 * problem, straight-line scalar code on named scalars (see linalg3.cl). */

#ifndef SLS_ORIENT_MIN
#define SLS_ORIENT_MIN 1e-3
#endif

/* out = C V diag(i0, i1, i2) V^T: C times the (pseudo-)inverse of the
 * symmetric matrix whose eigenvectors are the columns of V and whose
 * inverted (or zeroed) eigenvalues are i0..i2. */
#define SLS_MUL_PINV(c00, c01, c02, c10, c11, c12, c20, c21, c22, v00, v01, v02, v10, v11, v12, v20, v21, v22, i0, i1, \
                     i2, o00, o01, o02, o10, o11, o12, o20, o21, o22)                                                  \
  do {                                                                                                                 \
    real_t pv_b00 = ((c00)*v00 + (c01)*v10 + (c02)*v20) * (i0);                                                        \
    real_t pv_b01 = ((c00)*v01 + (c01)*v11 + (c02)*v21) * (i1);                                                        \
    real_t pv_b02 = ((c00)*v02 + (c01)*v12 + (c02)*v22) * (i2);                                                        \
    real_t pv_b10 = ((c10)*v00 + (c11)*v10 + (c12)*v20) * (i0);                                                        \
    real_t pv_b11 = ((c10)*v01 + (c11)*v11 + (c12)*v21) * (i1);                                                        \
    real_t pv_b12 = ((c10)*v02 + (c11)*v12 + (c12)*v22) * (i2);                                                        \
    real_t pv_b20 = ((c20)*v00 + (c21)*v10 + (c22)*v20) * (i0);                                                        \
    real_t pv_b21 = ((c20)*v01 + (c21)*v11 + (c22)*v21) * (i1);                                                        \
    real_t pv_b22 = ((c20)*v02 + (c21)*v12 + (c22)*v22) * (i2);                                                        \
    o00 = pv_b00 * v00 + pv_b01 * v01 + pv_b02 * v02;                                                                  \
    o01 = pv_b00 * v10 + pv_b01 * v11 + pv_b02 * v12;                                                                  \
    o02 = pv_b00 * v20 + pv_b01 * v21 + pv_b02 * v22;                                                                  \
    o10 = pv_b10 * v00 + pv_b11 * v01 + pv_b12 * v02;                                                                  \
    o11 = pv_b10 * v10 + pv_b11 * v11 + pv_b12 * v12;                                                                  \
    o12 = pv_b10 * v20 + pv_b11 * v21 + pv_b12 * v22;                                                                  \
    o20 = pv_b20 * v00 + pv_b21 * v01 + pv_b22 * v02;                                                                  \
    o21 = pv_b20 * v10 + pv_b21 * v11 + pv_b22 * v12;                                                                  \
    o22 = pv_b20 * v20 + pv_b21 * v21 + pv_b22 * v22;                                                                  \
  } while (0)

/* Field f of the moments record of the current problem. */
#define SLS_M(f) M[(size_t)(f)*stride]

/* Store v as field f of a map record, 0 for a problem without a map. */
__attribute__((always_inline)) inline void sls_put(__global real_t *R, uint f, uint stride, int ok, real_t v)
{
  R[(size_t)f * stride] = ok ? v : (real_t)0;
}

/* A map being built: phi(z) = A ((z - ox) - p) + q + oy, with the
 * decision so far. */
typedef struct sls_solved {
  real_t a00, a01, a02, a10, a11, a12, a20, a21, a22;
  real_t p0, p1, p2, q0, q1, q2;
  real_t ux0, ux1, ux2, uy0, uy1, uy2;
  real_t s0, s1, s2;
  int st, kc;
} sls_solved_t;

/* C N^+ for the symmetric N (n00 n01 n02 n11 n12 n22) and the 3x3 C, by
 * the Jacobi eigenvectors of N; the rank rule is on the singular values of
 * the point matrix, the square roots of N's eigenvalues.  *full: N has
 * full rank under tau. */
__attribute__((always_inline)) inline void sls_fit_pinv(const real_t n00, const real_t n01, const real_t n02,
                                                        const real_t n11, const real_t n12, const real_t n22,
                                                        const real_t *c, const real_t tau, real_t *f, int *full)
{
  real_t l0, l1, l2, e00, e01, e02, e10, e11, e12, e20, e21, e22;
  real_t w0, w1, w2, i0, i1, i2;
  SLS_EIGSYM3(n00, n01, n02, n11, n12, n22, l0, l1, l2, e00, e01, e02, e10, e11, e12, e20, e21, e22);
  w0 = sqrt(fmax(l0, (real_t)0));
  w1 = sqrt(fmax(l1, (real_t)0));
  w2 = sqrt(fmax(l2, (real_t)0));
  i0 = w0 > (real_t)0 ? (real_t)1 / l0 : (real_t)0;
  i1 = w1 > tau * w0 ? (real_t)1 / l1 : (real_t)0;
  i2 = w2 > tau * w0 ? (real_t)1 / l2 : (real_t)0;
  *full = w0 > (real_t)0 && w1 > tau * w0 && w2 > tau * w0;
  SLS_MUL_PINV(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], e00, e01, e02, e10, e11, e12, e20, e21, e22, i0,
               i1, i2, f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8]);
}

/* Table 1, STEPs 3 and 4 for H: uX, uY from the pseudo-normals (case 3a,
 * rank 3) or from the kernel of A_F and the complement of its range, with
 * the signs taken from the pseudo-normals (3b); then
 * A = A_F (I - uX uX^T) + uY uX^T.  f: A_F. */
__attribute__((always_inline)) inline void sls_decide_h(__global const real_t *M, const uint stride, const real_t tau,
                                                        const real_t *f, const sls_svd3_t *sv, const int r,
                                                        sls_solved_t *o)
{
  const real_t ax0 = SLS_M(SLS_MF_AX), ax1 = SLS_M(SLS_MF_AX + 1), ax2 = SLS_M(SLS_MF_AX + 2);
  const real_t ay0 = SLS_M(SLS_MF_AY), ay1 = SLS_M(SLS_MF_AY + 1), ay2 = SLS_M(SLS_MF_AY + 2);
  const real_t nax = sqrt(ax0 * ax0 + ax1 * ax1 + ax2 * ax2);
  const real_t nay = sqrt(ay0 * ay0 + ay1 * ay1 + ay2 * ay2);
  const real_t nx0 = ax0 / nax, nx1 = ax1 / nax, nx2 = ax2 / nax;
  const real_t ny0 = ay0 / nay, ny1 = ay1 / nay, ny2 = ay2 / nay;
  const real_t dx = sv->v02 * nx0 + sv->v12 * nx1 + sv->v22 * nx2;
  const real_t dy = sv->u02 * ny0 + sv->u12 * ny1 + sv->u22 * ny2;
  const real_t fx = dx < (real_t)0 ? (real_t)-1 : (real_t)1;
  const real_t fy = dy < (real_t)0 ? (real_t)-1 : (real_t)1;
  const int has_normals = nax > tau * SLS_M(SLS_MF_QX) && nay > tau * SLS_M(SLS_MF_QY);
  const int three = r == 3;
  const int oriented = SLS_ABS(dx) >= (real_t)SLS_ORIENT_MIN && SLS_ABS(dy) >= (real_t)SLS_ORIENT_MIN;
  real_t h0, h1, h2;
  o->kc = r <= 1 ? SLS_CASE_3C : (three ? SLS_CASE_3A : SLS_CASE_3B);
  o->st = o->st != SLS_ST_OK  ? o->st
      : r <= 1                ? SLS_ST_DEGENERATE
      : !has_normals          ? SLS_ST_NO_PSEUDO_NORMAL
      : (!three && !oriented) ? SLS_ST_NO_ORIENTATION
                              : SLS_ST_OK;
  o->ux0 = three ? nx0 : fx * sv->v02;
  o->ux1 = three ? nx1 : fx * sv->v12;
  o->ux2 = three ? nx2 : fx * sv->v22;
  o->uy0 = three ? ny0 : fy * sv->u02;
  o->uy1 = three ? ny1 : fy * sv->u12;
  o->uy2 = three ? ny2 : fy * sv->u22;
  /* STEP 4 */
  h0 = o->uy0 - (f[0] * o->ux0 + f[1] * o->ux1 + f[2] * o->ux2);
  h1 = o->uy1 - (f[3] * o->ux0 + f[4] * o->ux1 + f[5] * o->ux2);
  h2 = o->uy2 - (f[6] * o->ux0 + f[7] * o->ux1 + f[8] * o->ux2);
  o->a00 += h0 * o->ux0, o->a01 += h0 * o->ux1, o->a02 += h0 * o->ux2;
  o->a10 += h1 * o->ux0, o->a11 += h1 * o->ux1, o->a12 += h1 * o->ux2;
  o->a20 += h2 * o->ux0, o->a21 += h2 * o->ux1, o->a22 += h2 * o->ux2;
}

/* H with the caller's uX, uY (eq. 8): A = (Syx + uY uX^T)(Sxx + uX uX^T)^-1;
 * uX, uY plane by plane like the records: u[k * stride + p]. */
__attribute__((always_inline)) inline void sls_decide_hu(__global const real_t *M, __global const real_t *U,
                                                         const uint stride, const real_t tau, sls_solved_t *o)
{
  const real_t ux0 = U[0], ux1 = U[stride], ux2 = U[(size_t)2 * stride];
  const real_t uy0 = U[(size_t)3 * stride], uy1 = U[(size_t)4 * stride], uy2 = U[(size_t)5 * stride];
  const int ufin = isfinite(ux0) & isfinite(ux1) & isfinite(ux2) & isfinite(uy0) & isfinite(uy1) & isfinite(uy2);
  const real_t c[9] = {
      SLS_M(SLS_MF_YX) + uy0 * ux0,     SLS_M(SLS_MF_YX + 1) + uy0 * ux1, SLS_M(SLS_MF_YX + 2) + uy0 * ux2,
      SLS_M(SLS_MF_YX + 3) + uy1 * ux0, SLS_M(SLS_MF_YX + 4) + uy1 * ux1, SLS_M(SLS_MF_YX + 5) + uy1 * ux2,
      SLS_M(SLS_MF_YX + 6) + uy2 * ux0, SLS_M(SLS_MF_YX + 7) + uy2 * ux1, SLS_M(SLS_MF_YX + 8) + uy2 * ux2};
  real_t a[9];
  int full;
  sls_fit_pinv(SLS_M(SLS_MF_XX) + ux0 * ux0, SLS_M(SLS_MF_XX + 1) + ux0 * ux1, SLS_M(SLS_MF_XX + 2) + ux0 * ux2,
               SLS_M(SLS_MF_XX + 3) + ux1 * ux1, SLS_M(SLS_MF_XX + 4) + ux1 * ux2, SLS_M(SLS_MF_XX + 5) + ux2 * ux2, c,
               tau, a, &full);
  o->a00 = a[0], o->a01 = a[1], o->a02 = a[2], o->a10 = a[3], o->a11 = a[4], o->a12 = a[5];
  o->a20 = a[6], o->a21 = a[7], o->a22 = a[8];
  o->ux0 = ux0, o->ux1 = ux1, o->ux2 = ux2, o->uy0 = uy0, o->uy1 = uy1, o->uy2 = uy2;
  o->kc = SLS_CASE_H_USER;
  o->st = o->st != SLS_ST_OK ? o->st : !ufin ? SLS_ST_BAD_VALUE : !full ? SLS_ST_SINGULAR : SLS_ST_OK;
}

/* The map record of a problem (0 where it has no map), its status, case. */
__attribute__((always_inline)) inline void sls_store_map(__global real_t *R, const uint stride, const sls_solved_t *o,
                                                         __global int *status, __global int *kase)
{
  const int ok = o->st == SLS_ST_OK;
  sls_put(R, SLS_PF_A + 0, stride, ok, o->a00);
  sls_put(R, SLS_PF_A + 1, stride, ok, o->a01);
  sls_put(R, SLS_PF_A + 2, stride, ok, o->a02);
  sls_put(R, SLS_PF_A + 3, stride, ok, o->a10);
  sls_put(R, SLS_PF_A + 4, stride, ok, o->a11);
  sls_put(R, SLS_PF_A + 5, stride, ok, o->a12);
  sls_put(R, SLS_PF_A + 6, stride, ok, o->a20);
  sls_put(R, SLS_PF_A + 7, stride, ok, o->a21);
  sls_put(R, SLS_PF_A + 8, stride, ok, o->a22);
  sls_put(R, SLS_PF_P + 0, stride, ok, o->p0);
  sls_put(R, SLS_PF_P + 1, stride, ok, o->p1);
  sls_put(R, SLS_PF_P + 2, stride, ok, o->p2);
  sls_put(R, SLS_PF_Q + 0, stride, ok, o->q0);
  sls_put(R, SLS_PF_Q + 1, stride, ok, o->q1);
  sls_put(R, SLS_PF_Q + 2, stride, ok, o->q2);
  sls_put(R, SLS_PF_UX + 0, stride, ok, o->ux0);
  sls_put(R, SLS_PF_UX + 1, stride, ok, o->ux1);
  sls_put(R, SLS_PF_UX + 2, stride, ok, o->ux2);
  sls_put(R, SLS_PF_UY + 0, stride, ok, o->uy0);
  sls_put(R, SLS_PF_UY + 1, stride, ok, o->uy1);
  sls_put(R, SLS_PF_UY + 2, stride, ok, o->uy2);
  sls_put(R, SLS_PF_SIGMA + 0, stride, ok, o->s0);
  sls_put(R, SLS_PF_SIGMA + 1, stride, ok, o->s1);
  sls_put(R, SLS_PF_SIGMA + 2, stride, ok, o->s2);
  *status = o->st;
  *kase = ok ? o->kc : ((o->st == SLS_ST_DEGENERATE && o->kc == SLS_CASE_3C) ? SLS_CASE_3C : SLS_CASE_NONE);
}

/* The whole solve of problem p for one functional.  Written once, inlined
 * into one kernel per functional so that the functional is a constant and
 * its branches fold away; everything that depends on the problem is a
 * select, and every output is stored unconditionally, so the code the
 * vectoriser sees is a single basic block.  The host pads the problem
 * arrays to the padded global size, so no bounds check is needed either. */
__attribute__((always_inline)) inline void sls_solve_one(const uint p, const uint stride, const int functional,
                                                         const real_t tau, __global const real_t *mom,
                                                         __global const real_t *uin, __global int *status,
                                                         __global int *kase, __global real_t *map)
{
  __global const real_t *M = mom + p;
  /* centroids relative to the problem's origins ox (cx) and oy (cy) */
  const real_t cx0 = SLS_M(SLS_MF_CX), cx1 = SLS_M(SLS_MF_CX + 1), cx2 = SLS_M(SLS_MF_CX + 2);
  const real_t cy0 = SLS_M(SLS_MF_CY), cy1 = SLS_M(SLS_MF_CY + 1), cy2 = SLS_M(SLS_MF_CY + 2);
  /* Knupp's shift d = cY - cX, in the shifted frame: (oy - ox) comes from
   * the arrays' own precision (exact for nearby layers), the centroid
   * offsets are of the problem's size; cY - cX of the absolute centroids
   * would lose every digit the offset from the origin takes. */
  const real_t o0 = SLS_M(SLS_MF_DO), o1 = SLS_M(SLS_MF_DO + 1), o2 = SLS_M(SLS_MF_DO + 2);
  const real_t d0 = o0 + (cy0 - cx0), d1 = o1 + (cy1 - cx1), d2 = o2 + (cy2 - cx2);
  /* G: sum x~ x~^T = Sxx + m d d^T and sum y~ x~^T = Syx + m d d^T (the
   * cross terms vanish because the centred points sum to zero) */
  const real_t g = functional == SLS_FN_G ? SLS_M(SLS_MF_M) : (real_t)0;
  const real_t c[9] = {
      SLS_M(SLS_MF_YX) + g * d0 * d0,     SLS_M(SLS_MF_YX + 1) + g * d0 * d1, SLS_M(SLS_MF_YX + 2) + g * d0 * d2,
      SLS_M(SLS_MF_YX + 3) + g * d1 * d0, SLS_M(SLS_MF_YX + 4) + g * d1 * d1, SLS_M(SLS_MF_YX + 5) + g * d1 * d2,
      SLS_M(SLS_MF_YX + 6) + g * d2 * d0, SLS_M(SLS_MF_YX + 7) + g * d2 * d1, SLS_M(SLS_MF_YX + 8) + g * d2 * d2};
  sls_solved_t o;
  sls_svd3_t sv;
  real_t f[9];
  int full, r;
  /* STEP 1: A_F (A_G for G) */
  sls_fit_pinv(SLS_M(SLS_MF_XX) + g * d0 * d0, SLS_M(SLS_MF_XX + 1) + g * d0 * d1, SLS_M(SLS_MF_XX + 2) + g * d0 * d2,
               SLS_M(SLS_MF_XX + 3) + g * d1 * d1, SLS_M(SLS_MF_XX + 4) + g * d1 * d2,
               SLS_M(SLS_MF_XX + 5) + g * d2 * d2, c, tau, f, &full);
  /* STEP 2: its SVD and rank */
  sv = sls_svd3_of(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8]);
  r = (sv.s0 > (real_t)0) + (sv.s1 > tau * sv.s0) + (sv.s2 > tau * sv.s0);
  o.a00 = f[0], o.a01 = f[1], o.a02 = f[2], o.a10 = f[3], o.a11 = f[4], o.a12 = f[5];
  o.a20 = f[6], o.a21 = f[7], o.a22 = f[8];
  o.p0 = cx0, o.p1 = cx1, o.p2 = cx2, o.q0 = cy0, o.q1 = cy1, o.q2 = cy2;
  o.ux0 = o.ux1 = o.ux2 = o.uy0 = o.uy1 = o.uy2 = 0;
  o.s0 = sv.s0, o.s1 = sv.s1, o.s2 = sv.s2;
  o.st = status[p];
  o.kc = SLS_CASE_NONE;
  if (functional == SLS_FN_F) {
    o.kc = SLS_CASE_F;
    o.st = o.st != SLS_ST_OK ? o.st : (r <= 1 ? SLS_ST_DEGENERATE : SLS_ST_OK);
  } else if (functional == SLS_FN_G) {
    o.kc = SLS_CASE_G;
    o.st = o.st != SLS_ST_OK ? o.st : (!full ? SLS_ST_SINGULAR : SLS_ST_OK);
    /* phi_G(z) = A_G (z - 2 cX + cY) + cX: p = cX - d relative to ox,
     * q = cX relative to oy */
    o.p0 = cx0 - d0, o.p1 = cx1 - d1, o.p2 = cx2 - d2;
    o.q0 = cx0 - o0, o.q1 = cx1 - o1, o.q2 = cx2 - o2;
  } else if (functional == SLS_FN_H) {
    sls_decide_h(M, stride, tau, f, &sv, r, &o);
  } else {
    sls_decide_hu(M, uin + p, stride, tau, &o);
  }
  sls_store_map(map + p, stride, &o, &status[p], &kase[p]);
}

/* One kernel per functional, so that the functional is a constant inside
 * it.  The global size is the chunk's padded problem count, which is also
 * the plane stride: padded work-items compute garbage in their own slots. */
__kernel void sls_solve_h(const uint stride, const real_t tau, __global const real_t *mom, __global const real_t *uin,
                          __global int *status, __global int *kase, __global real_t *map)
{
  sls_solve_one((uint)get_global_id(0), stride, SLS_FN_H, tau, mom, uin, status, kase, map);
}

__kernel void sls_solve_f(const uint stride, const real_t tau, __global const real_t *mom, __global const real_t *uin,
                          __global int *status, __global int *kase, __global real_t *map)
{
  sls_solve_one((uint)get_global_id(0), stride, SLS_FN_F, tau, mom, uin, status, kase, map);
}

__kernel void sls_solve_g(const uint stride, const real_t tau, __global const real_t *mom, __global const real_t *uin,
                          __global int *status, __global int *kase, __global real_t *map)
{
  sls_solve_one((uint)get_global_id(0), stride, SLS_FN_G, tau, mom, uin, status, kase, map);
}

__kernel void sls_solve_hu(const uint stride, const real_t tau, __global const real_t *mom, __global const real_t *uin,
                           __global int *status, __global int *kase, __global real_t *map)
{
  sls_solve_one((uint)get_global_id(0), stride, SLS_FN_H_USER, tau, mom, uin, status, kase, map);
}
