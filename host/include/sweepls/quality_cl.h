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

/* Builds the program (common.cl + quality.cl) on cl's device, or takes it
 * from cl's program cache when an earlier call built it.
 *   cl            [in,out] the backend; it must outlive the launcher
 *   precision     [in]     the precision wanted
 *   log, log_user [in]     the launcher's log callback; it stands in for
 *                          cl's during this launcher's calls (NULL: cl's
 *                          is used)
 *   out           [out]    the launcher (sls_quality_cl_destroy); NULL on
 *                          failure
 * Returns SLS_OK; SLS_ERR_BUILD (with the build log through log) when it
 * does not build; SLS_ERR_INVALID_ARGUMENT (cl or out is NULL),
 * SLS_ERR_NO_MEMORY, or the status of a failed OpenCL call. */
sls_status_t sls_quality_cl_new(sls_opencl_t *cl, sls_precision_t precision, sls_log_fn log, void *log_user,
                                sls_quality_cl_t **out);
/* Free a launcher (the program stays in cl's cache).
 *   q [in] the launcher; NULL does nothing */
void sls_quality_cl_destroy(sls_quality_cl_t *q);
/* The precision actually built (float when the device lacks fp64).
 *   q [in] the launcher */
sls_precision_t sls_quality_cl_precision(const sls_quality_cl_t *q);

/* f_shape[e], shape[e] for hexes hex[8e..8e+7] (indices into nodes).
 * One launch when everything fits the device memory budget (the one the
 * other launchers use: half the device's memory, capped by
 * $SWEEPLS_DEVICE_MEM_CAP, each buffer within the largest allocation);
 * else chunks of hexes, each carrying only the nodes it uses.  Host
 * memory: about 8 bytes per node and 48 per hex extra.
 *   q       [in]  the launcher
 *   nodes   [in]  [3 nnodes] x y z per node (may be NULL when nhex is 0)
 *   nnodes  [in]  the number of nodes
 *   hex     [in]  [8 nhex] node indices, VTK_HEXAHEDRON order
 *   nhex    [in]  the number of hexes (0: nothing is done)
 *   f_shape [out] [nhex] Knupp's f_shape (may be NULL: not read back)
 *   shape   [out] [nhex] Verdict's shape (may be NULL likewise)
 * Returns SLS_OK; SLS_ERR_INVALID_ARGUMENT when an index is >= nnodes (or
 * q, nodes or hex is NULL; nothing written); SLS_ERR_DEVICE_MEMORY,
 * SLS_ERR_OPENCL or SLS_ERR_NO_MEMORY, logged, with f_shape and shape
 * then partly written. */
sls_status_t sls_quality_cl_run(sls_quality_cl_t *q, const double *nodes, size_t nnodes, const size_t *hex, size_t nhex,
                                double *f_shape, double *shape);

#ifdef __cplusplus
}
#endif
#endif
