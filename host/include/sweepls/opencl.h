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
 * call, or eagerly by sls_opencl_build(). */
sls_status_t sls_opencl_new(cl_context ctx, cl_device_id dev, cl_command_queue queue,
                            sls_log_fn log, void *log_user, sls_opencl_t **out);

/* Pick a device itself: device_index counts all devices of all platforms in
 * the order sls_opencl_list_devices() reports them; -1 = first GPU, else
 * the first device. Creates (and owns) a context and an in-order queue. */
sls_status_t sls_opencl_new_auto(int device_index, sls_log_fn log, void *log_user,
                                 sls_opencl_t **out);

void sls_opencl_destroy(sls_opencl_t *cl);

/* Build the kernels for a precision now (returns SLS_ERR_BUILD on failure).
 * When double is asked for and the device lacks cl_khr_fp64, float is
 * built instead and said once through the log callback. */
sls_status_t sls_opencl_build(sls_opencl_t *cl, sls_precision_t precision);

int sls_opencl_has_fp64(const sls_opencl_t *cl);
const char *sls_opencl_device_name(const sls_opencl_t *cl);

/* Project a whole batch in a fixed number of launches per chunk; chunks
 * are made so that each fits the device memory (see device_mem_cap).
 * Same outputs as sls_project_reference. */
sls_status_t sls_project_opencl(sls_opencl_t *cl, const sls_batch_view_t *b,
                                const sls_options_t *opt, sls_result_t *results,
                                double *mapped);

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
 * (which may exceed cap). SLS_ERR_NO_PLATFORM when there is none. */
sls_status_t sls_opencl_list_devices(sls_device_info_t *out, size_t cap, size_t *count);

/* Access to the underlying objects (for other kernels of the library). */
cl_context sls_opencl_context(const sls_opencl_t *cl);
cl_command_queue sls_opencl_queue(const sls_opencl_t *cl);
cl_device_id sls_opencl_device(const sls_opencl_t *cl);

#ifdef __cplusplus
}
#endif
#endif
