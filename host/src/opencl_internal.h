/* Internal: stage-by-stage access to the OpenCL projector, for sweepls-bench.
 *
 * sls_project_opencl runs moments, solve, residual and apply back to back
 * per chunk.  These hooks split that up so that one stage can be timed
 * alone: upload a batch once (it must fit one chunk), run one stage as often
 * as wanted, read the mapped points back.  The kernels, their arguments and
 * the data layout on the device are exactly those of sls_project_opencl
 * (same buffers, same float shift); nothing here changes the public
 * behaviour.  The staged batch lives in the backend's buffers, so any
 * sls_project_opencl call in between invalidates it (upload again).
 *
 * Stage times come from OpenCL event profiling when the queue was created
 * with CL_QUEUE_PROFILING_ENABLE, else from the wall clock around the
 * enqueue and its wait. */
#ifndef SLS_OPENCL_INTERNAL_H
#define SLS_OPENCL_INTERNAL_H

#include <sweepls/opencl.h>

/* Device memory budget in bytes for one chunk, shared by every launcher
 * (projector, sweep, quality): the smaller of half the device's global
 * memory, opt->device_mem_cap (when set) and $SWEEPLS_DEVICE_MEM_CAP (bytes,
 * k/M/G suffixes; a value that is no byte count is ignored with a warning).
 * *max_alloc (when not NULL) gets the device's largest single allocation,
 * never more than the budget. */
size_t sls_cl_memory_budget(sls_opencl_t *cl, const sls_options_t *opt, size_t *max_alloc);

typedef enum sls_cl_stage {
  SLS_CL_STAGE_MOMENTS = 0, /* sls_moments */
  SLS_CL_STAGE_SOLVE,       /* sls_solve_<functional> */
  SLS_CL_STAGE_RESIDUAL,    /* sls_residual */
  SLS_CL_STAGE_APPLY,       /* sls_apply */
  SLS_CL_STAGE_COUNT
} sls_cl_stage_t;

/* Upload batch b for opt (functional, tau, precision) and wait until it is
 * on the device.  SLS_ERR_DEVICE_MEMORY when it would need more than one
 * chunk. */
sls_status_t sls_opencl_stage_upload(sls_opencl_t *cl, const sls_batch_view_t *b,
                                     const sls_options_t *opt);

/* Run one stage of the staged batch once and wait for it; *seconds is the
 * kernel's time (see above). */
sls_status_t sls_opencl_stage_run(sls_opencl_t *cl, sls_cl_stage_t stage, double *seconds);

/* Read back the mapped inner points (3 per point, double, the float shift
 * added back) and/or the per-problem statuses; either may be NULL. */
sls_status_t sls_opencl_stage_read(sls_opencl_t *cl, double *mapped, sls_status_t *status);

/* The standalone sls_svd3 kernel (kernels/linalg3.cl) on n matrices in the
 * plane layout a[(3r + c) n + i] (doubles, rounded to float on upload when
 * the precision is float). */
sls_status_t sls_opencl_svd3_upload(sls_opencl_t *cl, sls_precision_t precision, size_t n,
                                    const double *a);
sls_status_t sls_opencl_svd3_run(sls_opencl_t *cl, double *seconds);
/* s: 3n, u and v: 9n, same plane layout; any may be NULL. */
sls_status_t sls_opencl_svd3_read(sls_opencl_t *cl, double *s, double *u, double *v);

#endif
