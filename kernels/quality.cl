/* Hex quality: Knupp's f_shape and Verdict's min-corner shape.
 *
 * One work-item computes 8 hexes, one per lane of 8-wide vectors: a node of
 * the 8 hexes is one sls_node8_t (three vectors), the 8 corners are written
 * out one labelled line each, and there are no private arrays.  Why
 * explicit vectors rather than one scalar work-item per hex: PoCL's LLVM
 * pipeline SLP-vectorises the scalar corner arithmetic into 2-wide pieces
 * before it builds the work-item loop, and the extractelements that leaves
 * behind stop the loop vectoriser ("instruction return type cannot be
 * vectorized", POCL_VECTORIZER_REMARKS=1), so the kernel ran one hex at a
 * time.  The host pads the hex list to a multiple of 8 (padding hexes use
 * node 0; their results are dropped).
 *
 * The steps are always_inline functions: inlined, the kernel is one
 * straight-line body with no calls and no loops, which is what keeps it
 * 8-wide.  Each function holds whole expressions: the compiler fuses a
 * multiply and an add into one FMA only inside one expression, so an
 * expression split across a call would round differently (moving code
 * between these functions must not change the results' bits).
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

/* One node of 8 hexes, lane h for hex h. */
typedef struct sls_node8 {
  sls_real8 x, y, z;
} sls_node8_t;

/* One corner of 8 hexes: alpha = det [a b c] and |A|^2 = |a|^2 + |b|^2 +
 * |c|^2 of its edge vectors a, b, c. */
typedef struct sls_corner8 {
  sls_real8 alpha, norm2;
} sls_corner8_t;

/* The 8 corners of 8 hexes, corner k at node Pk. */
typedef struct sls_corners8 {
  sls_corner8_t c0, c1, c2, c3, c4, c5, c6, c7;
} sls_corners8_t;

__attribute__((always_inline)) inline sls_real8 sls_min8(sls_real8 a, sls_real8 b) { return select(b, a, a < b); }
__attribute__((always_inline)) inline sls_real8 sls_max8(sls_real8 a, sls_real8 b) { return select(b, a, a > b); }
__attribute__((always_inline)) inline sls_mask8 sls_finite8(sls_real8 a) { return a - a == (sls_real8)0; }

/* r = x^(-1/3) lane by lane for positive normal x; x below the smallest
 * normal is raised to it (the callers discard such corners). */
#ifdef SLS_DOUBLE
__attribute__((always_inline)) inline sls_real8 sls_rcbrt8(sls_real8 x)
{
  const sls_real8 xn = sls_max8(x, (sls_real8)2.2250738585072014e-308);
  const uint8 hi = convert_uint8(as_ulong8(xn) >> 32);
  sls_real8 r = as_double8(convert_ulong8((uint8)0x553F63C0u - hi / (uint8)3u) << 32);
  /* four Newton steps, written out */
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0 / 3.0);
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0 / 3.0);
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0 / 3.0);
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0 / 3.0);
  return r;
}
#else
__attribute__((always_inline)) inline sls_real8 sls_rcbrt8(sls_real8 x)
{
  const sls_real8 xn = sls_max8(x, (sls_real8)1.17549435e-38f);
  sls_real8 r = as_float8((uint8)0x54A49028u - as_uint8(xn) / (uint8)3u);
  /* three Newton steps, written out */
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0f / 3.0f);
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0f / 3.0f);
  r += r * ((sls_real8)1 - xn * (r * r * r)) * (sls_real8)(1.0f / 3.0f);
  return r;
}
#endif

/* Node k of the 8 hexes at hx (8 node indices per hex). */
__attribute__((always_inline)) inline sls_node8_t sls_node8_load(__global const real_t *xyz, __global const uint *hx,
                                                                 const uint k)
{
  const size_t i0 = 3 * (size_t)hx[k], i1 = 3 * (size_t)hx[8 + k], i2 = 3 * (size_t)hx[16 + k];
  const size_t i3 = 3 * (size_t)hx[24 + k], i4 = 3 * (size_t)hx[32 + k], i5 = 3 * (size_t)hx[40 + k];
  const size_t i6 = 3 * (size_t)hx[48 + k], i7 = 3 * (size_t)hx[56 + k];
  sls_node8_t n;
  n.x = (sls_real8)(xyz[i0], xyz[i1], xyz[i2], xyz[i3], xyz[i4], xyz[i5], xyz[i6], xyz[i7]);
  n.y = (sls_real8)(xyz[i0 + 1], xyz[i1 + 1], xyz[i2 + 1], xyz[i3 + 1], xyz[i4 + 1], xyz[i5 + 1], xyz[i6 + 1],
                    xyz[i7 + 1]);
  n.z = (sls_real8)(xyz[i0 + 2], xyz[i1 + 2], xyz[i2 + 2], xyz[i3 + 2], xyz[i4 + 2], xyz[i5 + 2], xyz[i6 + 2],
                    xyz[i7 + 2]);
  return n;
}

/* The corner at node o with edges to a, b and c. */
__attribute__((always_inline)) inline sls_corner8_t sls_corner8(sls_node8_t o, sls_node8_t a, sls_node8_t b,
                                                                sls_node8_t c)
{
  const sls_real8 ax = a.x - o.x, ay = a.y - o.y, az = a.z - o.z;
  const sls_real8 bx = b.x - o.x, by = b.y - o.y, bz = b.z - o.z;
  const sls_real8 cx = c.x - o.x, cy = c.y - o.y, cz = c.z - o.z;
  sls_corner8_t k;
  k.alpha = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
  k.norm2 = ax * ax + ay * ay + az * az + bx * bx + by * by + bz * bz + cx * cx + cy * cy + cz * cz;
  return k;
}

/* The corner table of ALGORITHM.md 3: corner k at Pk, its edges a, b, c. */
__attribute__((always_inline)) inline sls_corners8_t sls_hex_corners8(sls_node8_t p0, sls_node8_t p1, sls_node8_t p2,
                                                                      sls_node8_t p3, sls_node8_t p4, sls_node8_t p5,
                                                                      sls_node8_t p6, sls_node8_t p7)
{
  sls_corners8_t k;
  k.c0 = sls_corner8(p0, p1, p3, p4); /* corner 0: P1-P0, P3-P0, P4-P0 */
  k.c1 = sls_corner8(p1, p2, p0, p5); /* corner 1: P2-P1, P0-P1, P5-P1 */
  k.c2 = sls_corner8(p2, p3, p1, p6); /* corner 2: P3-P2, P1-P2, P6-P2 */
  k.c3 = sls_corner8(p3, p0, p2, p7); /* corner 3: P0-P3, P2-P3, P7-P3 */
  k.c4 = sls_corner8(p4, p7, p5, p0); /* corner 4: P7-P4, P5-P4, P0-P4 */
  k.c5 = sls_corner8(p5, p4, p6, p1); /* corner 5: P4-P5, P6-P5, P1-P5 */
  k.c6 = sls_corner8(p6, p5, p7, p2); /* corner 6: P5-P6, P7-P6, P2-P6 */
  k.c7 = sls_corner8(p7, p6, p4, p3); /* corner 7: P6-P7, P4-P7, P3-P7 */
  return k;
}

/* One corner's |A|^2 / alpha^(2/3) added to sum; valid loses the lanes
 * where alpha or alpha^2 is not positive.  At the ends of the range this
 * keeps what n2 / cbrt(alpha^2) does: alpha^2 underflowing to 0 makes the
 * sum infinite (f_shape 0), alpha^2 overflowing makes the corner add 0. */
__attribute__((always_inline)) inline void sls_fshape_add(sls_corner8_t k, sls_real8 *sum, sls_mask8 *valid)
{
  const sls_real8 al2 = k.alpha * k.alpha;
  *valid &= (k.alpha > (sls_real8)0) & (al2 > (sls_real8)0);
  const sls_real8 r = sls_rcbrt8(k.alpha);
  *sum += select((sls_real8)0, k.norm2 * (r * r), sls_finite8(al2));
}

/* f_shape = 24 / sum_k |A_k|^2 / alpha_k^(2/3) on the raw coordinates, 0
 * where a corner is inverted or the sum is not a positive number. */
__attribute__((always_inline)) inline sls_real8 sls_fshape8(sls_corners8_t k)
{
  sls_real8 sum = (sls_real8)0;
  sls_mask8 valid = (sls_mask8)(-1);
  sls_fshape_add(k.c0, &sum, &valid);
  sls_fshape_add(k.c1, &sum, &valid);
  sls_fshape_add(k.c2, &sum, &valid);
  sls_fshape_add(k.c3, &sum, &valid);
  sls_fshape_add(k.c4, &sum, &valid);
  sls_fshape_add(k.c5, &sum, &valid);
  sls_fshape_add(k.c6, &sum, &valid);
  sls_fshape_add(k.c7, &sum, &valid);
  valid &= (sum > (sls_real8)0) & sls_finite8(sum);
  return select((sls_real8)0, (sls_real8)24 / sum, valid);
}

/* One corner's 3 alpha^(2/3) / |A|^2 into the minimum smin; valid loses the
 * lanes where the (scaled) corner volume is at or below Verdict's 2.22e-15. */
__attribute__((always_inline)) inline void sls_shape_min(sls_corner8_t k, sls_real8 *smin, sls_mask8 *valid)
{
  *valid &= k.alpha > (sls_real8)2.22e-15;
  const sls_real8 r = sls_rcbrt8(k.alpha);
  const sls_real8 v = (sls_real8)3 * (k.alpha * r) / sls_max8(k.norm2, (sls_real8)1e-300);
  *smin = sls_min8(*smin, v);
}

/* p translated by -lo and scaled by sc. */
__attribute__((always_inline)) inline sls_node8_t sls_node8_scale(sls_node8_t p, sls_node8_t lo, sls_real8 sc)
{
  sls_node8_t q;
  q.x = (p.x - lo.x) * sc;
  q.y = (p.y - lo.y) * sc;
  q.z = (p.z - lo.z) * sc;
  return q;
}

/* Verdict's shape = min_k 3 alpha_k^(2/3) / |A_k|^2 on the hexes translated
 * to their bounding-box corner and scaled to unit diagonal; 0 where a
 * corner is inverted or the box is empty or not finite. */
__attribute__((always_inline)) inline sls_real8 sls_shape8(sls_node8_t p0, sls_node8_t p1, sls_node8_t p2,
                                                           sls_node8_t p3, sls_node8_t p4, sls_node8_t p5,
                                                           sls_node8_t p6, sls_node8_t p7)
{
  sls_node8_t lo, hi;
  /* the box as a tree of pairs: nodes (0,1) (2,3) (4,5) (6,7), then up */
  lo.x = sls_min8(sls_min8(sls_min8(p0.x, p1.x), sls_min8(p2.x, p3.x)),
                  sls_min8(sls_min8(p4.x, p5.x), sls_min8(p6.x, p7.x)));
  lo.y = sls_min8(sls_min8(sls_min8(p0.y, p1.y), sls_min8(p2.y, p3.y)),
                  sls_min8(sls_min8(p4.y, p5.y), sls_min8(p6.y, p7.y)));
  lo.z = sls_min8(sls_min8(sls_min8(p0.z, p1.z), sls_min8(p2.z, p3.z)),
                  sls_min8(sls_min8(p4.z, p5.z), sls_min8(p6.z, p7.z)));
  hi.x = sls_max8(sls_max8(sls_max8(p0.x, p1.x), sls_max8(p2.x, p3.x)),
                  sls_max8(sls_max8(p4.x, p5.x), sls_max8(p6.x, p7.x)));
  hi.y = sls_max8(sls_max8(sls_max8(p0.y, p1.y), sls_max8(p2.y, p3.y)),
                  sls_max8(sls_max8(p4.y, p5.y), sls_max8(p6.y, p7.y)));
  hi.z = sls_max8(sls_max8(sls_max8(p0.z, p1.z), sls_max8(p2.z, p3.z)),
                  sls_max8(sls_max8(p4.z, p5.z), sls_max8(p6.z, p7.z)));
  const sls_real8 dx = hi.x - lo.x, dy = hi.y - lo.y, dz = hi.z - lo.z;
  const sls_real8 d2 = dx * dx + dy * dy + dz * dz;
  sls_mask8 valid = (d2 > (sls_real8)0) & sls_finite8(d2);
  const sls_real8 sc = select((sls_real8)0, (sls_real8)1 / sqrt(d2), valid);
  const sls_corners8_t k =
      sls_hex_corners8(sls_node8_scale(p0, lo, sc), sls_node8_scale(p1, lo, sc), sls_node8_scale(p2, lo, sc),
                       sls_node8_scale(p3, lo, sc), sls_node8_scale(p4, lo, sc), sls_node8_scale(p5, lo, sc),
                       sls_node8_scale(p6, lo, sc), sls_node8_scale(p7, lo, sc));
  sls_real8 smin = (sls_real8)1;
  sls_shape_min(k.c0, &smin, &valid);
  sls_shape_min(k.c1, &smin, &valid);
  sls_shape_min(k.c2, &smin, &valid);
  sls_shape_min(k.c3, &smin, &valid);
  sls_shape_min(k.c4, &smin, &valid);
  sls_shape_min(k.c5, &smin, &valid);
  sls_shape_min(k.c6, &smin, &valid);
  sls_shape_min(k.c7, &smin, &valid);
  return select((sls_real8)0, smin, valid);
}

/* nblk blocks of 8 hexes; fshape and shape hold 8 * nblk results. */
__kernel void sls_hex_quality(const uint nblk, __global const real_t *xyz, __global const uint *hex,
                              __global real_t *fshape, __global real_t *shape)
{
  const uint g = (uint)get_global_id(0);
  if (g >= nblk)
    return;
  __global const uint *hx = hex + 64 * (size_t)g;
  const sls_node8_t p0 = sls_node8_load(xyz, hx, 0), p1 = sls_node8_load(xyz, hx, 1);
  const sls_node8_t p2 = sls_node8_load(xyz, hx, 2), p3 = sls_node8_load(xyz, hx, 3);
  const sls_node8_t p4 = sls_node8_load(xyz, hx, 4), p5 = sls_node8_load(xyz, hx, 5);
  const sls_node8_t p6 = sls_node8_load(xyz, hx, 6), p7 = sls_node8_load(xyz, hx, 7);
  vstore8(sls_fshape8(sls_hex_corners8(p0, p1, p2, p3, p4, p5, p6, p7)), g, fshape);
  vstore8(sls_shape8(p0, p1, p2, p3, p4, p5, p6, p7), g, shape);
}
