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

#include <stdint.h>
#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SLS_SHAPE_DET_EPS 2.22e-15
#define SLS_QUALITY_BINS 20

/* [in] p: 8 nodes, 24 doubles (x0 y0 z0 x1 ...).  Return the metric, in
 * [0, 1] for finite nodes. */
double sls_hex_fshape(const double p[24]);
double sls_hex_shape(const double p[24]);

/* Both metrics for nhex hexes.
 *   nodes, nnodes   [in]  node i at nodes[3*i..3*i+2]
 *   hex, nhex       [in]  8 node indices each (hex[8e..8e+7])
 *   f_shape, shape  [out] nhex doubles each; either may be NULL
 * Returns SLS_OK or SLS_ERR_INVALID_ARGUMENT when an index is >= nnodes
 * (the outputs are then partly written). */
sls_status_t sls_hex_quality_reference(const double *nodes, size_t nnodes, const size_t *hex, size_t nhex,
                                       double *f_shape, double *shape);

typedef struct sls_quality_summary {
  size_t elements;
  size_t inverted;                    /* hexes with f_shape == 0 */
  double f_min, f_max, f_mean, f_std; /* std: population (divide by n) */
  double s_min, s_max, s_mean;        /* Verdict shape */
  /* f_shape histogram: bin b counts b/20 <= f < (b+1)/20; f = 1 is in bin 19 */
  size_t histogram[SLS_QUALITY_BINS];
} sls_quality_summary_t;

/* [in] f_shape[n], shape[n] (shape may be NULL: its fields are then NaN);
 * [out] out.  Returns SLS_OK, or SLS_ERR_INVALID_ARGUMENT (out NULL, or
 * f_shape NULL with n > 0).  With
 * n == 0 every statistic is NaN.  NaN entries count as inverted (f_shape)
 * and make the statistics NaN: they never come out of the metrics above.
 * The sums behind mean and std are exact (sls_xsum_t) and rounded once, so
 * the summary does not depend on the order of the hexes: a mesh summarised
 * in parts (sls_quality_acc_t, streamed groups, MPI ranks) gives the same
 * bits.  std = sqrt(sum (f - mean)^2 / n), the terms rounded one by one. */
sls_status_t sls_quality_summarize(const double *f_shape, const double *shape, size_t n, sls_quality_summary_t *out);

/* ---- exact sums ---------------------------------------------------------
 * A superaccumulator: the sum held exactly as a fixed-point number of 32-bit
 * digits from 2^-1074 (the smallest subnormal) up (Neal's "small
 * superaccumulator" layout), so adding in any order, or adding partial sums
 * (sls_xsum_merge, or an MPI sum of normalised digits), gives the same
 * exactly rounded result.  Infinities and NaN are counted apart. */
#define SLS_XSUM_DIGITS 67
typedef struct sls_xsum {
  int64_t digit[SLS_XSUM_DIGITS]; /* value = sum digit[i] 2^(32 i - 1074) */
  int64_t pending;                /* additions since the carries were last propagated */
  int64_t nan, pinf, ninf;        /* special values added */
} sls_xsum_t;

/* [out] s: the empty sum. */
void sls_xsum_init(sls_xsum_t *s);
/* [in,out] s += x [in], exactly (x may be any double). */
void sls_xsum_add(sls_xsum_t *s, double x);
/* [in,out] s: carries propagated, every digit but the last in [0, 2^32),
 * pending 0.
 * Normalised sums can be added digit by digit (up to 2^30 of them) as
 * int64 without overflow, e.g. by MPI_SUM. */
void sls_xsum_normalize(sls_xsum_t *s);
/* [in,out] dst += [in] src (src unchanged). */
void sls_xsum_merge(sls_xsum_t *dst, const sls_xsum_t *src);
/* [in] s.  Returns the sum rounded to the nearest double (ties to even);
 * +-inf beyond the range or with infinities of one sign; NaN with a NaN or
 * both infinities. */
double sls_xsum_value(const sls_xsum_t *s);

/* ---- a summary in parts -------------------------------------------------
 * Pass 1 (sls_quality_acc_add) over every part, merge the parts, take the
 * mean (sls_quality_acc_mean); pass 2 (sls_quality_acc_add_dev) over every
 * part with that mean, merge again, finish.  The result equals
 * sls_quality_summarize over the whole mesh, bit for bit. */
typedef struct sls_quality_acc {
  uint64_t elements, inverted;
  uint64_t histogram[SLS_QUALITY_BINS];
  uint64_t f_nan, s_nan, with_shape; /* NaN entries; hexes that came with a shape */
  double f_min, f_max, s_min, s_max; /* over the entries that are not NaN */
  sls_xsum_t f_sum, s_sum, f_dev2;   /* sum f, sum shape, sum (f - mean)^2 */
} sls_quality_acc_t;

/* [out] a: nothing seen yet. */
void sls_quality_acc_init(sls_quality_acc_t *a);
/* Pass 1: [in,out] a takes [in] f_shape[n] and shape[n] (shape may be NULL). */
void sls_quality_acc_add(sls_quality_acc_t *a, const double *f_shape, const double *shape, size_t n);
/* [in] a after pass 1 (merged).  Returns the f_shape mean (NaN when nothing). */
double sls_quality_acc_mean(const sls_quality_acc_t *a);
/* Pass 2: [in,out] a takes sum (f - mean)^2 over [in] f_shape[n], with [in]
 * mean from sls_quality_acc_mean of the whole. */
void sls_quality_acc_add_dev(sls_quality_acc_t *a, const double *f_shape, size_t n, double mean);
/* [in,out] dst += [in] src: counts, extremes and both passes' sums. */
void sls_quality_acc_merge(sls_quality_acc_t *dst, const sls_quality_acc_t *src);
/* [in] a after both passes; [out] out the summary (shape fields NaN unless
 * every hex came with a shape). */
void sls_quality_acc_finish(const sls_quality_acc_t *a, sls_quality_summary_t *out);

/* {"elements":E,"inverted":I,"f_shape":{"min":..,"max":..,"mean":..,"std":..},
 *  "shape":{"min":..,"max":..,"mean":..},"histogram":[20 counts]}
 * on one line followed by a newline; doubles with %.17g, NaN as null.
 *   f [in] the stream (not closed);  q [in] the summary
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT or SLS_ERR_IO. */
sls_status_t sls_quality_write_json(FILE *f, const sls_quality_summary_t *q);
/* The same into a file, written under a temp name and renamed.
 *   path [in] the file (left as it was on failure; the error logged) */
sls_status_t sls_quality_write_json_file(const char *path, const sls_quality_summary_t *q, sls_log_fn log,
                                         void *log_user);
/* Human-readable summary with a 20-bin text histogram.
 *   f [in] the caller's stream;  q [in] the summary
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT or SLS_ERR_IO. */
sls_status_t sls_quality_print(FILE *f, const sls_quality_summary_t *q);

#ifdef __cplusplus
}
#endif
#endif
