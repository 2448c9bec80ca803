/* Hex quality on an OpenCL device (kernels/quality.cl): f_shape and
 * Verdict's shape per hex, the same definitions as <sweepls/quality.h>,
 * computed by an independent kernel.
 *
 * Precision: double when the device has cl_khr_fp64 and double is asked
 * for, else float (then said once through the log callback).  Documented
 * agreement with the reference: double, |d| <= 1e-12; float, |d| <= 1e-4
 * for elements whose smallest corner volume (relative to the bounding-box
 * diagonal cubed) is above 1e-3; elements near the inversion threshold may
 * differ in being reported 0 or a small positive value.
 */
#ifndef SWEEPLS_QUALITY_CL_H
#define SWEEPLS_QUALITY_CL_H

#include <sweepls/opencl.h>
#include <sweepls/quality.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sls_quality_cl sls_quality_cl_t;

/* Builds the program (common.cl + quality.cl) on cl's device.
 * SLS_ERR_BUILD (with the build log through log) when it does not build. */
sls_status_t sls_quality_cl_new(sls_opencl_t *cl, sls_precision_t precision, sls_log_fn log,
                                void *log_user, sls_quality_cl_t **out);
void sls_quality_cl_destroy(sls_quality_cl_t *q);
/* The precision actually built (float when the device lacks fp64). */
sls_precision_t sls_quality_cl_precision(const sls_quality_cl_t *q);

/* f_shape[e], shape[e] for hexes hex[8e..8e+7] (indices into nodes).
 * One launch when everything fits the device memory budget (the one the
 * other launchers use: half the device's memory, capped by
 * $SWEEPLS_DEVICE_MEM_CAP, each buffer within the largest allocation);
 * else chunks of hexes, each carrying only the nodes it uses.  Host memory: about 8 bytes per node and 48 per hex extra.
 * SLS_ERR_INVALID_ARGUMENT when an index is >= nnodes. */
sls_status_t sls_quality_cl_run(sls_quality_cl_t *q, const double *nodes, size_t nnodes,
                                const size_t *hex, size_t nhex, double *f_shape, double *shape);

#ifdef __cplusplus
}
#endif
#endif
