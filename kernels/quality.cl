/* Hex quality: Knupp's f_shape and Verdict's min-corner shape, one
 * work-item per hex.  Written as straight-line scalar code (the 8 nodes in
 * 24 named scalars, the corners expanded by a macro) so that PoCL can
 * vectorise across work-items; no private arrays.
 *
 * Verdict measures corner volumes on the element scaled to unit bounding-box
 * diagonal and calls anything at or below 2.22e-15 inverted; that is why the
 * shape path rescales while f_shape tests alpha > 0 on the raw coordinates.
 * cbrt(alpha^2) rather than pow(alpha, 2/3): pow's float accuracy on some
 * devices is several ulp worse, and cbrt is defined for the whole range.
 */

#define SLS_CORNER(ox, oy, oz, ax_, ay_, az_, bx_, by_, bz_, cx_, cy_, cz_, ALPHA, NORM2) \
  {                                                                                        \
    real_t ax = (ax_) - (ox), ay = (ay_) - (oy), az = (az_) - (oz);                        \
    real_t bx = (bx_) - (ox), by = (by_) - (oy), bz = (bz_) - (oz);                        \
    real_t cx = (cx_) - (ox), cy = (cy_) - (oy), cz = (cz_) - (oz);                        \
    ALPHA = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx); \
    NORM2 = ax * ax + ay * ay + az * az + bx * bx + by * by + bz * bz + cx * cx + cy * cy + cz * cz; \
  }

/* The corner table of ALGORITHM.md 3 over 24 scalars named P<node><axis>,
 * accumulated into the f_shape sum / validity flag and the shape minimum. */
#define SLS_ALL_CORNERS(P)                                                                  \
  SLS_ONE(P##0x, P##0y, P##0z, P##1x, P##1y, P##1z, P##3x, P##3y, P##3z, P##4x, P##4y, P##4z) \
  SLS_ONE(P##1x, P##1y, P##1z, P##2x, P##2y, P##2z, P##0x, P##0y, P##0z, P##5x, P##5y, P##5z) \
  SLS_ONE(P##2x, P##2y, P##2z, P##3x, P##3y, P##3z, P##1x, P##1y, P##1z, P##6x, P##6y, P##6z) \
  SLS_ONE(P##3x, P##3y, P##3z, P##0x, P##0y, P##0z, P##2x, P##2y, P##2z, P##7x, P##7y, P##7z) \
  SLS_ONE(P##4x, P##4y, P##4z, P##7x, P##7y, P##7z, P##5x, P##5y, P##5z, P##0x, P##0y, P##0z) \
  SLS_ONE(P##5x, P##5y, P##5z, P##4x, P##4y, P##4z, P##6x, P##6y, P##6z, P##1x, P##1y, P##1z) \
  SLS_ONE(P##6x, P##6y, P##6z, P##5x, P##5y, P##5z, P##7x, P##7y, P##7z, P##2x, P##2y, P##2z) \
  SLS_ONE(P##7x, P##7y, P##7z, P##6x, P##6y, P##6z, P##4x, P##4y, P##4z, P##3x, P##3y, P##3z)

#define SLS_LOAD(I, S)                                                                      \
  real_t S##x = xyz[3 * (size_t)(I)], S##y = xyz[3 * (size_t)(I) + 1], S##z = xyz[3 * (size_t)(I) + 2];

__kernel void sls_hex_quality(const uint nhex, __global const real_t *xyz,
                              __global const uint *hex, __global real_t *fshape,
                              __global real_t *shape)
{
  const uint e = (uint)get_global_id(0);
  if (e >= nhex)
    return;
  const size_t h = 8 * (size_t)e;
  SLS_LOAD(hex[h + 0], p0)
  SLS_LOAD(hex[h + 1], p1)
  SLS_LOAD(hex[h + 2], p2)
  SLS_LOAD(hex[h + 3], p3)
  SLS_LOAD(hex[h + 4], p4)
  SLS_LOAD(hex[h + 5], p5)
  SLS_LOAD(hex[h + 6], p6)
  SLS_LOAD(hex[h + 7], p7)

  /* f_shape on the raw coordinates */
  real_t fsum = (real_t)0;
  int fvalid = 1;
#define SLS_ONE(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz)                    \
  {                                                                               \
    real_t al, n2;                                                                \
    SLS_CORNER(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz, al, n2)            \
    fvalid = fvalid && (al > (real_t)0);                                          \
    fsum += n2 / cbrt(fmax(al, (real_t)0) * fmax(al, (real_t)0));                 \
  }
  SLS_ALL_CORNERS(p)
#undef SLS_ONE
  real_t fs = (fvalid && fsum > (real_t)0 && isfinite(fsum)) ? (real_t)24 / fsum : (real_t)0;

  /* shape: translate to the bounding-box corner, scale to unit diagonal */
  real_t lox = fmin(fmin(fmin(p0x, p1x), fmin(p2x, p3x)), fmin(fmin(p4x, p5x), fmin(p6x, p7x)));
  real_t loy = fmin(fmin(fmin(p0y, p1y), fmin(p2y, p3y)), fmin(fmin(p4y, p5y), fmin(p6y, p7y)));
  real_t loz = fmin(fmin(fmin(p0z, p1z), fmin(p2z, p3z)), fmin(fmin(p4z, p5z), fmin(p6z, p7z)));
  real_t hix = fmax(fmax(fmax(p0x, p1x), fmax(p2x, p3x)), fmax(fmax(p4x, p5x), fmax(p6x, p7x)));
  real_t hiy = fmax(fmax(fmax(p0y, p1y), fmax(p2y, p3y)), fmax(fmax(p4y, p5y), fmax(p6y, p7y)));
  real_t hiz = fmax(fmax(fmax(p0z, p1z), fmax(p2z, p3z)), fmax(fmax(p4z, p5z), fmax(p6z, p7z)));
  real_t dx = hix - lox, dy = hiy - loy, dz = hiz - loz;
  real_t d2 = dx * dx + dy * dy + dz * dz;
  real_t sc = d2 > (real_t)0 ? rsqrt(d2) : (real_t)0;
#define SLS_S(P, N)                                                                 \
  real_t q##N##x = (P##N##x - lox) * sc, q##N##y = (P##N##y - loy) * sc, q##N##z = (P##N##z - loz) * sc;
  SLS_S(p, 0) SLS_S(p, 1) SLS_S(p, 2) SLS_S(p, 3) SLS_S(p, 4) SLS_S(p, 5) SLS_S(p, 6) SLS_S(p, 7)
#undef SLS_S
  real_t smin = (real_t)1;
  int svalid = d2 > (real_t)0 && isfinite(d2);
#define SLS_ONE(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz)                    \
  {                                                                               \
    real_t al, n2;                                                                \
    SLS_CORNER(ox, oy, oz, ax, ay, az, bx, by, bz, cx, cy, cz, al, n2)            \
    svalid = svalid && (al > (real_t)2.22e-15);                                   \
    real_t alc = fmax(al, (real_t)0);                                             \
    smin = fmin(smin, (real_t)3 * cbrt(alc * alc) / fmax(n2, (real_t)1e-300));    \
  }
  SLS_ALL_CORNERS(q)
#undef SLS_ONE
  fshape[e] = fs;
  shape[e] = svalid ? smin : (real_t)0;
}
