/* The quality launcher (kernels/quality.cl): f_shape and Verdict's shape
 * per hex, in one launch when everything fits the device memory budget,
 * else in chunks of hexes that carry only the nodes they use.  Per chunk:
 * the connectivity and the nodes are written through mappings of
 * runtime-allocated buffers (on a CPU device that is the memory the kernel
 * uses, with no staging copy; for 1 M hexes those copies and their page
 * faults cost more than the kernel), one launch, the results read through
 * mappings. */
#include <sweepls/quality_cl.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "opencl_layer.h"

struct sls_quality_cl {
  sls_opencl_t *cl;
  const sls_cl_program_t *prog; /* from the backend's cache */
  sls_precision_t precision;
  size_t real_size;
  size_t max_alloc; /* per buffer */
  size_t budget;    /* per launch, all buffers */
  sls_log_fn log;
  void *log_user;
};

sls_status_t sls_quality_cl_new(sls_opencl_t *cl, sls_precision_t precision, sls_log_fn log, void *log_user,
                                sls_quality_cl_t **out)
{
  sls_quality_cl_t *q;
  sls_cl_log_scope_t scope;
  sls_status_t st;
  if (!cl || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!(q = calloc(1, sizeof *q)))
    return SLS_ERR_NO_MEMORY;
  q->cl = cl;
  q->log = log;
  q->log_user = log_user;
  sls_cl_log_enter(cl, log, log_user, &scope);
  q->precision = cl->has_fp64 ? precision : SLS_PRECISION_FLOAT;
  if (q->precision != precision) /* info only: the projector has said it once as a warning */
    sls_cl_logf(cl, SLS_LOG_INFO, "quality: device has no cl_khr_fp64, computing in float");
  q->real_size = q->precision == SLS_PRECISION_DOUBLE ? sizeof(cl_double) : sizeof(cl_float);
  q->budget = sls_cl_memory_budget(cl, NULL, &q->max_alloc);
  if (q->budget == 0 || q->max_alloc == 0)
    q->budget = q->max_alloc = 64u << 20;
  st = sls_cl_program(cl, SLS_CL_PROG_QUALITY, q->precision == SLS_PRECISION_DOUBLE ? SLS_CL_DOUBLE : SLS_CL_FLOAT,
                      &q->prog);
  sls_cl_log_leave(cl, &scope);
  if (st != SLS_OK) {
    free(q);
    return st;
  }
  *out = q;
  return SLS_OK;
}

void sls_quality_cl_destroy(sls_quality_cl_t *q) { free(q); }

sls_precision_t sls_quality_cl_precision(const sls_quality_cl_t *q) { return q->precision; }

/* The buffers of one chunk of hexes [h0, h1). */
typedef struct qchunk {
  size_t h0, h1, n8; /* n8: hexes padded to blocks of 8 */
  size_t nx;         /* nodes in the chunk's node buffer */
  cl_mem xyz, hex, fshape, shape;
} qchunk_t;

/* A buffer the runtime allocates, mapped for writing. */
static sls_status_t map_new(sls_opencl_t *cl, size_t bytes, cl_mem *buf, void **host, const char *what)
{
  cl_int err = CL_SUCCESS;
  sls_status_t st = sls_cl_buffer(cl, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, bytes, NULL, buf, what);
  if (st != SLS_OK)
    return st;
  *host = clEnqueueMapBuffer(cl->queue, *buf, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, bytes < 8 ? 8 : bytes, 0,
                             NULL, NULL, &err);
  return sls_cl_check(cl, *host ? err : CL_MAP_FAILURE, what);
}

static sls_status_t unmap(sls_opencl_t *cl, cl_mem buf, void *host, const char *what)
{
  return sls_cl_check(cl, clEnqueueUnmapMemObject(cl->queue, buf, host, 0, NULL, NULL), what);
}

/* The connectivity of the chunk, padded with hexes of node 0 (their
 * results are dropped).  map == NULL: the whole node array goes as it is;
 * else nodes are renumbered to the ones the chunk uses (used[] lists them,
 * map[] is their new number, SIZE_MAX elsewhere), so a chunk's node buffer
 * is bounded by 8 nodes per hex. */
static sls_status_t upload_hexes(sls_opencl_t *cl, const size_t *hex, size_t *map, size_t *used, qchunk_t *c)
{
  const size_t n = c->h1 - c->h0;
  cl_uint *conn = NULL;
  size_t e, i;
  sls_status_t st = map_new(cl, 8 * c->n8 * sizeof *conn, &c->hex, (void **)&conn, "hex connectivity");
  if (st != SLS_OK)
    return st;
  for (e = 0; e < n; e++)
    for (i = 0; i < 8; i++) {
      size_t g = hex[8 * (c->h0 + e) + i];
      if (map && map[g] == SIZE_MAX) {
        map[g] = c->nx;
        used[c->nx++] = g;
      }
      conn[8 * e + i] = (cl_uint)(map ? map[g] : g);
    }
  for (i = 8 * n; i < 8 * c->n8; i++)
    conn[i] = 0;
  return unmap(cl, c->hex, conn, "hex connectivity");
}

/* The nodes: in double and without renumbering straight from the caller's
 * array (CL_MEM_USE_HOST_PTR), else converted into a mapped buffer. */
static sls_status_t upload_nodes(sls_quality_cl_t *q, const double *nodes, const size_t *used, qchunk_t *c)
{
  sls_opencl_t *cl = q->cl;
  const size_t rs = q->real_size, bytes = 3 * (c->nx ? c->nx : 1) * rs;
  void *xyz = NULL;
  size_t i;
  int a;
  sls_status_t st;
  if (!used && rs == sizeof(cl_double))
    return sls_cl_buffer(cl, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes, nodes, &c->xyz, "hex nodes");
  if ((st = map_new(cl, bytes, &c->xyz, &xyz, "hex nodes")) != SLS_OK)
    return st;
  for (i = 0; i < c->nx; i++) {
    const double *p = nodes + 3 * (used ? used[i] : i);
    for (a = 0; a < 3; a++) {
      if (rs == sizeof(cl_double))
        ((cl_double *)xyz)[3 * i + a] = p[a];
      else
        ((cl_float *)xyz)[3 * i + a] = (cl_float)p[a];
    }
  }
  return unmap(cl, c->xyz, xyz, "hex nodes");
}

static sls_status_t launch(sls_quality_cl_t *q, qchunk_t *c)
{
  sls_opencl_t *cl = q->cl;
  cl_kernel k = q->prog->k[SLS_CLK_HEX_QUALITY];
  const cl_uint nblk = (cl_uint)(c->n8 / 8);
  sls_status_t st;
  if ((st = sls_cl_buffer(cl, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, c->n8 * q->real_size, NULL, &c->fshape,
                          "f_shape")) != SLS_OK ||
      (st = sls_cl_buffer(cl, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, c->n8 * q->real_size, NULL, &c->shape,
                          "shape")) != SLS_OK)
    return st;
  {
    const sls_cl_arg_t args[] = {SLS_CL_ARG(nblk), SLS_CL_ARG(c->xyz), SLS_CL_ARG(c->hex), SLS_CL_ARG(c->fshape),
                                 SLS_CL_ARG(c->shape)};
    if ((st = sls_cl_set_args(cl, k, args, sizeof args / sizeof args[0], "sls_hex_quality")) != SLS_OK)
      return st;
  }
  /* an explicit work-group size: PoCL would otherwise run up to 4096
   * work-items (32768 hexes) as one work-group on one core; the global
   * size is a multiple of 64 */
  return sls_cl_launch(cl, k, sls_cl_round_up(nblk, 64), sls_cl_local_size(k, cl->dev, 64), 0, NULL, NULL,
                       "sls_hex_quality");
}

/* One result array of the chunk through a mapping into out (when not
 * NULL). */
static sls_status_t download(sls_quality_cl_t *q, cl_mem buf, const qchunk_t *c, double *out)
{
  sls_opencl_t *cl = q->cl;
  const size_t n = c->h1 - c->h0;
  cl_int err = CL_SUCCESS;
  sls_status_t st;
  void *h;
  size_t e;
  if (!out)
    return SLS_OK;
  h = clEnqueueMapBuffer(cl->queue, buf, CL_TRUE, CL_MAP_READ, 0, n * q->real_size, 0, NULL, NULL, &err);
  if ((st = sls_cl_check(cl, h ? err : CL_MAP_FAILURE, "reading the qualities")) != SLS_OK)
    return st;
  for (e = 0; e < n; e++)
    out[c->h0 + e] = q->real_size == sizeof(cl_double) ? ((const cl_double *)h)[e] : ((const cl_float *)h)[e];
  return unmap(q->cl, buf, h, "reading the qualities");
}

static sls_status_t run_chunk(sls_quality_cl_t *q, const double *nodes, size_t nnodes, const size_t *hex, size_t h0,
                              size_t h1, double *f_shape, double *shape, size_t *map)
{
  qchunk_t c;
  size_t *used = NULL, i;
  sls_status_t st;
  memset(&c, 0, sizeof c);
  c.h0 = h0;
  c.h1 = h1;
  c.n8 = sls_cl_round_up(h1 - h0, 8);
  c.nx = map ? 0 : nnodes;
  if (map && !(used = malloc(8 * (h1 - h0) * sizeof *used)))
    return SLS_ERR_NO_MEMORY;
  if ((st = upload_hexes(q->cl, hex, map, used, &c)) != SLS_OK || (st = upload_nodes(q, nodes, used, &c)) != SLS_OK ||
      (st = launch(q, &c)) != SLS_OK || (st = download(q, c.fshape, &c, f_shape)) != SLS_OK ||
      (st = download(q, c.shape, &c, shape)) != SLS_OK)
    goto release_buffers;
  st = sls_cl_check(q->cl, clFinish(q->cl->queue), "clFinish");
release_buffers:
  if (st != SLS_OK)
    clFinish(q->cl->queue); /* nothing may still use the caller's nodes */
  if (map)                  /* the renumbering is local to the chunk */
    for (i = 0; i < c.nx; i++)
      map[used[i]] = SIZE_MAX;
  sls_cl_release(&c.xyz);
  sls_cl_release(&c.hex);
  sls_cl_release(&c.fshape);
  sls_cl_release(&c.shape);
  free(used);
  return st;
}

/* Hexes per chunk when the whole mesh does not fit one launch: per hex at
 * most 8 nodes x 3 reals, 8 indices and 2 results; the largest single
 * buffer is the node array. */
static size_t chunk_hexes(const sls_quality_cl_t *q)
{
  size_t chunk = q->budget / (26 * q->real_size + 8 * sizeof(cl_uint));
  if (chunk > q->max_alloc / (24 * q->real_size))
    chunk = q->max_alloc / (24 * q->real_size);
  if (chunk > (size_t)1 << 22)
    chunk = (size_t)1 << 22;
  return chunk < 1 ? 1 : chunk;
}

sls_status_t sls_quality_cl_run(sls_quality_cl_t *q, const double *nodes, size_t nnodes, const size_t *hex, size_t nhex,
                                double *f_shape, double *shape)
{
  sls_cl_log_scope_t scope;
  sls_status_t st = SLS_OK;
  size_t *map = NULL, i, chunk, h0;
  if (!q || (nhex && (!nodes || !hex)))
    return SLS_ERR_INVALID_ARGUMENT;
  if (nhex == 0)
    return SLS_OK;
  for (i = 0; i < 8 * nhex; i++)
    if (hex[i] >= nnodes)
      return SLS_ERR_INVALID_ARGUMENT;
  sls_cl_log_enter(q->cl, q->log, q->log_user, &scope);
  /* everything in one launch when the node array, the connectivity and the
   * outputs each fit one device allocation */
  if (nnodes <= UINT32_MAX && nhex <= UINT32_MAX && 3 * nnodes * q->real_size <= q->max_alloc &&
      8 * nhex * sizeof(cl_uint) <= q->max_alloc &&
      3 * nnodes * q->real_size + nhex * (8 * sizeof(cl_uint) + 2 * q->real_size) <= q->budget) {
    st = run_chunk(q, nodes, nnodes, hex, 0, nhex, f_shape, shape, NULL);
    goto leave;
  }
  if (!(map = malloc(nnodes * sizeof *map))) {
    st = SLS_ERR_NO_MEMORY;
    goto leave;
  }
  for (i = 0; i < nnodes; i++)
    map[i] = SIZE_MAX;
  chunk = chunk_hexes(q);
  for (h0 = 0; h0 < nhex && st == SLS_OK; h0 += chunk)
    st = run_chunk(q, nodes, nnodes, hex, h0, nhex - h0 < chunk ? nhex : h0 + chunk, f_shape, shape, map);
  free(map);
leave:
  sls_cl_log_leave(q->cl, &scope);
  return st;
}
