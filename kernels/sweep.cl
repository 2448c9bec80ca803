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
 * Per volume v, desc[SLS_DESC * v + ..]: 0 out_off (first output point: the
 * inner node jj of layer k, 1 <= k <= L-1, goes to out_off + (k-1)*Q + jj),
 * 1 N (cap nodes), 2 Q (inner
 * cap nodes), 3 L (element layers), 4 B (boundary nodes), 5 qoff (into qidx),
 * 6 boff (layer k's boundary nodes are bpos[boff + k*B ..], k = 0..L),
 * 7 moff (map slots: dir*(L-1) + (k-1) after moff), 8 cap_off (source cap
 * nodes at caps[cap_off ..], target cap right after), 9 woff (layer weights
 * wk[woff + k]), 10 roff (residual of slot s' at res[roff + s'*B + i]).
 * maps[15*s ..] = A (row-major 9), c (3), e (3) with phi(z) = A (z - c) + e:
 * anchored so that large coordinates cancel before the product.
 * Caps mode: dir 0 maps the source cap (layer 0) to layer k, dir 1 the
 * target cap (layer L) to layer k.  Advancing: dir 0 maps layer k-1 to k,
 * dir 1 layer k+1 to k.
 */

/* Gap below which a point counts as sitting on a boundary node: the weight
 * 1/d^2 is then so large that the correction is that node's residual. */
#ifdef SLS_DOUBLE
#define SLS_TINY2 1e-280
#else
#define SLS_TINY2 1e-30f
#endif

/* Weighted mean of the residuals of layer slot s seen from z, with the
 * boundary of the layer the map starts from at bl. */
#define SLS_CORRECTION(zx, zy, zz, bl, rs, B, ox, oy, oz)                  \
  {                                                                        \
    real_t sw_ = 0, ax_ = 0, ay_ = 0, az_ = 0;                             \
    for (uint i_ = 0; i_ < (B); i_++) {                                    \
      real_t dx_ = (zx) - (bl)[3 * i_], dy_ = (zy) - (bl)[3 * i_ + 1];      \
      real_t dz_ = (zz) - (bl)[3 * i_ + 2];                                \
      real_t w_ = (real_t)1 / fmax(dx_ * dx_ + dy_ * dy_ + dz_ * dz_, SLS_TINY2); \
      sw_ += w_;                                                           \
      ax_ += w_ * (rs)[3 * i_];                                            \
      ay_ += w_ * (rs)[3 * i_ + 1];                                        \
      az_ += w_ * (rs)[3 * i_ + 2];                                        \
    }                                                                      \
    ox = ax_ / sw_;                                                        \
    oy = ay_ / sw_;                                                        \
    oz = az_ / sw_;                                                        \
  }

#define SLS_APPLY(mp, zx, zy, zz, ox, oy, oz)                              \
  {                                                                        \
    real_t dx_ = (zx) - (mp)[9], dy_ = (zy) - (mp)[10], dz_ = (zz) - (mp)[11]; \
    ox = (mp)[0] * dx_ + (mp)[1] * dy_ + (mp)[2] * dz_ + (mp)[12];         \
    oy = (mp)[3] * dx_ + (mp)[4] * dy_ + (mp)[5] * dz_ + (mp)[13];         \
    oz = (mp)[6] * dx_ + (mp)[7] * dy_ + (mp)[8] * dz_ + (mp)[14];         \
  }

#define SLS_DESC 11

__kernel void sls_sweep_inner(const uint nitems, __global const uint *item_vol,
                              __global const uint *item_first, __global const uint *desc,
                              __global const uint *qidx, __global const real_t *caps,
                              __global const real_t *bpos, __global const real_t *maps,
                              __global const real_t *res, __global const real_t *wk,
                              __global real_t *nodes, const int advancing, const int correct)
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
  real_t sx = src[3 * j], sy = src[3 * j + 1], sz = src[3 * j + 2];
  real_t fx = sx, fy = sy, fz = sz;

  for (uint k = 1; k < L; k++) {
    uint sl = k - 1;
    __global const real_t *mp = mvol + (size_t)15 * sl;
    /* caps mode starts every layer from the source cap; advancing from the
     * previous layer's front */
    real_t zx = advancing ? fx : sx, zy = advancing ? fy : sy, zz = advancing ? fz : sz;
    __global const real_t *bl = bvol + (size_t)3 * (advancing ? k - 1 : 0) * B;
    real_t px, py, pz, cx = 0, cy = 0, cz = 0;
    SLS_APPLY(mp, zx, zy, zz, px, py, pz);
    if (correct)
      SLS_CORRECTION(zx, zy, zz, bl, rvol + (size_t)3 * sl * B, B, cx, cy, cz);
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
  for (uint k = L - 1; k >= 1; k--) {
    uint sl = (L - 1) + (k - 1);
    __global const real_t *mp = mvol + (size_t)15 * sl;
    real_t zx = advancing ? fx : sx, zy = advancing ? fy : sy, zz = advancing ? fz : sz;
    __global const real_t *bl = bvol + (size_t)3 * (advancing ? k + 1 : L) * B;
    real_t px, py, pz, cx = 0, cy = 0, cz = 0;
    SLS_APPLY(mp, zx, zy, zz, px, py, pz);
    if (correct)
      SLS_CORRECTION(zx, zy, zz, bl, rvol + (size_t)3 * sl * B, B, cx, cy, cz);
    fx = px + cx;
    fy = py + cy;
    fz = pz + cz;
    size_t o = (size_t)3 * ((size_t)(k - 1) * Q + jj);
    out[o] += w[k] * fx;
    out[o + 1] += w[k] * fy;
    out[o + 2] += w[k] * fz;
  }
}
