/* Inner nodes of swept volumes: map application, boundary error correction
 * (inverse squared distance) and the blend of the two fronts, for every
 * layer of every volume in one launch.  The descriptor of each volume, the
 * map slots and the buffers are named in sweep_layout.h, which the host
 * includes too.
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
 * The second direction adds into the output the first one wrote, so the
 * output buffer is read and written (the host creates it read-write).
 */

#ifdef SLS_DOUBLE
typedef double8 sls_real8;
typedef double3 sls_real3;
/* Gap below which a point counts as sitting on a boundary node: the weight
 * 1/d^2 is then so large that the correction is that node's residual. */
#define SLS_TINY2 1e-280
#else
typedef float8 sls_real8;
typedef float3 sls_real3;
#define SLS_TINY2 1e-30f
#endif

__attribute__((always_inline)) inline real_t sls_hsum8(sls_real8 a)
{
  a.lo += a.hi;
  a.s01 += a.s23;
  return a.s0 + a.s1;
}

/* phi(z) = A (z - c) + e of the map slot mp, the difference first. */
__attribute__((always_inline)) inline sls_real3 sls_map_apply(__global const real_t *mp, sls_real3 z)
{
  const real_t dx = z.x - mp[SLS_SM_C], dy = z.y - mp[SLS_SM_C + 1], dz = z.z - mp[SLS_SM_C + 2];
  return (sls_real3)(mp[SLS_SM_A] * dx + mp[SLS_SM_A + 1] * dy + mp[SLS_SM_A + 2] * dz + mp[SLS_SM_E],
                     mp[SLS_SM_A + 3] * dx + mp[SLS_SM_A + 4] * dy + mp[SLS_SM_A + 5] * dz + mp[SLS_SM_E + 1],
                     mp[SLS_SM_A + 6] * dx + mp[SLS_SM_A + 7] * dy + mp[SLS_SM_A + 8] * dz + mp[SLS_SM_E + 2]);
}

/* Weights 1/max(|z - b_i|^2, tiny) of one boundary block bl (B of them),
 * stored in wrow; returns their sum. */
__attribute__((always_inline)) inline real_t sls_weights(sls_real3 z, __global const real_t *bl, uint B,
                                                         __global real_t *wrow)
{
  sls_real8 sw = (sls_real8)0;
  uint c, i;
  for (c = 0; c < B / 8; c++) {
    sls_real8 dx = (sls_real8)z.x - vload8(c, bl);
    sls_real8 dy = (sls_real8)z.y - vload8(c, bl + B);
    sls_real8 dz = (sls_real8)z.z - vload8(c, bl + 2 * B);
    sls_real8 w = (sls_real8)1 / fmax(dx * dx + dy * dy + dz * dz, (sls_real8)SLS_TINY2);
    vstore8(w, c, wrow);
    sw += w;
  }
  real_t s = sls_hsum8(sw);
  for (i = B & ~7u; i < B; i++) {
    real_t dx = z.x - bl[i], dy = z.y - bl[B + i], dz = z.z - bl[2 * B + i];
    real_t w = (real_t)1 / fmax(dx * dx + dy * dy + dz * dz, (real_t)SLS_TINY2);
    wrow[i] = w;
    s += w;
  }
  return s;
}

/* Weighted mean of the residual block rs seen from z (boundary block bl),
 * the weights computed on the way: the same terms in the same order as
 * sls_weights followed by sls_correction_kept. */
__attribute__((always_inline)) inline sls_real3 sls_correction_fresh(sls_real3 z, __global const real_t *bl,
                                                                     __global const real_t *rs, uint B)
{
  sls_real8 sw = (sls_real8)0, ax = (sls_real8)0, ay = (sls_real8)0, az = (sls_real8)0;
  uint c, i;
  for (c = 0; c < B / 8; c++) {
    sls_real8 dx = (sls_real8)z.x - vload8(c, bl);
    sls_real8 dy = (sls_real8)z.y - vload8(c, bl + B);
    sls_real8 dz = (sls_real8)z.z - vload8(c, bl + 2 * B);
    sls_real8 w = (sls_real8)1 / fmax(dx * dx + dy * dy + dz * dz, (sls_real8)SLS_TINY2);
    sw += w;
    ax += w * vload8(c, rs);
    ay += w * vload8(c, rs + B);
    az += w * vload8(c, rs + 2 * B);
  }
  real_t s = sls_hsum8(sw), x = sls_hsum8(ax), y = sls_hsum8(ay), zz = sls_hsum8(az);
  for (i = B & ~7u; i < B; i++) {
    real_t dx = z.x - bl[i], dy = z.y - bl[B + i], dz = z.z - bl[2 * B + i];
    real_t w = (real_t)1 / fmax(dx * dx + dy * dy + dz * dz, (real_t)SLS_TINY2);
    s += w;
    x += w * rs[i];
    y += w * rs[B + i];
    zz += w * rs[2 * B + i];
  }
  return (sls_real3)(x / s, y / s, zz / s);
}

/* The same with the weights of wrow (their sum sw) kept from the cap. */
__attribute__((always_inline)) inline sls_real3 sls_correction_kept(__global const real_t *wrow, real_t sw,
                                                                    __global const real_t *rs, uint B)
{
  sls_real8 ax = (sls_real8)0, ay = (sls_real8)0, az = (sls_real8)0;
  uint c, i;
  for (c = 0; c < B / 8; c++) {
    sls_real8 w = vload8(c, wrow);
    ax += w * vload8(c, rs);
    ay += w * vload8(c, rs + B);
    az += w * vload8(c, rs + 2 * B);
  }
  real_t x = sls_hsum8(ax), y = sls_hsum8(ay), z = sls_hsum8(az);
  for (i = B & ~7u; i < B; i++) {
    real_t w = wrow[i];
    x += w * rs[i];
    y += w * rs[B + i];
    z += w * rs[2 * B + i];
  }
  return (sls_real3)(x / sw, y / sw, z / sw);
}

__kernel void sls_sweep_inner(const uint nitems, __global const uint *item_vol, __global const uint *item_first,
                              __global const uint *desc, __global const uint *qidx, __global const real_t *caps,
                              __global const real_t *bpos, __global const real_t *maps, __global const real_t *res,
                              __global const real_t *wk, __global real_t *nodes, __global real_t *scratch,
                              const int advancing, const int correct, const int keep_weights)
{
  uint gid = get_global_id(0);
  if (gid >= nitems)
    return;
  uint v = item_vol[gid];
  __global const uint *d = desc + SLS_SD_COUNT * v;
  uint N = d[SLS_SD_N], Q = d[SLS_SD_Q], L = d[SLS_SD_L], B = d[SLS_SD_B];
  uint jj = gid - item_first[v];
  uint j = qidx[d[SLS_SD_QIDX] + jj];
  __global const real_t *src = caps + (size_t)3 * d[SLS_SD_CAPS];
  __global const real_t *bvol = bpos + (size_t)3 * d[SLS_SD_BPOS];
  __global const real_t *rvol = res + (size_t)3 * d[SLS_SD_RES];
  __global const real_t *mvol = maps + (size_t)SLS_SM_COUNT * d[SLS_SD_MAPS];
  __global const real_t *w = wk + d[SLS_SD_WEIGHTS];
  __global real_t *out = nodes + (size_t)3 * d[SLS_SD_OUT];
  /* caps mode only: the advancing fronts move, so their weights change */
  const int kept = correct && keep_weights && !advancing;
  __global real_t *wrow = scratch + (kept ? d[SLS_SD_SCRATCH] + (size_t)jj * B : 0);

  /* dir 0 walks k = 1 .. L-1 from the source cap and stores (1 - w_k) p;
   * dir 1 walks k = L-1 .. 1 from the target cap and adds w_k p */
  for (uint dir = 0; dir < 2; dir++) {
    const sls_real3 s = vload3(j, src + (size_t)3 * N * dir);
    sls_real3 f = s;
    real_t sw = 1;
    if (kept)
      sw = sls_weights(s, bvol + (size_t)3 * (dir ? L : 0) * B, B, wrow);
    for (uint i = 1; i < L; i++) {
      const uint k = dir ? L - i : i, sl = dir * (L - 1) + (k - 1);
      /* caps mode starts every layer from its cap; advancing from the
       * previous layer's front */
      const sls_real3 z = advancing ? f : s;
      __global const real_t *bl = bvol + (size_t)3 * (advancing ? (dir ? k + 1 : k - 1) : (dir ? L : 0)) * B;
      __global const real_t *rs = rvol + (size_t)3 * sl * B;
      sls_real3 c = (sls_real3)0;
      if (kept)
        c = sls_correction_kept(wrow, sw, rs, B);
      else if (correct)
        c = sls_correction_fresh(z, bl, rs, B);
      f = sls_map_apply(mvol + (size_t)SLS_SM_COUNT * sl, z) + c;
      __global real_t *o = out + (size_t)3 * ((size_t)(k - 1) * Q + jj);
      if (dir)
        vstore3(vload3(0, o) + w[k] * f, 0, o);
      else
        vstore3((1 - w[k]) * f, 0, o);
    }
  }
}

/* The kept-weights correction of 4 inner nodes for one layer: the
 * residual block (3 B reals) comes from the cache once for the 4 nodes. */
__attribute__((always_inline)) inline void sls_correction_kept4(__global real_t *const *wrow, const real_t *sw,
                                                                __global const real_t *rs, uint B, sls_real3 *corr)
{
  sls_real8 ax[4], ay[4], az[4];
  uint c, n, t;
#pragma unroll
  for (n = 0; n < 4; n++)
    ax[n] = ay[n] = az[n] = (sls_real8)0;
  for (c = 0; c < B / 8; c++) {
    const sls_real8 rx = vload8(c, rs), ry = vload8(c, rs + B), rz = vload8(c, rs + 2 * B);
#pragma unroll
    for (n = 0; n < 4; n++) {
      const sls_real8 w = vload8(c, wrow[n]);
      ax[n] += w * rx;
      ay[n] += w * ry;
      az[n] += w * rz;
    }
  }
#pragma unroll
  for (n = 0; n < 4; n++) {
    real_t x = sls_hsum8(ax[n]), y = sls_hsum8(ay[n]), z = sls_hsum8(az[n]);
    for (t = B & ~7u; t < B; t++) {
      const real_t w = wrow[n][t];
      x += w * rs[t];
      y += w * rs[B + t];
      z += w * rs[2 * B + t];
    }
    corr[n] = (sls_real3)(x / sw[n], y / sw[n], z / sw[n]);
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
__kernel void sls_sweep_caps4(const uint nitems, __global const uint *item_vol, __global const uint *item_first,
                              __global const uint *desc, __global const uint *qidx, __global const real_t *caps,
                              __global const real_t *bpos, __global const real_t *maps, __global const real_t *res,
                              __global const real_t *wk, __global real_t *nodes, __global real_t *scratch)
{
  uint gid = get_global_id(0);
  if (gid >= nitems)
    return;
  uint v = item_vol[gid];
  __global const uint *d = desc + SLS_SD_COUNT * v;
  uint N = d[SLS_SD_N], Q = d[SLS_SD_Q], L = d[SLS_SD_L], B = d[SLS_SD_B];
  uint jb = 4 * (gid - item_first[v]), n;
  __global const real_t *src = caps + (size_t)3 * d[SLS_SD_CAPS];
  __global const real_t *bvol = bpos + (size_t)3 * d[SLS_SD_BPOS];
  __global const real_t *rvol = res + (size_t)3 * d[SLS_SD_RES];
  __global const real_t *mvol = maps + (size_t)SLS_SM_COUNT * d[SLS_SD_MAPS];
  __global const real_t *w = wk + d[SLS_SD_WEIGHTS];
  __global real_t *out = nodes + (size_t)3 * d[SLS_SD_OUT];
  uint jj[4], j[4];
  __global real_t *wrow[4];
  sls_real3 s[4], corr[4];
  real_t sw[4];
#pragma unroll
  for (n = 0; n < 4; n++) {
    jj[n] = min(jb + n, Q - 1);
    j[n] = qidx[d[SLS_SD_QIDX] + jj[n]];
    wrow[n] = scratch + d[SLS_SD_SCRATCH] + (size_t)jj[n] * B;
  }

  for (uint dir = 0; dir < 2; dir++) {
    __global const real_t *cap = src + (size_t)3 * N * dir;
    __global const real_t *bl = bvol + (size_t)3 * (dir ? L : 0) * B;
#pragma unroll
    for (n = 0; n < 4; n++) {
      s[n] = vload3(j[n], cap);
      sw[n] = sls_weights(s[n], bl, B, wrow[n]);
    }
    for (uint i = 1; i < L; i++) {
      /* dir 0 walks k = 1 .. L-1 and stores; dir 1 walks k = L-1 .. 1 and adds */
      const uint k = dir ? L - i : i, sl = dir * (L - 1) + (k - 1);
      __global const real_t *mp = mvol + (size_t)SLS_SM_COUNT * sl;
      const real_t wkk = dir ? w[k] : 1 - w[k];
      sls_correction_kept4(wrow, sw, rvol + (size_t)3 * sl * B, B, corr);
#pragma unroll
      for (n = 0; n < 4; n++) {
        const sls_real3 f = sls_map_apply(mp, s[n]) + corr[n];
        __global real_t *o = out + (size_t)3 * ((size_t)(k - 1) * Q + jj[n]);
        if (jb + n >= Q)
          continue;
        if (dir)
          vstore3(vload3(0, o) + wkk * f, 0, o);
        else
          vstore3(wkk * f, 0, o);
      }
    }
  }
}
