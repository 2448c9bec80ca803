/* Inner nodes of swept volumes: map application, boundary error correction
 * (inverse squared distance) and the blend of the two fronts, for every
 * layer of every volume in one launch.
 *
 * One work-item owns one inner cap node of one volume and walks all the
 * layers of that volume.  That is what makes the advancing mode a single
 * launch: its front at layer k needs the same work-item's front at layer
 * k-1, and nothing else.  The layer maps were all fitted beforehand in one
 * batch (they depend only on the boundary loops, which are known).
 *
 * Why the correction is written with 8-wide vectors inside one work-item:
 * its loop over the boundary nodes has a per-volume trip count, so PoCL
 * cannot turn the work-item loop into the innermost (vectorised) one; the
 * kernel vectorises the boundary loop itself instead: 8 boundary nodes at a
 * time, then a scalar tail for the last B mod 8.  For that the boundary
 * positions and residuals are stored as structure of arrays (B x, B y,
 * B z).
 *
 * Why the weights are kept in caps mode: there every layer's correction is
 * seen from the same point (the node on its cap) and the same boundary (the
 * cap's), so 1/|z - b_i|^2 is the same for all L-1 layers; with the weights
 * in a per-work-item row of scratch (B reals, L1-resident) a layer costs 3
 * multiply-adds per boundary node instead of a distance and a division.
 * Both routes add the same terms in the same order, so they give the same
 * bits (the host keeps the weights only where the scratch fits).
 *
 * Per volume v, desc[SLS_DESC * v + ..]: 0 out_off (first output point: the
 * inner node jj of layer k, 1 <= k <= L-1, goes to out_off + (k-1)*Q + jj),
 * 1 N (cap nodes), 2 Q (inner cap nodes), 3 L (element layers), 4 B
 * (boundary nodes), 5 qoff (into qidx), 6 boff (layer k's boundary block
 * is bpos[3 * (boff + k*B) ..]: B x, B y, B z; k = 0..L), 7 moff (map
 * slots: dir*(L-1) + (k-1) after moff),
 * 8 cap_off (source cap nodes at caps[cap_off ..], target cap right after),
 * 9 woff (layer weights wk[woff + k]), 10 roff (residuals of slot s' in the
 * block res[3 * (roff + s'*B) ..], laid out as the boundary blocks),
 * 11 soff (caps mode with keep_weights: the scratch row of inner node jj
 * is scratch[soff + jj*B ..]).
 * maps[15*s ..] = A (row-major 9), c (3), e (3) with phi(z) = A (z - c) + e:
 * anchored so that large coordinates cancel before the product.
 * Caps mode: dir 0 maps the source cap (layer 0) to layer k, dir 1 the
 * target cap (layer L) to layer k.  Advancing: dir 0 maps layer k-1 to k,
 * dir 1 layer k+1 to k.
 */

#ifdef SLS_DOUBLE
typedef double8 sls_real8;
/* Gap below which a point counts as sitting on a boundary node: the weight
 * 1/d^2 is then so large that the correction is that node's residual. */
#define SLS_TINY2 1e-280
#else
typedef float8 sls_real8;
#define SLS_TINY2 1e-30f
#endif

#define SLS_DESC 12

__attribute__((always_inline)) inline real_t sls_hsum8(sls_real8 a)
{
  a.lo += a.hi;
  a.s01 += a.s23;
  return a.s0 + a.s1;
}

/* Weights 1/max(|z - b_i|^2, tiny) of one boundary block bl (B of them),
 * stored in wrow; returns their sum. */
__attribute__((always_inline)) inline real_t sls_weights(real_t zx, real_t zy, real_t zz,
                                                         __global const real_t *bl, uint B,
                                                         __global real_t *wrow)
{
  sls_real8 sw = (sls_real8)0;
  uint c, i;
  for (c = 0; c < B / 8; c++) {
    sls_real8 dx = (sls_real8)zx - vload8(c, bl);
    sls_real8 dy = (sls_real8)zy - vload8(c, bl + B);
    sls_real8 dz = (sls_real8)zz - vload8(c, bl + 2 * B);
    sls_real8 w = (sls_real8)1 / fmax(dx * dx + dy * dy + dz * dz, (sls_real8)SLS_TINY2);
    vstore8(w, c, wrow);
    sw += w;
  }
  real_t s = sls_hsum8(sw);
  for (i = B & ~7u; i < B; i++) {
    real_t dx = zx - bl[i], dy = zy - bl[B + i], dz = zz - bl[2 * B + i];
    real_t w = (real_t)1 / fmax(dx * dx + dy * dy + dz * dz, (real_t)SLS_TINY2);
    wrow[i] = w;
    s += w;
  }
  return s;
}

/* Weighted mean of the residual block rs seen from z (boundary block bl),
 * weights computed on the way: the same terms in the same order as
 * sls_weights + SLS_CORRECTION_KEPT. */
#define SLS_CORRECTION_FRESH(zx, zy, zz, bl, rs, B, ox, oy, oz)                       \
  {                                                                                   \
    sls_real8 sw_ = (sls_real8)0, ax_ = (sls_real8)0, ay_ = (sls_real8)0, az_ = (sls_real8)0; \
    uint c_, i_;                                                                      \
    for (c_ = 0; c_ < (B) / 8; c_++) {                                                \
      sls_real8 dx_ = (sls_real8)(zx) - vload8(c_, (bl));                             \
      sls_real8 dy_ = (sls_real8)(zy) - vload8(c_, (bl) + (B));                       \
      sls_real8 dz_ = (sls_real8)(zz) - vload8(c_, (bl) + 2 * (B));                   \
      sls_real8 w_ = (sls_real8)1 / fmax(dx_ * dx_ + dy_ * dy_ + dz_ * dz_, (sls_real8)SLS_TINY2); \
      sw_ += w_;                                                                      \
      ax_ += w_ * vload8(c_, (rs));                                                   \
      ay_ += w_ * vload8(c_, (rs) + (B));                                             \
      az_ += w_ * vload8(c_, (rs) + 2 * (B));                                         \
    }                                                                                 \
    real_t s_ = sls_hsum8(sw_), x_ = sls_hsum8(ax_), y_ = sls_hsum8(ay_), z_ = sls_hsum8(az_); \
    for (i_ = (B) & ~7u; i_ < (B); i_++) {                                            \
      real_t dx_ = (zx) - (bl)[i_], dy_ = (zy) - (bl)[(B) + i_], dz_ = (zz) - (bl)[2 * (B) + i_]; \
      real_t w_ = (real_t)1 / fmax(dx_ * dx_ + dy_ * dy_ + dz_ * dz_, (real_t)SLS_TINY2); \
      s_ += w_;                                                                       \
      x_ += w_ * (rs)[i_];                                                            \
      y_ += w_ * (rs)[(B) + i_];                                                      \
      z_ += w_ * (rs)[2 * (B) + i_];                                                  \
    }                                                                                 \
    ox = x_ / s_;                                                                     \
    oy = y_ / s_;                                                                     \
    oz = z_ / s_;                                                                     \
  }

/* The same with the weights of wrow (sum sw) kept from the cap. */
#define SLS_CORRECTION_KEPT(wrow, sw, rs, B, ox, oy, oz)                              \
  {                                                                                   \
    sls_real8 ax_ = (sls_real8)0, ay_ = (sls_real8)0, az_ = (sls_real8)0;             \
    uint c_, i_;                                                                      \
    for (c_ = 0; c_ < (B) / 8; c_++) {                                                \
      sls_real8 w_ = vload8(c_, (wrow));                                              \
      ax_ += w_ * vload8(c_, (rs));                                                   \
      ay_ += w_ * vload8(c_, (rs) + (B));                                             \
      az_ += w_ * vload8(c_, (rs) + 2 * (B));                                         \
    }                                                                                 \
    real_t x_ = sls_hsum8(ax_), y_ = sls_hsum8(ay_), z_ = sls_hsum8(az_);             \
    for (i_ = (B) & ~7u; i_ < (B); i_++) {                                            \
      real_t w_ = (wrow)[i_];                                                         \
      x_ += w_ * (rs)[i_];                                                            \
      y_ += w_ * (rs)[(B) + i_];                                                      \
      z_ += w_ * (rs)[2 * (B) + i_];                                                  \
    }                                                                                 \
    ox = x_ / (sw);                                                                   \
    oy = y_ / (sw);                                                                   \
    oz = z_ / (sw);                                                                   \
  }

#define SLS_APPLY(mp, zx, zy, zz, ox, oy, oz)                              \
  {                                                                        \
    real_t dx_ = (zx) - (mp)[9], dy_ = (zy) - (mp)[10], dz_ = (zz) - (mp)[11]; \
    ox = (mp)[0] * dx_ + (mp)[1] * dy_ + (mp)[2] * dz_ + (mp)[12];         \
    oy = (mp)[3] * dx_ + (mp)[4] * dy_ + (mp)[5] * dz_ + (mp)[13];         \
    oz = (mp)[6] * dx_ + (mp)[7] * dy_ + (mp)[8] * dz_ + (mp)[14];         \
  }

__kernel void sls_sweep_inner(const uint nitems, __global const uint *item_vol,
                              __global const uint *item_first, __global const uint *desc,
                              __global const uint *qidx, __global const real_t *caps,
                              __global const real_t *bpos, __global const real_t *maps,
                              __global const real_t *res, __global const real_t *wk,
                              __global real_t *nodes, const int advancing, const int correct,
                              __global real_t *scratch, const int keep_weights)
{
  uint gid = get_global_id(0);
  if (gid >= nitems)
    return;
  uint v = item_vol[gid];
  __global const uint *d = desc + SLS_DESC * v;
  uint N = d[1], Q = d[2], L = d[3], B = d[4];
  uint jj = gid - item_first[v];
  uint j = qidx[d[5] + jj];
  __global const real_t *src = caps + (size_t)3 * d[8];
  __global const real_t *tgt = src + (size_t)3 * N;
  __global const real_t *bvol = bpos + (size_t)3 * d[6];
  __global const real_t *rvol = res + (size_t)3 * d[10];
  __global const real_t *mvol = maps + (size_t)15 * d[7];
  __global const real_t *w = wk + d[9];
  __global real_t *out = nodes + (size_t)3 * d[0];
  /* caps mode only: the advancing fronts move, so their weights change */
  int kept = correct && keep_weights && !advancing;
  __global real_t *wrow = scratch + (kept ? d[11] + (size_t)jj * B : 0);
  real_t sx = src[3 * j], sy = src[3 * j + 1], sz = src[3 * j + 2];
  real_t fx = sx, fy = sy, fz = sz, sw = 1;

  if (kept)
    sw = sls_weights(sx, sy, sz, bvol, B, wrow);
  for (uint k = 1; k < L; k++) {
    uint sl = k - 1;
    __global const real_t *mp = mvol + (size_t)15 * sl;
    /* caps mode starts every layer from the source cap; advancing from the
     * previous layer's front */
    real_t zx = advancing ? fx : sx, zy = advancing ? fy : sy, zz = advancing ? fz : sz;
    __global const real_t *bl = bvol + (size_t)3 * (advancing ? k - 1 : 0) * B;
    __global const real_t *rs = rvol + (size_t)3 * sl * B;
    real_t px, py, pz, cx = 0, cy = 0, cz = 0;
    SLS_APPLY(mp, zx, zy, zz, px, py, pz);
    if (kept)
      SLS_CORRECTION_KEPT(wrow, sw, rs, B, cx, cy, cz)
    else if (correct)
      SLS_CORRECTION_FRESH(zx, zy, zz, bl, rs, B, cx, cy, cz)
    fx = px + cx;
    fy = py + cy;
    fz = pz + cz;
    size_t o = (size_t)3 * ((size_t)(k - 1) * Q + jj);
    out[o] = (1 - w[k]) * fx;
    out[o + 1] = (1 - w[k]) * fy;
    out[o + 2] = (1 - w[k]) * fz;
  }
  sx = tgt[3 * j];
  sy = tgt[3 * j + 1];
  sz = tgt[3 * j + 2];
  fx = sx;
  fy = sy;
  fz = sz;
  if (kept)
    sw = sls_weights(sx, sy, sz, bvol + (size_t)3 * L * B, B, wrow);
  for (uint k = L - 1; k >= 1; k--) {
    uint sl = (L - 1) + (k - 1);
    __global const real_t *mp = mvol + (size_t)15 * sl;
    real_t zx = advancing ? fx : sx, zy = advancing ? fy : sy, zz = advancing ? fz : sz;
    __global const real_t *bl = bvol + (size_t)3 * (advancing ? k + 1 : L) * B;
    __global const real_t *rs = rvol + (size_t)3 * sl * B;
    real_t px, py, pz, cx = 0, cy = 0, cz = 0;
    SLS_APPLY(mp, zx, zy, zz, px, py, pz);
    if (kept)
      SLS_CORRECTION_KEPT(wrow, sw, rs, B, cx, cy, cz)
    else if (correct)
      SLS_CORRECTION_FRESH(zx, zy, zz, bl, rs, B, cx, cy, cz)
    fx = px + cx;
    fy = py + cy;
    fz = pz + cz;
    size_t o = (size_t)3 * ((size_t)(k - 1) * Q + jj);
    out[o] += w[k] * fx;
    out[o + 1] += w[k] * fy;
    out[o + 2] += w[k] * fz;
  }
}

/* Caps mode with the weights kept: the same as sls_sweep_inner with
 * keep_weights, for 4 inner nodes per work-item.  Why 4: a layer's
 * residual block (3 B reals) then comes from the cache once for 4 nodes
 * instead of once per node, and that stream, not the arithmetic, bounded
 * the one-node kernel.  Each node still adds the same terms in the same
 * order, so the results are the same bits.  Work-item g of volume v takes
 * the inner nodes 4 (g - item_first[v]) .. + 3; past the volume's last
 * inner node it repeats that node and writes nothing for it. */
#define SLS_N4(X) X(0) X(1) X(2) X(3)

__kernel void sls_sweep_caps4(const uint nitems, __global const uint *item_vol,
                              __global const uint *item_first, __global const uint *desc,
                              __global const uint *qidx, __global const real_t *caps,
                              __global const real_t *bpos, __global const real_t *maps,
                              __global const real_t *res, __global const real_t *wk,
                              __global real_t *nodes, __global real_t *scratch)
{
  uint gid = get_global_id(0);
  if (gid >= nitems)
    return;
  uint v = item_vol[gid];
  __global const uint *d = desc + SLS_DESC * v;
  uint N = d[1], Q = d[2], L = d[3], B = d[4];
  uint jb = 4 * (gid - item_first[v]);
  __global const real_t *src = caps + (size_t)3 * d[8];
  __global const real_t *bvol = bpos + (size_t)3 * d[6];
  __global const real_t *rvol = res + (size_t)3 * d[10];
  __global const real_t *mvol = maps + (size_t)15 * d[7];
  __global const real_t *w = wk + d[9];
  __global real_t *out = nodes + (size_t)3 * d[0];
#define SLS_SETUP(n)                                                                      \
  uint jj##n = min(jb + n, Q - 1);                                                        \
  uint j##n = qidx[d[5] + jj##n];                                                         \
  int live##n = jb + n < Q;                                                               \
  __global real_t *wrow##n = scratch + d[11] + (size_t)jj##n * B;                         \
  real_t sx##n, sy##n, sz##n, sw##n;
  SLS_N4(SLS_SETUP)
#undef SLS_SETUP

  for (uint dir = 0; dir < 2; dir++) {
    __global const real_t *cap = src + (size_t)3 * N * dir;
    __global const real_t *bl = bvol + (size_t)3 * (dir ? L : 0) * B;
#define SLS_CAP(n)                                                                        \
    sx##n = cap[3 * j##n];                                                                \
    sy##n = cap[3 * j##n + 1];                                                            \
    sz##n = cap[3 * j##n + 2];                                                            \
    sw##n = sls_weights(sx##n, sy##n, sz##n, bl, B, wrow##n);
    SLS_N4(SLS_CAP)
#undef SLS_CAP
    for (uint i = 1; i < L; i++) {
      /* dir 0 walks k = 1 .. L-1 and stores; dir 1 walks k = L-1 .. 1 and adds */
      uint k = dir ? L - i : i;
      uint sl = dir * (L - 1) + (k - 1);
      __global const real_t *mp = mvol + (size_t)15 * sl;
      __global const real_t *rs = rvol + (size_t)3 * sl * B;
      real_t wkk = dir ? w[k] : 1 - w[k];
#define SLS_ZERO(n) sls_real8 ax##n = (sls_real8)0, ay##n = (sls_real8)0, az##n = (sls_real8)0;
      SLS_N4(SLS_ZERO)
#undef SLS_ZERO
      uint c, t;
      for (c = 0; c < B / 8; c++) {
        sls_real8 rx = vload8(c, rs), ry = vload8(c, rs + B), rz = vload8(c, rs + 2 * B);
#define SLS_ACC(n)                                                                        \
        {                                                                                 \
          sls_real8 w_ = vload8(c, wrow##n);                                              \
          ax##n += w_ * rx;                                                               \
          ay##n += w_ * ry;                                                               \
          az##n += w_ * rz;                                                               \
        }
        SLS_N4(SLS_ACC)
#undef SLS_ACC
      }
#define SLS_FIN(n)                                                                        \
      {                                                                                   \
        real_t x_ = sls_hsum8(ax##n), y_ = sls_hsum8(ay##n), z_ = sls_hsum8(az##n);       \
        for (t = B & ~7u; t < B; t++) {                                                   \
          real_t w_ = wrow##n[t];                                                         \
          x_ += w_ * rs[t];                                                               \
          y_ += w_ * rs[B + t];                                                           \
          z_ += w_ * rs[2 * B + t];                                                       \
        }                                                                                 \
        real_t px, py, pz;                                                                \
        SLS_APPLY(mp, sx##n, sy##n, sz##n, px, py, pz);                                   \
        real_t fx = px + x_ / sw##n, fy = py + y_ / sw##n, fz = pz + z_ / sw##n;          \
        if (live##n) {                                                                    \
          size_t o = (size_t)3 * ((size_t)(k - 1) * Q + jj##n);                           \
          if (dir) {                                                                      \
            out[o] += wkk * fx;                                                           \
            out[o + 1] += wkk * fy;                                                       \
            out[o + 2] += wkk * fz;                                                       \
          } else {                                                                        \
            out[o] = wkk * fx;                                                            \
            out[o + 1] = wkk * fy;                                                        \
            out[o + 2] = wkk * fz;                                                        \
          }                                                                               \
        }                                                                                 \
      }
      SLS_N4(SLS_FIN)
#undef SLS_FIN
    }
  }
}
