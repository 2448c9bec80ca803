/* The projector's records and segment shape, named once for the host
 * (host/src/opencl_project.c includes this file) and the kernels (the host
 * puts it before kernels/moments.cl in the program).  Only enums, so that
 * it is both C and OpenCL C.
 *
 * Per-problem records are stored plane by plane (structure of arrays):
 * field f of problem p is at [f * stride + p], stride = the chunk's padded
 * problem count; per-segment records likewise with the segment count as
 * stride.  Planes keep the loads and stores of the per-problem kernels
 * unit-stride across work-items.
 *
 * Frames: every coordinate a kernel touches is taken relative to its
 * problem's origin, the problem's first x point ox (for x and z) and first
 * y point oy (for y), in the precision of the arrays before it is rounded
 * to the working precision.  So a centroid in a record is the offset of
 * the centroid from ox (or oy), a map's p is relative to ox and its q to
 * oy, and large common offsets never meet the arithmetic. */
#ifndef SLS_PROJECT_LAYOUT_H
#define SLS_PROJECT_LAYOUT_H

/* Segments: a problem's pairs are cut into runs of SLS_SEG_K * lanes consecutive elements, one run per
 * work-group of `lanes` work-items (the local size, a power of two from 8
 * to SLS_SEG_MAX_LANES, picked by the host from the batch's typical
 * problem).  Work-item l of a group reads elements first + t lanes + l,
 * t = 0 .. SLS_SEG_K - 1. */
enum sls_seg_shape {
  SLS_SEG_K = 4,
  SLS_SEG_MIN_LANES = 8,
  SLS_SEG_MAX_LANES = 64,
  /* sls_apply: tiles of SLS_APPLY_K * SLS_APPLY_LANES inner points over the
   * chunk (whatever the problems), one per work-group */
  SLS_APPLY_K = 4,
  SLS_APPLY_LANES = 256
};

/* Partial moments of one segment (sls_moments -> sls_combine): n pairs,
 * their centroid offsets from the problem's origins, the moments centred
 * at that centroid, the pseudo-area terms (x^_i x x^_{i+1} for the pairs
 * of the segment whose successor is in the problem, also centred at the
 * segment's centroid), and the sum of v - v over every coordinate (0 when
 * all are finite, NaN else). */
enum sls_part_field {
  SLS_PT_N = 0,
  SLS_PT_MX = 1,  /* 3 */
  SLS_PT_MY = 4,  /* 3 */
  SLS_PT_XX = 7,  /* 6: 00 01 02 11 12 22 */
  SLS_PT_YX = 13, /* 9: row-major, [r][c] = sum y^_r x^_c */
  SLS_PT_QY = 22, /* sum |y^|^2 */
  SLS_PT_AX = 23, /* 3 */
  SLS_PT_AY = 26, /* 3 */
  SLS_PT_FIN = 29,
  SLS_PT_COUNT = 30
};

/* Moments of a problem (sls_combine -> solve). */
enum sls_mom_field {
  SLS_MF_CX = 0,  /* 3: cX - ox */
  SLS_MF_CY = 3,  /* 3: cY - oy */
  SLS_MF_XX = 6,  /* 6: Sxx 00 01 02 11 12 22 */
  SLS_MF_YX = 12, /* 9: Syx row-major, Syx[r][c] = sum y^_r x^_c */
  SLS_MF_AX = 21, /* 3: pseudo-area of X */
  SLS_MF_AY = 24, /* 3: of Y */
  SLS_MF_QX = 27, /* loop scale (1/m) sum |x^|^2 */
  SLS_MF_QY = 28, /* (1/m) sum |y^|^2 */
  SLS_MF_M = 29,  /* pairs */
  SLS_MF_DO = 30, /* 3: oy - ox, in the arrays' precision, then rounded */
  SLS_MF_COUNT = 33
};

/* The map of a problem (solve -> residual, apply, host):
 * phi(z) = A ((z - ox) - p) + q + oy. */
enum sls_map_field {
  SLS_PF_A = 0,      /* 9: row-major */
  SLS_PF_P = 9,      /* 3: relative to ox */
  SLS_PF_Q = 12,     /* 3: relative to oy */
  SLS_PF_UX = 15,    /* 3 */
  SLS_PF_UY = 18,    /* 3 */
  SLS_PF_SIGMA = 21, /* 3: singular values of the fitted linear part */
  SLS_PF_COUNT = 24
};

#endif
