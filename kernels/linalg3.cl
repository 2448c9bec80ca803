/* 3x3 linear algebra on named scalars.
 *
 * Everything here is a macro over scalar lvalues rather than a function over
 * arrays: PoCL only vectorises across work-items when the per-item code is
 * straight-line scalar code, and private arrays or non-inlined calls defeat
 * that.  The Jacobi sweeps are a fixed, unrolled sequence with no early exit
 * for the same reason (the control flow must be uniform across work-items).
 *
 * Matrices are written with row/column digits in their names: a01 is row 0,
 * column 1.  Eigenvectors and singular vectors are the columns of V and U.
 */

/* |x| as a maximum: LLVM 15's loop vectoriser (PoCL 3.1) rejects some
 * kernels that call fabs ("instruction return type cannot be vectorized"),
 * and one such call keeps the whole kernel scalar. */
#define SLS_ABS(x) fmax((x), -(x))

#ifdef SLS_DOUBLE
#define SLS_EPS DBL_EPSILON
#else
#define SLS_EPS FLT_EPSILON
#endif

/* One Jacobi rotation annihilating apq of a symmetric matrix; arp, arq are
 * the entries of the remaining row r against p and q; v?p, v?q are columns
 * p and q of the accumulated eigenvector matrix.  The rotation angle uses
 * the stable small-root formula (t = tan theta with |theta| <= pi/4); when
 * apq is already zero t is zero, so the rotation is the identity and no
 * branch is needed. */
#define SLS_JROT(app, aqq, apq, arp, arq, v0p, v0q, v1p, v1q, v2p, v2q)                                                \
  do {                                                                                                                 \
    real_t jr_d = (aqq) - (app);                                                                                       \
    real_t jr_h = sqrt(jr_d * jr_d + (real_t)4 * (apq) * (apq));                                                       \
    real_t jr_den = SLS_ABS(jr_d) + jr_h;                                                                              \
    real_t jr_sg = jr_d >= (real_t)0 ? (real_t)1 : (real_t)-1;                                                         \
    real_t jr_t = jr_den > (real_t)0 ? (real_t)2 * (apq)*jr_sg / jr_den : (real_t)0;                                   \
    real_t jr_c = (real_t)1 / sqrt(jr_t * jr_t + (real_t)1);                                                           \
    real_t jr_s = jr_t * jr_c;                                                                                         \
    real_t jr_x;                                                                                                       \
    (app) -= jr_t * (apq);                                                                                             \
    (aqq) += jr_t * (apq);                                                                                             \
    (apq) = (real_t)0;                                                                                                 \
    jr_x = (arp);                                                                                                      \
    (arp) = jr_c * jr_x - jr_s * (arq);                                                                                \
    (arq) = jr_s * jr_x + jr_c * (arq);                                                                                \
    jr_x = (v0p);                                                                                                      \
    (v0p) = jr_c * jr_x - jr_s * (v0q);                                                                                \
    (v0q) = jr_s * jr_x + jr_c * (v0q);                                                                                \
    jr_x = (v1p);                                                                                                      \
    (v1p) = jr_c * jr_x - jr_s * (v1q);                                                                                \
    (v1q) = jr_s * jr_x + jr_c * (v1q);                                                                                \
    jr_x = (v2p);                                                                                                      \
    (v2p) = jr_c * jr_x - jr_s * (v2q);                                                                                \
    (v2q) = jr_s * jr_x + jr_c * (v2q);                                                                                \
  } while (0)

/* One cyclic sweep (pairs 01, 02, 12), and eight of them written out.
 * Cyclic Jacobi converges quadratically; 8 sweeps reach rounding level for
 * any 3x3 symmetric matrix with margin.  They are unrolled by hand because
 * LLVM's loop vectoriser (which PoCL relies on across work-items) only
 * vectorises innermost loops: a sweep loop inside the work-item loop would
 * keep the whole kernel scalar. */
#define SLS_JSWEEP(a00, a01, a02, a11, a12, a22, v00, v01, v02, v10, v11, v12, v20, v21, v22)                          \
  do {                                                                                                                 \
    SLS_JROT(a00, a11, a01, a02, a12, v00, v01, v10, v11, v20, v21);                                                   \
    SLS_JROT(a00, a22, a02, a01, a12, v00, v02, v10, v12, v20, v22);                                                   \
    SLS_JROT(a11, a22, a12, a01, a02, v01, v02, v11, v12, v21, v22);                                                   \
  } while (0)
#define SLS_JSWEEP2(...)                                                                                               \
  do {                                                                                                                 \
    SLS_JSWEEP(__VA_ARGS__);                                                                                           \
    SLS_JSWEEP(__VA_ARGS__);                                                                                           \
  } while (0)
#define SLS_JSWEEP8(...)                                                                                               \
  do {                                                                                                                 \
    SLS_JSWEEP2(__VA_ARGS__);                                                                                          \
    SLS_JSWEEP2(__VA_ARGS__);                                                                                          \
    SLS_JSWEEP2(__VA_ARGS__);                                                                                          \
    SLS_JSWEEP2(__VA_ARGS__);                                                                                          \
  } while (0)

/* Swap eigenpair b in front of pair a when b's key is larger (descending). */
#define SLS_SORT_PAIR(ka, kb, a0, a1, a2, b0, b1, b2)                                                                  \
  do {                                                                                                                 \
    int sp_sw = (ka) < (kb);                                                                                           \
    real_t sp_t;                                                                                                       \
    sp_t = sp_sw ? (kb) : (ka);                                                                                        \
    (kb) = sp_sw ? (ka) : (kb);                                                                                        \
    (ka) = sp_t;                                                                                                       \
    sp_t = sp_sw ? (b0) : (a0);                                                                                        \
    (b0) = sp_sw ? (a0) : (b0);                                                                                        \
    (a0) = sp_t;                                                                                                       \
    sp_t = sp_sw ? (b1) : (a1);                                                                                        \
    (b1) = sp_sw ? (a1) : (b1);                                                                                        \
    (a1) = sp_t;                                                                                                       \
    sp_t = sp_sw ? (b2) : (a2);                                                                                        \
    (b2) = sp_sw ? (a2) : (b2);                                                                                        \
    (a2) = sp_t;                                                                                                       \
  } while (0)

/* Same, carrying a second vector along (singular value, v column, u column). */
#define SLS_SORT_PAIR2(ka, kb, a0, a1, a2, b0, b1, b2, c0, c1, c2, d0, d1, d2)                                         \
  do {                                                                                                                 \
    int sq_sw = (ka) < (kb);                                                                                           \
    real_t sq_t;                                                                                                       \
    sq_t = sq_sw ? (kb) : (ka);                                                                                        \
    (kb) = sq_sw ? (ka) : (kb);                                                                                        \
    (ka) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (b0) : (a0);                                                                                        \
    (b0) = sq_sw ? (a0) : (b0);                                                                                        \
    (a0) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (b1) : (a1);                                                                                        \
    (b1) = sq_sw ? (a1) : (b1);                                                                                        \
    (a1) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (b2) : (a2);                                                                                        \
    (b2) = sq_sw ? (a2) : (b2);                                                                                        \
    (a2) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (d0) : (c0);                                                                                        \
    (d0) = sq_sw ? (c0) : (d0);                                                                                        \
    (c0) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (d1) : (c1);                                                                                        \
    (d1) = sq_sw ? (c1) : (d1);                                                                                        \
    (c1) = sq_t;                                                                                                       \
    sq_t = sq_sw ? (d2) : (c2);                                                                                        \
    (d2) = sq_sw ? (c2) : (d2);                                                                                        \
    (c2) = sq_t;                                                                                                       \
  } while (0)

/* Eigen-decomposition of the symmetric positive semi-definite matrix
 * (m00 .. m22, upper triangle, any expressions): eigenvalues l0 >= l1 >= l2
 * and eigenvectors as columns of V.  The matrix is scaled by its trace first
 * (the sum of its eigenvalues), so that squares inside the rotations stay far
 * from overflow in float whatever the coordinate scale (a semi-definite
 * matrix has a non-negative diagonal, so its trace needs no absolute values). */
#define SLS_EIGSYM3(m00, m01, m02, m11, m12, m22, l0, l1, l2, v00, v01, v02, v10, v11, v12, v20, v21, v22)             \
  do {                                                                                                                 \
    real_t es_tr = (m00) + (m11) + (m22);                                                                              \
    real_t es_sc = es_tr > (real_t)0 ? (real_t)1 / es_tr : (real_t)1;                                                  \
    real_t es_a00 = (m00)*es_sc, es_a01 = (m01)*es_sc, es_a02 = (m02)*es_sc;                                           \
    real_t es_a11 = (m11)*es_sc, es_a12 = (m12)*es_sc, es_a22 = (m22)*es_sc;                                           \
    v00 = 1;                                                                                                           \
    v01 = 0;                                                                                                           \
    v02 = 0;                                                                                                           \
    v10 = 0;                                                                                                           \
    v11 = 1;                                                                                                           \
    v12 = 0;                                                                                                           \
    v20 = 0;                                                                                                           \
    v21 = 0;                                                                                                           \
    v22 = 1;                                                                                                           \
    SLS_JSWEEP8(es_a00, es_a01, es_a02, es_a11, es_a12, es_a22, v00, v01, v02, v10, v11, v12, v20, v21, v22);          \
    SLS_SORT_PAIR(es_a00, es_a11, v00, v10, v20, v01, v11, v21);                                                       \
    SLS_SORT_PAIR(es_a11, es_a22, v01, v11, v21, v02, v12, v22);                                                       \
    SLS_SORT_PAIR(es_a00, es_a11, v00, v10, v20, v01, v11, v21);                                                       \
    l0 = es_a00 / es_sc;                                                                                               \
    l1 = es_a11 / es_sc;                                                                                               \
    l2 = es_a22 / es_sc;                                                                                               \
  } while (0)

/* One-sided Jacobi rotation of columns p and q of C (and of V alongside):
 * the 2x2 symmetric Jacobi rotation of their Gram matrix, which makes the
 * two columns orthogonal.  Same stable small-angle formula as SLS_JROT;
 * orthogonal columns give t = 0 and no branch. */
#define SLS_CROT(c0p, c1p, c2p, c0q, c1q, c2q, v0p, v1p, v2p, v0q, v1q, v2q)                                           \
  do {                                                                                                                 \
    real_t cr_al = (c0p) * (c0p) + (c1p) * (c1p) + (c2p) * (c2p);                                                      \
    real_t cr_be = (c0q) * (c0q) + (c1q) * (c1q) + (c2q) * (c2q);                                                      \
    real_t cr_ga = (c0p) * (c0q) + (c1p) * (c1q) + (c2p) * (c2q);                                                      \
    real_t cr_d = cr_be - cr_al;                                                                                       \
    real_t cr_den = SLS_ABS(cr_d) + sqrt(cr_d * cr_d + (real_t)4 * cr_ga * cr_ga);                                     \
    real_t cr_sg = cr_d >= (real_t)0 ? (real_t)1 : (real_t)-1;                                                         \
    real_t cr_t = cr_den > (real_t)0 ? (real_t)2 * cr_ga * cr_sg / cr_den : (real_t)0;                                 \
    real_t cr_c = (real_t)1 / sqrt(cr_t * cr_t + (real_t)1);                                                           \
    real_t cr_s = cr_t * cr_c;                                                                                         \
    real_t cr_x;                                                                                                       \
    cr_x = (c0p);                                                                                                      \
    (c0p) = cr_c * cr_x - cr_s * (c0q);                                                                                \
    (c0q) = cr_s * cr_x + cr_c * (c0q);                                                                                \
    cr_x = (c1p);                                                                                                      \
    (c1p) = cr_c * cr_x - cr_s * (c1q);                                                                                \
    (c1q) = cr_s * cr_x + cr_c * (c1q);                                                                                \
    cr_x = (c2p);                                                                                                      \
    (c2p) = cr_c * cr_x - cr_s * (c2q);                                                                                \
    (c2q) = cr_s * cr_x + cr_c * (c2q);                                                                                \
    cr_x = (v0p);                                                                                                      \
    (v0p) = cr_c * cr_x - cr_s * (v0q);                                                                                \
    (v0q) = cr_s * cr_x + cr_c * (v0q);                                                                                \
    cr_x = (v1p);                                                                                                      \
    (v1p) = cr_c * cr_x - cr_s * (v1q);                                                                                \
    (v1q) = cr_s * cr_x + cr_c * (v1q);                                                                                \
    cr_x = (v2p);                                                                                                      \
    (v2p) = cr_c * cr_x - cr_s * (v2q);                                                                                \
    (v2q) = cr_s * cr_x + cr_c * (v2q);                                                                                \
  } while (0)

/* SVD of a general 3x3 matrix A = U diag(s) V^T, s0 >= s1 >= s2 >= 0.
 * V comes from the Jacobi eigenvectors of A^T A (A scaled by its Frobenius
 * norm first; a max-abs scaling would be safer against overflow, but a chain
 * of fmax/fabs keeps LLVM 15 from vectorising the kernel), but the singular values are the norms of the columns of A V
 * rather than square roots of eigenvalues: that keeps the small ones
 * accurate to rounding relative to s0 (sqrt(eps) otherwise).  The eigen
 * route leaves A V columns non-orthogonal by about eps s0^2 / s_k; two
 * one-sided Jacobi sweeps on them remove that, so a small s_k is accurate to
 * about eps s0 rather than eps s0^2 / s1.  U: the first
 * column is normalised, the second Gram-Schmidt-orthogonalised against it
 * (or any unit vector perpendicular when s1 is at rounding level), the third
 * is the cross product with the sign of the third column of A V, so U is
 * orthonormal to rounding even for rank-deficient A. */
#define SLS_SVD3(a00, a01, a02, a10, a11, a12, a20, a21, a22, s0, s1, s2, u00, u01, u02, u10, u11, u12, u20, u21, u22, \
                 v00, v01, v02, v10, v11, v12, v20, v21, v22)                                                          \
  do {                                                                                                                 \
    real_t sv_fr = (a00) * (a00) + (a01) * (a01) + (a02) * (a02) + (a10) * (a10) + (a11) * (a11) + (a12) * (a12) +     \
        (a20) * (a20) + (a21) * (a21) + (a22) * (a22);                                                                 \
    real_t sv_f = sv_fr > (real_t)0 ? (real_t)1 / sqrt(sv_fr) : (real_t)1;                                             \
    real_t sv_b00 = (a00)*sv_f, sv_b01 = (a01)*sv_f, sv_b02 = (a02)*sv_f;                                              \
    real_t sv_b10 = (a10)*sv_f, sv_b11 = (a11)*sv_f, sv_b12 = (a12)*sv_f;                                              \
    real_t sv_b20 = (a20)*sv_f, sv_b21 = (a21)*sv_f, sv_b22 = (a22)*sv_f;                                              \
    real_t sv_l0, sv_l1, sv_l2, sv_n, sv_d, sv_sg;                                                                     \
    real_t sv_c00, sv_c01, sv_c02, sv_c10, sv_c11, sv_c12, sv_c20, sv_c21, sv_c22;                                     \
    SLS_EIGSYM3(                                                                                                       \
        sv_b00 *sv_b00 + sv_b10 * sv_b10 + sv_b20 * sv_b20, sv_b00 * sv_b01 + sv_b10 * sv_b11 + sv_b20 * sv_b21,       \
        sv_b00 * sv_b02 + sv_b10 * sv_b12 + sv_b20 * sv_b22, sv_b01 * sv_b01 + sv_b11 * sv_b11 + sv_b21 * sv_b21,      \
        sv_b01 * sv_b02 + sv_b11 * sv_b12 + sv_b21 * sv_b22, sv_b02 * sv_b02 + sv_b12 * sv_b12 + sv_b22 * sv_b22,      \
        sv_l0, sv_l1, sv_l2, v00, v01, v02, v10, v11, v12, v20, v21, v22);                                             \
    /* columns of A V (unscaled A) */                                                                                  \
    sv_c00 = (a00)*v00 + (a01)*v10 + (a02)*v20;                                                                        \
    sv_c10 = (a10)*v00 + (a11)*v10 + (a12)*v20;                                                                        \
    sv_c20 = (a20)*v00 + (a21)*v10 + (a22)*v20;                                                                        \
    sv_c01 = (a00)*v01 + (a01)*v11 + (a02)*v21;                                                                        \
    sv_c11 = (a10)*v01 + (a11)*v11 + (a12)*v21;                                                                        \
    sv_c21 = (a20)*v01 + (a21)*v11 + (a22)*v21;                                                                        \
    sv_c02 = (a00)*v02 + (a01)*v12 + (a02)*v22;                                                                        \
    sv_c12 = (a10)*v02 + (a11)*v12 + (a12)*v22;                                                                        \
    sv_c22 = (a20)*v02 + (a21)*v12 + (a22)*v22;                                                                        \
    SLS_CROT(sv_c00, sv_c10, sv_c20, sv_c01, sv_c11, sv_c21, v00, v10, v20, v01, v11, v21);                            \
    SLS_CROT(sv_c00, sv_c10, sv_c20, sv_c02, sv_c12, sv_c22, v00, v10, v20, v02, v12, v22);                            \
    SLS_CROT(sv_c01, sv_c11, sv_c21, sv_c02, sv_c12, sv_c22, v01, v11, v21, v02, v12, v22);                            \
    SLS_CROT(sv_c00, sv_c10, sv_c20, sv_c01, sv_c11, sv_c21, v00, v10, v20, v01, v11, v21);                            \
    SLS_CROT(sv_c00, sv_c10, sv_c20, sv_c02, sv_c12, sv_c22, v00, v10, v20, v02, v12, v22);                            \
    SLS_CROT(sv_c01, sv_c11, sv_c21, sv_c02, sv_c12, sv_c22, v01, v11, v21, v02, v12, v22);                            \
    s0 = sqrt(sv_c00 * sv_c00 + sv_c10 * sv_c10 + sv_c20 * sv_c20);                                                    \
    s1 = sqrt(sv_c01 * sv_c01 + sv_c11 * sv_c11 + sv_c21 * sv_c21);                                                    \
    s2 = sqrt(sv_c02 * sv_c02 + sv_c12 * sv_c12 + sv_c22 * sv_c22);                                                    \
    /* The eigen order is the singular order up to rounding (the rotations                                             \
     * above are small-angle ones and keep the columns' roles), so ties that                                           \
     * rounding put out of order are clamped rather than re-sorted: a select                                           \
     * network here gets SLP-vectorised and then stops the loop vectoriser.  */                                        \
    s1 = fmin(s1, s0);                                                                                                 \
    s2 = fmin(s2, s1);                                                                                                 \
    /* U column 0 */                                                                                                   \
    sv_n = s0 > (real_t)0 ? (real_t)1 / s0 : (real_t)0;                                                                \
    u00 = s0 > (real_t)0 ? sv_c00 * sv_n : (real_t)1;                                                                  \
    u10 = sv_c10 * sv_n;                                                                                               \
    u20 = sv_c20 * sv_n;                                                                                               \
    /* U column 1: Gram-Schmidt, or a perpendicular of column 0 built on the                                           \
     * axis where column 0 is smallest */                                                                              \
    sv_d = sv_c01 * u00 + sv_c11 * u10 + sv_c21 * u20;                                                                 \
    sv_c01 -= sv_d * u00;                                                                                              \
    sv_c11 -= sv_d * u10;                                                                                              \
    sv_c21 -= sv_d * u20;                                                                                              \
    {                                                                                                                  \
      int sv_ok = s1 > (real_t)64 * SLS_EPS * s0;                                                                      \
      int sv_ax = SLS_ABS(u00) <= SLS_ABS(u10) && SLS_ABS(u00) <= SLS_ABS(u20);                                        \
      int sv_ay = !sv_ax && SLS_ABS(u10) <= SLS_ABS(u20);                                                              \
      int sv_az = !sv_ax && !sv_ay;                                                                                    \
      /* perpendicular = u0 x e_axis */                                                                                \
      real_t sv_p0 = sv_ay ? -u20 : (sv_az ? u10 : (real_t)0);                                                         \
      real_t sv_p1 = sv_ax ? u20 : (sv_az ? -u00 : (real_t)0);                                                         \
      real_t sv_p2 = sv_ax ? -u10 : (sv_ay ? u00 : (real_t)0);                                                         \
      u01 = sv_ok ? sv_c01 : sv_p0;                                                                                    \
      u11 = sv_ok ? sv_c11 : sv_p1;                                                                                    \
      u21 = sv_ok ? sv_c21 : sv_p2;                                                                                    \
      sv_n = sqrt(u01 * u01 + u11 * u11 + u21 * u21);                                                                  \
      sv_n = sv_n > (real_t)0 ? (real_t)1 / sv_n : (real_t)0;                                                          \
      u01 *= sv_n;                                                                                                     \
      u11 *= sv_n;                                                                                                     \
      u21 *= sv_n;                                                                                                     \
    }                                                                                                                  \
    /* U column 2 = +-(u0 x u1) */                                                                                     \
    u02 = u10 * u21 - u20 * u11;                                                                                       \
    u12 = u20 * u01 - u00 * u21;                                                                                       \
    u22 = u00 * u11 - u10 * u01;                                                                                       \
    sv_sg = (sv_c02 * u02 + sv_c12 * u12 + sv_c22 * u22) >= (real_t)0 ? (real_t)1 : (real_t)-1;                        \
    u02 *= sv_sg;                                                                                                      \
    u12 *= sv_sg;                                                                                                      \
    u22 *= sv_sg;                                                                                                      \
    (void)sv_l0;                                                                                                       \
    (void)sv_l1;                                                                                                       \
    (void)sv_l2;                                                                                                       \
  } while (0)
