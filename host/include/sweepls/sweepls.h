/* sweepls: batched least-squares layer projection for sweep meshing.
 *
 * Core public API: status codes, logging, options, batches in CSR form,
 * per-problem results and the scalar reference backend.  The OpenCL
 * backend lives in <sweepls/opencl.h>.
 *
 * The library never exits, aborts or prints.  Every call returns an
 * sls_status_t; messages go through the caller's log callback.
 *
 * The parameters of every public function are marked [in] (read only),
 * [out] (written by the call) or [in,out] (read and changed), as p4est
 * does.  A pointer that may be NULL says so; any other must not be NULL.
 * Each comment also says which statuses come back and what the outputs
 * hold when the call fails.
 */
#ifndef SWEEPLS_SWEEPLS_H
#define SWEEPLS_SWEEPLS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SLS_VERSION_MAJOR 0
#define SLS_VERSION_MINOR 1
#define SLS_VERSION_PATCH 0
#define SLS_VERSION_STRING "0.1.0"

/* The library's version.
 * Returns SLS_VERSION_STRING (static storage; never NULL). */
const char *sls_version(void);

/* ------------------------------------------------------------------ */
/* Status: one enum for whole-call errors and per-problem outcomes.    */

typedef enum sls_status {
  SLS_OK = 0,
  /* per-problem statuses (also reported in sls_result_t.status) */
  SLS_TOO_FEW_POINTS,   /* "too_few_points": m < 3, or a loop with < 3 points */
  SLS_BAD_VALUE,        /* "bad_value": NaN or Inf in the problem's data */
  SLS_DEGENERATE,       /* "degenerate": rank(A_F) <= 1 (Table 1, case 3c) */
  SLS_NO_PSEUDO_NORMAL, /* "no_pseudo_normal": |a| <= tau * scale */
  SLS_NO_ORIENTATION,   /* "no_orientation": |uX.nX| or |uY.nY| < 1e-3, case 3b */
  SLS_SINGULAR,         /* "singular": normal matrix rank-deficient (G, H-user) */
  /* whole-call statuses */
  SLS_ERR_INVALID_ARGUMENT, /* "invalid_argument" */
  SLS_ERR_NO_MEMORY,        /* "no_memory" */
  SLS_ERR_PARSE,            /* "parse_error" */
  SLS_ERR_IO,               /* "io_error" */
  SLS_ERR_NO_PLATFORM,      /* "no_platform": no OpenCL platform or device */
  SLS_ERR_BUILD,            /* "build_failed": the kernels did not build */
  SLS_ERR_DEVICE_MEMORY,    /* "device_memory": a chunk does not fit the device */
  SLS_ERR_OPENCL,           /* "opencl_error": any other OpenCL failure */
  SLS_ERR_UNSUPPORTED,      /* "unsupported" */
  SLS_STATUS_COUNT
} sls_status_t;

/* Short snake_case name of a status.
 *   s [in] any value
 * Returns "ok", "too_few_points", ... (static storage; never NULL), or
 * "unknown_status" for a value outside the enum. */
const char *sls_status_string(sls_status_t s);
/* Whether a status is a per-problem one.
 *   s [in] any value
 * Returns 1 when s is one of the per-problem statuses (including SLS_OK),
 * else 0. */
int sls_status_is_per_problem(sls_status_t s);

/* ------------------------------------------------------------------ */
/* Logging                                                             */

typedef enum sls_log_level {
  SLS_LOG_DEBUG = 0,
  SLS_LOG_INFO = 1,
  SLS_LOG_WARNING = 2,
  SLS_LOG_ERROR = 3
} sls_log_level_t;

typedef void (*sls_log_fn)(void *user, sls_log_level_t level, const char *msg);

/* ------------------------------------------------------------------ */
/* Options                                                             */

typedef enum sls_functional {
  SLS_FUNCTIONAL_H = 0, /* automatic parameters, Table 1 (default) */
  SLS_FUNCTIONAL_F,     /* classical fit, eq. 3 */
  SLS_FUNCTIONAL_G,     /* Knupp's shifted fit, eq. 7 */
  SLS_FUNCTIONAL_H_USER /* eq. 8 with the batch's per-problem uX, uY */
} sls_functional_t;

typedef enum sls_precision { SLS_PRECISION_DOUBLE = 0, SLS_PRECISION_FLOAT } sls_precision_t;

/* Rank threshold floor used in single precision (ALGORITHM.md 1). */
#define SLS_FLOAT_TAU_FLOOR 1e-3
/* Below this |u.n| the orientation of case 3b is undefined. */
#define SLS_ORIENTATION_MIN 1e-3

typedef struct sls_options {
  sls_functional_t functional; /* default SLS_FUNCTIONAL_H */
  double tau;                  /* rank threshold, default 1e-6 */
  sls_precision_t precision;   /* default SLS_PRECISION_DOUBLE */
  sls_log_fn log;              /* may be NULL: then nothing is logged */
  void *log_user;
  /* OpenCL only: bytes of device memory the backend may use; 0 = derive
   * from the device (the SWEEPLS_DEVICE_MEM_CAP environment variable,
   * when set, caps it further). */
  size_t device_mem_cap;
} sls_options_t;

/* Set the defaults.
 *   opt [out] functional H, tau 1e-6, double precision, no log callback,
 *             device_mem_cap 0; NULL does nothing */
void sls_options_init(sls_options_t *opt);
/* The rank threshold actually used.
 *   opt [in] the options; NULL gives the default tau 1e-6
 * Returns max(tau, 1e-3) in float, tau in double. */
double sls_options_effective_tau(const sls_options_t *opt);

/* ------------------------------------------------------------------ */
/* Batch (CSR view over caller-owned arrays; nothing is copied)        */
/*
 * Problem p owns loops loop_ptr[p] .. loop_ptr[p+1]-1.
 * Loop l owns pairs pair_ptr[l] .. pair_ptr[l+1]-1; pair i is
 * (x[3i..3i+2], y[3i..3i+2]).  The loops of a problem are consecutive,
 * so problem p owns pairs pair_ptr[loop_ptr[p]] .. pair_ptr[loop_ptr[p+1]]-1.
 * Problem p owns inner points inner_ptr[p] .. inner_ptr[p+1]-1 in z.
 * loop_ptr[0], pair_ptr[0] and inner_ptr[0] are 0.
 * u (optional, only for SLS_FUNCTIONAL_H_USER): 6 doubles per problem,
 * uX then uY.
 */
typedef struct sls_batch_view {
  size_t nproblems;
  const size_t *loop_ptr;  /* [nproblems + 1] */
  const size_t *pair_ptr;  /* [nloops + 1] */
  const double *x;         /* [3 * npairs] */
  const double *y;         /* [3 * npairs] */
  const size_t *inner_ptr; /* [nproblems + 1] */
  const double *z;         /* [3 * ninner], may be NULL when ninner == 0 */
  const double *u;         /* [6 * nproblems] or NULL */
} sls_batch_view_t;

/* Totals of a view.
 *   b [in] a view whose offset arrays are there (not checked)
 * Return the number of pairs, resp. inner points, of the whole batch (0
 * when it has no problems). */
size_t sls_batch_view_npairs(const sls_batch_view_t *b);
size_t sls_batch_view_ninner(const sls_batch_view_t *b);
/* Structural check (pointers, monotone offsets); not the values.
 *   b [in] the view (may be NULL: then the check fails)
 * Returns SLS_OK, or SLS_ERR_INVALID_ARGUMENT when b is NULL, an offset
 * array is missing, an offset array does not start at 0 or goes down, or
 * x, y or z is NULL while the batch has pairs or inner points.  A view
 * with no problems is valid whatever its pointers. */
sls_status_t sls_batch_view_validate(const sls_batch_view_t *b);

/* An owning, growable batch with problem names (what the parser fills). */
typedef struct sls_batch sls_batch_t;

/* A new empty batch.
 *   out [out] the batch (sls_batch_destroy); NULL on failure
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (out is NULL) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_batch_new(sls_batch_t **out);
/* Free a batch and its names.
 *   b [in] the batch; NULL does nothing */
void sls_batch_destroy(sls_batch_t *b);

/* The editing calls below add to the end of the batch.  Each returns
 * SLS_OK, SLS_ERR_INVALID_ARGUMENT (b or a point is NULL, or nothing is
 * begun to add to) or SLS_ERR_NO_MEMORY; on failure the batch's contents are
 * unchanged. */

/* Start a problem.
 *   b    [in,out] the batch
 *   name [in]     copied; NULL gives "p<index>" */
sls_status_t sls_batch_begin_problem(sls_batch_t *b, const char *name);
/* Start a new loop in the current problem.
 *   b [in,out] the batch; a problem must have been begun */
sls_status_t sls_batch_begin_loop(sls_batch_t *b);
/* Append a pair to the current loop.
 *   b [in,out] the batch; the current problem must have a loop
 *   x [in]     the point on the source loop
 *   y [in]     its image on the target loop */
sls_status_t sls_batch_add_pair(sls_batch_t *b, const double x[3], const double y[3]);
/* Append an inner point to the current problem.
 *   b [in,out] the batch; a problem must have been begun
 *   z [in]     the point */
sls_status_t sls_batch_add_inner(sls_batch_t *b, const double z[3]);
/* Set uX, uY of the current problem (for SLS_FUNCTIONAL_H_USER).  Once a
 * problem has them, the batch's view has u, with zeros for the problems
 * that set none.
 *   b      [in,out] the batch; a problem must have been begun
 *   ux, uy [in]     the two vectors (a second call replaces them) */
sls_status_t sls_batch_set_user_u(sls_batch_t *b, const double ux[3], const double uy[3]);
/* Reserve capacity (hint; never required).
 *   b                             [in,out] the batch
 *   problems, loops, pairs, inner [in]     the totals to make room for */
sls_status_t sls_batch_reserve(sls_batch_t *b, size_t problems, size_t loops, size_t pairs, size_t inner);
/* Returns the number of problems (0 when b is NULL).
 *   b [in] the batch (may be NULL) */
size_t sls_batch_nproblems(const sls_batch_t *b);
/* The name of problem p.
 *   b [in] the batch (may be NULL)
 *   p [in] the problem's index
 * Returns the name (owned by the batch, valid until it is destroyed), or
 * NULL when b is NULL or p >= the number of problems. */
const char *sls_batch_name(const sls_batch_t *b, size_t p);
/* A view over the batch's arrays; valid until the batch changes.
 *   b [in] the batch (may be NULL: then an empty view, all zero)
 * Returns the view; its u is NULL unless some problem set user vectors. */
sls_batch_view_t sls_batch_view(const sls_batch_t *b);

/* ------------------------------------------------------------------ */
/* Results                                                             */

typedef enum sls_case {
  SLS_CASE_NONE = 0, /* no map (non-ok status) */
  SLS_CASE_3A,       /* "3a" */
  SLS_CASE_3B,       /* "3b" */
  SLS_CASE_3C,       /* "3c" (status SLS_DEGENERATE) */
  SLS_CASE_F,        /* "F" */
  SLS_CASE_G,        /* "G" */
  SLS_CASE_H_USER    /* "H-user" */
} sls_case_t;

/* Name of a case.
 *   c [in] any value
 * Returns "3a", ..., "H-user" (static storage), or "" for SLS_CASE_NONE
 * and values outside the enum. */
const char *sls_case_string(sls_case_t c);

typedef struct sls_result {
  sls_status_t status;
  sls_case_t kase;
  double A[9]; /* row-major: A[3*r + c]; phi(z) = A z + t */
  double t[3];
  double cX[3], cY[3];
  double uX[3], uY[3]; /* zero for F and G */
  double sigma[3];     /* singular values of A_F (H, F, H-user) or A_G, descending */
  double rms;          /* sqrt(sum |y_i - phi(x_i)|^2 / m) */
} sls_result_t;

/* ------------------------------------------------------------------ */
/* Reference backend: scalar C in double, follows the paper literally. */
/*
 *   b       [in]  the batch (sls_batch_view_validate must accept it)
 *   opt     [in]  the functional and the tau of sls_options_effective_tau
 *                 (NULL: defaults); the arithmetic is double whatever
 *                 the precision; no log messages
 *   results [out] [nproblems]: one result per problem, in batch order
 *   mapped  [out] [3 * ninner]: the inner points' images, in batch order
 *                 (may be NULL when the batch has no inner points).
 *                 Inner points of a non-ok problem are set to NaN.
 * Returns SLS_OK when the call ran (per-problem outcomes are in results),
 * or a whole-call error: SLS_ERR_INVALID_ARGUMENT (the view is not valid,
 * results or mapped is missing, tau is negative or NaN, or H-user without
 * u; nothing written), SLS_ERR_NO_MEMORY (results and mapped partly
 * written: do not use them).
 */
sls_status_t sls_project_reference(const sls_batch_view_t *b, const sls_options_t *opt, sls_result_t *results,
                                   double *mapped);

/* Helpers to read results. */
/* How many problems failed.
 *   r [in] [n] results
 *   n [in] their number
 * Returns the number of results whose status is not SLS_OK. */
size_t sls_results_count_failed(const sls_result_t *r, size_t n);

#ifdef __cplusplus
}
#endif
#endif
