/* Deterministic random layer-projection problems for tests and the bench.
 *
 * Every problem is built in a local frame (u, v, h): a closed loop around
 * the h axis (holes for the multi-loop kinds), lifted by a bump in h for the
 * non-planar kinds, then scaled (1e-6 .. 1e6), rotated and offset (up to
 * 1e6) into X; Y is an affine or rigid image of a (possibly different)
 * local loop, plus noise for some kinds.  Problem names are
 * "<kind>_<index>" so a test can tell what each problem was meant to be. */
#ifndef SLS_TESTGEN_H
#define SLS_TESTGEN_H

#include <stddef.h>
#include <stdint.h>

#include <sweepls/sweepls.h>

typedef enum sls_testgen_kind {
  SLS_TG_NONPLANAR = 0, /* X and Y non-planar, affine map plus noise */
  SLS_TG_PLANAR_X,      /* X planar, Y non-planar */
  SLS_TG_PLANAR_Y,      /* X non-planar, Y planar */
  SLS_TG_PLANAR_XY,     /* both planar */
  SLS_TG_NEAR_ABOVE,    /* w3/w1 of X = 5 tau (tau = 1e-6): rank 3 */
  SLS_TG_NEAR_BELOW,    /* w3/w1 of X = tau / 5: rank 2 */
  SLS_TG_HOLES,         /* outer loop CCW plus 1..3 CW holes */
  SLS_TG_RIGID,         /* exact rigid motion, no noise */
  SLS_TG_COLLINEAR,     /* X on a line: degenerate */
  SLS_TG_FIGURE8,       /* planar figure-eight loop: zero pseudo-area */
  SLS_TG_NO_ORIENT,     /* rank-2 map whose kernel is almost in X's plane */
  SLS_TG_TOO_FEW,       /* a loop with 2 points */
  SLS_TG_BAD_VALUE,     /* a NaN or Inf somewhere */
  SLS_TG_KIND_COUNT
} sls_testgen_kind_t;

/* splitmix64 state */
typedef struct sls_testgen_rng {
  uint64_t s;
} sls_testgen_rng_t;

void sls_testgen_seed(sls_testgen_rng_t *r, uint64_t seed);
uint64_t sls_testgen_next(sls_testgen_rng_t *r);
double sls_testgen_uniform01(sls_testgen_rng_t *r); /* [0, 1) */

const char *sls_testgen_kind_name(sls_testgen_kind_t k);
/* Kind from a problem name made by this generator; -1 when unknown. */
int sls_testgen_kind_of(const char *name);

/* Append one problem of the given kind with about m pairs (the kind may
 * raise it to its minimum) and q inner points.  Every problem also gets
 * user uX, uY (for SLS_FUNCTIONAL_H_USER): unit vectors tilted from the
 * local normals. */
sls_status_t sls_testgen_problem(sls_batch_t *b, sls_testgen_kind_t kind, size_t m, size_t q, size_t index,
                                 sls_testgen_rng_t *rng);

/* Append nproblems problems mixing all kinds, m mostly small (3 .. 32) with
 * some up to 256 and a few up to 2000, 0 .. 8 inner points each. */
sls_status_t sls_testgen_mixed(sls_batch_t *b, size_t nproblems, uint64_t seed);

/* Append nproblems non-planar problems (kind SLS_TG_NONPLANAR) with exactly
 * m pairs in one loop and q inner points each (for benchmarks). */
sls_status_t sls_testgen_uniform(sls_batch_t *b, size_t nproblems, size_t m, size_t q, uint64_t seed);

#endif
