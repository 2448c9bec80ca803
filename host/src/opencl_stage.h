/* Internal: stage-by-stage access to the OpenCL projector, for sweepls-bench.
 *
 * sls_project_opencl runs moments, solve, residual and apply back to back
 * per chunk.  These hooks split that up so that one stage can be timed
 * alone: upload a batch once (it must fit one chunk), run one stage as often
 * as wanted, read the mapped points back.  They drive the same run as
 * sls_project_opencl (opencl_project.h): the same packing, kernels,
 * arguments, buffers and float shift; only the split into calls differs.
 * The staged batch lives in the backend's buffers, so any
 * sls_project_opencl call in between invalidates it, and so does reading
 * it back (upload again).
 *
 * Stage times come from OpenCL event profiling when the queue was created
 * with CL_QUEUE_PROFILING_ENABLE (the sum over the stage's launches), else
 * from the wall clock around the enqueue and its wait. */
#ifndef SLS_OPENCL_STAGE_H
#define SLS_OPENCL_STAGE_H

#include <sweepls/opencl.h>

#include "opencl_project.h"

/* Upload batch b for opt (functional, tau, precision) and wait until it is
 * on the device.  SLS_ERR_DEVICE_MEMORY when it would need more than one
 * chunk.  The batch must stay valid while it is staged. */
sls_status_t sls_opencl_stage_upload(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt);

/* Bytes of a coordinate in the staged batch's device arrays (8 for the
 * float program on double arrays), 0 when nothing is staged. */
size_t sls_opencl_stage_io_bytes(const sls_opencl_t *cl);

/* Run one stage of the staged batch once and wait for it; *seconds is the
 * kernels' time (see above). */
sls_status_t sls_opencl_stage_run(sls_opencl_t *cl, sls_cl_stage_t stage, double *seconds);

/* Read back the mapped inner points (3 per point, double) and/or the
 * per-problem statuses; either may be NULL. */
sls_status_t sls_opencl_stage_read(sls_opencl_t *cl, double *mapped, sls_status_t *status);

/* The standalone sls_svd3 kernel (kernels/linalg3.cl) on n matrices in the
 * plane layout a[(3r + c) n + i] (doubles, rounded to float on upload when
 * the precision is float). */
sls_status_t sls_opencl_svd3_upload(sls_opencl_t *cl, sls_precision_t precision, size_t n, const double *a);
sls_status_t sls_opencl_svd3_run(sls_opencl_t *cl, double *seconds);
/* s: 3n, u and v: 9n, same plane layout; any may be NULL. */
sls_status_t sls_opencl_svd3_read(sls_opencl_t *cl, double *s, double *u, double *v);

#endif
