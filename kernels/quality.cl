/* Hex quality: Knupp's f_shape and Verdict's min-corner shape.
 *
 * One work-item computes 8 hexes, one per lane of 8-wide vectors (the 8
 * nodes in 24 named vectors, the corners expanded by a macro, no private
 * arrays).  Why explicit vectors rather than one scalar work-item per hex:
 * PoCL's LLVM pipeline SLP-vectorises the scalar corner arithmetic into
 * 2-wide pieces before it builds the work-item loop, and the extractelements
 * that leaves behind stop the loop vectoriser ("instruction return type
 * cannot be vectorized", POCL_VECTORIZER_REMARKS=1), so the kernel ran one
 * hex at a time.  The host pads the hex list to a multiple of 8 (padding
 * hexes use node 0; their results are dropped).
 *
 * Verdict measures corner volumes on the element scaled to unit bounding-box
 * diagonal and calls anything at or below 2.22e-15 inverted; that is why the
 * shape path rescales while f_shape tests alpha > 0 on the raw coordinates.
 *
 * alpha^(2/3) without cbrt or pow: PoCL calls a scalar cbrt per lane (it
 * was half the run time of a 1 M-hex sweep) and pow's float accuracy is
 * several ulp worse on some devices.  r = alpha^(-1/3) comes from a
 * bit-pattern guess (the exponent divided by -3, error < 5.5e-2) refined by
 * Newton steps r += r (1 - alpha r^3) / 3, which square the error: 4 steps
 * give < 1e-15 in double, 3 give ~1 ulp in float (measured over 1e-300 ..
 * 1e300, resp. 1e-30 .. 1e30).  Then alpha^(2/3) = alpha r and
 * alpha^(-2/3) = r r, so f_shape divides by nothing per corner.
 *
 * min / max / tests are written as comparisons and select(): the fmin /
 * fmax / isfinite builtins are calls PoCL does not inline.
 */

#ifdef SLS_DOUBLE
typedef double8 sls_real8;
typedef long8 sls_mask8; /* comparisons of double8 */
#else
typedef float8 sls_real8;
typedef int8 sls_mask8;
#endif

#define SLS_MIN8(a, b) select((b), (a), (a) < (b))
#define SLS_MAX8(a, b) select((b), (a), (a) > (b))
#define SLS_FINITE8(a) ((a) - (a) == (sls_real8)0)

/* r = x^(-1/3) lane by lane for positive normal x; x below the smallest
 * normal is raised to it (the callers discard such corners). */
#ifdef SLS_DOUBLE
#define SLS_RCBRT(x, r)                                                                    \
  {                                                                                        \
    sls_real8 x_ = SLS_MAX8((x), (sls_real8)2.2250738585072014e-308);                      \
    uint8 hi_ = convert_uint8(as_ulong8(x_) >> 32);                                        \
    r = as_double8(convert_ulong8((uint8)0x553F63C0u - hi_ / (uint8)3u) << 32);            \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0 / 3.0);                   \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0 / 3.0);                   \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0 / 3.0);                   \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0 / 3.0);                   \
  }
#else
#define SLS_RCBRT(x, r)                                                                    \
  {                                                                                        \
    sls_real8 x_ = SLS_MAX8((x), (sls_real8)1.17549435e-38f);                              \
    r = as_float8((uint8)0x54A49028u - as_uint8(x_) / (uint8)3u);                          \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0f / 3.0f);                 \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0f / 3.0f);                 \
    r += r * ((sls_real8)1 - x_ * (r * r * r)) * (sls_real8)(1.0f / 3.0f);                 \
  }
#endif

#define SLS_CORNER(ox, oy, oz, ax_, ay_, az_, bx_, by_, bz_, cx_, cy_, cz_, ALPHA, NORM2) \
  {                                                                                        \
    sls_real8 ax = (ax_) - (ox), ay = (ay_) - (oy), az = (az_) - (oz);                     \
    sls_real8 bx = (bx_) - (ox), by = (by_) - (oy), bz = (bz_) - (oz);                     \
    sls_real8 cx = (cx_) - (ox), cy = (cy_) - (oy), cz = (cz_) - (oz);                     \
    ALPHA = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx); \
    NORM2 = ax * ax + ay * ay + az * az + bx * bx + by * by + bz * bz + cx * cx + cy * cy + cz * cz; \
  }

/* The corner table of ALGORITHM.md 3 over 24 vectors named P<node><axis>,
 * accumulated into the f_shape sum / validity mask and the shape minimum. */
#define SLS_ALL_CORNERS(P)                                                                  \
  SLS_ONE(P##0x, P##0y, P##0z, P##1x, P##1y, P##1z, P##3x, P##3y, P##3z, P##4x, P##4y, P##4z) \
  SLS_ONE(P##1x, P##1y, P##1z, P##2x, P##2y, P##2z, P##0x, P##0y, P##0z, P##5x, P##5y, P##5z) \
  SLS_ONE(P##2x, P##2y, P##2z, P##3x, P##3y, P##3z, P##1x, P##1y, P##1z, P##6x, P##6y, P##6z) \
  SLS_ONE(P##3x, P##3y, P##3z, P##0x, P##0y, P##0z, P##2x, P##2y, P##2z, P##7x, P##7y, P##7z) \
  SLS_ONE(P##4x, P##4y, P##4z, P##7x, P##7y, P##7z, P##5x, P##5y, P##5z, P##0x, P##0y, P##0z) \
  SLS_ONE(P##5x, P##5y, P##5z, P##4x, P##4y, P##4z, P##6x, P##6y, P##6z, P##1x, P##1y, P##1z) \
  SLS_ONE(P##6x, P##6y, P##6z, P##5x, P##5y, P##5z, P##7x, P##7y, P##7z, P##2x, P##2y, P##2z) \
  SLS_ONE(P##7x, P##7y, P##7z, P##6x, P##6y, P##6z, P##4x, P##4y, P##4z, P##3x, P##3y, P##3z)

/* Node K of the 8 hexes at hx (8 indices per hex) into S##x, S##y, S##z. */
#define SLS_LOAD8(K, S)                                                                     \
  const uint S##i0 = hx[K], S##i1 = hx[8 + K], S##i2 = hx[16 + K], S##i3 = hx[24 + K];     \
  const uint S##i4 = hx[32 + K], S##i5 = hx[40 + K], S##i6 = hx[48 + K], S##i7 = hx[56 + K]; \
  const sls_real8 S##x = (sls_real8)(xyz[3 * (size_t)S##i0], xyz[3 * (size_t)S##i1],       \
                                     xyz[3 * (size_t)S##i2], xyz[3 * (size_t)S##i3],       \
                                     xyz[3 * (size_t)S##i4], xyz[3 * (size_t)S##i5],       \
                                     xyz[3 * (size_t)S##i6], xyz[3 * (size_t)S##i7]);      \
  const sls_real8 S##y = (sls_real8)(xyz[3 * (size_t)S##i0 + 1], xyz[3 * (size_t)S##i1 + 1], \
                                     xyz[3 * (size_t)S##i2 + 1], xyz[3 * (size_t)S##i3 + 1], \
                                     xyz[3 * (size_t)S##i4 + 1], xyz[3 * (size_t)S##i5 + 1], \
                                     xyz[3 * (size_t)S##i6 + 1], xyz[3 * (size_t)S##i7 + 1]); \
  const sls_real8 S##z = (sls_real8)(xyz[3 * (size_t)S##i0 + 2], xyz[3 * (size_t)S##i1 + 2], \
                                     xyz[3 * (size_t)S##i2 + 2], xyz[3 * (size_t)S##i3 + 2], \
                                     xyz[3 * (size_t)S##i4 + 2], xyz[3 * (size_t)S##i5 + 2], \
                                     xyz[3 * (size_t)S##i6 + 2], xyz[3 * (size_t)S##i7 + 2]);

/* nblk blocks of 8 hexes; fshape and shape hold 8 * nblk results. */
__kernel void sls_hex_quality(const uint nblk, __global const real_t *xyz,
                              __global const uint *hex, __global real_t *fshape,
                              __global real_t *shape)
{
  const uint g = (uint)get_global_id(0);
  if (g >= nblk)
    return;
  __global const uint *hx = hex + 64 * (size_t)g;
  SLS_LOAD8(0, p0)
  SLS_LOAD8(1, p1)
  SLS_LOAD8(2, p2)
  SLS_LOAD8(3, p3)
  SLS_LOAD8(4, p4)
  SLS_LOAD8(5, p5)
  SLS_LOAD8(6, p6)
  SLS_LOAD8(7, p7)

  /* f_shape on the raw coordinates.  At the ends of the range this keeps
   * what n2 / cbrt(alpha^2) does: alpha^2 underflowing to 0 makes the sum
   * infinite (f_shape 0), alpha^2 overflowing makes the corner add 0. */
  sls_real8 fsum = (sls_real8)0;
  sls_mask8 fvalid = (sls_mask8)(-1);
#define SLS_ONE(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz)                    \
  {                                                                               \
    sls_real8 al, n2, r;                                                          \
    SLS_CORNER(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz, al, n2)            \
    sls_real8 al2 = al * al;                                                      \
    fvalid &= (al > (sls_real8)0) & (al2 > (sls_real8)0);                         \
    SLS_RCBRT(al, r)                                                              \
    fsum += select((sls_real8)0, n2 * (r * r), SLS_FINITE8(al2));                 \
  }
  SLS_ALL_CORNERS(p)
#undef SLS_ONE
  fvalid &= (fsum > (sls_real8)0) & SLS_FINITE8(fsum);
  sls_real8 fs = select((sls_real8)0, (sls_real8)24 / fsum, fvalid);

  /* shape: translate to the bounding-box corner, scale to unit diagonal */
#define SLS_BOX(OP, a)                                                                      \
  OP(OP(OP(p0##a, p1##a), OP(p2##a, p3##a)), OP(OP(p4##a, p5##a), OP(p6##a, p7##a)))
  sls_real8 lox = SLS_BOX(SLS_MIN8, x), loy = SLS_BOX(SLS_MIN8, y), loz = SLS_BOX(SLS_MIN8, z);
  sls_real8 hix = SLS_BOX(SLS_MAX8, x), hiy = SLS_BOX(SLS_MAX8, y), hiz = SLS_BOX(SLS_MAX8, z);
#undef SLS_BOX
  sls_real8 dx = hix - lox, dy = hiy - loy, dz = hiz - loz;
  sls_real8 d2 = dx * dx + dy * dy + dz * dz;
  sls_mask8 svalid = (d2 > (sls_real8)0) & SLS_FINITE8(d2);
  sls_real8 sc = select((sls_real8)0, (sls_real8)1 / sqrt(d2), svalid);
#define SLS_S(P, N)                                                                 \
  sls_real8 q##N##x = (P##N##x - lox) * sc, q##N##y = (P##N##y - loy) * sc, q##N##z = (P##N##z - loz) * sc;
  SLS_S(p, 0) SLS_S(p, 1) SLS_S(p, 2) SLS_S(p, 3) SLS_S(p, 4) SLS_S(p, 5) SLS_S(p, 6) SLS_S(p, 7)
#undef SLS_S
  sls_real8 smin = (sls_real8)1;
#define SLS_ONE(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz)                    \
  {                                                                               \
    sls_real8 al, n2, r;                                                          \
    SLS_CORNER(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz, al, n2)            \
    svalid &= al > (sls_real8)2.22e-15;                                           \
    SLS_RCBRT(al, r)                                                              \
    sls_real8 v = (sls_real8)3 * (al * r) / SLS_MAX8(n2, (sls_real8)1e-300);       \
    smin = SLS_MIN8(smin, v);                                                     \
  }
  SLS_ALL_CORNERS(q)
#undef SLS_ONE
  vstore8(fs, g, fshape);
  vstore8(select((sls_real8)0, smin, svalid), g, shape);
}
