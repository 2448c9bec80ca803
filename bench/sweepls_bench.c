/* sweepls-bench: throughput of the projector stages and of whole sweeps,
 * against the memcpy bandwidth, the reference backend and the peers (gmsh,
 * numpy).  See bench/README.md for what each stage measures.
 *
 * Every figure is the median of --reps (>= 5 by default) timed repetitions
 * after one warm-up, with min and max, all inside this one process run. */
#define _POSIX_C_SOURCE 200809L

#include <sweepls/gen.h>
#include <sweepls/mesh_io.h>
#include <sweepls/msh.h>
#include <sweepls/opencl.h>
#include <sweepls/sweep.h>
#include <sweepls/sweepls.h>
#include <sweepls/volume.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "bench_scalar.h"
#include "opencl_stage.h"
#include "reference_internal.h"
#include "sls_testgen.h"
#include "sweep_internal.h"

#ifndef SWEEPLS_CLI_PATH
#define SWEEPLS_CLI_PATH "sweepls"
#endif
#ifndef SWEEPLS_PEERS_DIR
#define SWEEPLS_PEERS_DIR "bench/peers"
#endif

/* ------------------------------------------------------------------ */
/* configuration                                                       */

typedef struct cfg {
  const char *size;
  size_t P, m, q;          /* moments / solve / apply / layer */
  size_t nsvd;             /* svd3 and numpy_svd matrices */
  int bulk_count;          /* correction and sweep: bulk volumes */
  int rot_res, rot_layers; /* gmsh_extrude and sweep_rotated */
  int reps;
  int peers;
  int device; /* -1: first GPU, else the first device */
  const char *json;
  const char *cli;
  const char *peers_dir;
  const char *tmpdir;
  const char *only; /* comma-separated groups, NULL: all */
} cfg_t;

/* --only groups: svd3 (svd3, numpy_svd), projector (moments, solve, apply,
 * layer, and the transfers), transfers (devcopy, h2d, d2h), sweep
 * (correction, sweep, sweep_write), peers (gmsh_extrude, sweep_rotated), model (model,
 * model_read, gmsh_read: the rotated volume as a gmsh boundary mesh). */
static int want(const cfg_t *c, const char *group)
{
  const char *p = c->only;
  size_t n = strlen(group);
  if (!p)
    return 1;
  while (*p) {
    if (!strncmp(p, group, n) && (p[n] == ',' || p[n] == '\0'))
      return 1;
    p = strchr(p, ',');
    if (!p)
      break;
    p++;
  }
  return 0;
}

static int set_size(cfg_t *c, const char *s)
{
  c->size = s;
  if (!strcmp(s, "tiny")) { /* ctest smoke size */
    c->P = 64;
    c->m = 16;
    c->q = 32;
    c->nsvd = 4096;
    c->bulk_count = 1;
    c->rot_res = 8;
    c->rot_layers = 8;
  } else if (!strcmp(s, "small")) {
    c->P = 2000;
    c->m = 128;
    c->q = 256;
    c->nsvd = 1 << 18;
    c->bulk_count = 10;
    c->rot_res = 50;
    c->rot_layers = 50;
  } else if (!strcmp(s, "medium")) {
    c->P = 20000;
    c->m = 256;
    c->q = 1024;
    c->nsvd = 1 << 20;
    c->bulk_count = 100;
    c->rot_res = 100;
    c->rot_layers = 100;
  } else if (!strcmp(s, "large")) {
    c->P = 50000;
    c->m = 256;
    c->q = 2048;
    c->nsvd = 1 << 22;
    c->bulk_count = 300;
    c->rot_res = 100;
    c->rot_layers = 100;
  } else
    return -1;
  return 0;
}

/* ------------------------------------------------------------------ */
/* results                                                             */

typedef struct row {
  char stage[32], backend[16], precision[8];
  double med, min, max;
  double items;
  double bytes; /* bytes moved per repetition; < 0: not given */
  int bw_bound; /* compared with memcpy */
  char unit[16];
} row_t;

static row_t rows[128];
static int nrows;
static double memcpy_gbps;
static double layer_in_bytes; /* of layer_bytes: what goes to the device */

static double now_s(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static void add_row(const char *stage, const char *backend, const char *prec, double *t, int n, double items,
                    double bytes, int bw_bound, const char *unit)
{
  row_t *r;
  if (nrows >= (int)(sizeof rows / sizeof rows[0]) || n <= 0)
    return;
  r = &rows[nrows++];
  memset(r, 0, sizeof *r);
  snprintf(r->stage, sizeof r->stage, "%s", stage);
  snprintf(r->backend, sizeof r->backend, "%s", backend);
  snprintf(r->precision, sizeof r->precision, "%s", prec);
  snprintf(r->unit, sizeof r->unit, "%s", unit);
  qsort(t, (size_t)n, sizeof *t, cmp_d);
  r->min = t[0];
  r->max = t[n - 1];
  r->med = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
  r->items = items;
  r->bytes = bytes;
  r->bw_bound = bw_bound;
  fprintf(stderr, "  %-14s %-9s %-6s median %.4g s (min %.4g, max %.4g)\n", stage, backend, prec, r->med, r->min,
          r->max);
}

static void note(const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  fputs("sweepls-bench: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

static void log_cb(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  if (level >= SLS_LOG_WARNING)
    note("%s", msg);
}

/* Time fn(ctx) reps times after one warm-up; t gets the wall times, or the
 * device times when fn returns them (> 0) through *dev. */
typedef int (*timed_fn)(void *ctx, double *dev);

static int time_it(const cfg_t *c, timed_fn fn, void *ctx, double *t)
{
  int i;
  double dev = -1;
  if (fn(ctx, &dev))
    return -1;
  for (i = 0; i < c->reps; i++) {
    double t0, t1;
    dev = -1;
    t0 = now_s();
    if (fn(ctx, &dev))
      return -1;
    t1 = now_s();
    t[i] = dev > 0 ? dev : t1 - t0;
  }
  return 0;
}

/* ------------------------------------------------------------------ */
/* OpenCL set-up: our own context and a profiling queue                 */

static sls_opencl_t *open_device(int want, char *platform, size_t plen)
{
  cl_uint np = 0, p, nd, d;
  cl_platform_id plats[16];
  cl_device_id pick = NULL, first = NULL;
  cl_platform_id pick_p = NULL, first_p = NULL;
  cl_context ctx = NULL;
  cl_command_queue q = NULL;
  cl_int err;
  sls_opencl_t *cl = NULL;
  int idx = 0;
  cl_context_properties props[3];
  if (clGetPlatformIDs(16, plats, &np) != CL_SUCCESS || np == 0)
    return NULL;
  if (np > 16)
    np = 16;
  for (p = 0; p < np && !pick; p++) {
    cl_device_id devs[16];
    if (clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, 16, devs, &nd) != CL_SUCCESS)
      continue;
    if (nd > 16)
      nd = 16;
    for (d = 0; d < nd && !pick; d++, idx++) {
      cl_device_type ty = 0;
      if (!first) {
        first = devs[d];
        first_p = plats[p];
      }
      clGetDeviceInfo(devs[d], CL_DEVICE_TYPE, sizeof ty, &ty, NULL);
      if ((want >= 0 && idx == want) || (want < 0 && (ty & CL_DEVICE_TYPE_GPU))) {
        pick = devs[d];
        pick_p = plats[p];
      }
    }
  }
  if (!pick) {
    if (want >= 0 || !first)
      return NULL;
    pick = first;
    pick_p = first_p;
  }
  clGetPlatformInfo(pick_p, CL_PLATFORM_VERSION, plen - 1, platform, NULL);
  props[0] = CL_CONTEXT_PLATFORM;
  props[1] = (cl_context_properties)pick_p;
  props[2] = 0;
  ctx = clCreateContext(props, 1, &pick, NULL, NULL, &err);
  if (!ctx)
    return NULL;
  q = clCreateCommandQueue(ctx, pick, CL_QUEUE_PROFILING_ENABLE, &err);
  if (q)
    sls_opencl_new(ctx, pick, q, log_cb, NULL, &cl);
  if (q)
    clReleaseCommandQueue(q);
  clReleaseContext(ctx);
  return cl;
}

static const char *prec_name(int dbl) { return dbl ? "double" : "float"; }

/* ------------------------------------------------------------------ */
/* memcpy                                                              */

typedef struct memcpy_ctx {
  char *src, *dst;
  size_t n;
} memcpy_ctx_t;

static int run_memcpy(void *ctx, double *dev)
{
  memcpy_ctx_t *m = ctx;
  (void)dev;
  memcpy(m->dst, m->src, m->n);
  return 0;
}

static void bench_memcpy(const cfg_t *c, size_t bytes, double *t)
{
  memcpy_ctx_t m;
  m.n = bytes;
  m.src = malloc(bytes);
  m.dst = malloc(bytes);
  if (!m.src || !m.dst) {
    note("memcpy: cannot allocate 2 x %zu bytes", bytes);
    free(m.src);
    free(m.dst);
    return;
  }
  memset(m.src, 1, bytes);
  memset(m.dst, 2, bytes);
  if (time_it(c, run_memcpy, &m, t) == 0) {
    /* bytes moved = read + written, like every stage's figure */
    add_row("memcpy", "host", "-", t, c->reps, (double)bytes, 2.0 * (double)bytes, 0, "B");
    memcpy_gbps = 2.0 * (double)bytes / rows[nrows - 1].med * 1e-9;
  }
  free(m.src);
  free(m.dst);
}

/* ------------------------------------------------------------------ */
/* device bandwidths: a copy kernel, host to device, device to host     */

typedef struct xfer_ctx {
  sls_opencl_t *cl;
  cl_kernel k;
  cl_mem a, b, pin;
  void *host; /* the pinned buffer, mapped */
  size_t bytes;
  int which; /* 0 copy kernel, 1 host to device, 2 device to host */
} xfer_ctx_t;

static int run_xfer(void *ctx, double *dev)
{
  xfer_ctx_t *x = ctx;
  cl_command_queue q = sls_opencl_queue(x->cl);
  cl_event ev = NULL;
  cl_ulong t0 = 0, t1 = 0;
  cl_int err;
  size_t g = x->bytes / 64;
  if (x->which == 0)
    err = clEnqueueNDRangeKernel(q, x->k, 1, NULL, &g, NULL, 0, NULL, &ev);
  else if (x->which == 1)
    err = clEnqueueWriteBuffer(q, x->a, CL_FALSE, 0, x->bytes, x->host, 0, NULL, &ev);
  else
    err = clEnqueueReadBuffer(q, x->b, CL_FALSE, 0, x->bytes, x->host, 0, NULL, &ev);
  if (err != CL_SUCCESS || clWaitForEvents(1, &ev) != CL_SUCCESS)
    return 1;
  if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, NULL) == CL_SUCCESS &&
      clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, NULL) == CL_SUCCESS && t1 > t0)
    *dev = 1e-9 * (double)(t1 - t0);
  clReleaseEvent(ev);
  return 0;
}

/* devcopy: a kernel copying a buffer of the layer's input size on the
 * device (the device's own copy bandwidth, read + written); h2d / d2h:
 * the same bytes from / to pinned host memory (what a layer's transfers
 * can reach).  On a CPU device all three are memory copies. */
static void bench_transfers(const cfg_t *c, sls_opencl_t *cl, double *t)
{
  static const char *src = "__kernel void sls_bench_copy(__global const float16 *a, __global float16 *b)"
                           "{ const size_t i = get_global_id(0); b[i] = a[i]; }";
  xfer_ctx_t x;
  cl_context ctx = sls_opencl_context(cl);
  cl_device_id dev = sls_opencl_device(cl);
  cl_program prog = NULL;
  cl_int err;
  memset(&x, 0, sizeof x);
  x.cl = cl;
  x.bytes = (6 * c->P * c->m + 3 * c->P * c->q) * sizeof(double) / 64 * 64;
  prog = clCreateProgramWithSource(ctx, 1, &src, NULL, &err);
  if (!prog || clBuildProgram(prog, 1, &dev, "", NULL, NULL) != CL_SUCCESS ||
      !(x.k = clCreateKernel(prog, "sls_bench_copy", &err)))
    goto cleanup;
  x.a = clCreateBuffer(ctx, CL_MEM_READ_WRITE, x.bytes, NULL, &err);
  x.b = clCreateBuffer(ctx, CL_MEM_READ_WRITE, x.bytes, NULL, &err);
  x.pin = clCreateBuffer(ctx, CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR, x.bytes, NULL, &err);
  if (!x.a || !x.b || !x.pin)
    goto cleanup;
  x.host = clEnqueueMapBuffer(sls_opencl_queue(cl), x.pin, CL_TRUE, CL_MAP_READ | CL_MAP_WRITE, 0, x.bytes, 0, NULL,
                              NULL, &err);
  if (!x.host || clSetKernelArg(x.k, 0, sizeof x.a, &x.a) != CL_SUCCESS ||
      clSetKernelArg(x.k, 1, sizeof x.b, &x.b) != CL_SUCCESS)
    goto cleanup;
  memset(x.host, 1, x.bytes);
  for (x.which = 0; x.which < 3; x.which++) {
    static const char *const names[] = {"devcopy", "h2d", "d2h"};
    if (time_it(c, run_xfer, &x, t) == 0)
      add_row(names[x.which], "opencl", "-", t, c->reps, (double)x.bytes, (x.which ? 1.0 : 2.0) * (double)x.bytes, 0,
              "B");
    else
      note("%s did not run", names[x.which]);
  }
cleanup:
  if (!x.k)
    note("devcopy: the copy kernel did not build");
  if (x.host)
    clEnqueueUnmapMemObject(sls_opencl_queue(cl), x.pin, x.host, 0, NULL, NULL);
  clFinish(sls_opencl_queue(cl));
  if (x.pin)
    clReleaseMemObject(x.pin);
  if (x.a)
    clReleaseMemObject(x.a);
  if (x.b)
    clReleaseMemObject(x.b);
  if (x.k)
    clReleaseKernel(x.k);
  if (prog)
    clReleaseProgram(prog);
}

/* ------------------------------------------------------------------ */
/* svd3                                                                */

typedef struct svd_ctx {
  size_t n;
  const double *a; /* row-major, 9 per matrix */
  double *s;       /* 3 per matrix */
  sls_opencl_t *cl;
} svd_ctx_t;

static int run_svd_ref(void *ctx, double *dev)
{
  svd_ctx_t *s = ctx;
  size_t i;
  double U[9], V[9];
  (void)dev;
  for (i = 0; i < s->n; i++)
    sls_reference_svd3(s->a + 9 * i, 1e-6, U, s->s + 3 * i, V);
  return 0;
}

static int run_svd_cl(void *ctx, double *dev)
{
  svd_ctx_t *s = ctx;
  return sls_opencl_svd3_run(s->cl, dev) != SLS_OK;
}

/* Runs `cmd`, whose last stdout line is the numpy peer's JSON
 * {"times":[...]}; returns the number of times read. */
static int read_peer_times(const char *cmd, double *t, int cap)
{
  FILE *f = popen(cmd, "r");
  char line[8192], last[8192] = "";
  int n = 0;
  char *p;
  if (!f)
    return 0;
  while (fgets(line, sizeof line, f))
    if (strstr(line, "\"times\""))
      snprintf(last, sizeof last, "%s", line);
  if (pclose(f) != 0)
    return 0;
  p = strchr(last, '[');
  while (p && n < cap) {
    char *end;
    double v;
    p++;
    v = strtod(p, &end);
    if (end == p)
      break;
    t[n++] = v;
    p = strchr(end, ',');
  }
  return n;
}

static int have_exec(const char *path) { return access(path, X_OK) == 0; }

static void bench_svd3(const cfg_t *c, sls_opencl_t *cl, double *t)
{
  svd_ctx_t s;
  sls_testgen_rng_t rng;
  double *a = NULL, *plane = NULL, *sref = NULL, *scl = NULL;
  size_t n = c->nsvd, i, k;
  double bytes_per = 9 + 3 + 18; /* reals read and written per SVD */
  int dbl;
  memset(&s, 0, sizeof s);
  a = malloc(9 * n * sizeof *a);
  plane = malloc(9 * n * sizeof *plane);
  sref = malloc(3 * n * sizeof *sref);
  scl = malloc(3 * n * sizeof *scl);
  if (!a || !plane || !sref || !scl) {
    note("svd3: out of memory");
    goto cleanup;
  }
  sls_testgen_seed(&rng, 12345);
  for (i = 0; i < 9 * n; i++)
    a[i] = 2.0 * sls_testgen_uniform01(&rng) - 1.0;
  for (i = 0; i < n; i++)
    for (k = 0; k < 9; k++)
      plane[k * n + i] = a[9 * i + k];
  s.n = n;
  s.a = a;
  s.s = sref;
  if (time_it(c, run_svd_ref, &s, t) == 0)
    add_row("svd3", "reference", "double", t, c->reps, (double)n, bytes_per * 8 * (double)n, 0, "SVD");
  for (dbl = 1; cl && dbl >= 0; dbl--) {
    if (sls_opencl_svd3_upload(cl, dbl ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT, n, plane) != SLS_OK) {
      note("svd3: opencl upload failed");
      continue;
    }
    s.cl = cl;
    if (time_it(c, run_svd_cl, &s, t) == 0) {
      double worst = 0, sv[3];
      add_row("svd3", "opencl", prec_name(dbl), t, c->reps, (double)n, bytes_per * (dbl ? 8 : 4) * (double)n, 0, "SVD");
      /* sanity: singular values against the reference, relative to s0 */
      if (sls_opencl_svd3_read(cl, scl, NULL, NULL) == SLS_OK) {
        for (i = 0; i < n; i++)
          for (k = 0; k < 3; k++) {
            double d;
            sv[k] = scl[k * n + i];
            d = fabs(sv[k] - sref[3 * i + k]) / sref[3 * i];
            if (!(d <= worst))
              worst = d;
          }
        note("svd3 %s: largest |s_k - s_k(reference)| / s_0 = %.3g", prec_name(dbl), worst);
      }
    }
  }
  /* numpy peer on the same matrices */
  if (c->peers && have_exec("/usr/bin/python3")) {
    char path[1024], cmd[4096];
    FILE *f;
    snprintf(path, sizeof path, "%s/sweepls-bench-svd-%ld.bin", c->tmpdir, (long)getpid());
    f = fopen(path, "wb");
    if (f && fwrite(a, sizeof *a, 9 * n, f) == 9 * n && fclose(f) == 0) {
      for (dbl = 1; dbl >= 0; dbl--) {
        int got;
        /* OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE may be set on this machine
         * for other programs; numpy gets its own defaults */
        snprintf(cmd, sizeof cmd,
                 "env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 %s/numpy_svd.py "
                 "%s %zu %d %s",
                 c->peers_dir, path, n, c->reps, prec_name(dbl));
        got = read_peer_times(cmd, t, c->reps);
        if (got == c->reps)
          add_row("numpy_svd", "numpy", prec_name(dbl), t, got, (double)n, bytes_per * (dbl ? 8 : 4) * (double)n, 0,
                  "SVD");
        else
          note("numpy_svd: the numpy peer did not run (%s)", cmd);
      }
    } else {
      if (f)
        fclose(f);
      note("numpy_svd: cannot write %s", path);
    }
    remove(path);
  }
cleanup:
  free(a);
  free(plane);
  free(sref);
  free(scl);
}

/* ------------------------------------------------------------------ */
/* moments, solve, apply, layer                                         */

typedef struct proj_ctx {
  sls_batch_view_t v;
  sls_options_t opt;
  sls_opencl_t *cl;
  sls_cl_stage_t stage;
  /* scalar: float copies (shifted like the device's), moments, maps */
  float *xf, *yf, *zf, *momf, *mapf, *outf;
  double *momd, *mapd, *outd;
  int *status, *zbad;
  int which; /* 0 moments, 1 solve, 2 apply */
  int dbl;
  sls_result_t *res;
  double *mapped;
} proj_ctx_t;

static int run_stage_cl(void *ctx, double *dev)
{
  proj_ctx_t *p = ctx;
  return sls_opencl_stage_run(p->cl, p->stage, dev) != SLS_OK;
}

static int run_stage_scalar(void *ctx, double *dev)
{
  proj_ctx_t *p = ctx;
  const sls_batch_view_t *b = &p->v;
  (void)dev;
  if (p->which == 0) {
    if (p->dbl)
      sls_bench_moments_d(b->nproblems, b->loop_ptr, b->pair_ptr, b->x, b->y, p->momd, p->status);
    else
      sls_bench_moments_f(b->nproblems, b->loop_ptr, b->pair_ptr, p->xf, p->yf, p->momf, p->status);
  } else if (p->which == 1) {
    size_t i;
    /* the solve overwrites the statuses: start each run from the moments' */
    for (i = 0; i < b->nproblems; i++)
      p->status[i] = p->status[b->nproblems + i];
    sls_bench_solve_d(b->nproblems, 1e-6, p->momd, p->status, p->mapd);
  } else {
    if (p->dbl)
      sls_bench_apply_d(b->nproblems, b->inner_ptr, b->z, p->status, p->mapd, p->outd, p->zbad);
    else
      sls_bench_apply_f(b->nproblems, b->inner_ptr, p->zf, p->status, p->mapf, p->outf, p->zbad);
  }
  return 0;
}

static int run_layer(void *ctx, double *dev)
{
  proj_ctx_t *p = ctx;
  (void)dev;
  if (p->cl)
    return sls_project_opencl(p->cl, &p->v, &p->opt, p->res, p->mapped) != SLS_OK;
  return sls_project_reference(&p->v, &p->opt, p->res, p->mapped) != SLS_OK;
}

/* Bytes each stage moves per run (compulsory traffic: every input read
 * once, every output written once), for reals of rs bytes and coordinates
 * of ins bytes (the float program reads and writes double coordinates on a
 * host-memory device). */
static double moments_bytes(const sls_batch_view_t *b, double rs, double ins)
{
  const double P = (double)b->nproblems, np = (double)sls_batch_view_npairs(b);
  return 6 * ins * np + 4.0 * (2 * P + (double)b->loop_ptr[b->nproblems]) + (33 * rs + 4) * P;
}

/* z in (checked), mapped out, the map of each problem */
static double apply_bytes(const sls_batch_view_t *b, double rs, double ins)
{
  const double P = (double)b->nproblems, nz = (double)sls_batch_view_ninner(b);
  return 6 * ins * nz + (15 * rs + 4) * P;
}

static double solve_bytes(const sls_batch_view_t *b, double rs)
{
  return (double)b->nproblems * ((33 + 6) * rs + 24 * rs + 12);
}

/* The whole call: the caller's offsets, x, y, z (double) read once, the
 * mapped points and the results written once. */
static double layer_bytes(const sls_batch_view_t *b)
{
  const double P = (double)b->nproblems, np = (double)sls_batch_view_npairs(b), nz = (double)sls_batch_view_ninner(b),
               nl = (double)b->loop_ptr[b->nproblems];
  layer_in_bytes = 8 * (6 * np + 3 * nz) + 8.0 * (2 * P + nl + 3);
  return layer_in_bytes + 8 * 3 * nz + (double)sizeof(sls_result_t) * P;
}

/* The bench-only scalar steps: moments and apply in both precisions, solve
 * in double (the map of the float apply is the double one rounded). */
static void bench_projector_scalar(const cfg_t *c, proj_ctx_t *pp, double *t)
{
  proj_ctx_t p = *pp;
  const size_t P = p.v.nproblems, np = sls_batch_view_npairs(&p.v), nz = sls_batch_view_ninner(&p.v);
  size_t i;
  int dbl;
  p.which = 0;
  for (dbl = 1; dbl >= 0; dbl--) {
    p.dbl = dbl;
    if (time_it(c, run_stage_scalar, &p, t) == 0)
      add_row("moments", "reference", prec_name(dbl), t, c->reps, (double)np,
              moments_bytes(&p.v, dbl ? 8 : 4, dbl ? 8 : 4), 1, "pair");
  }
  p.dbl = 1;
  run_stage_scalar(&p, NULL); /* the double moments again, for the solve */
  memcpy(p.status + P, p.status, P * sizeof *p.status);
  p.which = 1;
  if (time_it(c, run_stage_scalar, &p, t) == 0)
    add_row("solve", "reference", "double", t, c->reps, (double)P, solve_bytes(&p.v, 8), 0, "problem");
  for (i = 0; i < SLS_BENCH_MAP * P; i++)
    p.mapf[i] = (float)p.mapd[i];
  for (i = 0; i < P; i++) {
    /* the float map in the shifted frame: p and q less the shifts */
    const size_t q0 = p.v.pair_ptr[p.v.loop_ptr[i]];
    int a;
    for (a = 0; a < 3; a++) {
      p.mapf[SLS_BENCH_MAP * i + 9 + a] = (float)(p.mapd[SLS_BENCH_MAP * i + 9 + a] - p.v.x[3 * q0 + a]);
      p.mapf[SLS_BENCH_MAP * i + 12 + a] = (float)(p.mapd[SLS_BENCH_MAP * i + 12 + a] - p.v.y[3 * q0 + a]);
    }
  }
  p.which = 2;
  for (dbl = 1; dbl >= 0; dbl--) {
    p.dbl = dbl;
    if (time_it(c, run_stage_scalar, &p, t) == 0)
      add_row("apply", "reference", prec_name(dbl), t, c->reps, (double)nz, apply_bytes(&p.v, dbl ? 8 : 4, dbl ? 8 : 4),
              1, "point");
  }

  *pp = p;
}

/* The OpenCL stages one kernel at a time on the staged batch, then the
 * whole call as a user runs it, in double and float. */
static void bench_projector_opencl(const cfg_t *c, sls_opencl_t *cl, proj_ctx_t *pp, double *cl_mapped, double *t)
{
  proj_ctx_t p = *pp;
  const size_t P = p.v.nproblems, np = sls_batch_view_npairs(&p.v), nz = sls_batch_view_ninner(&p.v);
  size_t i;
  int dbl;
  for (dbl = 1; cl && dbl >= 0; dbl--) {
    static const char *const names[] = {"moments", "solve", NULL, "apply"};
    static const char *const units[] = {"pair", "problem", NULL, "point"};
    int s;
    p.opt.precision = dbl ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
    p.cl = cl;
    if (sls_opencl_stage_upload(cl, &p.v, &p.opt) != SLS_OK) {
      note("opencl %s: the staged batch did not upload", prec_name(dbl));
      continue;
    }
    for (s = SLS_CL_STAGE_MOMENTS; s < SLS_CL_STAGE_COUNT; s++) {
      const double rs = dbl ? 8 : 4, ins = (double)sls_opencl_stage_io_bytes(cl);
      p.stage = (sls_cl_stage_t)s;
      if (!names[s]) { /* residual: run once so the map is complete */
        sls_opencl_stage_run(cl, p.stage, NULL);
        continue;
      }
      if (time_it(c, run_stage_cl, &p, t) != 0) {
        note("opencl %s stage %s failed", prec_name(dbl), names[s]);
        break;
      }
      add_row(names[s], "opencl", prec_name(dbl), t, c->reps,
              s == SLS_CL_STAGE_MOMENTS     ? (double)np
                  : s == SLS_CL_STAGE_SOLVE ? (double)P
                                            : (double)nz,
              s == SLS_CL_STAGE_MOMENTS     ? moments_bytes(&p.v, rs, ins)
                  : s == SLS_CL_STAGE_SOLVE ? solve_bytes(&p.v, rs)
                                            : apply_bytes(&p.v, rs, ins),
              s != SLS_CL_STAGE_SOLVE, units[s]);
    }
    sls_opencl_stage_read(cl, cl_mapped, NULL);
    /* the whole batch as a user runs it */
    if (time_it(c, run_layer, &p, t) == 0) {
      size_t diff = 0;
      add_row("layer", "opencl", prec_name(dbl), t, c->reps, (double)P, layer_bytes(&p.v), 1, "problem");
      /* sanity: the staged kernels give the layer's points */
      for (i = 0; i < 3 * nz; i++)
        diff += !(fabs(cl_mapped[i] - p.mapped[i]) <= 1e-12 * (1 + fabs(p.mapped[i])));
      if (diff)
        note("layer opencl %s: %zu staged coordinates differ from the layer's", prec_name(dbl), diff);
    }
  }
  *pp = p;
}

static void bench_projector(const cfg_t *c, sls_opencl_t *cl, double *t)
{
  sls_batch_t *batch = NULL;
  proj_ctx_t p;
  size_t P, np, nz, i, l;
  double *cl_mapped = NULL;
  memset(&p, 0, sizeof p);
  if (sls_batch_new(&batch) != SLS_OK || sls_testgen_uniform(batch, c->P, c->m, c->q, 2026) != SLS_OK) {
    note("projector: cannot generate the batch");
    goto cleanup;
  }
  p.v = sls_batch_view(batch);
  P = p.v.nproblems;
  np = sls_batch_view_npairs(&p.v);
  nz = sls_batch_view_ninner(&p.v);
  note("projector batch: P %zu, m %zu, q %zu (%zu pairs, %zu inner points)", P, c->m, c->q, np, nz);
  sls_options_init(&p.opt);
  p.opt.log = log_cb;
  p.status = malloc(2 * P * sizeof *p.status);
  p.zbad = malloc(P * sizeof *p.zbad);
  p.momd = malloc(SLS_BENCH_MOM * P * sizeof *p.momd);
  p.mapd = malloc(SLS_BENCH_MAP * P * sizeof *p.mapd);
  p.outd = malloc(3 * nz * sizeof *p.outd + 1);
  p.xf = malloc(3 * np * sizeof *p.xf);
  p.yf = malloc(3 * np * sizeof *p.yf);
  p.zf = malloc(3 * nz * sizeof *p.zf + 1);
  p.momf = malloc(SLS_BENCH_MOM * P * sizeof *p.momf);
  p.mapf = malloc(SLS_BENCH_MAP * P * sizeof *p.mapf);
  p.outf = malloc(3 * nz * sizeof *p.outf + 1);
  p.res = malloc(P * sizeof *p.res);
  p.mapped = malloc(3 * nz * sizeof *p.mapped + 1);
  cl_mapped = malloc(3 * nz * sizeof *cl_mapped + 1);
  if (!p.status || !p.zbad || !p.momd || !p.mapd || !p.outd || !p.xf || !p.yf || !p.zf || !p.momf || !p.mapf ||
      !p.outf || !p.res || !p.mapped || !cl_mapped) {
    note("projector: out of memory");
    goto cleanup;
  }
  /* float copies shifted by each problem's first point, as the device's */
  for (i = 0; i < P; i++) {
    const size_t q0 = p.v.pair_ptr[p.v.loop_ptr[i]], q1 = p.v.pair_ptr[p.v.loop_ptr[i + 1]];
    int a;
    for (l = q0; l < q1; l++)
      for (a = 0; a < 3; a++) {
        p.xf[3 * l + a] = (float)(p.v.x[3 * l + a] - p.v.x[3 * q0 + a]);
        p.yf[3 * l + a] = (float)(p.v.y[3 * l + a] - p.v.y[3 * q0 + a]);
      }
    for (l = p.v.inner_ptr[i]; l < p.v.inner_ptr[i + 1]; l++)
      for (a = 0; a < 3; a++)
        p.zf[3 * l + a] = (float)(p.v.z[3 * l + a] - p.v.x[3 * q0 + a]);
  }

  bench_projector_scalar(c, &p, t);
  bench_projector_opencl(c, cl, &p, cl_mapped, t);
  p.cl = NULL;
  p.opt.precision = SLS_PRECISION_DOUBLE;
  if (time_it(c, run_layer, &p, t) == 0) {
    double worst = 0;
    add_row("layer", "reference", "double", t, c->reps, (double)P, layer_bytes(&p.v), 1, "problem");
    /* sanity: the bench's scalar steps against the reference backend */
    for (i = 0; i < 3 * nz; i++) {
      double d = fabs(p.outd[i] - p.mapped[i]) / (1 + fabs(p.mapped[i]));
      if (!(d <= worst))
        worst = d;
    }
    note("bench scalar moments/solve/apply vs reference backend: largest relative difference %.3g", worst);
  }
cleanup:
  sls_batch_destroy(batch);
  free(p.status);
  free(p.zbad);
  free(p.momd);
  free(p.mapd);
  free(p.outd);
  free(p.xf);
  free(p.yf);
  free(p.zf);
  free(p.momf);
  free(p.mapf);
  free(p.outf);
  free(p.res);
  free(p.mapped);
  free(cl_mapped);
}

/* ------------------------------------------------------------------ */
/* correction and sweep                                                 */

typedef struct sweep_ctx {
  sls_volume_t **vols;
  size_t nv;
  sls_opencl_t *cl;
  sls_sweep_options_t so;
  sls_sweep_plan_t pl;
  double *outd;
  float *outf;
  int dbl;
  const char *write_path; /* NULL: no writing */
} sweep_ctx_t;

static int run_inner_cl(void *ctx, double *dev)
{
  sweep_ctx_t *s = ctx;
  (void)dev;
  return sls_sweep_inner_cl(s->cl, &s->pl, &s->so.proj, s->outd) != SLS_OK;
}

static int run_inner_scalar(void *ctx, double *dev)
{
  sweep_ctx_t *s = ctx;
  (void)dev;
  if (s->dbl)
    sls_bench_inner_d(&s->pl, s->outd);
  else
    sls_bench_inner_f(&s->pl, s->outf);
  return 0;
}

static int run_sweep(void *ctx, double *dev)
{
  sweep_ctx_t *s = ctx;
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t *m = NULL;
  int bad = 0;
  (void)dev;
  if (sls_sweep(s->vols, s->nv, &s->so, s->cl, &r) != SLS_OK)
    return 1;
  if (s->write_path) {
    /* the mesh as the CLI writes it (every volume of the set sweeps) */
    if (sls_hexmesh_new(r->nnodes, r->nhexes, 0, &m) != SLS_OK)
      bad = 1;
    else {
      memcpy(m->nodes, r->nodes, 3 * r->nnodes * sizeof(double));
      memcpy(m->hex, r->hexes, 8 * r->nhexes * sizeof(size_t));
      bad = sls_hexmesh_write_msh(s->write_path, m, log_cb, NULL) != SLS_OK;
    }
    sls_hexmesh_destroy(m);
  }
  sls_sweep_result_destroy(r);
  return bad;
}

/* The plan of the caps mode with identity maps: the correction's cost does
 * not depend on the maps, and with them the inner-node pass interpolates
 * the boundary displacement into the volume.  Returns the inner x boundary
 * pairs of one pass. */
static double make_plan(sweep_ctx_t *s, size_t *nout)
{
  sls_sweep_plan_t *pl = &s->pl;
  size_t v, nslots = 0, nres = 0, nw = 0, no = 0, k, i;
  double pairs = 0;
  memset(pl, 0, sizeof *pl);
  pl->vols = s->vols;
  pl->count = s->nv;
  pl->mode = SLS_SWEEP_CAPS;
  pl->correction = 1;
  pl->slot_off = calloc(s->nv + 1, sizeof(size_t));
  pl->res_off = calloc(s->nv + 1, sizeof(size_t));
  pl->w_off = calloc(s->nv + 1, sizeof(size_t));
  pl->out_off = calloc(s->nv + 1, sizeof(size_t));
  if (!pl->slot_off || !pl->res_off || !pl->w_off || !pl->out_off)
    return -1;
  for (v = 0; v < s->nv; v++) {
    const sls_volume_t *vol = s->vols[v];
    const size_t L = vol->nlayers;
    pl->slot_off[v] = nslots;
    pl->res_off[v] = nres;
    pl->w_off[v] = nw;
    pl->out_off[v] = no;
    nslots += 2 * (L - 1);
    nres += 2 * (L - 1) * vol->nboundary;
    nw += L + 1;
    no += (L - 1) * vol->ninner;
    pairs += 2.0 * (double)(L - 1) * (double)vol->ninner * (double)vol->nboundary;
  }
  pl->slot_off[s->nv] = nslots;
  pl->res_off[s->nv] = nres;
  pl->w_off[s->nv] = nw;
  pl->out_off[s->nv] = no;
  pl->maps = calloc(15 * nslots + 1, sizeof(double));
  pl->res = calloc(3 * nres + 1, sizeof(double));
  pl->weights = calloc(nw + 1, sizeof(double));
  if (!pl->maps || !pl->res || !pl->weights)
    return -1;
  for (v = 0; v < s->nv; v++) {
    const sls_volume_t *vol = s->vols[v];
    const size_t L = vol->nlayers, B = vol->nboundary;
    size_t sl;
    sls_sweep_layer_weights(vol, pl->weights + pl->w_off[v]);
    for (sl = 0; sl < 2 * (L - 1); sl++) {
      const size_t dir = sl / (L - 1), kk = sl % (L - 1) + 1, from = dir ? L : 0;
      double *m = pl->maps + 15 * (pl->slot_off[v] + sl);
      m[0] = m[4] = m[8] = 1;
      for (i = 0; i < B; i++) {
        const double *a = sls_volume_boundary_position(vol, from, i);
        const double *b = sls_volume_boundary_position(vol, kk, i);
        for (k = 0; k < 3; k++)
          pl->res[3 * (pl->res_off[v] + sl * B + i) + k] = b[k] - a[k];
      }
    }
  }
  *nout = no;
  return pairs;
}

static void free_plan(sls_sweep_plan_t *pl)
{
  free(pl->slot_off);
  free(pl->res_off);
  free(pl->w_off);
  free(pl->out_off);
  free(pl->maps);
  free(pl->res);
  free(pl->weights);
}

static void bench_sweep(const cfg_t *c, sls_opencl_t *cl, double *t)
{
  sweep_ctx_t s;
  sls_gen_params_t gp;
  size_t nout = 0, i, nhex = 0;
  double pairs, *refd = NULL;
  int dbl, w;
  char path[1024];
  memset(&s, 0, sizeof s);
  sls_gen_params_init(&gp);
  gp.count = c->bulk_count;
  if (!strcmp(c->size, "tiny")) {
    gp.res = 6;
    gp.layers = 6;
  }
  if (sls_gen("bulk", &gp, log_cb, NULL, &s.vols, &s.nv) != SLS_OK) {
    note("sweep: sls_gen bulk failed");
    return;
  }
  for (i = 0; i < s.nv; i++)
    nhex += s.vols[i]->nlayers * s.vols[i]->nquads;
  note("bulk volume set: %zu volumes, %zu hexes", s.nv, nhex);
  sls_sweep_options_init(&s.so);
  s.so.proj.log = log_cb;

  pairs = make_plan(&s, &nout);
  s.outd = calloc(3 * nout + 1, sizeof(double));
  s.outf = calloc(3 * nout + 1, sizeof(float));
  refd = calloc(3 * nout + 1, sizeof(double));
  if (pairs < 0 || !s.outd || !s.outf || !refd) {
    note("correction: out of memory");
    goto cleanup;
  }
  for (dbl = 1; dbl >= 0; dbl--) {
    s.dbl = dbl;
    if (time_it(c, run_inner_scalar, &s, t) == 0)
      add_row("correction", "reference", prec_name(dbl), t, c->reps, pairs, -1, 0, "pair");
  }
  for (dbl = 1; cl && dbl >= 0; dbl--) {
    s.cl = cl;
    s.so.proj.precision = dbl ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
    if (dbl)
      memcpy(refd, s.outd, 3 * nout * sizeof(double)); /* the scalar double pass */
    if (time_it(c, run_inner_cl, &s, t) == 0) {
      double worst = 0;
      add_row("correction", "opencl", prec_name(dbl), t, c->reps, pairs, -1, 0, "pair");
      for (i = 0; i < 3 * nout; i++) {
        double d = fabs(s.outd[i] - refd[i]) / (1 + fabs(refd[i]));
        if (!(d <= worst))
          worst = d;
      }
      note("correction opencl %s vs bench scalar double: largest relative difference %.3g", prec_name(dbl), worst);
    }
  }

  /* whole sweeps of the bulk set, without and with writing the .msh */
  snprintf(path, sizeof path, "%s/sweepls-bench-%ld.msh", c->tmpdir, (long)getpid());
  for (w = 0; w < 2; w++) {
    const char *stage = w ? "sweep_write" : "sweep";
    s.write_path = w ? path : NULL;
    s.cl = NULL;
    s.so.proj.precision = SLS_PRECISION_DOUBLE;
    if (time_it(c, run_sweep, &s, t) == 0)
      add_row(stage, "reference", "double", t, c->reps, (double)nhex, -1, 0, "hex");
    for (dbl = 1; cl && dbl >= 0; dbl--) {
      s.cl = cl;
      s.so.proj.precision = dbl ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
      if (time_it(c, run_sweep, &s, t) == 0)
        add_row(stage, "opencl", prec_name(dbl), t, c->reps, (double)nhex, -1, 0, "hex");
      else
        note("%s opencl %s failed", stage, prec_name(dbl));
    }
  }
  remove(path);
cleanup:
  free_plan(&s.pl);
  free(s.outd);
  free(s.outf);
  free(refd);
  sls_volume_list_destroy(s.vols, s.nv);
}

/* ------------------------------------------------------------------ */
/* peers run as subprocesses: gmsh, and the sweepls CLI                 */

/* Runs cmd reps + 1 times (the first is the warm-up), wall time each. */
static int time_command(const cfg_t *c, const char *cmd, double *t)
{
  int i;
  for (i = -1; i < c->reps; i++) {
    double t0 = now_s();
    int rc = system(cmd);
    if (rc != 0) {
      note("command failed (%d): %s", rc, cmd);
      return -1;
    }
    if (i >= 0)
      t[i] = now_s() - t0;
  }
  return 0;
}

static void bench_peers_mesh(const cfg_t *c, double *t)
{
  char vol[1024], out[1024], cmd[4096];
  const double nhex = (double)c->rot_res * c->rot_res * c->rot_layers;
  snprintf(vol, sizeof vol, "%s/sweepls-bench-rot-%ld.vol", c->tmpdir, (long)getpid());
  snprintf(out, sizeof out, "%s/sweepls-bench-rot-%ld.msh", c->tmpdir, (long)getpid());
  if (have_exec("/usr/bin/gmsh")) {
    snprintf(cmd, sizeof cmd,
             "/usr/bin/gmsh %s/rotated.geo -3 -format msh41 -o %s -setnumber res %d "
             "-setnumber layers %d > /dev/null 2>&1",
             c->peers_dir, out, c->rot_res, c->rot_layers);
    if (time_command(c, cmd, t) == 0)
      add_row("gmsh_extrude", "gmsh", "double", t, c->reps, nhex, -1, 0, "hex");
  } else
    note("gmsh_extrude: /usr/bin/gmsh not found, peer skipped");
  remove(out);
  if (have_exec(c->cli)) {
    snprintf(cmd, sizeof cmd, "%s gen rotated --res %d --layers %d -o %s", c->cli, c->rot_res, c->rot_layers, vol);
    if (system(cmd) != 0)
      note("sweep_rotated: '%s' failed", cmd);
    else {
      snprintf(cmd, sizeof cmd, "%s sweep --backend opencl %s -o %s > /dev/null 2>&1", c->cli, vol, out);
      if (time_command(c, cmd, t) == 0)
        add_row("sweep_rotated", "opencl", "double", t, c->reps, nhex, -1, 0, "hex");
    }
  } else
    note("sweep_rotated: CLI %s not found", c->cli);
  remove(vol);
  remove(out);
}

/* The rotated volume as a gmsh model (bench/peers/rotated_model.geo, its
 * boundary meshed by gmsh once): `sweepls sweep MODEL.msh -o OUT.msh`
 * end to end (model), sweepls's .msh reader in this process (model_read)
 * and gmsh's API opening the same file in its process (gmsh_read). */
static int time_model_read(void *ctx, double *dev)
{
  sls_msh_t *m = NULL;
  (void)dev;
  if (sls_msh_read_file((const char *)ctx, log_cb, NULL, &m) != SLS_OK)
    return -1;
  sls_msh_destroy(m);
  return 0;
}

static void bench_model(const cfg_t *c, double *t)
{
  char model[1024], out[1024], cmd[4096];
  const double nhex = (double)c->rot_res * c->rot_res * c->rot_layers;
  int got;
  if (!have_exec("/usr/bin/gmsh") || !have_exec(c->cli)) {
    note("model: needs /usr/bin/gmsh (to mesh the model's boundary) and the CLI %s; stage skipped", c->cli);
    return;
  }
  snprintf(model, sizeof model, "%s/sweepls-bench-model-%ld.msh", c->tmpdir, (long)getpid());
  snprintf(out, sizeof out, "%s/sweepls-bench-model-out-%ld.msh", c->tmpdir, (long)getpid());
  snprintf(cmd, sizeof cmd,
           "/usr/bin/gmsh %s/rotated_model.geo -2 -format msh41 -o %s -setnumber res %d -setnumber layers %d "
           "> /dev/null 2>&1",
           c->peers_dir, model, c->rot_res, c->rot_layers);
  if (system(cmd) != 0) {
    note("model: '%s' failed", cmd);
    goto done;
  }
  snprintf(cmd, sizeof cmd, "%s sweep --backend opencl %s -o %s > /dev/null 2>&1", c->cli, model, out);
  if (time_command(c, cmd, t) == 0)
    add_row("model", "opencl", "double", t, c->reps, nhex, -1, 0, "hex");
  if (time_it(c, time_model_read, model, t) == 0)
    add_row("model_read", "sweepls", "-", t, c->reps, 1, -1, 0, "file");
  snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/gmsh_read.py %s %d 2>/dev/null", c->peers_dir, model, c->reps);
  if ((got = read_peer_times(cmd, t, c->reps)) == c->reps)
    add_row("gmsh_read", "gmsh", "-", t, got, 1, -1, 0, "file");
  else
    note("gmsh_read: the gmsh peer did not run (%s)", cmd);
done:
  remove(model);
  remove(out);
}

/* ------------------------------------------------------------------ */
/* output                                                              */

static void cpu_model(char *buf, size_t n)
{
  FILE *f = fopen("/proc/cpuinfo", "r");
  char line[512];
  snprintf(buf, n, "unknown");
  if (!f)
    return;
  while (fgets(line, sizeof line, f))
    if (!strncmp(line, "model name", 10)) {
      char *p = strchr(line, ':');
      if (p) {
        p++;
        while (*p == ' ')
          p++;
        p[strcspn(p, "\n")] = '\0';
        snprintf(buf, n, "%s", p);
      }
      break;
    }
  fclose(f);
}

static void json_str(FILE *f, const char *s)
{
  fputc('"', f);
  for (; *s; s++) {
    if (*s == '"' || *s == '\\')
      fprintf(f, "\\%c", *s);
    else if ((unsigned char)*s < 0x20)
      fprintf(f, "\\u%04x", (unsigned)(unsigned char)*s);
    else
      fputc(*s, f);
  }
  fputc('"', f);
}

static void json_num(FILE *f, double v)
{
  if (isfinite(v))
    fprintf(f, "%.6g", v);
  else
    fputs("null", f);
}

static double row_gbps(const row_t *r) { return r->bytes >= 0 ? r->bytes / r->med * 1e-9 : NAN; }

static double row_frac(const row_t *r) { return r->bw_bound && memcpy_gbps > 0 ? row_gbps(r) / memcpy_gbps : NAN; }

static int write_json(const cfg_t *c, const char *cpu, const char *dev, const char *plat, int fp64)
{
  char tmp[2048];
  FILE *f;
  int i, bad, first = 1;
  snprintf(tmp, sizeof tmp, "%s.tmp%ld", c->json, (long)getpid());
  f = fopen(tmp, "w");
  if (!f) {
    note("cannot write %s: %s", tmp, strerror(errno));
    return -1;
  }
  fputs("{\"machine\":{\"cpu\":", f);
  json_str(f, cpu);
  fprintf(f, ",\"cores\":%ld,\"opencl_device\":", sysconf(_SC_NPROCESSORS_ONLN));
  json_str(f, dev);
  fputs(",\"opencl_platform\":", f);
  json_str(f, plat);
  fprintf(f, ",\"fp64\":%s,\"size\":", fp64 ? "true" : "false");
  json_str(f, c->size);
  fprintf(f,
          ",\"P\":%zu,\"m\":%zu,\"q\":%zu,\"svd_matrices\":%zu,\"bulk_count\":%d,"
          "\"rotated_hexes\":%d,\"reps\":%d,\"sweepls_version\":",
          c->P, c->m, c->q, c->nsvd, c->bulk_count, c->rot_res * c->rot_res * c->rot_layers, c->reps);
  json_str(f, sls_version());
  fputs("},\"memcpy_GBps\":", f);
  json_num(f, memcpy_gbps);
  fputs(",\"stages\":[", f);
  for (i = 0; i < nrows; i++) {
    const row_t *r = &rows[i];
    if (!strcmp(r->stage, "memcpy"))
      continue;
    fprintf(f, "%s\n{\"stage\":", first ? "" : ",");
    first = 0;
    json_str(f, r->stage);
    fputs(",\"backend\":", f);
    json_str(f, r->backend);
    fputs(",\"precision\":", f);
    json_str(f, r->precision);
    fputs(",\"median_s\":", f);
    json_num(f, r->med);
    fputs(",\"min_s\":", f);
    json_num(f, r->min);
    fputs(",\"max_s\":", f);
    json_num(f, r->max);
    fputs(",\"items\":", f);
    json_num(f, r->items);
    fputs(",\"items_per_s\":", f);
    json_num(f, r->items / r->med);
    fputs(",\"GBps\":", f);
    json_num(f, row_gbps(r));
    fputs(",\"fraction_of_memcpy\":", f);
    json_num(f, row_frac(r));
    fputc('}', f);
  }
  fputs("\n]}\n", f);
  bad = ferror(f);
  bad |= fclose(f) != 0;
  if (bad || rename(tmp, c->json) != 0) {
    note("cannot write %s", c->json);
    remove(tmp);
    return -1;
  }
  return 0;
}

static void print_table(void)
{
  int i;
  printf("%-14s %-9s %-6s %11s %11s %11s %12s %12s %-7s %8s %6s\n", "stage", "backend", "prec", "median_s", "min_s",
         "max_s", "items", "items/s", "item", "GB/s", "%mcpy");
  for (i = 0; i < nrows; i++) {
    const row_t *r = &rows[i];
    double g = row_gbps(r), fr = row_frac(r);
    printf("%-14s %-9s %-6s %11.4g %11.4g %11.4g %12.4g %12.4g %-7s ", r->stage, r->backend, r->precision, r->med,
           r->min, r->max, r->items, r->items / r->med, r->unit);
    if (isfinite(g))
      printf("%8.2f ", g);
    else
      printf("%8s ", "-");
    if (isfinite(fr))
      printf("%5.0f%%\n", 100 * fr);
    else
      printf("%6s\n", "-");
  }
}

/* The ratios the targets of issue 5 are about. */
static const row_t *find(const char *stage, const char *backend, const char *prec)
{
  int i;
  for (i = 0; i < nrows; i++)
    if (!strcmp(rows[i].stage, stage) && !strcmp(rows[i].backend, backend) && !strcmp(rows[i].precision, prec))
      return &rows[i];
  return NULL;
}

static void print_targets(void)
{
  const row_t *a, *b;
  printf("\ntargets (median figures of this run):\n");
  if ((a = find("moments", "opencl", "double")))
    printf("  moments opencl double: %.0f%% of memcpy (target >= 70%%)\n", 100 * row_frac(a));
  if ((a = find("apply", "opencl", "double")))
    printf("  apply   opencl double: %.0f%% of memcpy (target >= 80%%)\n", 100 * row_frac(a));
  if ((a = find("layer", "opencl", "double")) && (b = find("layer", "reference", "double")))
    printf("  layer   opencl double / reference: %.2fx (target >= 5x)\n", b->med / a->med);
  if ((a = find("layer", "opencl", "double")))
    printf("  layer   opencl double: %.0f%% of its bound, %.3g GB read and written once at the memcpy rate "
           "(target >= 50%%)\n",
           100 * row_frac(a), a->bytes * 1e-9);
  if ((a = find("layer", "opencl", "float")) && (b = find("layer", "reference", "double")))
    printf("  layer   opencl float / reference: %.2fx\n", b->med / a->med);
  if ((a = find("layer", "opencl", "float")) && (b = find("layer", "opencl", "double")))
    printf("  layer   opencl float / double speed: %.2f (target >= 1 on the CPU device)\n", b->med / a->med);
  if ((a = find("svd3", "opencl", "float")))
    printf("  svd3    opencl float: %.2f ns per SVD (target <= 10 ns)\n", a->med / a->items * 1e9);
  if ((a = find("moments", "opencl", "double")) && (b = find("devcopy", "opencl", "-")))
    printf("  moments opencl double: %.0f%% of the device's copy kernel (target >= 60%% on a GPU)\n",
           100 * row_gbps(a) / row_gbps(b));
  {
    const row_t *h = find("h2d", "opencl", "-"), *d = find("d2h", "opencl", "-");
    if ((a = find("layer", "opencl", "double")) && h && d && layer_in_bytes > 0) {
      /* inputs up, outputs down, overlapping (full duplex): the larger of the two times */
      const double bound =
          fmax(layer_in_bytes / (row_gbps(h) * 1e9), (a->bytes - layer_in_bytes) / (row_gbps(d) * 1e9));
      printf("  layer   opencl double end to end: %.0f%% of the host-device copy bandwidth (target >= 70%% on a GPU)\n",
             100 * bound / a->med);
    }
  }
  if ((a = find("sweep_rotated", "opencl", "double")) && (b = find("gmsh_extrude", "gmsh", "double")))
    printf("  sweep_rotated vs gmsh_extrude: %.2fx faster (target >= 5x)\n", b->med / a->med);
  if ((a = find("model", "opencl", "double")) && (b = find("gmsh_extrude", "gmsh", "double")))
    printf("  model (gmsh boundary mesh, end to end) vs gmsh_extrude: %.2fx faster (target >= 5x)\n", b->med / a->med);
  if ((a = find("model_read", "sweepls", "-")) && (b = find("gmsh_read", "gmsh", "-")))
    printf("  model_read vs gmsh_read: %.2fx (target >= 1: no slower than gmsh reading it)\n", b->med / a->med);
}

static void usage(FILE *f)
{
  fputs("usage: sweepls-bench [--size tiny|small|medium|large] [--reps N] [--json FILE]\n"
        "                     [--no-peers] [--device I] [--cli PATH] [--peers-dir DIR]\n"
        "                     [--tmpdir DIR] [--only svd3,projector,transfers,sweep,peers,model]\n"
        "Times the projector stages (svd3, moments, solve, apply, layer), the boundary\n"
        "correction and whole sweeps for the reference and opencl backends in double and\n"
        "float, the memcpy bandwidth, the peers (gmsh, sweepls sweep, numpy) and the gmsh\n"
        "model stage (the rotated volume as a boundary mesh) when gmsh is present.\n"
        "Default size medium (P 20000, m 256, q 1024), 5 repetitions after a warm-up.\n",
        f);
}

int main(int argc, char **argv)
{
  cfg_t c;
  sls_opencl_t *cl = NULL;
  double *t = NULL, t_start = now_s();
  char cpu[256], plat[256] = "", dev[256] = "none";
  int i, rc = 0, fp64 = 0;
  size_t largest;

  memset(&c, 0, sizeof c);
  set_size(&c, "medium");
  c.reps = 5;
  c.peers = 1;
  c.device = -1;
  c.cli = SWEEPLS_CLI_PATH;
  c.peers_dir = SWEEPLS_PEERS_DIR;
  c.tmpdir = getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  for (i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--no-peers"))
      c.peers = 0;
    else if (v && !strcmp(a, "--size")) {
      if (set_size(&c, v)) {
        fprintf(stderr, "sweepls-bench: --size: expected tiny, small, medium or large\n");
        return 2;
      }
      i++;
    } else if (v && !strcmp(a, "--reps")) {
      c.reps = atoi(v);
      if (c.reps < 1 || c.reps > 1000) {
        fprintf(stderr, "sweepls-bench: --reps: expected 1..1000\n");
        return 2;
      }
      i++;
    } else if (v && !strcmp(a, "--json")) {
      c.json = v;
      i++;
    } else if (v && !strcmp(a, "--device")) {
      c.device = atoi(v);
      i++;
    } else if (v && !strcmp(a, "--cli")) {
      c.cli = v;
      i++;
    } else if (v && !strcmp(a, "--peers-dir")) {
      c.peers_dir = v;
      i++;
    } else if (v && !strcmp(a, "--only")) {
      c.only = v;
      i++;
    } else if (v && !strcmp(a, "--tmpdir")) {
      c.tmpdir = v;
      i++;
    } else {
      fprintf(stderr, "sweepls-bench: unknown or incomplete option '%s'\n", a);
      usage(stderr);
      return 2;
    }
  }
  t = malloc((size_t)c.reps * sizeof *t);
  if (!t)
    return 1;
  cpu_model(cpu, sizeof cpu);
  cl = open_device(c.device, plat, sizeof plat);
  if (cl) {
    snprintf(dev, sizeof dev, "%s", sls_opencl_device_name(cl));
    fp64 = sls_opencl_has_fp64(cl);
    if (sls_opencl_build(cl, SLS_PRECISION_DOUBLE) != SLS_OK || sls_opencl_build(cl, SLS_PRECISION_FLOAT) != SLS_OK) {
      note("the kernels did not build on %s: opencl rows skipped", dev);
      sls_opencl_destroy(cl);
      cl = NULL;
    }
  } else
    note("no OpenCL device: opencl rows skipped");
  note("size %s, %d repetitions after a warm-up; cpu %s, %ld cores; device %s", c.size, c.reps, cpu,
       sysconf(_SC_NPROCESSORS_ONLN), dev);

  /* memcpy of the largest stage's data: the layer's x, y, z and mapped
   * points in double */
  largest = (6 * c.P * c.m + 6 * c.P * c.q) * sizeof(double);
  bench_memcpy(&c, largest, t);
  if (cl && (want(&c, "projector") || want(&c, "transfers")))
    bench_transfers(&c, cl, t);
  if (want(&c, "svd3"))
    bench_svd3(&c, cl, t);
  if (want(&c, "projector"))
    bench_projector(&c, cl, t);
  if (want(&c, "sweep"))
    bench_sweep(&c, cl, t);
  if (c.peers && want(&c, "peers"))
    bench_peers_mesh(&c, t);
  if (c.peers && want(&c, "model"))
    bench_model(&c, t);

  printf("sweepls-bench %s, size %s (P %zu, m %zu, q %zu), %d reps; cpu %s (%ld cores); "
         "opencl %s\nmemcpy %.2f GB/s (read + written, %zu-byte buffer)\n\n",
         sls_version(), c.size, c.P, c.m, c.q, c.reps, cpu, sysconf(_SC_NPROCESSORS_ONLN), dev, memcpy_gbps, largest);
  print_table();
  print_targets();
  printf("\ntotal bench time %.1f s\n", now_s() - t_start);
  if (c.json && write_json(&c, cpu, dev, plat, fp64))
    rc = 1;
  sls_opencl_destroy(cl);
  free(t);
  return rc;
}
