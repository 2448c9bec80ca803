/* Per-problem reduction: centroids, centred moments, pseudo-areas, loop
 * scales, and the input checks that give too_few_points / bad_value; as a
 * segmented reduction (layouts in project_layout.h).
 *
 * sls_moments: one work-group per segment of a problem's pairs (see
 * enum sls_seg_shape).  Consecutive work-items read consecutive pairs, so
 * the loads are coalesced on a GPU, and on PoCL the index is affine in the
 * local id, which is what lets its work-group vectoriser make vector loads
 * of them.  The trip count SLS_SEG_K is a constant (the loop is unrolled,
 * lanes past the segment's end add zeros through selects), so the code
 * between two barriers is straight-line and uniform across the group.
 * Two passes over the segment, the second from a tile in local memory that
 * the first one filled: its centroid (summed in registers, combined once
 * through local memory), then the moments centred at it (likewise).  The two passes keep the rounding of
 * the old per-problem kernel: centred sums, not sums of squares less a
 * product of means.
 *
 * sls_moments_tail: the same for the last segments of a chunk, whose
 * window would read past the end of the arrays: the indices are clamped
 * (a clamped index is not affine, so the other segments do not pay it).
 *
 * sls_combine: one work-item per problem merges its segments: the
 * centroid c from the segments' sums, then M = sum_s M_s + n_s d_s d_s^T
 * with d_s = c_s - c (parallel axes, Chan et al.'s pairwise update in one
 * step; exact for any split; likewise the cross moments and the traces).  The pseudo-area terms of a segment are
 * centred at its own centroid; moved to the problem's centroid c they change by (x^_e - x^_a) x (c - c_s) (the sum
 * telescopes: a and e are the first pair of the segment and the last successor it used).  Then each loop's wrap-around
 * term x^_last x x^_first is added, and the term that joined the last pair of a loop to the first pair of the next loop
 * is taken out again (the segments do not know where loops end). */

/* Defaults for compiling the file on its own; the host passes the values
 * of sweepls.h with -D so that kernels and header cannot drift apart. */
#ifndef SLS_ST_OK
#define SLS_ST_OK 0
#define SLS_ST_TOO_FEW_POINTS 1
#define SLS_ST_BAD_VALUE 2
#define SLS_ST_DEGENERATE 3
#define SLS_ST_NO_PSEUDO_NORMAL 4
#define SLS_ST_NO_ORIENTATION 5
#define SLS_ST_SINGULAR 6
#define SLS_CASE_NONE 0
#define SLS_CASE_3A 1
#define SLS_CASE_3B 2
#define SLS_CASE_3C 3
#define SLS_CASE_F 4
#define SLS_CASE_G 5
#define SLS_CASE_H_USER 6
#define SLS_FN_H 0
#define SLS_FN_F 1
#define SLS_FN_G 2
#define SLS_FN_H_USER 3
#endif

/* Local memory of a reduction: field f of work-item l at
 * [f * SLS_SEG_MAX_LANES + l]. */
#define SLS_RED(f, l) red[(f)*SLS_SEG_MAX_LANES + (l)]

/* The sum over the work-group of field f of red, in 8 independent
 * partial sums (a single chain of dependent additions would wait on each
 * one's latency), over SLS_SEG_MAX_LANES slots with the ones past the
 * group's size masked: a loop bound of get_local_size() inside the
 * callers' per-field code made PoCL 3.1 miscompile the kernel (stores
 * through a wrong index; oclgrind found the kernel itself clean), and a
 * constant trip count is straight-line code anyway.  The callers let
 * work-item f mod lanes sum field f: one barrier before, and each sum
 * unit-stride over the group's slots (a tree would need log2(lanes)
 * barriers for the same arithmetic). */
__attribute__((always_inline)) inline real_t sls_field_sum(__local const real_t *red, const uint f)
{
  const uint lanes = get_local_size(0);
  real_t a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0;
#pragma unroll
  for (uint l = 0; l < SLS_SEG_MAX_LANES; l += 8) {
    const int on = l < lanes; /* lanes is a multiple of 8 */
    a0 += on ? SLS_RED(f, l) : (real_t)0;
    a1 += on ? SLS_RED(f, l + 1) : (real_t)0;
    a2 += on ? SLS_RED(f, l + 2) : (real_t)0;
    a3 += on ? SLS_RED(f, l + 3) : (real_t)0;
    a4 += on ? SLS_RED(f, l + 4) : (real_t)0;
    a5 += on ? SLS_RED(f, l + 5) : (real_t)0;
    a6 += on ? SLS_RED(f, l + 6) : (real_t)0;
    a7 += on ? SLS_RED(f, l + 7) : (real_t)0;
  }
  return ((a0 + a4) + (a1 + a5)) + ((a2 + a6) + (a3 + a7));
}

/* Coordinate c of point i of an array relative to an origin, rounded to
 * real_t.  Indices are size_t: a 32-bit index converted late is not
 * affine to LLVM, and the loads would become gathers. */
__attribute__((always_inline)) inline real_t sls_rel(__global const in_t *a, size_t i, uint c, in_t o)
{
  return (real_t)(a[3 * i + c] - o);
}

/* The segment's points relative to the problem's origins, staged in local
 * memory plane by plane: coordinate c of the segment's element j (the one
 * work-item j % lanes read in trip j / lanes) at [c * SLS_TILE + j], plus
 * one slot for the element after the segment.  Pass 2 and the pseudo-area
 * terms read them from there: a pair's successor is the next slot, which
 * another work-item loaded (no second load from global memory, and the
 * reads are unit-stride across work-items). */
#define SLS_TILE (SLS_SEG_K * SLS_SEG_MAX_LANES + 1)

/* One segment: the work-group's segment is seg0 + group id.  clamp: clamp
 * indices to the last pair of the chunk (npairs > 0). */
/* Pass 1 of a segment: its points relative to the origins into the tile,
 * and this work-item's sums of them (and of v - v) into red. */
__attribute__((always_inline)) inline void sls_pass1(const size_t a, const size_t b, const size_t last, const int clamp,
                                                     const in_t ox0, const in_t ox1, const in_t ox2, const in_t oy0,
                                                     const in_t oy1, const in_t oy2, __global const in_t *x,
                                                     __global const in_t *y, __local real_t *red, __local real_t *tx,
                                                     __local real_t *ty)
{
  const size_t lid = get_local_id(0), lanes = get_local_size(0);
  real_t sx0 = 0, sx1 = 0, sx2 = 0, sy0 = 0, sy1 = 0, sy2 = 0, fin = 0;
  uint t;
#pragma unroll
  for (t = 0; t < SLS_SEG_K; t++) {
    const size_t j = t * lanes + lid, i = a + j, ic = clamp ? min(i, last) : i;
    const int v = i < b;
    const real_t h0 = sls_rel(x, ic, 0, ox0), h1 = sls_rel(x, ic, 1, ox1), h2 = sls_rel(x, ic, 2, ox2);
    const real_t g0 = sls_rel(y, ic, 0, oy0), g1 = sls_rel(y, ic, 1, oy1), g2 = sls_rel(y, ic, 2, oy2);
    tx[j] = h0;
    tx[SLS_TILE + j] = h1;
    tx[2 * SLS_TILE + j] = h2;
    ty[j] = g0;
    ty[SLS_TILE + j] = g1;
    ty[2 * SLS_TILE + j] = g2;
    /* v - v is 0 for a finite v and NaN for NaN or Inf (no fast-math) */
    fin += v ? (h0 - h0) + (h1 - h1) + (h2 - h2) + (g0 - g0) + (g1 - g1) + (g2 - g2) : (real_t)0;
    sx0 += v ? h0 : (real_t)0;
    sx1 += v ? h1 : (real_t)0;
    sx2 += v ? h2 : (real_t)0;
    sy0 += v ? g0 : (real_t)0;
    sy1 += v ? g1 : (real_t)0;
    sy2 += v ? g2 : (real_t)0;
  }
  SLS_RED(0, lid) = sx0;
  SLS_RED(1, lid) = sx1;
  SLS_RED(2, lid) = sx2;
  SLS_RED(3, lid) = sy0;
  SLS_RED(4, lid) = sy1;
  SLS_RED(5, lid) = sy2;
  SLS_RED(6, lid) = fin;
}

/* Pass 2 of a segment: the moments centred at its centroid (mx, my), from
 * the tile; e: the element after the segment, for the last pseudo-area
 * term; this work-item's sums into red. */
__attribute__((always_inline)) inline void
sls_pass2(const size_t a, const size_t b, const size_t pend, const real_t mx0, const real_t mx1, const real_t mx2,
          const real_t my0, const real_t my1, const real_t my2, const real_t ex0, const real_t ex1, const real_t ex2,
          const real_t ey0, const real_t ey1, const real_t ey2, __local real_t *red, __local const real_t *tx,
          __local const real_t *ty)
{
  const size_t lid = get_local_id(0), lanes = get_local_size(0), len = SLS_SEG_K * lanes;
  real_t xx00 = 0, xx01 = 0, xx02 = 0, xx11 = 0, xx12 = 0, xx22 = 0;
  real_t yx00 = 0, yx01 = 0, yx02 = 0, yx10 = 0, yx11 = 0, yx12 = 0, yx20 = 0, yx21 = 0, yx22 = 0;
  real_t qy = 0, ax0 = 0, ax1 = 0, ax2 = 0, ay0 = 0, ay1 = 0, ay2 = 0;
  uint t;
#pragma unroll
  for (t = 0; t < SLS_SEG_K; t++) {
    const size_t j = t * lanes + lid, i = a + j;
    const int v = i < b, vn = v && i + 1 < pend, tail = j + 1 == len;
    const real_t h0 = tx[j] - mx0, h1 = tx[SLS_TILE + j] - mx1, h2 = tx[2 * SLS_TILE + j] - mx2;
    const real_t g0 = ty[j] - my0, g1 = ty[SLS_TILE + j] - my1, g2 = ty[2 * SLS_TILE + j] - my2;
    const real_t k0 = (tail ? ex0 : tx[j + 1]) - mx0, k1 = (tail ? ex1 : tx[SLS_TILE + j + 1]) - mx1;
    const real_t k2 = (tail ? ex2 : tx[2 * SLS_TILE + j + 1]) - mx2;
    const real_t l0 = (tail ? ey0 : ty[j + 1]) - my0, l1 = (tail ? ey1 : ty[SLS_TILE + j + 1]) - my1;
    const real_t l2 = (tail ? ey2 : ty[2 * SLS_TILE + j + 1]) - my2;
    xx00 += v ? h0 * h0 : (real_t)0;
    xx01 += v ? h0 * h1 : (real_t)0;
    xx02 += v ? h0 * h2 : (real_t)0;
    xx11 += v ? h1 * h1 : (real_t)0;
    xx12 += v ? h1 * h2 : (real_t)0;
    xx22 += v ? h2 * h2 : (real_t)0;
    yx00 += v ? g0 * h0 : (real_t)0;
    yx01 += v ? g0 * h1 : (real_t)0;
    yx02 += v ? g0 * h2 : (real_t)0;
    yx10 += v ? g1 * h0 : (real_t)0;
    yx11 += v ? g1 * h1 : (real_t)0;
    yx12 += v ? g1 * h2 : (real_t)0;
    yx20 += v ? g2 * h0 : (real_t)0;
    yx21 += v ? g2 * h1 : (real_t)0;
    yx22 += v ? g2 * h2 : (real_t)0;
    qy += v ? g0 * g0 + g1 * g1 + g2 * g2 : (real_t)0;
    ax0 += vn ? h1 * k2 - h2 * k1 : (real_t)0;
    ax1 += vn ? h2 * k0 - h0 * k2 : (real_t)0;
    ax2 += vn ? h0 * k1 - h1 * k0 : (real_t)0;
    ay0 += vn ? g1 * l2 - g2 * l1 : (real_t)0;
    ay1 += vn ? g2 * l0 - g0 * l2 : (real_t)0;
    ay2 += vn ? g0 * l1 - g1 * l0 : (real_t)0;
  }
  SLS_RED(0, lid) = xx00;
  SLS_RED(1, lid) = xx01;
  SLS_RED(2, lid) = xx02;
  SLS_RED(3, lid) = xx11;
  SLS_RED(4, lid) = xx12;
  SLS_RED(5, lid) = xx22;
  SLS_RED(6, lid) = yx00;
  SLS_RED(7, lid) = yx01;
  SLS_RED(8, lid) = yx02;
  SLS_RED(9, lid) = yx10;
  SLS_RED(10, lid) = yx11;
  SLS_RED(11, lid) = yx12;
  SLS_RED(12, lid) = yx20;
  SLS_RED(13, lid) = yx21;
  SLS_RED(14, lid) = yx22;
  SLS_RED(15, lid) = qy;
  SLS_RED(16, lid) = ax0;
  SLS_RED(17, lid) = ax1;
  SLS_RED(18, lid) = ax2;
  SLS_RED(19, lid) = ay0;
  SLS_RED(20, lid) = ay1;
  SLS_RED(21, lid) = ay2;
}

__attribute__((always_inline)) inline void
sls_moments_segment(const uint seg0, const uint nseg, const uint npairs, const int clamp, __global const uint *seg_prob,
                    __global const uint *seg_first, __global const uint *prob_loop, __global const uint *loop_pair,
                    __global const in_t *x, __global const in_t *y, __global real_t *part, __local real_t *red,
                    __local real_t *sums, __local real_t *tx, __local real_t *ty)
{
  const size_t lid = get_local_id(0), lanes = get_local_size(0), s = seg0 + get_group_id(0);
  const uint p = seg_prob[s];
  const size_t a = seg_first[s], pfirst = loop_pair[prob_loop[p]], pend = loop_pair[prob_loop[p + 1]];
  const size_t len = SLS_SEG_K * lanes, b = min(a + len, pend), last = npairs - 1;
  /* the element after the segment, for the last pseudo-area term */
  const size_t after = min(a + len, last);
  const in_t ox0 = x[3 * pfirst], ox1 = x[3 * pfirst + 1], ox2 = x[3 * pfirst + 2];
  const in_t oy0 = y[3 * pfirst], oy1 = y[3 * pfirst + 1], oy2 = y[3 * pfirst + 2];
  const real_t n = (real_t)(b - a);
  const real_t ex0 = sls_rel(x, after, 0, ox0), ex1 = sls_rel(x, after, 1, ox1), ex2 = sls_rel(x, after, 2, ox2);
  const real_t ey0 = sls_rel(y, after, 0, oy0), ey1 = sls_rel(y, after, 1, oy1), ey2 = sls_rel(y, after, 2, oy2);
  real_t mx0, mx1, mx2, my0, my1, my2, fin;

  /* pass 1: the segment's centroid, and the points into the tile */
  sls_pass1(a, b, last, clamp, ox0, ox1, ox2, oy0, oy1, oy2, x, y, red, tx, ty);
  barrier(CLK_LOCAL_MEM_FENCE);
  if (lid < 7) /* lanes >= 8 */
    sums[lid] = sls_field_sum(red, lid);
  barrier(CLK_LOCAL_MEM_FENCE);
  mx0 = sums[0] / n;
  mx1 = sums[1] / n;
  mx2 = sums[2] / n;
  my0 = sums[3] / n;
  my1 = sums[4] / n;
  my2 = sums[5] / n;
  fin = sums[6];

  /* pass 2: moments centred at the segment's centroid, from the tile */
  sls_pass2(a, b, pend, mx0, mx1, mx2, my0, my1, my2, ex0, ex1, ex2, ey0, ey1, ey2, red, tx, ty);
  barrier(CLK_LOCAL_MEM_FENCE);
  /* XX, YX, QY, AX, AY are 22 consecutive fields, in the order of red:
   * work-item l sums fields l, l + lanes and l + 2 lanes (lanes >= 8) */
  if (lid < 22)
    part[(size_t)(SLS_PT_XX + lid) * nseg + s] = sls_field_sum(red, lid);
  if (lid + lanes < 22)
    part[(size_t)(SLS_PT_XX + lid + lanes) * nseg + s] = sls_field_sum(red, lid + lanes);
  if (lid + 2 * lanes < 22)
    part[(size_t)(SLS_PT_XX + lid + 2 * lanes) * nseg + s] = sls_field_sum(red, lid + 2 * lanes);
  if (lid == 0) {
    __global real_t *P = part + s; /* the record's planes have nseg entries */
    P[(size_t)SLS_PT_N * nseg] = n;
    P[(size_t)(SLS_PT_MX + 0) * nseg] = mx0;
    P[(size_t)(SLS_PT_MX + 1) * nseg] = mx1;
    P[(size_t)(SLS_PT_MX + 2) * nseg] = mx2;
    P[(size_t)(SLS_PT_MY + 0) * nseg] = my0;
    P[(size_t)(SLS_PT_MY + 1) * nseg] = my1;
    P[(size_t)(SLS_PT_MY + 2) * nseg] = my2;
    P[(size_t)SLS_PT_FIN * nseg] = fin;
  }
}

/* The local memory comes as arguments (red: 22 SLS_SEG_MAX_LANES reals,
 * sums: 8, tx and ty: 3 SLS_TILE each), so that a launch holds only its
 * own (the simulator adds up a program's kernel-scope local arrays). */
__kernel void sls_moments(const uint seg0, const uint nseg, const uint npairs, __global const uint *seg_prob,
                          __global const uint *seg_first, __global const uint *prob_loop,
                          __global const uint *loop_pair, __global const in_t *x, __global const in_t *y,
                          __global real_t *part, __local real_t *red, __local real_t *sums, __local real_t *tx,
                          __local real_t *ty)
{
  sls_moments_segment(seg0, nseg, npairs, 0, seg_prob, seg_first, prob_loop, loop_pair, x, y, part, red, sums, tx, ty);
}

__kernel void sls_moments_tail(const uint seg0, const uint nseg, const uint npairs, __global const uint *seg_prob,
                               __global const uint *seg_first, __global const uint *prob_loop,
                               __global const uint *loop_pair, __global const in_t *x, __global const in_t *y,
                               __global real_t *part, __local real_t *red, __local real_t *sums, __local real_t *tx,
                               __local real_t *ty)
{
  sls_moments_segment(seg0, nseg, npairs, 1, seg_prob, seg_first, prob_loop, loop_pair, x, y, part, red, sums, tx, ty);
}

#ifdef SLS_DOUBLE
typedef double3 sls_vec3;
#else
typedef float3 sls_vec3;
#endif

/* A point of the arrays relative to the origin o, rounded to real_t. */
__attribute__((always_inline)) inline sls_vec3 sls_rel3(__global const in_t *a, uint i, const in_t *o)
{
  return (sls_vec3)((real_t)(a[3 * (size_t)i] - o[0]), (real_t)(a[3 * (size_t)i + 1] - o[1]),
                    (real_t)(a[3 * (size_t)i + 2] - o[2]));
}

/* Merged moments of a problem's segments. */
typedef struct sls_merged {
  real_t n, qy, fin;
  sls_vec3 mx, my, ax, ay;
  real_t xx[6], yx[9];
} sls_merged_t;

/* Centroid offset of segment s (field f: SLS_PT_MX or SLS_PT_MY). */
__attribute__((always_inline)) inline sls_vec3 sls_seg_mean(__global const real_t *part, uint s, uint nseg, uint f)
{
  return (sls_vec3)(part[(size_t)f * nseg + s], part[(size_t)(f + 1) * nseg + s], part[(size_t)(f + 2) * nseg + s]);
}

/* The segments' moments merged: the centroid from the segments' sums,
 * then each segment's centred moments moved to it (parallel axes):
 * M = sum_s M_s + n_s d_s d_s^T with d_s = c_s - c, every term centred at
 * the final centroid (Chan et al.'s pairwise update, in one step). */
__attribute__((always_inline)) inline void sls_merge_segments(sls_merged_t *M, const uint s0, const uint s1,
                                                              const uint nseg, __global const real_t *part)
{
  sls_vec3 sx = (sls_vec3)0, sy = (sls_vec3)0;
  uint s, k, r, c;
  for (s = s0; s < s1; s++) {
    const real_t ns = part[(size_t)SLS_PT_N * nseg + s];
    M->n += ns;
    sx += ns * sls_seg_mean(part, s, nseg, SLS_PT_MX);
    sy += ns * sls_seg_mean(part, s, nseg, SLS_PT_MY);
  }
  M->mx = sx / M->n;
  M->my = sy / M->n;
  for (s = s0; s < s1; s++) {
    __global const real_t *P = part + s;
    const real_t ns = P[(size_t)SLS_PT_N * nseg];
    const sls_vec3 dx = sls_seg_mean(part, s, nseg, SLS_PT_MX) - M->mx;
    const sls_vec3 dy = sls_seg_mean(part, s, nseg, SLS_PT_MY) - M->my;
    const real_t d[3] = {dx.x, dx.y, dx.z}, e[3] = {dy.x, dy.y, dy.z};
    for (r = 0, k = 0; r < 3; r++)
      for (c = r; c < 3; c++, k++)
        M->xx[k] += P[(size_t)(SLS_PT_XX + k) * nseg] + ns * d[r] * d[c];
    for (r = 0; r < 3; r++)
      for (c = 0; c < 3; c++)
        M->yx[3 * r + c] += P[(size_t)(SLS_PT_YX + 3 * r + c) * nseg] + ns * e[r] * d[c];
    M->qy += P[(size_t)SLS_PT_QY * nseg] + ns * dot(dy, dy);
    M->fin += P[(size_t)SLS_PT_FIN * nseg];
  }
}

/* The pseudo-areas centred at the problem's centroid: each segment's terms
 * moved from its own centroid, then the loops' wrap-around terms. */
__attribute__((always_inline)) inline void
sls_merge_areas(sls_merged_t *M, const uint s0, const uint s1, const uint nseg, const uint lanes, const uint lb,
                const uint le, const uint pend, __global const uint *seg_first, __global const uint *loop_pair,
                __global const real_t *part, __global const in_t *x, __global const in_t *y, const in_t *ox,
                const in_t *oy)
{
  uint s, l;
  M->ax = M->ay = (sls_vec3)0;
  for (s = s0; s < s1; s++) {
    __global const real_t *P = part + s;
    const uint a = seg_first[s], e = min(a + SLS_SEG_K * lanes, pend - 1);
    const sls_vec3 msx = sls_seg_mean(part, s, nseg, SLS_PT_MX), msy = sls_seg_mean(part, s, nseg, SLS_PT_MY);
    M->ax +=
        (sls_vec3)(P[(size_t)SLS_PT_AX * nseg], P[(size_t)(SLS_PT_AX + 1) * nseg], P[(size_t)(SLS_PT_AX + 2) * nseg]) +
        cross(sls_rel3(x, e, ox) - sls_rel3(x, a, ox), M->mx - msx);
    M->ay +=
        (sls_vec3)(P[(size_t)SLS_PT_AY * nseg], P[(size_t)(SLS_PT_AY + 1) * nseg], P[(size_t)(SLS_PT_AY + 2) * nseg]) +
        cross(sls_rel3(y, e, oy) - sls_rel3(y, a, oy), M->my - msy);
  }
  for (l = lb; l < le; l++) {
    const uint ls = loop_pair[l], lend = loop_pair[l + 1];
    const sls_vec3 hl = sls_rel3(x, lend - 1, ox) - M->mx, hf = sls_rel3(x, ls, ox) - M->mx;
    const sls_vec3 gl = sls_rel3(y, lend - 1, oy) - M->my, gf = sls_rel3(y, ls, oy) - M->my;
    if (lend == ls)
      continue;
    M->ax += cross(hl, hf);
    M->ay += cross(gl, gf);
    if (lend < pend) {
      M->ax -= cross(hl, sls_rel3(x, lend, ox) - M->mx);
      M->ay -= cross(gl, sls_rel3(y, lend, oy) - M->my);
    }
  }
}

/* One work-item per padded problem: the moments record and the status
 * (too_few_points, bad_value; the solve decides the rest).  Padded
 * problems get an empty record. */
__kernel void sls_combine(const uint nprob, const uint stride, const uint nseg, const uint lanes,
                          __global const uint *prob_loop, __global const uint *loop_pair, __global const uint *prob_seg,
                          __global const uint *seg_first, __global const in_t *x, __global const in_t *y,
                          __global const real_t *part, __global real_t *mom, __global int *status)
{
  const uint p = get_global_id(0);
  __global real_t *R = mom + p;
  sls_merged_t M = {0};
  in_t ox[3] = {0, 0, 0}, oy[3] = {0, 0, 0};
  uint lb = 0, le = 0, pfirst = 0, pend = 0, l, k;
  int st = SLS_ST_TOO_FEW_POINTS;
  if (p < nprob) {
    lb = prob_loop[p];
    le = prob_loop[p + 1];
    pfirst = loop_pair[lb];
    pend = loop_pair[le];
    st = pend - pfirst < 3 || le == lb ? SLS_ST_TOO_FEW_POINTS : SLS_ST_OK;
    for (l = lb; l < le; l++)
      if (loop_pair[l + 1] - loop_pair[l] < 3)
        st = SLS_ST_TOO_FEW_POINTS;
  }
  if (pend > pfirst) {
    for (k = 0; k < 3; k++) {
      ox[k] = x[3 * (size_t)pfirst + k];
      oy[k] = y[3 * (size_t)pfirst + k];
    }
    sls_merge_segments(&M, prob_seg[p], prob_seg[p + 1], nseg, part);
    sls_merge_areas(&M, prob_seg[p], prob_seg[p + 1], nseg, lanes, lb, le, pend, seg_first, loop_pair, part, x, y, ox,
                    oy);
    if (!(M.fin == (real_t)0) && st == SLS_ST_OK)
      st = SLS_ST_BAD_VALUE;
  }
  R[(size_t)(SLS_MF_CX + 0) * stride] = M.mx.x;
  R[(size_t)(SLS_MF_CX + 1) * stride] = M.mx.y;
  R[(size_t)(SLS_MF_CX + 2) * stride] = M.mx.z;
  R[(size_t)(SLS_MF_CY + 0) * stride] = M.my.x;
  R[(size_t)(SLS_MF_CY + 1) * stride] = M.my.y;
  R[(size_t)(SLS_MF_CY + 2) * stride] = M.my.z;
  for (k = 0; k < 6; k++)
    R[(size_t)(SLS_MF_XX + k) * stride] = M.xx[k];
  for (k = 0; k < 9; k++)
    R[(size_t)(SLS_MF_YX + k) * stride] = M.yx[k];
  R[(size_t)(SLS_MF_AX + 0) * stride] = M.ax.x;
  R[(size_t)(SLS_MF_AX + 1) * stride] = M.ax.y;
  R[(size_t)(SLS_MF_AX + 2) * stride] = M.ax.z;
  R[(size_t)(SLS_MF_AY + 0) * stride] = M.ay.x;
  R[(size_t)(SLS_MF_AY + 1) * stride] = M.ay.y;
  R[(size_t)(SLS_MF_AY + 2) * stride] = M.ay.z;
  R[(size_t)SLS_MF_QX * stride] = M.n > 0 ? (M.xx[0] + M.xx[3] + M.xx[5]) / M.n : (real_t)0;
  R[(size_t)SLS_MF_QY * stride] = M.n > 0 ? M.qy / M.n : (real_t)0;
  R[(size_t)SLS_MF_M * stride] = (real_t)(pend - pfirst);
  for (k = 0; k < 3; k++)
    R[(size_t)(SLS_MF_DO + k) * stride] = (real_t)(oy[k] - ox[k]);
  status[p] = st;
}
