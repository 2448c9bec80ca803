/* Bench-only scalar C, single thread: the projector's steps that the
 * reference backend does not have as separate steps (it follows the paper
 * literally, SVD of the m x 3 point matrix, and never forms moments), and
 * the sweep's inner-node pass (static in host/src/sweep.c).  They are
 * written here from ALGORITHM.md to give the "reference" rows of the
 * moments, solve, apply and correction stages a scalar single-thread
 * baseline doing the same work as the kernels; they are not part of the
 * library and nothing checks results against them except the bench's own
 * sanity lines. */
#ifndef SLS_BENCH_SCALAR_H
#define SLS_BENCH_SCALAR_H

#include <stddef.h>

#include "sweep_internal.h"

/* Moments record per problem, 30 values (the kernels' field order):
 * cX 0-2, cY 3-5, Sxx 6-11, Syx 12-20, aX 21-23, aY 24-26, sX 27, sY 28, m 29.
 * status[p]: 0 ok, 1 too few points, 2 bad value (of x or y; the inner points
 * are checked where they are mapped, as the kernels do). */
#define SLS_BENCH_MOM 30
/* Map record per problem, 15 values: A 0-8, p 9-11, q 12-14, phi(z) = A (z - p) + q. */
#define SLS_BENCH_MAP 15

void sls_bench_moments_d(size_t P, const size_t *loop_ptr, const size_t *pair_ptr, const double *x, const double *y,
                         double *mom, int *status);
void sls_bench_moments_f(size_t P, const size_t *loop_ptr, const size_t *pair_ptr, const float *x, const float *y,
                         float *mom, int *status);

/* Functional H (Table 1) from the moments, with the reference's 3x3 SVD
 * (double only: the reference has no single-precision SVD). */
void sls_bench_solve_d(size_t P, double tau, const double *mom, int *status, double *map);

/* zbad[p]: 1 when an inner point of p is NaN or Inf. */
void sls_bench_apply_d(size_t P, const size_t *inner_ptr, const double *z, const int *status, const double *map,
                       double *out, int *zbad);
void sls_bench_apply_f(size_t P, const size_t *inner_ptr, const float *z, const int *status, const float *map,
                       float *out, int *zbad);

/* The inner-node pass of the caps mode (map, inverse-squared-distance
 * boundary correction, blend), as kernels/sweep.cl does it, over the plan;
 * out: 3 per inner output point (pl->out_off layout). */
void sls_bench_inner_d(const sls_sweep_plan_t *pl, double *out);
void sls_bench_inner_f(const sls_sweep_plan_t *pl, float *out);

#endif
