/* Host launcher of kernels/quality.cl. */
#include <sweepls/quality_cl.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"
#include "sls_kernels.h"
#include "sweep_internal.h" /* sls_cl_local_size; sls_cl_memory_budget via opencl_internal.h */

struct sls_quality_cl {
  sls_opencl_t *cl;
  cl_program prog;
  cl_kernel kern;
  sls_precision_t precision;
  size_t real_size;
  size_t max_alloc; /* per buffer */
  size_t budget;    /* per launch, all buffers */
  sls_log_fn log;
  void *log_user;
};

sls_status_t sls_quality_cl_new(sls_opencl_t *cl, sls_precision_t precision, sls_log_fn log,
                                void *log_user, sls_quality_cl_t **out)
{
  static const char *const files[] = {"common.cl", "quality.cl", NULL};
  sls_quality_cl_t *q = NULL;
  sls_status_t st = SLS_OK;
  char *src = NULL;
  const char *missing = NULL;
  cl_int err;
  cl_device_id dev;

  if (!cl || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  q = calloc(1, sizeof *q);
  if (!q) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  q->cl = cl;
  q->log = log;
  q->log_user = log_user;
  dev = sls_opencl_device(cl);
  q->precision = precision;
  if (precision == SLS_PRECISION_DOUBLE && !sls_opencl_has_fp64(cl)) {
    /* info only: the projector has said it once as a warning */
    sls_io_logf(log, log_user, SLS_LOG_INFO, "quality: device has no cl_khr_fp64, computing in float");
    q->precision = SLS_PRECISION_FLOAT;
  }
  q->real_size = q->precision == SLS_PRECISION_DOUBLE ? sizeof(cl_double) : sizeof(cl_float);
  q->budget = sls_cl_memory_budget(cl, NULL, &q->max_alloc);
  if (q->budget == 0 || q->max_alloc == 0) {
    q->budget = q->max_alloc = 64u << 20;
  }
  src = sls_kernels_concat(files, &missing);
  if (!src) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "quality: kernel source %s missing",
                missing ? missing : "(out of memory)");
    st = missing ? SLS_ERR_BUILD : SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  {
    const char *s = src;
    q->prog = clCreateProgramWithSource(sls_opencl_context(cl), 1, &s, NULL, &err);
  }
  if (err != CL_SUCCESS) {
    st = SLS_ERR_OPENCL;
    goto cleanup;
  }
  err = clBuildProgram(q->prog, 1, &dev, q->precision == SLS_PRECISION_DOUBLE ? "-DSLS_DOUBLE=1" : "",
                       NULL, NULL);
  if (err != CL_SUCCESS) {
    size_t n = 0;
    char *blog = NULL;
    clGetProgramBuildInfo(q->prog, dev, CL_PROGRAM_BUILD_LOG, 0, NULL, &n);
    if (n && (blog = malloc(n + 1)) != NULL) {
      clGetProgramBuildInfo(q->prog, dev, CL_PROGRAM_BUILD_LOG, n, blog, NULL);
      blog[n] = '\0';
      sls_io_logf(log, log_user, SLS_LOG_ERROR, "quality.cl did not build: %.900s", blog);
      free(blog);
    }
    st = SLS_ERR_BUILD;
    goto cleanup;
  }
  q->kern = clCreateKernel(q->prog, "sls_hex_quality", &err);
  if (err != CL_SUCCESS) {
    st = SLS_ERR_BUILD;
    goto cleanup;
  }
  *out = q;
  q = NULL;
cleanup:
  free(src);
  sls_quality_cl_destroy(q);
  return st;
}

void sls_quality_cl_destroy(sls_quality_cl_t *q)
{
  if (!q)
    return;
  if (q->kern)
    clReleaseKernel(q->kern);
  if (q->prog)
    clReleaseProgram(q->prog);
  free(q);
}

sls_precision_t sls_quality_cl_precision(const sls_quality_cl_t *q) { return q->precision; }

/* One chunk: hexes [h0, h1).  Nodes are renumbered to the ones the chunk
 * uses, so a chunk's node buffer is bounded by 8 nodes per hex.  The kernel
 * takes blocks of 8 hexes: the list is padded with hexes of node 0 (whose
 * results are dropped). */
static sls_status_t run_chunk(sls_quality_cl_t *q, const double *nodes, size_t nnodes,
                              const size_t *hex, size_t h0, size_t h1, double *f_shape,
                              double *shape, size_t *map)
{
  /* map == NULL: the whole node array goes as it is (it fits one buffer),
   * in double straight from the caller's array (CL_MEM_USE_HOST_PTR).  The
   * other buffers are allocated by the runtime and filled or read through
   * mappings: on a CPU device that is the memory the kernel uses, with no
   * staging copy (for 1 M hexes those copies and their page faults cost
   * more than the kernel). */
  sls_status_t st = SLS_OK;
  size_t n = h1 - h0, n8 = (h1 - h0 + 7) / 8 * 8, nused = 0, i, e, gsize;
  const size_t rs = q->real_size;
  const int direct = !map && rs == sizeof(cl_double);
  size_t nx = map ? 0 : nnodes; /* nodes in the chunk's buffer (map: counted below) */
  size_t *used = NULL;
  cl_uint *conn = NULL;
  void *xyz = NULL, *fr = NULL, *sr = NULL;
  cl_mem bx = NULL, bh = NULL, bf = NULL, bs = NULL;
  cl_int err = CL_SUCCESS;
  cl_uint nblk = (cl_uint)(n8 / 8);
  cl_context ctx = sls_opencl_context(q->cl);
  cl_command_queue queue = sls_opencl_queue(q->cl);

  if (map && !(used = malloc(8 * n * sizeof *used))) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  bh = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, 8 * n8 * sizeof *conn, NULL, &err);
  if (err == CL_SUCCESS)
    conn = clEnqueueMapBuffer(queue, bh, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, 8 * n8 * sizeof *conn, 0,
                              NULL, NULL, &err);
  if (err != CL_SUCCESS)
    goto cl_fail;
  if (!map)
    for (i = 0; i < 8 * n; i++)
      conn[i] = (cl_uint)hex[8 * h0 + i];
  for (e = 0; map && e < n; e++)
    for (i = 0; i < 8; i++) {
      size_t g = hex[8 * (h0 + e) + i];
      if (map[g] == SIZE_MAX) {
        map[g] = nused;
        used[nused++] = g;
      }
      conn[8 * e + i] = (cl_uint)map[g];
    }
  for (i = 8 * n; i < 8 * n8; i++)
    conn[i] = 0;
  err = clEnqueueUnmapMemObject(queue, bh, conn, 0, NULL, NULL);
  conn = NULL;
  if (map)
    nx = nused;
  if (err != CL_SUCCESS)
    goto cl_fail;
  if (direct) {
    bx = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, 3 * (nx ? nx : 1) * rs, (void *)nodes, &err);
  } else {
    bx = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, 3 * (nx ? nx : 1) * rs, NULL, &err);
    if (err == CL_SUCCESS)
      xyz = clEnqueueMapBuffer(queue, bx, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, 3 * (nx ? nx : 1) * rs, 0,
                               NULL, NULL, &err);
    if (err != CL_SUCCESS)
      goto cl_fail;
    for (i = 0; i < nx; i++) {
      const double *p = nodes + 3 * (map ? used[i] : i);
      int c;
      for (c = 0; c < 3; c++) {
        if (rs == sizeof(cl_double))
          ((cl_double *)xyz)[3 * i + c] = p[c];
        else
          ((cl_float *)xyz)[3 * i + c] = (cl_float)p[c];
      }
    }
    err = clEnqueueUnmapMemObject(queue, bx, xyz, 0, NULL, NULL);
    xyz = NULL;
  }
  if (err == CL_SUCCESS)
    bf = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, n8 * rs, NULL, &err);
  if (err == CL_SUCCESS)
    bs = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, n8 * rs, NULL, &err);
  if (err != CL_SUCCESS)
    goto cl_fail;
  err = clSetKernelArg(q->kern, 0, sizeof nblk, &nblk);
  err |= clSetKernelArg(q->kern, 1, sizeof bx, &bx);
  err |= clSetKernelArg(q->kern, 2, sizeof bh, &bh);
  err |= clSetKernelArg(q->kern, 3, sizeof bf, &bf);
  err |= clSetKernelArg(q->kern, 4, sizeof bs, &bs);
  if (err != CL_SUCCESS) {
    st = SLS_ERR_OPENCL;
    goto cleanup;
  }
  gsize = ((size_t)nblk + 63) / 64 * 64; /* a multiple of 16 (and of common work-group sizes) */
  {
    /* explicit: PoCL would otherwise run up to 4096 work-items (32768
     * hexes) as one work-group on one core */
    size_t lsize = sls_cl_local_size(q->kern, sls_opencl_device(q->cl), 64);
    err = clEnqueueNDRangeKernel(queue, q->kern, 1, NULL, &gsize, &lsize, 0, NULL, NULL);
  }
  if (err == CL_SUCCESS)
    fr = clEnqueueMapBuffer(queue, bf, CL_TRUE, CL_MAP_READ, 0, n * rs, 0, NULL, NULL, &err);
  if (err == CL_SUCCESS)
    sr = clEnqueueMapBuffer(queue, bs, CL_TRUE, CL_MAP_READ, 0, n * rs, 0, NULL, NULL, &err);
  if (err != CL_SUCCESS) {
    sls_io_logf(q->log, q->log_user, SLS_LOG_ERROR, "quality kernel failed (OpenCL error %d)", (int)err);
    st = SLS_ERR_OPENCL;
    goto cleanup;
  }
  for (e = 0; e < n; e++) {
    double fv, sv;
    if (rs == sizeof(cl_double)) {
      fv = ((cl_double *)fr)[e];
      sv = ((cl_double *)sr)[e];
    } else {
      fv = ((cl_float *)fr)[e];
      sv = ((cl_float *)sr)[e];
    }
    if (f_shape)
      f_shape[h0 + e] = fv;
    if (shape)
      shape[h0 + e] = sv;
  }
  goto cleanup;
cl_fail:
  st = (err == CL_MEM_OBJECT_ALLOCATION_FAILURE || err == CL_OUT_OF_RESOURCES ||
        err == CL_OUT_OF_HOST_MEMORY) ? SLS_ERR_DEVICE_MEMORY : SLS_ERR_OPENCL;
cleanup:
  if (used && map)
    for (i = 0; i < nused; i++)
      map[used[i]] = SIZE_MAX;
  if (conn)
    clEnqueueUnmapMemObject(queue, bh, conn, 0, NULL, NULL);
  if (xyz)
    clEnqueueUnmapMemObject(queue, bx, xyz, 0, NULL, NULL);
  if (fr)
    clEnqueueUnmapMemObject(queue, bf, fr, 0, NULL, NULL);
  if (sr)
    clEnqueueUnmapMemObject(queue, bs, sr, 0, NULL, NULL);
  if (conn || xyz || fr || sr)
    clFinish(queue);
  if (bx)
    clReleaseMemObject(bx);
  if (bh)
    clReleaseMemObject(bh);
  if (bf)
    clReleaseMemObject(bf);
  if (bs)
    clReleaseMemObject(bs);
  free(used);
  return st;
}

sls_status_t sls_quality_cl_run(sls_quality_cl_t *q, const double *nodes, size_t nnodes,
                                const size_t *hex, size_t nhex, double *f_shape, double *shape)
{
  sls_status_t st = SLS_OK;
  size_t *map = NULL, i, chunk, h0;
  if (!q || (nhex && (!nodes || !hex)))
    return SLS_ERR_INVALID_ARGUMENT;
  if (nhex == 0)
    return SLS_OK;
  for (i = 0; i < 8 * nhex; i++)
    if (hex[i] >= nnodes)
      return SLS_ERR_INVALID_ARGUMENT;
  /* everything in one launch when the node array, the connectivity and the
   * outputs each fit one device allocation */
  if (nnodes <= UINT32_MAX && nhex <= UINT32_MAX && 3 * nnodes * q->real_size <= q->max_alloc &&
      8 * nhex * sizeof(cl_uint) <= q->max_alloc &&
      3 * nnodes * q->real_size + nhex * (8 * sizeof(cl_uint) + 2 * q->real_size) <= q->budget)
    return run_chunk(q, nodes, nnodes, hex, 0, nhex, f_shape, shape, NULL);
  map = malloc(nnodes * sizeof *map);
  if (!map)
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < nnodes; i++)
    map[i] = SIZE_MAX;
  /* per hex at most 8 nodes x 3 reals, 8 indices and 2 results; the
   * largest single buffer is the node array */
  chunk = q->budget / (26 * q->real_size + 8 * sizeof(cl_uint));
  if (chunk > q->max_alloc / (24 * q->real_size))
    chunk = q->max_alloc / (24 * q->real_size);
  if (chunk > (size_t)1 << 22)
    chunk = (size_t)1 << 22;
  if (chunk < 1)
    chunk = 1;
  for (h0 = 0; h0 < nhex && st == SLS_OK; h0 += chunk) {
    size_t h1 = nhex - h0 < chunk ? nhex : h0 + chunk;
    st = run_chunk(q, nodes, nnodes, hex, h0, h1, f_shape, shape, map);
  }
  free(map);
  return st;
}
