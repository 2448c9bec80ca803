/* Hexahedron quality (ALGORITHM.md section 3): Knupp's f_shape and
 * Verdict's min-corner shape, a summary over a mesh, and its JSON and text
 * forms.
 *
 * A hex is 8 nodes in the VTK_HEXAHEDRON (12) / gmsh type-5 order: P0..P3
 * one face, P4..P7 the opposite face, Pi+4 above Pi; the unit cube with P0
 * at the origin, P1 on x, P3 on y, P4 on z is positive.  At corner k the
 * edge vectors a, b, c (table in ALGORITHM.md) give A_k = [a b c],
 * alpha_k = det A_k, |A_k|^2 = |a|^2 + |b|^2 + |c|^2.
 *
 *   f_shape = 24 / sum_k |A_k|^2 / alpha_k^(2/3),  0 if any alpha_k <= 0
 *   shape   = min_k 3 alpha_k^(2/3) / |A_k|^2,     0 if any alpha_k <= eps
 *
 * For shape, as Verdict does, the corner volumes are measured on the
 * element scaled to unit bounding-box diagonal and eps = 2.22e-15
 * (SLS_SHAPE_DET_EPS); a hex whose nodes all coincide gets 0 for both.
 * Both metrics are 1 for a cube, in [0, 1], scale and rotation invariant.
 *
 * These are the scalar double reference; kernels/quality.cl computes the
 * same quantities independently (see sweepls/quality_cl.h).
 */
#ifndef SWEEPLS_QUALITY_H
#define SWEEPLS_QUALITY_H

#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SLS_SHAPE_DET_EPS 2.22e-15
#define SLS_QUALITY_BINS 20

/* p: 8 nodes, 24 doubles (x0 y0 z0 x1 ...). */
double sls_hex_fshape(const double p[24]);
double sls_hex_shape(const double p[24]);

/* Both metrics for nhex hexes given by 8 node indices each (hex[8e..8e+7])
 * into nodes[3*i..3*i+2].  f_shape or shape may be NULL.
 * SLS_ERR_INVALID_ARGUMENT when an index is >= nnodes. */
sls_status_t sls_hex_quality_reference(const double *nodes, size_t nnodes, const size_t *hex,
                                       size_t nhex, double *f_shape, double *shape);

typedef struct sls_quality_summary {
  size_t elements;
  size_t inverted; /* hexes with f_shape == 0 */
  double f_min, f_max, f_mean, f_std; /* std: population (divide by n) */
  double s_min, s_max, s_mean;        /* Verdict shape */
  /* f_shape histogram: bin b counts b/20 <= f < (b+1)/20; f = 1 is in bin 19 */
  size_t histogram[SLS_QUALITY_BINS];
} sls_quality_summary_t;

/* From per-hex arrays (shape may be NULL: its fields are then NaN).  With
 * n == 0 every statistic is NaN.  NaN entries count as inverted (f_shape)
 * and make the statistics NaN: they never come out of the metrics above. */
sls_status_t sls_quality_summarize(const double *f_shape, const double *shape, size_t n,
                                   sls_quality_summary_t *out);

/* {"elements":E,"inverted":I,"f_shape":{"min":..,"max":..,"mean":..,"std":..},
 *  "shape":{"min":..,"max":..,"mean":..},"histogram":[20 counts]}
 * on one line followed by a newline; doubles with %.17g, NaN as null. */
sls_status_t sls_quality_write_json(FILE *f, const sls_quality_summary_t *q);
/* The same into a file, written under a temp name and renamed. */
sls_status_t sls_quality_write_json_file(const char *path, const sls_quality_summary_t *q,
                                         sls_log_fn log, void *log_user);
/* Human-readable summary with a 20-bin text histogram, to the caller's f. */
sls_status_t sls_quality_print(FILE *f, const sls_quality_summary_t *q);

#ifdef __cplusplus
}
#endif
#endif
