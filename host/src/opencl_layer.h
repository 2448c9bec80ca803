/* Internal: the one OpenCL layer under the three launchers (projector
 * opencl_project.c, sweep sweep_cl.c, quality quality_cl.c) and the
 * bench's stage hooks (opencl_stage.c).
 *
 * What lives here, once: the backend object; the program cache (every
 * program built once per backend and variant, on first use, and kept until
 * sls_opencl_destroy); the conversion of OpenCL errors to statuses and the
 * log helper that names the failed call; the device memory budget every
 * launcher chunks by; buffer, argument and launch helpers.  A launcher
 * calls these and repeats none of them.
 *
 * Error paths: every helper returns a status (and has logged what failed),
 * so a launcher writes
 *     if ((st = sls_cl_check(cl, clEnqueue...(...), "write x")) != SLS_OK)
 *       goto release_buffers;
 * with a label named for what it undoes.
 *
 * An sls_opencl_t is used by one thread at a time. */
#ifndef SLS_OPENCL_LAYER_H
#define SLS_OPENCL_LAYER_H

#include <sweepls/opencl.h>

#include <stddef.h>

/* ---- programs and kernels ------------------------------------------- */

typedef enum sls_cl_prog_id {
  SLS_CL_PROG_PROJECT, /* common project_layout.h linalg3 moments solve apply */
  SLS_CL_PROG_SWEEP,   /* common sweep_layout.h sweep */
  SLS_CL_PROG_QUALITY, /* common quality */
  SLS_CL_PROG_COUNT
} sls_cl_prog_id_t;

/* The arithmetic a program is built for.  FLOAT_IO_DOUBLE: float
 * arithmetic on double input and output arrays (the float projector on a
 * device that shares host memory and has fp64: it shifts and rounds on the
 * device instead of in a host pass). */
typedef enum sls_cl_variant {
  SLS_CL_FLOAT = 0,
  SLS_CL_DOUBLE,
  SLS_CL_FLOAT_IO_DOUBLE,
  SLS_CL_VARIANT_COUNT
} sls_cl_variant_t;

/* Every kernel of the library; the table in opencl.c says which program
 * holds it. */
typedef enum sls_cl_kernel_id {
  SLS_CLK_MOMENTS,      /* project: per-segment partial moments */
  SLS_CLK_MOMENTS_TAIL, /* project: the same, indices clamped (last segments) */
  SLS_CLK_COMBINE,      /* project: segments -> per-problem moments */
  SLS_CLK_SOLVE_H,      /* project: solve, one kernel per functional, */
  SLS_CLK_SOLVE_F,      /*   in the order of sls_functional_t */
  SLS_CLK_SOLVE_G,
  SLS_CLK_SOLVE_HU,
  SLS_CLK_RESIDUAL, /* project: per-segment residual sums */
  SLS_CLK_RESIDUAL_TAIL,
  SLS_CLK_APPLY,       /* project: mapped and checked inner points */
  SLS_CLK_SVD3,        /* project: the standalone batched 3x3 SVD */
  SLS_CLK_SWEEP_INNER, /* sweep: inner nodes, one per work-item */
  SLS_CLK_SWEEP_CAPS4, /* sweep: caps mode with kept weights, 4 nodes */
  SLS_CLK_HEX_QUALITY, /* quality: 8 hexes per work-item */
  SLS_CLK_COUNT
} sls_cl_kernel_id_t;

typedef struct sls_cl_program {
  cl_program prog;            /* NULL until built */
  int is_double;              /* real_t is double */
  int io_double;              /* the coordinate arrays (in_t) are double */
  cl_kernel k[SLS_CLK_COUNT]; /* this program's kernels; NULL for others' */
} sls_cl_program_t;

/* The program id for variant v, built on first use (the source files,
 * the enum values passed with -D, the build log through the log helper on
 * failure: SLS_ERR_BUILD).  The same object is returned on every later
 * call. */
sls_status_t sls_cl_program(sls_opencl_t *cl, sls_cl_prog_id_t id, sls_cl_variant_t v, const sls_cl_program_t **out);

/* 1 when precision p runs in double on this device.  Double asked for on
 * a device without cl_khr_fp64 gives 0, said once as a warning. */
int sls_cl_runs_double(sls_opencl_t *cl, sls_precision_t p);

/* ---- the backend object -------------------------------------------- */

struct sls_cl_project; /* the projector's reusable buffers (opencl_project.c) */
struct sls_cl_staged;  /* the bench hooks' staged batch (opencl_stage.c) */

struct sls_opencl {
  cl_context ctx;
  cl_device_id dev;
  cl_command_queue queue;
  sls_log_fn log; /* the current call's callback (see sls_cl_log_enter) */
  void *log_user;
  int has_fp64;
  int warned_fp64;
  int host_unified; /* device memory is host memory (CPU devices) */
  int is_gpu;       /* CL_DEVICE_TYPE_GPU */
  int profiling;    /* the queue was made with CL_QUEUE_PROFILING_ENABLE */
  char name[256];
  unsigned long long global_mem, max_alloc;
  sls_cl_program_t prog[SLS_CL_PROG_COUNT][SLS_CL_VARIANT_COUNT];
  struct sls_cl_project *project;
  struct sls_cl_staged *staged;
};

/* Release the launchers' state (called by sls_opencl_destroy). */
void sls_cl_project_free(struct sls_cl_project *p);
void sls_cl_staged_free(struct sls_cl_staged *s);

/* ---- logging and errors --------------------------------------------- */

/* printf-style message through the backend's current callback. */
void sls_cl_logf(const sls_opencl_t *cl, sls_log_level_t level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A call's own callback (when log is not NULL) takes over from the
 * backend's until sls_cl_log_leave restores what *saved holds. */
typedef struct sls_cl_log_scope {
  sls_log_fn log;
  void *user;
} sls_cl_log_scope_t;
void sls_cl_log_enter(sls_opencl_t *cl, sls_log_fn log, void *user, sls_cl_log_scope_t *saved);
void sls_cl_log_leave(sls_opencl_t *cl, const sls_cl_log_scope_t *saved);

/* The status an OpenCL error stands for: device_memory for allocation
 * failures and exhausted resources, no_memory for host memory,
 * build_failed for a program that does not build, opencl_error else. */
sls_status_t sls_cl_status(cl_int err);
/* "CL_OUT_OF_RESOURCES" etc.; "CL_ERROR" for codes it does not know. */
const char *sls_cl_error_name(cl_int err);
/* SLS_OK for CL_SUCCESS; else logs "<what> failed (NAME, code)" as an
 * error and returns sls_cl_status(err). */
sls_status_t sls_cl_check(const sls_opencl_t *cl, cl_int err, const char *what);

/* ---- memory ----------------------------------------------------------- */

/* Device memory budget in bytes for one chunk, shared by every launcher:
 * the smaller of half the device's global memory, opt->device_mem_cap
 * (when set) and $SWEEPLS_DEVICE_MEM_CAP (bytes, k/M/G suffixes; a value
 * that is no byte count is ignored with a warning).  *max_alloc (when not
 * NULL) gets the device's largest single allocation, never more than the
 * budget. */
size_t sls_cl_memory_budget(sls_opencl_t *cl, const sls_options_t *opt, size_t *max_alloc);

/* A device buffer that is reused across chunks and calls and grows when a
 * chunk needs more (its contents are not kept when it grows). */
typedef struct sls_cl_buf {
  cl_mem mem;
  size_t cap; /* bytes */
} sls_cl_buf_t;
sls_status_t sls_cl_buf_reserve(sls_opencl_t *cl, sls_cl_buf_t *b, cl_mem_flags flags, size_t bytes, const char *what);
void sls_cl_buf_release(sls_cl_buf_t *b);

/* A new buffer of bytes (at least 8, so that empty arrays still have one);
 * host: its initial contents (CL_MEM_COPY_HOST_PTR), or the memory it
 * wraps when flags hold CL_MEM_USE_HOST_PTR. */
sls_status_t sls_cl_buffer(sls_opencl_t *cl, cl_mem_flags flags, size_t bytes, const void *host, cl_mem *out,
                           const char *what);
/* clReleaseMemObject when *m is set; *m becomes NULL. */
void sls_cl_release(cl_mem *m);

/* ---- arguments and launches ------------------------------------------ */

typedef struct sls_cl_arg {
  size_t size;
  const void *value;
} sls_cl_arg_t;
/* {sizeof x, &x}: one kernel argument from an lvalue */
#define SLS_CL_ARG(x)                                                                                                  \
  {                                                                                                                    \
    sizeof(x), &(x)                                                                                                    \
  }

/* Arguments 0 .. n-1 of k from the table. */
sls_status_t sls_cl_set_args(const sls_opencl_t *cl, cl_kernel k, const sls_cl_arg_t *args, size_t n, const char *what);

/* Enqueue a 1-D launch of gsize work-items in groups of lsize (0: the
 * runtime picks) on cl's queue, after the nwait events of wait; *ev (when
 * not NULL) gets its event. */
sls_status_t sls_cl_launch(const sls_opencl_t *cl, cl_kernel k, size_t gsize, size_t lsize, cl_uint nwait,
                           const cl_event *wait, cl_event *ev, const char *what);

/* Work-group size for a launch: want (a power of two), halved until the
 * kernel allows it on dev; the caller makes the global size a multiple of
 * what it returns (of 64 when want <= 64). */
size_t sls_cl_local_size(cl_kernel k, cl_device_id dev, size_t want);

/* n rounded up to a multiple of m (m > 0). */
static inline size_t sls_cl_round_up(size_t n, size_t m) { return (n + m - 1) / m * m; }

#endif
