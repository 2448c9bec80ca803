/* sweepls OpenCL backend.
 *
 * The library takes the caller's context, device and queue and does not
 * enumerate, except through the explicit helpers below (the CLI uses them).
 */
#ifndef SWEEPLS_OPENCL_H
#define SWEEPLS_OPENCL_H

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sls_opencl sls_opencl_t;

/* Wrap the caller's context, device and queue (retained, released on
 * destroy).  Kernels are built lazily per precision on the first project
 * call, or eagerly by sls_opencl_build().
 *   ctx, dev, queue [in]  the caller's objects; queue on dev in ctx
 *   log, log_user   [in]  the backend's log callback and its first
 *                         argument (log may be NULL: nothing is logged)
 *   out             [out] the backend (sls_opencl_destroy); NULL on failure
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (a NULL argument),
 * SLS_ERR_NO_MEMORY, or SLS_ERR_OPENCL when ctx or queue cannot be
 * retained. */
sls_status_t sls_opencl_new(cl_context ctx, cl_device_id dev, cl_command_queue queue, sls_log_fn log, void *log_user,
                            sls_opencl_t **out);

/* Pick a device itself: device_index counts all devices of all platforms in
 * the order sls_opencl_list_devices() reports them; -1 = first GPU, else
 * the first device. Creates (and owns) a context and an in-order queue.
 *   device_index    [in]  the device, or -1 (any negative value)
 *   log, log_user   [in]  as for sls_opencl_new
 *   out             [out] the backend (sls_opencl_destroy); NULL on failure
 * Returns SLS_OK, SLS_ERR_NO_PLATFORM (no device at all),
 * SLS_ERR_INVALID_ARGUMENT (out is NULL, or no device of that index),
 * SLS_ERR_OPENCL (the context or queue could not be made) or
 * SLS_ERR_NO_MEMORY.  A missing device and an OpenCL failure are logged. */
sls_status_t sls_opencl_new_auto(int device_index, sls_log_fn log, void *log_user, sls_opencl_t **out);

/* Release the programs, buffers, queue and context the backend holds.
 *   cl [in] the backend; NULL does nothing.  Quality launchers made on
 *           it (quality_cl.h) must not be used afterwards. */
void sls_opencl_destroy(sls_opencl_t *cl);

/* Build the kernels for a precision now.  They are kept until
 * sls_opencl_destroy, so a later call with the same precision is cheap.
 * When double is asked for and the device lacks cl_khr_fp64, float is
 * built instead and said once through the log callback.
 *   cl        [in,out] the backend
 *   precision [in]     the precision wanted
 * Returns SLS_OK; SLS_ERR_BUILD when they do not build (the build log
 * goes through the log callback); SLS_ERR_INVALID_ARGUMENT (cl is NULL);
 * or the status of a failed OpenCL call (SLS_ERR_OPENCL,
 * SLS_ERR_NO_MEMORY, SLS_ERR_DEVICE_MEMORY). */
sls_status_t sls_opencl_build(sls_opencl_t *cl, sls_precision_t precision);

/* What the device is.
 *   cl [in] the backend (may be NULL)
 * sls_opencl_has_fp64 returns 1 when the kernels can run in double (the
 * device has cl_khr_fp64 and SWEEPLS_NO_FP64 does not hide it), else 0
 * (also for NULL); sls_opencl_device_name returns the device's name
 * (owned by cl; "" for NULL). */
int sls_opencl_has_fp64(const sls_opencl_t *cl);
const char *sls_opencl_device_name(const sls_opencl_t *cl);

/* Project a whole batch in a fixed number of launches per chunk; chunks
 * are made so that each fits the device memory (see device_mem_cap).
 * Same outputs as sls_project_reference.
 *   cl      [in,out] the backend (its programs are built on first use)
 *   b       [in]     the batch (sls_batch_view_validate must accept it)
 *   opt     [in]     functional, tau, precision, device_mem_cap (NULL:
 *                    defaults); opt->log, when set, takes over from the
 *                    backend's log callback for this call
 *   results [out]    [nproblems], as for sls_project_reference
 *   mapped  [out]    [3 * ninner], as for sls_project_reference (may be
 *                    NULL when the batch has no inner points)
 * Returns SLS_OK when the call ran (per-problem outcomes in results), or a
 * whole-call error: SLS_ERR_INVALID_ARGUMENT (as for the reference, or
 * an unknown functional; nothing written), SLS_ERR_DEVICE_MEMORY (one
 * problem does not fit the memory budget on its own, or an allocation
 * failed), SLS_ERR_BUILD, SLS_ERR_OPENCL or SLS_ERR_NO_MEMORY, logged.
 * After an error results and mapped may be partly written: do not use
 * them. */
sls_status_t sls_project_opencl(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt,
                                sls_result_t *results, double *mapped);

/* Device listing for the CLI. */
typedef struct sls_device_info {
  int index;
  int platform_index;
  char platform_name[128];
  char device_name[128];
  int is_gpu;
  int has_fp64;
  unsigned long long global_mem_bytes;
  unsigned long long max_alloc_bytes;
} sls_device_info_t;

/* Fills up to cap entries of out, sets *count to the number of devices
 * (which may exceed cap). SLS_ERR_NO_PLATFORM when there is none.
 *   out   [out] [cap] the first cap devices (may be NULL when cap is 0)
 *   cap   [in]  room in out
 *   count [out] the number of devices of all platforms (0 when none)
 * Returns SLS_OK, SLS_ERR_NO_PLATFORM, or SLS_ERR_INVALID_ARGUMENT (count
 * is NULL, or out is NULL with cap > 0; nothing written). */
sls_status_t sls_opencl_list_devices(sls_device_info_t *out, size_t cap, size_t *count);

/* Access to the underlying objects (for other kernels of the library).
 *   cl [in] the backend (may be NULL)
 * Return the context, queue and device the backend uses (still owned by
 * it: the caller retains them to keep them longer), or NULL for NULL. */
cl_context sls_opencl_context(const sls_opencl_t *cl);
cl_command_queue sls_opencl_queue(const sls_opencl_t *cl);
cl_device_id sls_opencl_device(const sls_opencl_t *cl);

#ifdef __cplusplus
}
#endif
#endif
