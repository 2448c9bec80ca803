/* Device listing (sls_opencl_list_devices) and the backend's own device
 * pick (sls_opencl_new_auto), for the CLI: the library otherwise takes the
 * caller's context, device and queue. */
#include <sweepls/opencl.h>

#include "opencl_layer.h"

#include <stdlib.h>
#include <string.h>

/* Enumerate every device of every platform, in a fixed order; fn is called
 * for each with its global index.  Returns the number of devices (0 when
 * there is no platform). */
typedef int (*dev_visit_fn)(void *user, int index, int pidx, cl_platform_id plat, cl_device_id dev);

static size_t for_each_device(dev_visit_fn fn, void *user)
{
  cl_uint np = 0, p, nd, d;
  cl_platform_id *plats = NULL;
  cl_device_id *devs = NULL;
  size_t count = 0;
  if (clGetPlatformIDs(0, NULL, &np) != CL_SUCCESS || np == 0)
    return 0;
  plats = malloc(np * sizeof *plats);
  if (!plats || clGetPlatformIDs(np, plats, NULL) != CL_SUCCESS)
    goto free_lists;
  for (p = 0; p < np; p++) {
    nd = 0;
    if (clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS || nd == 0)
      continue;
    free(devs);
    devs = malloc(nd * sizeof *devs);
    if (!devs || clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, nd, devs, NULL) != CL_SUCCESS)
      continue;
    for (d = 0; d < nd; d++) {
      const int stop = fn && fn(user, (int)count, (int)p, plats[p], devs[d]);
      count++;
      if (stop)
        goto free_lists;
    }
  }
free_lists:
  free(plats);
  free(devs);
  return count;
}

typedef struct list_ctx {
  sls_device_info_t *out;
  size_t cap;
} list_ctx_t;

static int list_visit(void *user, int index, int pidx, cl_platform_id plat, cl_device_id dev)
{
  list_ctx_t *lc = user;
  sls_device_info_t *di;
  cl_device_type type = 0;
  cl_ulong v = 0;
  char ext[8192];
  size_t n = 0;
  if ((size_t)index >= lc->cap)
    return 0;
  di = &lc->out[index];
  memset(di, 0, sizeof *di);
  di->index = index;
  di->platform_index = pidx;
  clGetPlatformInfo(plat, CL_PLATFORM_NAME, sizeof di->platform_name - 1, di->platform_name, NULL);
  clGetDeviceInfo(dev, CL_DEVICE_NAME, sizeof di->device_name - 1, di->device_name, NULL);
  if (clGetDeviceInfo(dev, CL_DEVICE_TYPE, sizeof type, &type, NULL) == CL_SUCCESS)
    di->is_gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
  if (clGetDeviceInfo(dev, CL_DEVICE_EXTENSIONS, sizeof ext - 1, ext, &n) == CL_SUCCESS) {
    ext[n < sizeof ext ? n : sizeof ext - 1] = '\0';
    di->has_fp64 = strstr(ext, "cl_khr_fp64") != NULL;
  }
  if (clGetDeviceInfo(dev, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof v, &v, NULL) == CL_SUCCESS)
    di->global_mem_bytes = v;
  if (clGetDeviceInfo(dev, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof v, &v, NULL) == CL_SUCCESS)
    di->max_alloc_bytes = v;
  return 0;
}

sls_status_t sls_opencl_list_devices(sls_device_info_t *out, size_t cap, size_t *count)
{
  list_ctx_t lc;
  size_t n;
  if (!count || (cap && !out))
    return SLS_ERR_INVALID_ARGUMENT;
  lc.out = out;
  lc.cap = cap;
  n = for_each_device(list_visit, &lc);
  *count = n;
  return n ? SLS_OK : SLS_ERR_NO_PLATFORM;
}

typedef struct pick_ctx {
  int want; /* index wanted, or -1 for first GPU */
  int found;
  cl_platform_id plat;
  cl_device_id dev;
  cl_platform_id first_plat;
  cl_device_id first_dev;
} pick_ctx_t;

static int pick_visit(void *user, int index, int pidx, cl_platform_id plat, cl_device_id dev)
{
  pick_ctx_t *pc = user;
  cl_device_type type = 0;
  (void)pidx;
  if (index == 0) {
    pc->first_plat = plat;
    pc->first_dev = dev;
  }
  if (pc->want >= 0) {
    if (index == pc->want) {
      pc->found = 1;
      pc->plat = plat;
      pc->dev = dev;
      return 1;
    }
    return 0;
  }
  if (clGetDeviceInfo(dev, CL_DEVICE_TYPE, sizeof type, &type, NULL) == CL_SUCCESS && (type & CL_DEVICE_TYPE_GPU)) {
    pc->found = 1;
    pc->plat = plat;
    pc->dev = dev;
    return 1;
  }
  return 0;
}

sls_status_t sls_opencl_new_auto(int device_index, sls_log_fn log, void *log_user, sls_opencl_t **out)
{
  pick_ctx_t pc;
  size_t n;
  cl_context ctx;
  cl_command_queue q;
  cl_int err = CL_SUCCESS;
  cl_context_properties props[3];
  sls_status_t st = SLS_OK;
  sls_opencl_t tmp;

  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  memset(&tmp, 0, sizeof tmp);
  tmp.log = log;
  tmp.log_user = log_user;
  memset(&pc, 0, sizeof pc);
  pc.want = device_index < 0 ? -1 : device_index;
  n = for_each_device(pick_visit, &pc);
  if (n == 0) {
    sls_cl_logf(&tmp, SLS_LOG_ERROR, "no OpenCL platform or device found");
    return SLS_ERR_NO_PLATFORM;
  }
  if (!pc.found) {
    if (device_index >= 0) {
      sls_cl_logf(&tmp, SLS_LOG_ERROR, "OpenCL device index %d does not exist (%zu device(s))", device_index, n);
      return SLS_ERR_INVALID_ARGUMENT;
    }
    pc.plat = pc.first_plat;
    pc.dev = pc.first_dev;
  }
  props[0] = CL_CONTEXT_PLATFORM;
  props[1] = (cl_context_properties)pc.plat;
  props[2] = 0;
  ctx = clCreateContext(props, 1, &pc.dev, NULL, NULL, &err);
  if ((st = sls_cl_check(&tmp, ctx ? err : CL_INVALID_CONTEXT, "clCreateContext")) != SLS_OK)
    return SLS_ERR_OPENCL;
  q = clCreateCommandQueue(ctx, pc.dev, 0, &err);
  if ((st = sls_cl_check(&tmp, q ? err : CL_INVALID_COMMAND_QUEUE, "clCreateCommandQueue")) != SLS_OK) {
    st = SLS_ERR_OPENCL;
    goto release_context;
  }
  st = sls_opencl_new(ctx, pc.dev, q, log, log_user, out);
  /* sls_opencl_new retained what it keeps */
  clReleaseCommandQueue(q);
release_context:
  clReleaseContext(ctx);
  return st;
}
