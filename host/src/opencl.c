/* The OpenCL layer (opencl_layer.h): the backend object, the program cache,
 * errors and logging, the memory budget, buffer and launch helpers.  The
 * launchers are opencl_project.c, sweep_cl.c and quality_cl.c; device
 * listing and the CLI's own device pick are in opencl_devices.c. */
#include <sweepls/opencl.h>
#include <sweepls/sweepls.h>

#include "opencl_layer.h"
#include "sls_kernels.h"

#include <ctype.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* What each program is made of                                         */

static const char *const prog_files[SLS_CL_PROG_COUNT][8] = {
    [SLS_CL_PROG_PROJECT] = {"common.cl", "project_layout.h", "linalg3.cl", "svd3.cl", "moments.cl", "solve.cl",
                             "apply.cl", NULL},
    [SLS_CL_PROG_SWEEP] = {"common.cl", "sweep_layout.h", "sweep.cl", NULL},
    [SLS_CL_PROG_QUALITY] = {"common.cl", "quality.cl", NULL},
};
static const char *const prog_names[SLS_CL_PROG_COUNT] = {"projector", "sweep", "quality"};

static const struct {
  sls_cl_prog_id_t prog;
  const char *name;
} kernel_table[SLS_CLK_COUNT] = {
    [SLS_CLK_MOMENTS] = {SLS_CL_PROG_PROJECT, "sls_moments"},
    [SLS_CLK_MOMENTS_TAIL] = {SLS_CL_PROG_PROJECT, "sls_moments_tail"},
    [SLS_CLK_COMBINE] = {SLS_CL_PROG_PROJECT, "sls_combine"},
    [SLS_CLK_SOLVE_H] = {SLS_CL_PROG_PROJECT, "sls_solve_h"},
    [SLS_CLK_SOLVE_F] = {SLS_CL_PROG_PROJECT, "sls_solve_f"},
    [SLS_CLK_SOLVE_G] = {SLS_CL_PROG_PROJECT, "sls_solve_g"},
    [SLS_CLK_SOLVE_HU] = {SLS_CL_PROG_PROJECT, "sls_solve_hu"},
    [SLS_CLK_RESIDUAL] = {SLS_CL_PROG_PROJECT, "sls_residual"},
    [SLS_CLK_RESIDUAL_TAIL] = {SLS_CL_PROG_PROJECT, "sls_residual_tail"},
    [SLS_CLK_APPLY] = {SLS_CL_PROG_PROJECT, "sls_apply"},
    [SLS_CLK_SVD3] = {SLS_CL_PROG_PROJECT, "sls_svd3"},
    [SLS_CLK_SWEEP_INNER] = {SLS_CL_PROG_SWEEP, "sls_sweep_inner"},
    [SLS_CLK_SWEEP_CAPS4] = {SLS_CL_PROG_SWEEP, "sls_sweep_caps4"},
    [SLS_CLK_HEX_QUALITY] = {SLS_CL_PROG_QUALITY, "sls_hex_quality"},
};

/* ------------------------------------------------------------------ */
/* Logging and errors                                                   */

void sls_cl_logf(const sls_opencl_t *cl, sls_log_level_t level, const char *fmt, ...)
{
  char msg[1024];
  va_list ap;
  if (!cl || !cl->log)
    return;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  cl->log(cl->log_user, level, msg);
}

void sls_cl_log_enter(sls_opencl_t *cl, sls_log_fn log, void *user, sls_cl_log_scope_t *saved)
{
  saved->log = cl->log;
  saved->user = cl->log_user;
  if (log) {
    cl->log = log;
    cl->log_user = user;
  }
}

void sls_cl_log_leave(sls_opencl_t *cl, const sls_cl_log_scope_t *saved)
{
  cl->log = saved->log;
  cl->log_user = saved->user;
}

sls_status_t sls_cl_status(cl_int err)
{
  switch (err) {
  case CL_SUCCESS: return SLS_OK;
  case CL_MEM_OBJECT_ALLOCATION_FAILURE:
  case CL_OUT_OF_RESOURCES:
  case CL_INVALID_BUFFER_SIZE: return SLS_ERR_DEVICE_MEMORY;
  case CL_OUT_OF_HOST_MEMORY: return SLS_ERR_NO_MEMORY;
  case CL_BUILD_PROGRAM_FAILURE:
  case CL_INVALID_PROGRAM_EXECUTABLE:
  case CL_INVALID_KERNEL_NAME: return SLS_ERR_BUILD;
  default: return SLS_ERR_OPENCL;
  }
}

const char *sls_cl_error_name(cl_int err)
{
  switch (err) {
  case CL_SUCCESS: return "CL_SUCCESS";
  case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
  case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
  case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
  case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
  case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
  case CL_MAP_FAILURE: return "CL_MAP_FAILURE";
  case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
  case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
  case CL_INVALID_CONTEXT: return "CL_INVALID_CONTEXT";
  case CL_INVALID_COMMAND_QUEUE: return "CL_INVALID_COMMAND_QUEUE";
  case CL_INVALID_MEM_OBJECT: return "CL_INVALID_MEM_OBJECT";
  case CL_INVALID_PROGRAM_EXECUTABLE: return "CL_INVALID_PROGRAM_EXECUTABLE";
  case CL_INVALID_KERNEL_NAME: return "CL_INVALID_KERNEL_NAME";
  case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
  case CL_INVALID_ARG_INDEX: return "CL_INVALID_ARG_INDEX";
  case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
  case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
  case CL_INVALID_GLOBAL_WORK_SIZE: return "CL_INVALID_GLOBAL_WORK_SIZE";
  case CL_INVALID_EVENT_WAIT_LIST: return "CL_INVALID_EVENT_WAIT_LIST";
  case CL_INVALID_OPERATION: return "CL_INVALID_OPERATION";
  case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
  case CL_MISALIGNED_SUB_BUFFER_OFFSET: return "CL_MISALIGNED_SUB_BUFFER_OFFSET";
  default: return "CL_ERROR";
  }
}

sls_status_t sls_cl_check(const sls_opencl_t *cl, cl_int err, const char *what)
{
  if (err == CL_SUCCESS)
    return SLS_OK;
  sls_cl_logf(cl, SLS_LOG_ERROR, "%s failed (%s, %d)", what, sls_cl_error_name(err), (int)err);
  return sls_cl_status(err);
}

/* ------------------------------------------------------------------ */
/* The backend object                                                   */

static void query_device(sls_opencl_t *cl)
{
  char ext[8192];
  cl_ulong v;
  cl_bool hu = CL_FALSE;
  cl_command_queue_properties qp = 0;
  cl_device_type type = 0;
  size_t n = 0;
  const char *no64 = getenv("SWEEPLS_NO_FP64");
  if (clGetDeviceInfo(cl->dev, CL_DEVICE_NAME, sizeof cl->name - 1, cl->name, NULL) != CL_SUCCESS)
    strcpy(cl->name, "unknown");
  cl->name[sizeof cl->name - 1] = '\0';
  if (clGetDeviceInfo(cl->dev, CL_DEVICE_EXTENSIONS, sizeof ext - 1, ext, &n) == CL_SUCCESS) {
    ext[n < sizeof ext ? n : sizeof ext - 1] = '\0';
    cl->has_fp64 = strstr(ext, "cl_khr_fp64") != NULL;
  }
  /* SWEEPLS_NO_FP64=1 makes a device count as one without cl_khr_fp64, so
   * the float fallback can be tested on devices that have fp64 */
  if (no64 && *no64 && strcmp(no64, "0") != 0)
    cl->has_fp64 = 0;
  if (clGetDeviceInfo(cl->dev, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof v, &v, NULL) == CL_SUCCESS)
    cl->global_mem = v;
  if (clGetDeviceInfo(cl->dev, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof v, &v, NULL) == CL_SUCCESS)
    cl->max_alloc = v;
  cl->host_unified =
      clGetDeviceInfo(cl->dev, CL_DEVICE_HOST_UNIFIED_MEMORY, sizeof hu, &hu, NULL) == CL_SUCCESS && hu == CL_TRUE;
  if (clGetDeviceInfo(cl->dev, CL_DEVICE_TYPE, sizeof type, &type, NULL) == CL_SUCCESS)
    cl->is_gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
  if (clGetCommandQueueInfo(cl->queue, CL_QUEUE_PROPERTIES, sizeof qp, &qp, NULL) == CL_SUCCESS)
    cl->profiling = (qp & CL_QUEUE_PROFILING_ENABLE) != 0;
}

sls_status_t sls_opencl_new(cl_context ctx, cl_device_id dev, cl_command_queue queue, sls_log_fn log, void *log_user,
                            sls_opencl_t **out)
{
  sls_opencl_t *cl;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!ctx || !dev || !queue)
    return SLS_ERR_INVALID_ARGUMENT;
  cl = calloc(1, sizeof *cl);
  if (!cl)
    return SLS_ERR_NO_MEMORY;
  if (clRetainContext(ctx) != CL_SUCCESS)
    goto free_backend;
  if (clRetainCommandQueue(queue) != CL_SUCCESS)
    goto release_context;
  cl->ctx = ctx;
  cl->queue = queue;
  cl->dev = dev;
  cl->log = log;
  cl->log_user = log_user;
  query_device(cl);
  *out = cl;
  return SLS_OK;
release_context:
  clReleaseContext(ctx);
free_backend:
  free(cl);
  return SLS_ERR_OPENCL;
}

static void release_program(sls_cl_program_t *p)
{
  int k;
  for (k = 0; k < SLS_CLK_COUNT; k++)
    if (p->k[k])
      clReleaseKernel(p->k[k]);
  if (p->prog)
    clReleaseProgram(p->prog);
  memset(p, 0, sizeof *p);
}

void sls_opencl_destroy(sls_opencl_t *cl)
{
  int i, v;
  if (!cl)
    return;
  sls_cl_staged_free(cl->staged);
  sls_cl_project_free(cl->project);
  for (i = 0; i < SLS_CL_PROG_COUNT; i++)
    for (v = 0; v < SLS_CL_VARIANT_COUNT; v++)
      release_program(&cl->prog[i][v]);
  clReleaseCommandQueue(cl->queue);
  clReleaseContext(cl->ctx);
  free(cl);
}

int sls_opencl_has_fp64(const sls_opencl_t *cl) { return cl ? cl->has_fp64 : 0; }
const char *sls_opencl_device_name(const sls_opencl_t *cl) { return cl ? cl->name : ""; }
cl_context sls_opencl_context(const sls_opencl_t *cl) { return cl ? cl->ctx : NULL; }
cl_command_queue sls_opencl_queue(const sls_opencl_t *cl) { return cl ? cl->queue : NULL; }
cl_device_id sls_opencl_device(const sls_opencl_t *cl) { return cl ? cl->dev : NULL; }

/* ------------------------------------------------------------------ */
/* The program cache                                                    */

int sls_cl_runs_double(sls_opencl_t *cl, sls_precision_t p)
{
  if (p != SLS_PRECISION_DOUBLE)
    return 0;
  if (cl->has_fp64)
    return 1;
  if (!cl->warned_fp64) {
    sls_cl_logf(cl, SLS_LOG_WARNING, "device '%s' has no cl_khr_fp64: running in single precision instead of double",
                cl->name);
    cl->warned_fp64 = 1;
  }
  return 0;
}

/* The enum values go to the kernels with -D, so that kernels and
 * sweepls.h cannot drift apart. */
static void build_options(sls_cl_variant_t v, char *opts, size_t n)
{
  snprintf(opts, n,
           "%s%s -DSLS_ST_OK=%d -DSLS_ST_TOO_FEW_POINTS=%d -DSLS_ST_BAD_VALUE=%d "
           "-DSLS_ST_DEGENERATE=%d -DSLS_ST_NO_PSEUDO_NORMAL=%d -DSLS_ST_NO_ORIENTATION=%d "
           "-DSLS_ST_SINGULAR=%d -DSLS_CASE_NONE=%d -DSLS_CASE_3A=%d -DSLS_CASE_3B=%d "
           "-DSLS_CASE_3C=%d -DSLS_CASE_F=%d -DSLS_CASE_G=%d -DSLS_CASE_H_USER=%d "
           "-DSLS_FN_H=%d -DSLS_FN_F=%d -DSLS_FN_G=%d -DSLS_FN_H_USER=%d -DSLS_ORIENT_MIN=%.17g",
           v == SLS_CL_DOUBLE ? "-DSLS_DOUBLE=1" : "", v == SLS_CL_FLOAT_IO_DOUBLE ? " -DSLS_IO_DOUBLE=1" : "", SLS_OK,
           SLS_TOO_FEW_POINTS, SLS_BAD_VALUE, SLS_DEGENERATE, SLS_NO_PSEUDO_NORMAL, SLS_NO_ORIENTATION, SLS_SINGULAR,
           SLS_CASE_NONE, SLS_CASE_3A, SLS_CASE_3B, SLS_CASE_3C, SLS_CASE_F, SLS_CASE_G, SLS_CASE_H_USER,
           SLS_FUNCTIONAL_H, SLS_FUNCTIONAL_F, SLS_FUNCTIONAL_G, SLS_FUNCTIONAL_H_USER, SLS_ORIENTATION_MIN);
}

/* The build log of a program that did not build, through the log. */
static void log_build_failure(sls_opencl_t *cl, cl_program prog, const char *what, cl_int err)
{
  size_t n = 0;
  char *blog = NULL;
  sls_cl_logf(cl, SLS_LOG_ERROR, "%s kernels did not build (%s, %d):", what, sls_cl_error_name(err), (int)err);
  if (clGetProgramBuildInfo(prog, cl->dev, CL_PROGRAM_BUILD_LOG, 0, NULL, &n) != CL_SUCCESS || n == 0 ||
      !(blog = malloc(n + 1)))
    return;
  if (clGetProgramBuildInfo(prog, cl->dev, CL_PROGRAM_BUILD_LOG, n, blog, NULL) == CL_SUCCESS) {
    blog[n] = '\0';
    if (cl->log)
      cl->log(cl->log_user, SLS_LOG_ERROR, blog);
  }
  free(blog);
}

static sls_status_t build_program(sls_opencl_t *cl, sls_cl_prog_id_t id, sls_cl_variant_t v, sls_cl_program_t *p)
{
  const char *missing = NULL, *srcp;
  char what[64], opts[1024];
  char *src = sls_kernels_concat(prog_files[id], &missing);
  sls_status_t st = SLS_OK;
  cl_int err = CL_SUCCESS;
  int k;
  snprintf(what, sizeof what, "%s (%s)", prog_names[id],
           v == SLS_CL_DOUBLE      ? "double"
               : v == SLS_CL_FLOAT ? "float"
                                   : "float, double arrays");
  if (!src) {
    sls_cl_logf(cl, SLS_LOG_ERROR, "kernel source %s not found", missing ? missing : "(out of memory)");
    return missing ? SLS_ERR_BUILD : SLS_ERR_NO_MEMORY;
  }
  srcp = src;
  p->prog = clCreateProgramWithSource(cl->ctx, 1, &srcp, NULL, &err);
  free(src);
  if ((st = sls_cl_check(cl, err, "clCreateProgramWithSource")) != SLS_OK)
    goto release;
  build_options(v, opts, sizeof opts);
  err = clBuildProgram(p->prog, 1, &cl->dev, opts, NULL, NULL);
  if (err != CL_SUCCESS) {
    log_build_failure(cl, p->prog, what, err);
    st = SLS_ERR_BUILD;
    goto release;
  }
  for (k = 0; k < SLS_CLK_COUNT; k++) {
    if (kernel_table[k].prog != id)
      continue;
    p->k[k] = clCreateKernel(p->prog, kernel_table[k].name, &err);
    if ((st = sls_cl_check(cl, err, kernel_table[k].name)) != SLS_OK)
      goto release;
  }
  p->is_double = v == SLS_CL_DOUBLE;
  p->io_double = v != SLS_CL_FLOAT;
  sls_cl_logf(cl, SLS_LOG_DEBUG, "built the %s kernels for %s", what, cl->name);
  return SLS_OK;
release:
  release_program(p);
  return st == SLS_OK ? SLS_ERR_BUILD : st;
}

sls_status_t sls_cl_program(sls_opencl_t *cl, sls_cl_prog_id_t id, sls_cl_variant_t v, const sls_cl_program_t **out)
{
  sls_cl_program_t *p;
  sls_status_t st;
  *out = NULL;
  if ((int)id < 0 || id >= SLS_CL_PROG_COUNT || (int)v < 0 || v >= SLS_CL_VARIANT_COUNT)
    return SLS_ERR_INVALID_ARGUMENT;
  if (v != SLS_CL_FLOAT && !cl->has_fp64)
    return SLS_ERR_UNSUPPORTED;
  p = &cl->prog[id][v];
  if (!p->prog && (st = build_program(cl, id, v, p)) != SLS_OK)
    return st;
  *out = p;
  return SLS_OK;
}

/* ------------------------------------------------------------------ */
/* Device memory                                                        */

static unsigned long long parse_bytes(const char *s, int *ok)
{
  char *end = NULL;
  double v;
  *ok = 0;
  v = strtod(s, &end);
  if (end == s || !(v >= 0))
    return 0;
  while (*end && isspace((unsigned char)*end))
    end++;
  switch (*end) {
  case 'k':
  case 'K':
    v *= 1024.0;
    end++;
    break;
  case 'm':
  case 'M':
    v *= 1024.0 * 1024.0;
    end++;
    break;
  case 'g':
  case 'G':
    v *= 1024.0 * 1024.0 * 1024.0;
    end++;
    break;
  default: break;
  }
  if (*end == 'B' || *end == 'b')
    end++;
  if (*end != '\0' || v > 1.8e19)
    return 0;
  *ok = 1;
  return (unsigned long long)v;
}

size_t sls_cl_memory_budget(sls_opencl_t *cl, const sls_options_t *opt, size_t *max_alloc)
{
  unsigned long long bud = cl->global_mem ? cl->global_mem / 2 : (1ull << 30);
  const char *env = getenv("SWEEPLS_DEVICE_MEM_CAP");
  size_t budget;
  if (opt && opt->device_mem_cap && opt->device_mem_cap < bud)
    bud = opt->device_mem_cap;
  if (env && *env) {
    int ok;
    unsigned long long v = parse_bytes(env, &ok);
    if (!ok)
      sls_cl_logf(cl, SLS_LOG_WARNING, "SWEEPLS_DEVICE_MEM_CAP='%s' is not a byte count; ignored", env);
    else if (v < bud)
      bud = v;
  }
  budget = bud > (unsigned long long)SIZE_MAX ? SIZE_MAX : (size_t)bud;
  if (max_alloc) {
    unsigned long long a = cl->max_alloc ? cl->max_alloc : bud;
    *max_alloc = a > (unsigned long long)budget ? budget : (size_t)a;
  }
  return budget;
}

sls_status_t sls_cl_buffer(sls_opencl_t *cl, cl_mem_flags flags, size_t bytes, const void *host, cl_mem *out,
                           const char *what)
{
  cl_int err = CL_SUCCESS;
  char msg[128];
  if (host && !(flags & CL_MEM_USE_HOST_PTR))
    flags |= CL_MEM_COPY_HOST_PTR;
  *out = clCreateBuffer(cl->ctx, flags, bytes < 8 ? 8 : bytes, host ? (void *)host : NULL, &err);
  if (err == CL_SUCCESS && *out)
    return SLS_OK;
  *out = NULL;
  snprintf(msg, sizeof msg, "clCreateBuffer(%s, %zu bytes)", what, bytes);
  return sls_cl_check(cl, err != CL_SUCCESS ? err : CL_OUT_OF_RESOURCES, msg);
}

void sls_cl_release(cl_mem *m)
{
  if (*m)
    clReleaseMemObject(*m);
  *m = NULL;
}

sls_status_t sls_cl_buf_reserve(sls_opencl_t *cl, sls_cl_buf_t *b, cl_mem_flags flags, size_t bytes, const char *what)
{
  sls_status_t st;
  if (bytes < 64)
    bytes = 64;
  if (b->mem && b->cap >= bytes)
    return SLS_OK;
  sls_cl_buf_release(b);
  if ((st = sls_cl_buffer(cl, flags, bytes, NULL, &b->mem, what)) != SLS_OK)
    return st;
  b->cap = bytes;
  return SLS_OK;
}

void sls_cl_buf_release(sls_cl_buf_t *b)
{
  sls_cl_release(&b->mem);
  b->cap = 0;
}

/* ------------------------------------------------------------------ */
/* Arguments and launches                                               */

sls_status_t sls_cl_set_args(const sls_opencl_t *cl, cl_kernel k, const sls_cl_arg_t *args, size_t n, const char *what)
{
  size_t i;
  for (i = 0; i < n; i++) {
    cl_int err = clSetKernelArg(k, (cl_uint)i, args[i].size, args[i].value);
    if (err != CL_SUCCESS) {
      sls_cl_logf(cl, SLS_LOG_ERROR, "setting argument %zu of %s failed (%s, %d)", i, what, sls_cl_error_name(err),
                  (int)err);
      return sls_cl_status(err);
    }
  }
  return SLS_OK;
}

sls_status_t sls_cl_launch(const sls_opencl_t *cl, cl_kernel k, size_t gsize, size_t lsize, cl_uint nwait,
                           const cl_event *wait, cl_event *ev, const char *what)
{
  cl_int err =
      clEnqueueNDRangeKernel(cl->queue, k, 1, NULL, &gsize, lsize ? &lsize : NULL, nwait, nwait ? wait : NULL, ev);
  return sls_cl_check(cl, err, what);
}

size_t sls_cl_local_size(cl_kernel k, cl_device_id dev, size_t want)
{
  size_t max = 0;
  if (clGetKernelWorkGroupInfo(k, dev, CL_KERNEL_WORK_GROUP_SIZE, sizeof max, &max, NULL) != CL_SUCCESS || max == 0)
    return 1;
  /* the launchers pad global sizes to a multiple of 64: any power of two
   * up to 64 divides them */
  while (want > max)
    want /= 2;
  return want ? want : 1;
}

sls_status_t sls_opencl_build(sls_opencl_t *cl, sls_precision_t precision)
{
  const sls_cl_program_t *p;
  if (!cl)
    return SLS_ERR_INVALID_ARGUMENT;
  return sls_cl_program(cl, SLS_CL_PROG_PROJECT, sls_cl_runs_double(cl, precision) ? SLS_CL_DOUBLE : SLS_CL_FLOAT, &p);
}
