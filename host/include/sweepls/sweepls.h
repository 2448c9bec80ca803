/* sweepls: batched least-squares layer projection for sweep meshing.
 *
 * Core public API: status codes, logging, options, batches in CSR form,
 * per-problem results and the scalar reference backend.  The OpenCL
 * backend lives in <sweepls/opencl.h>.
 *
 * The library never exits, aborts or prints.  Every call returns an
 * sls_status_t; messages go through the caller's log callback.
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

/* Short snake_case name ("ok", "too_few_points", ...); never NULL. */
const char *sls_status_string(sls_status_t s);
/* 1 when s is one of the per-problem statuses (including SLS_OK). */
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

typedef enum sls_precision {
  SLS_PRECISION_DOUBLE = 0,
  SLS_PRECISION_FLOAT
} sls_precision_t;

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

void sls_options_init(sls_options_t *opt);
/* The rank threshold actually used: max(tau, 1e-3) in float. */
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

size_t sls_batch_view_npairs(const sls_batch_view_t *b);
size_t sls_batch_view_ninner(const sls_batch_view_t *b);
/* Structural check (pointers, monotone offsets); not the values. */
sls_status_t sls_batch_view_validate(const sls_batch_view_t *b);

/* An owning, growable batch with problem names (what the parser fills). */
typedef struct sls_batch sls_batch_t;

sls_status_t sls_batch_new(sls_batch_t **out);
void sls_batch_destroy(sls_batch_t *b);
/* Start a problem; name is copied (NULL gives "p<index>"). */
sls_status_t sls_batch_begin_problem(sls_batch_t *b, const char *name);
/* Start a new loop in the current problem. */
sls_status_t sls_batch_begin_loop(sls_batch_t *b);
/* Append a pair to the current loop. */
sls_status_t sls_batch_add_pair(sls_batch_t *b, const double x[3], const double y[3]);
/* Append an inner point to the current problem. */
sls_status_t sls_batch_add_inner(sls_batch_t *b, const double z[3]);
/* Set uX, uY of the current problem (for SLS_FUNCTIONAL_H_USER). */
sls_status_t sls_batch_set_user_u(sls_batch_t *b, const double ux[3], const double uy[3]);
/* Reserve capacity (hint; never required). */
sls_status_t sls_batch_reserve(sls_batch_t *b, size_t problems, size_t loops, size_t pairs, size_t inner);
size_t sls_batch_nproblems(const sls_batch_t *b);
const char *sls_batch_name(const sls_batch_t *b, size_t p);
/* A view over the batch's arrays; valid until the batch changes. */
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

const char *sls_case_string(sls_case_t c); /* "3a", ..., "" for NONE */

typedef struct sls_result {
  sls_status_t status;
  sls_case_t kase;
  double A[9];     /* row-major: A[3*r + c]; phi(z) = A z + t */
  double t[3];
  double cX[3], cY[3];
  double uX[3], uY[3]; /* zero for F and G */
  double sigma[3];     /* singular values of A_F (H, F, H-user) or A_G, descending */
  double rms;          /* sqrt(sum |y_i - phi(x_i)|^2 / m) */
} sls_result_t;

/* ------------------------------------------------------------------ */
/* Reference backend: scalar C in double, follows the paper literally. */
/*
 * results: [nproblems]; mapped: [3 * ninner] (may be NULL when the batch
 * has no inner points).  Inner points of a non-ok problem are set to NaN.
 * Returns SLS_OK when the call ran (per-problem outcomes are in results),
 * or a whole-call error.
 */
sls_status_t sls_project_reference(const sls_batch_view_t *b, const sls_options_t *opt,
                                   sls_result_t *results, double *mapped);

/* Helpers to read results. */
size_t sls_results_count_failed(const sls_result_t *r, size_t n);

#ifdef __cplusplus
}
#endif
#endif
