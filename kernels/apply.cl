/* Applying the fitted maps, as segmented kernels shaped like sls_moments
 * (project_layout.h): the RMS boundary residual (a sum per segment of a
 * problem's pairs; the host adds a problem's segments) and the mapped inner
 * points (tiles over the chunk's inner points, whatever the problems).  Both evaluate
 * phi(z) = A ((z - ox) - p) + q + oy with the differences first, so that a
 * large common offset of the coordinates cancels before it meets A.
 *
 * The inner points are read once per layer batch, here: sls_apply checks
 * them while it maps them, and a problem with a NaN or Inf says so in its
 * flag, from which the host gives that problem bad_value and nothing else
 * changes. */

/* The map of problem p (plane stride `stride`), named. */
typedef struct sls_map {
  real_t a00, a01, a02, a10, a11, a12, a20, a21, a22, p0, p1, p2, q0, q1, q2;
} sls_map_t;

__attribute__((always_inline)) inline sls_map_t sls_map_load(__global const real_t *map, uint p, uint stride)
{
  __global const real_t *R = map + p;
  sls_map_t m;
  m.a00 = R[(size_t)(SLS_PF_A + 0) * stride];
  m.a01 = R[(size_t)(SLS_PF_A + 1) * stride];
  m.a02 = R[(size_t)(SLS_PF_A + 2) * stride];
  m.a10 = R[(size_t)(SLS_PF_A + 3) * stride];
  m.a11 = R[(size_t)(SLS_PF_A + 4) * stride];
  m.a12 = R[(size_t)(SLS_PF_A + 5) * stride];
  m.a20 = R[(size_t)(SLS_PF_A + 6) * stride];
  m.a21 = R[(size_t)(SLS_PF_A + 7) * stride];
  m.a22 = R[(size_t)(SLS_PF_A + 8) * stride];
  m.p0 = R[(size_t)(SLS_PF_P + 0) * stride];
  m.p1 = R[(size_t)(SLS_PF_P + 1) * stride];
  m.p2 = R[(size_t)(SLS_PF_P + 2) * stride];
  m.q0 = R[(size_t)(SLS_PF_Q + 0) * stride];
  m.q1 = R[(size_t)(SLS_PF_Q + 1) * stride];
  m.q2 = R[(size_t)(SLS_PF_Q + 2) * stride];
  return m;
}

/* sqrt(sum |y_i - phi(x_i)|^2 / m) from the points themselves (the
 * expansion through the moments would cancel catastrophically when the fit
 * is good): per segment, the sum of the squared residuals of its pairs. */
__attribute__((always_inline)) inline void
sls_residual_segment(const uint seg0, const uint nseg, const uint npairs, const int clamp, const uint stride,
                     __global const uint *seg_prob, __global const uint *seg_first, __global const uint *prob_loop,
                     __global const uint *loop_pair, __global const in_t *x, __global const in_t *y,
                     __global const real_t *map, __global real_t *rpart, __local real_t *red)
{
  const size_t lid = get_local_id(0), lanes = get_local_size(0), s = seg0 + get_group_id(0);
  const uint p = seg_prob[s];
  const size_t a = seg_first[s], pfirst = loop_pair[prob_loop[p]], pend = loop_pair[prob_loop[p + 1]];
  const size_t b = min(a + SLS_SEG_K * lanes, pend), last = npairs - 1;
  const in_t ox0 = x[3 * pfirst], ox1 = x[3 * pfirst + 1], ox2 = x[3 * pfirst + 2];
  const in_t oy0 = y[3 * pfirst], oy1 = y[3 * pfirst + 1], oy2 = y[3 * pfirst + 2];
  const sls_map_t m = sls_map_load(map, p, stride);
  real_t sum = 0;
#pragma unroll
  for (uint t = 0; t < SLS_SEG_K; t++) {
    const size_t i = a + t * lanes + lid, ic = clamp ? min(i, last) : i;
    const real_t h0 = sls_rel(x, ic, 0, ox0) - m.p0, h1 = sls_rel(x, ic, 1, ox1) - m.p1;
    const real_t h2 = sls_rel(x, ic, 2, ox2) - m.p2;
    const real_t e0 = (sls_rel(y, ic, 0, oy0) - m.q0) - (m.a00 * h0 + m.a01 * h1 + m.a02 * h2);
    const real_t e1 = (sls_rel(y, ic, 1, oy1) - m.q1) - (m.a10 * h0 + m.a11 * h1 + m.a12 * h2);
    const real_t e2 = (sls_rel(y, ic, 2, oy2) - m.q2) - (m.a20 * h0 + m.a21 * h1 + m.a22 * h2);
    sum += i < b ? e0 * e0 + e1 * e1 + e2 * e2 : (real_t)0;
  }
  SLS_RED(0, lid) = sum;
  barrier(CLK_LOCAL_MEM_FENCE);
  if (lid == 0)
    rpart[s] = sls_field_sum(red, 0);
}

__kernel void sls_residual(const uint seg0, const uint nseg, const uint npairs, const uint stride,
                           __global const uint *seg_prob, __global const uint *seg_first,
                           __global const uint *prob_loop, __global const uint *loop_pair, __global const in_t *x,
                           __global const in_t *y, __global const real_t *map, __global real_t *rpart,
                           __local real_t *red)
{
  sls_residual_segment(seg0, nseg, npairs, 0, stride, seg_prob, seg_first, prob_loop, loop_pair, x, y, map, rpart, red);
}

__kernel void sls_residual_tail(const uint seg0, const uint nseg, const uint npairs, const uint stride,
                                __global const uint *seg_prob, __global const uint *seg_first,
                                __global const uint *prob_loop, __global const uint *loop_pair, __global const in_t *x,
                                __global const in_t *y, __global const real_t *map, __global real_t *rpart,
                                __local real_t *red)
{
  sls_residual_segment(seg0, nseg, npairs, 1, stride, seg_prob, seg_first, prob_loop, loop_pair, x, y, map, rpart, red);
}

/* The mapped inner points: one work-item per point, over the chunk's
 * inner points in tiles of SLS_APPLY_K * lanes (one tile per work-group,
 * work-item l taking points first + t lanes + l), so that consecutive
 * work-items map consecutive points whatever the problems' sizes: on a GPU
 * the loads are coalesced, on PoCL the work-group walks the arrays as one
 * stream.  tile_prob[g] is the problem that owns the first point of tile
 * g; a work-item steps from there to the problem of its own point (the
 * points of a problem are contiguous).
 *
 * Points of a problem without a map become NaN.  The problem's origin is
 * its first x point, or 0 for a problem with no pairs (then it has no map
 * either).  A work-item that meets a NaN or Inf stores 1 into its
 * problem's flag (the host zeroes the flags first): only the value 1 is
 * ever stored there, so the stores of several work-items agree, and no
 * reduction is needed for a case that almost never happens. */
/* What sls_apply needs of problem p: its map, its origins, whether it has
 * a map at all. */
typedef struct sls_apply_prob {
  sls_map_t m;
  in_t ox0, ox1, ox2, oy0, oy1, oy2;
  int ok;
} sls_apply_prob_t;

__attribute__((always_inline)) inline sls_apply_prob_t
sls_apply_load(uint p, uint stride, __global const uint *prob_loop, __global const uint *loop_pair,
               __global const in_t *x, __global const in_t *y, __global const int *status, __global const real_t *map)
{
  sls_apply_prob_t a;
  const size_t pfirst = loop_pair[prob_loop[p]];
  const int has = loop_pair[prob_loop[p + 1]] > pfirst;
  a.m = sls_map_load(map, p, stride);
  a.ox0 = has ? x[3 * pfirst] : 0;
  a.ox1 = has ? x[3 * pfirst + 1] : 0;
  a.ox2 = has ? x[3 * pfirst + 2] : 0;
  a.oy0 = has ? y[3 * pfirst] : 0;
  a.oy1 = has ? y[3 * pfirst + 1] : 0;
  a.oy2 = has ? y[3 * pfirst + 2] : 0;
  a.ok = status[p] == SLS_ST_OK;
  return a;
}

/* The problem's map and origins are loaded once and kept in registers
 * until the points reach the next problem (the compiler cannot keep them
 * itself: the stores to out might alias the map). */
__kernel void sls_apply(const uint ninner, const uint stride, __global const uint *restrict tile_prob,
                        __global const uint *restrict prob_loop, __global const uint *restrict loop_pair,
                        __global const uint *restrict prob_inner, __global const in_t *restrict x,
                        __global const in_t *restrict y, __global const in_t *restrict z,
                        __global const int *restrict status, __global const real_t *restrict map,
                        __global in_t *restrict out, __global int *restrict zbad)
{
  const size_t lid = get_local_id(0), lanes = get_local_size(0);
  const size_t first = get_group_id(0) * SLS_APPLY_K * lanes;
  uint p = tile_prob[get_group_id(0)];
  uint pend = prob_inner[p + 1];
  sls_apply_prob_t a = sls_apply_load(p, stride, prob_loop, loop_pair, x, y, status, map);
  for (uint t = 0; t < SLS_APPLY_K; t++) {
    const size_t i = first + t * lanes + lid;
    if (i >= ninner)
      break;
    if (pend <= i) {
      do
        pend = prob_inner[++p + 1];
      while (pend <= i);
      a = sls_apply_load(p, stride, prob_loop, loop_pair, x, y, status, map);
    }
    {
      const real_t h0 = sls_rel(z, i, 0, a.ox0) - a.m.p0, h1 = sls_rel(z, i, 1, a.ox1) - a.m.p1;
      const real_t h2 = sls_rel(z, i, 2, a.ox2) - a.m.p2;
      out[3 * i] = a.ok ? (in_t)(a.m.a00 * h0 + a.m.a01 * h1 + a.m.a02 * h2 + a.m.q0) + a.oy0 : (in_t)NAN;
      out[3 * i + 1] = a.ok ? (in_t)(a.m.a10 * h0 + a.m.a11 * h1 + a.m.a12 * h2 + a.m.q1) + a.oy1 : (in_t)NAN;
      out[3 * i + 2] = a.ok ? (in_t)(a.m.a20 * h0 + a.m.a21 * h1 + a.m.a22 * h2 + a.m.q2) + a.oy2 : (in_t)NAN;
      /* v - v is 0 for a finite v and NaN for NaN or Inf (no fast-math) */
      if (!((h0 - h0) + (h1 - h1) + (h2 - h2) == (real_t)0))
        zbad[p] = 1;
    }
  }
}
