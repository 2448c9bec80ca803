/* Per-problem solve: from the moments record to the map record (Table 1 of
 * the paper for H, and the F, G and H-user variants).  One work-item per
 * problem, straight-line scalar code on named scalars (see linalg3.cl). */

#ifndef SLS_ORIENT_MIN
#define SLS_ORIENT_MIN 1e-3
#endif

/* out = C V diag(i0, i1, i2) V^T: C times the (pseudo-)inverse of the
 * symmetric matrix whose eigenvectors are the columns of V and whose
 * inverted (or zeroed) eigenvalues are i0..i2. */
#define SLS_MUL_PINV(c00, c01, c02, c10, c11, c12, c20, c21, c22, v00, v01, v02, v10, v11, v12,  \
                     v20, v21, v22, i0, i1, i2, o00, o01, o02, o10, o11, o12, o20, o21, o22)      \
  do {                                                                                            \
    real_t pv_b00 = ((c00) * v00 + (c01) * v10 + (c02) * v20) * (i0);                             \
    real_t pv_b01 = ((c00) * v01 + (c01) * v11 + (c02) * v21) * (i1);                             \
    real_t pv_b02 = ((c00) * v02 + (c01) * v12 + (c02) * v22) * (i2);                             \
    real_t pv_b10 = ((c10) * v00 + (c11) * v10 + (c12) * v20) * (i0);                             \
    real_t pv_b11 = ((c10) * v01 + (c11) * v11 + (c12) * v21) * (i1);                             \
    real_t pv_b12 = ((c10) * v02 + (c11) * v12 + (c12) * v22) * (i2);                             \
    real_t pv_b20 = ((c20) * v00 + (c21) * v10 + (c22) * v20) * (i0);                             \
    real_t pv_b21 = ((c20) * v01 + (c21) * v11 + (c22) * v21) * (i1);                             \
    real_t pv_b22 = ((c20) * v02 + (c21) * v12 + (c22) * v22) * (i2);                             \
    o00 = pv_b00 * v00 + pv_b01 * v01 + pv_b02 * v02;                                             \
    o01 = pv_b00 * v10 + pv_b01 * v11 + pv_b02 * v12;                                             \
    o02 = pv_b00 * v20 + pv_b01 * v21 + pv_b02 * v22;                                             \
    o10 = pv_b10 * v00 + pv_b11 * v01 + pv_b12 * v02;                                             \
    o11 = pv_b10 * v10 + pv_b11 * v11 + pv_b12 * v12;                                             \
    o12 = pv_b10 * v20 + pv_b11 * v21 + pv_b12 * v22;                                             \
    o20 = pv_b20 * v00 + pv_b21 * v01 + pv_b22 * v02;                                             \
    o21 = pv_b20 * v10 + pv_b21 * v11 + pv_b22 * v12;                                             \
    o22 = pv_b20 * v20 + pv_b21 * v21 + pv_b22 * v22;                                             \
  } while (0)

/* Field f of the moments record of the current problem. */
#define SLS_M(f) M[(size_t)(f) * stride]

/* Store v as field f of a map record, 0 for a problem without a map. */
__attribute__((always_inline)) inline void sls_put(__global real_t *R, uint f, uint stride, int ok, real_t v)
{
  R[(size_t)f * stride] = ok ? v : (real_t)0;
}

/* The whole solve of problem p for one functional.  Written once, inlined
 * into one kernel per functional so that the functional is a constant and
 * its branches fold away; everything that depends on the problem is a
 * select, and every output is stored unconditionally, so the code the
 * vectoriser sees is a single basic block.  The host pads the problem
 * arrays to the padded global size, so no bounds check is needed either. */
__attribute__((always_inline)) inline void sls_solve_one(
    const uint p, const uint stride, const int functional, const real_t tau, __global const real_t *mom,
    __global const real_t *uin, __global int *status, __global int *kase, __global real_t *map)
{
  __global const real_t *M = mom + p;
  __global real_t *R = map + p;
  int st = status[p], kc = SLS_CASE_NONE, r, full, ok;
  /* centroids relative to the problem's origins ox (cx) and oy (cy) */
  const real_t cx0 = SLS_M(SLS_MF_CX), cx1 = SLS_M(SLS_MF_CX + 1), cx2 = SLS_M(SLS_MF_CX + 2);
  const real_t cy0 = SLS_M(SLS_MF_CY), cy1 = SLS_M(SLS_MF_CY + 1), cy2 = SLS_M(SLS_MF_CY + 2);
  const real_t ax0 = SLS_M(SLS_MF_AX), ax1 = SLS_M(SLS_MF_AX + 1), ax2 = SLS_M(SLS_MF_AX + 2);
  const real_t ay0 = SLS_M(SLS_MF_AY), ay1 = SLS_M(SLS_MF_AY + 1), ay2 = SLS_M(SLS_MF_AY + 2);
  const real_t qx = SLS_M(SLS_MF_QX), qy = SLS_M(SLS_MF_QY), mm = SLS_M(SLS_MF_M);
  /* Knupp's shift d = cY - cX, in the shifted frame: (oy - ox) comes from
   * the arrays' own precision (exact for nearby layers), the centroid
   * offsets are of the problem's size; cY - cX of the absolute centroids
   * would lose every digit the offset from the origin takes. */
  const real_t o0 = SLS_M(SLS_MF_DO), o1 = SLS_M(SLS_MF_DO + 1), o2 = SLS_M(SLS_MF_DO + 2);
  const real_t d0 = o0 + (cy0 - cx0), d1 = o1 + (cy1 - cx1), d2 = o2 + (cy2 - cx2);
  /* G: sum x~ x~^T = Sxx + m d d^T and sum y~ x~^T = Syx + m d d^T (the
   * cross terms vanish because the centred points sum to zero) */
  const real_t g = functional == SLS_FN_G ? mm : (real_t)0;
  real_t l0, l1, l2, w0, w1, w2, i0, i1, i2;
  real_t e00, e01, e02, e10, e11, e12, e20, e21, e22;
  real_t f00, f01, f02, f10, f11, f12, f20, f21, f22;
  real_t s0, s1, s2;
  real_t uu02, uu12, uu22, vv02, vv12, vv22;
  real_t A00, A01, A02, A10, A11, A12, A20, A21, A22;
  real_t pp0 = cx0, pp1 = cx1, pp2 = cx2, q0 = cy0, q1 = cy1, q2 = cy2;
  real_t ux0 = 0, ux1 = 0, ux2 = 0, uy0 = 0, uy1 = 0, uy2 = 0;
  {
    const real_t n00 = SLS_M(SLS_MF_XX) + g * d0 * d0, n01 = SLS_M(SLS_MF_XX + 1) + g * d0 * d1, n02 = SLS_M(SLS_MF_XX + 2) + g * d0 * d2;
    const real_t n11 = SLS_M(SLS_MF_XX + 3) + g * d1 * d1, n12 = SLS_M(SLS_MF_XX + 4) + g * d1 * d2, n22 = SLS_M(SLS_MF_XX + 5) + g * d2 * d2;
    const real_t c00 = SLS_M(SLS_MF_YX) + g * d0 * d0, c01 = SLS_M(SLS_MF_YX + 1) + g * d0 * d1, c02 = SLS_M(SLS_MF_YX + 2) + g * d0 * d2;
    const real_t c10 = SLS_M(SLS_MF_YX + 3) + g * d1 * d0, c11 = SLS_M(SLS_MF_YX + 4) + g * d1 * d1, c12 = SLS_M(SLS_MF_YX + 5) + g * d1 * d2;
    const real_t c20 = SLS_M(SLS_MF_YX + 6) + g * d2 * d0, c21 = SLS_M(SLS_MF_YX + 7) + g * d2 * d1, c22 = SLS_M(SLS_MF_YX + 8) + g * d2 * d2;
    SLS_EIGSYM3(n00, n01, n02, n11, n12, n22, l0, l1, l2, e00, e01, e02, e10, e11, e12, e20, e21,
                e22);
    /* the eigenvalues are the squared singular values of the point matrix;
     * the rank rule is on those singular values */
    w0 = sqrt(fmax(l0, (real_t)0));
    w1 = sqrt(fmax(l1, (real_t)0));
    w2 = sqrt(fmax(l2, (real_t)0));
    i0 = w0 > (real_t)0 ? (real_t)1 / l0 : (real_t)0;
    i1 = w1 > tau * w0 ? (real_t)1 / l1 : (real_t)0;
    i2 = w2 > tau * w0 ? (real_t)1 / l2 : (real_t)0;
    full = w0 > (real_t)0 && w1 > tau * w0 && w2 > tau * w0;
    SLS_MUL_PINV(c00, c01, c02, c10, c11, c12, c20, c21, c22, e00, e01, e02, e10, e11, e12, e20,
                 e21, e22, i0, i1, i2, f00, f01, f02, f10, f11, f12, f20, f21, f22);
  }
  {
    /* only the third columns of U and V are used (case 3b) */
    const sls_svd3_t sv = sls_svd3_of(f00, f01, f02, f10, f11, f12, f20, f21, f22);
    s0 = sv.s0;
    s1 = sv.s1;
    s2 = sv.s2;
    uu02 = sv.u02;
    uu12 = sv.u12;
    uu22 = sv.u22;
    vv02 = sv.v02;
    vv12 = sv.v12;
    vv22 = sv.v22;
  }
  r = (s0 > (real_t)0) + (s1 > tau * s0) + (s2 > tau * s0);

  A00 = f00; A01 = f01; A02 = f02;
  A10 = f10; A11 = f11; A12 = f12;
  A20 = f20; A21 = f21; A22 = f22;

  if (functional == SLS_FN_F) {
    kc = SLS_CASE_F;
    st = st != SLS_ST_OK ? st : (r <= 1 ? SLS_ST_DEGENERATE : SLS_ST_OK);
  } else if (functional == SLS_FN_G) {
    kc = SLS_CASE_G;
    st = st != SLS_ST_OK ? st : (!full ? SLS_ST_SINGULAR : SLS_ST_OK);
    /* phi_G(z) = A_G (z - 2 cX + cY) + cX: p = cX - d relative to ox,
     * q = cX relative to oy */
    pp0 = cx0 - d0; pp1 = cx1 - d1; pp2 = cx2 - d2;
    q0 = cx0 - o0; q1 = cx1 - o1; q2 = cx2 - o2;
  } else if (functional == SLS_FN_H) {
    const real_t nax = sqrt(ax0 * ax0 + ax1 * ax1 + ax2 * ax2);
    const real_t nay = sqrt(ay0 * ay0 + ay1 * ay1 + ay2 * ay2);
    const real_t nx0 = ax0 / nax, nx1 = ax1 / nax, nx2 = ax2 / nax;
    const real_t ny0 = ay0 / nay, ny1 = ay1 / nay, ny2 = ay2 / nay;
    /* case 3b: the kernel of A_F and the complement of its range, with the
     * signs taken from the pseudo-normals (no flipping) */
    const real_t dx = vv02 * nx0 + vv12 * nx1 + vv22 * nx2;
    const real_t dy = uu02 * ny0 + uu12 * ny1 + uu22 * ny2;
    const real_t fx = dx < (real_t)0 ? (real_t)-1 : (real_t)1;
    const real_t fy = dy < (real_t)0 ? (real_t)-1 : (real_t)1;
    const int has_normals = nax > tau * qx && nay > tau * qy;
    const int three = r == 3;
    const int oriented = fabs(dx) >= (real_t)SLS_ORIENT_MIN && fabs(dy) >= (real_t)SLS_ORIENT_MIN;
    kc = r <= 1 ? SLS_CASE_3C : (three ? SLS_CASE_3A : SLS_CASE_3B);
    st = st != SLS_ST_OK ? st
         : r <= 1        ? SLS_ST_DEGENERATE
         : !has_normals  ? SLS_ST_NO_PSEUDO_NORMAL
         : (!three && !oriented) ? SLS_ST_NO_ORIENTATION
                                 : SLS_ST_OK;
    ux0 = three ? nx0 : fx * vv02; ux1 = three ? nx1 : fx * vv12; ux2 = three ? nx2 : fx * vv22;
    uy0 = three ? ny0 : fy * uu02; uy1 = three ? ny1 : fy * uu12; uy2 = three ? ny2 : fy * uu22;
    {
      /* STEP 4: A = A_F (I - uX uX^T) + uY uX^T */
      const real_t h0 = uy0 - (f00 * ux0 + f01 * ux1 + f02 * ux2);
      const real_t h1 = uy1 - (f10 * ux0 + f11 * ux1 + f12 * ux2);
      const real_t h2 = uy2 - (f20 * ux0 + f21 * ux1 + f22 * ux2);
      A00 += h0 * ux0; A01 += h0 * ux1; A02 += h0 * ux2;
      A10 += h1 * ux0; A11 += h1 * ux1; A12 += h1 * ux2;
      A20 += h2 * ux0; A21 += h2 * ux1; A22 += h2 * ux2;
    }
  } else {
    /* H with the caller's uX, uY (eq. 8):
     * A = (Syx + uY uX^T)(Sxx + uX uX^T)^-1 */
    /* uX, uY plane by plane too: u[k * stride + p] */
    __global const real_t *U = uin + p;
    real_t k0, k1, k2, o00, o01, o02, o10, o11, o12, o20, o21, o22;
    int ufin;
    ux0 = U[0]; ux1 = U[stride]; ux2 = U[(size_t)2 * stride];
    uy0 = U[(size_t)3 * stride]; uy1 = U[(size_t)4 * stride]; uy2 = U[(size_t)5 * stride];
    ufin = isfinite(ux0) & isfinite(ux1) & isfinite(ux2) & isfinite(uy0) & isfinite(uy1) &
           isfinite(uy2);
    kc = SLS_CASE_H_USER;
    SLS_EIGSYM3(SLS_M(SLS_MF_XX) + ux0 * ux0, SLS_M(SLS_MF_XX + 1) + ux0 * ux1, SLS_M(SLS_MF_XX + 2) + ux0 * ux2, SLS_M(SLS_MF_XX + 3) + ux1 * ux1,
                SLS_M(SLS_MF_XX + 4) + ux1 * ux2, SLS_M(SLS_MF_XX + 5) + ux2 * ux2, k0, k1, k2, o00, o01, o02, o10, o11, o12,
                o20, o21, o22);
    w0 = sqrt(fmax(k0, (real_t)0));
    w1 = sqrt(fmax(k1, (real_t)0));
    w2 = sqrt(fmax(k2, (real_t)0));
    full = w0 > (real_t)0 && w1 > tau * w0 && w2 > tau * w0;
    i0 = w0 > (real_t)0 ? (real_t)1 / k0 : (real_t)0;
    i1 = w1 > tau * w0 ? (real_t)1 / k1 : (real_t)0;
    i2 = w2 > tau * w0 ? (real_t)1 / k2 : (real_t)0;
    SLS_MUL_PINV(SLS_M(SLS_MF_YX) + uy0 * ux0, SLS_M(SLS_MF_YX + 1) + uy0 * ux1, SLS_M(SLS_MF_YX + 2) + uy0 * ux2, SLS_M(SLS_MF_YX + 3) + uy1 * ux0,
                 SLS_M(SLS_MF_YX + 4) + uy1 * ux1, SLS_M(SLS_MF_YX + 5) + uy1 * ux2, SLS_M(SLS_MF_YX + 6) + uy2 * ux0, SLS_M(SLS_MF_YX + 7) + uy2 * ux1,
                 SLS_M(SLS_MF_YX + 8) + uy2 * ux2, o00, o01, o02, o10, o11, o12, o20, o21, o22, i0, i1, i2, A00,
                 A01, A02, A10, A11, A12, A20, A21, A22);
    st = st != SLS_ST_OK ? st : !ufin ? SLS_ST_BAD_VALUE : !full ? SLS_ST_SINGULAR : SLS_ST_OK;
  }

  ok = st == SLS_ST_OK;
  kc = ok ? kc : ((st == SLS_ST_DEGENERATE && kc == SLS_CASE_3C) ? SLS_CASE_3C : SLS_CASE_NONE);
  sls_put(R, SLS_PF_A + 0, stride, ok, A00);
  sls_put(R, SLS_PF_A + 1, stride, ok, A01);
  sls_put(R, SLS_PF_A + 2, stride, ok, A02);
  sls_put(R, SLS_PF_A + 3, stride, ok, A10);
  sls_put(R, SLS_PF_A + 4, stride, ok, A11);
  sls_put(R, SLS_PF_A + 5, stride, ok, A12);
  sls_put(R, SLS_PF_A + 6, stride, ok, A20);
  sls_put(R, SLS_PF_A + 7, stride, ok, A21);
  sls_put(R, SLS_PF_A + 8, stride, ok, A22);
  sls_put(R, SLS_PF_P + 0, stride, ok, pp0);
  sls_put(R, SLS_PF_P + 1, stride, ok, pp1);
  sls_put(R, SLS_PF_P + 2, stride, ok, pp2);
  sls_put(R, SLS_PF_Q + 0, stride, ok, q0);
  sls_put(R, SLS_PF_Q + 1, stride, ok, q1);
  sls_put(R, SLS_PF_Q + 2, stride, ok, q2);
  sls_put(R, SLS_PF_UX + 0, stride, ok, ux0);
  sls_put(R, SLS_PF_UX + 1, stride, ok, ux1);
  sls_put(R, SLS_PF_UX + 2, stride, ok, ux2);
  sls_put(R, SLS_PF_UY + 0, stride, ok, uy0);
  sls_put(R, SLS_PF_UY + 1, stride, ok, uy1);
  sls_put(R, SLS_PF_UY + 2, stride, ok, uy2);
  sls_put(R, SLS_PF_SIGMA + 0, stride, ok, s0);
  sls_put(R, SLS_PF_SIGMA + 1, stride, ok, s1);
  sls_put(R, SLS_PF_SIGMA + 2, stride, ok, s2);
  status[p] = st;
  kase[p] = kc;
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
