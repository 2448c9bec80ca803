/* Host launcher of kernels/sweep.cl: packs the plan per chunk of volumes
 * (each chunk fits the device memory budget), runs sls_sweep_inner once per
 * chunk, and unpacks the inner nodes. */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sls_kernels.h"
#include "sweep_internal.h"

#define DESC 12 /* uints per volume, as SLS_DESC in sweep.cl */

static void say(const sls_options_t *o, sls_log_level_t lv, const char *msg)
{
  if (o && o->log)
    o->log(o->log_user, lv, msg);
}

typedef struct {
  size_t items, caps, bpos, slots, res, w, out, scratch;
} chunk_size_t;

/* scratch: the reals of the kept caps-mode weights (a row of B per inner
 * node). */
static void volume_size(const sls_volume_t *v, chunk_size_t *c)
{
  size_t L = v->nlayers, B = v->nboundary;
  c->items += v->ninner;
  c->caps += 2 * v->nnodes;
  c->bpos += (L + 1) * B;
  c->slots += 2 * (L - 1);
  c->res += 2 * (L - 1) * B;
  c->w += L + 1;
  c->out += (L - 1) * v->ninner;
  c->scratch += v->ninner * B;
}

static size_t chunk_bytes(const chunk_size_t *c, size_t nvol, size_t real, int keep)
{
  return real * (3 * c->caps + 3 * c->bpos + 15 * c->slots + 3 * c->res + c->w + 3 * c->out +
                 (keep ? c->scratch : 0)) +
         sizeof(cl_uint) * (DESC * nvol + 2 * c->items + nvol + c->items);
}

static int fits_uint(const chunk_size_t *c, int keep)
{
  return c->items < UINT_MAX && c->caps < UINT_MAX / 3 && c->bpos < UINT_MAX / 3 && c->slots < UINT_MAX / 15 &&
         c->res < UINT_MAX / 3 && c->out < UINT_MAX / 3 && (!keep || c->scratch < UINT_MAX);
}

/* Packs volumes [v0, v1) into host arrays of real_t (float or double). */
static void put(void *arr, size_t i, double x, int dbl)
{
  if (dbl)
    ((double *)arr)[i] = x;
  else
    ((float *)arr)[i] = (float)x;
}


sls_status_t sls_sweep_inner_cl(sls_opencl_t *cl, const sls_sweep_plan_t *pl, const sls_options_t *opt,
                                double *out)
{
  static const char *const names[] = {"common.cl", "sweep.cl", NULL};
  cl_context ctx = sls_opencl_context(cl);
  cl_command_queue q = sls_opencl_queue(cl);
  cl_device_id dev = sls_opencl_device(cl);
  int dbl = opt->precision == SLS_PRECISION_DOUBLE && sls_opencl_has_fp64(cl);
  size_t real = dbl ? sizeof(double) : sizeof(float);
  size_t budget, max_alloc, v0 = 0, v1, v, i, k;
  sls_status_t st = SLS_OK;
  cl_int err = CL_SUCCESS;
  cl_program prog = NULL;
  cl_kernel kern = NULL, kern4 = NULL;
  char *src = NULL;
  const char *missing = NULL;
  char msg[512];
  cl_mem bufs[11] = {NULL};
  /* caps mode with correction keeps each inner node's weights (kernel
   * comment); only where that scratch fits the budget */
  int want_keep = pl->mode == SLS_SWEEP_CAPS && pl->correction;
  cl_uint *desc = NULL, *item_vol = NULL, *item_first = NULL, *qidx = NULL;
  void *caps = NULL, *bpos = NULL, *maps = NULL, *res = NULL, *w = NULL, *hout = NULL;

  budget = sls_cl_memory_budget(cl, opt, &max_alloc);
  src = sls_kernels_concat(names, &missing);
  if (!src) {
    snprintf(msg, sizeof msg, "sweep kernel source missing: %s", missing ? missing : "(no memory)");
    say(opt, SLS_LOG_ERROR, msg);
    st = missing ? SLS_ERR_BUILD : SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  prog = clCreateProgramWithSource(ctx, 1, (const char **)&src, NULL, &err);
  if (err != CL_SUCCESS) {
    st = SLS_ERR_OPENCL;
    goto cleanup;
  }
  err = clBuildProgram(prog, 1, &dev, dbl ? "-DSLS_DOUBLE=1" : "", NULL, NULL);
  if (err != CL_SUCCESS) {
    char log[4096] = "";
    clGetProgramBuildInfo(prog, dev, CL_PROGRAM_BUILD_LOG, sizeof log - 1, log, NULL);
    snprintf(msg, sizeof msg, "sweep kernel build failed: %.400s", log);
    say(opt, SLS_LOG_ERROR, msg);
    st = SLS_ERR_BUILD;
    goto cleanup;
  }
  kern = clCreateKernel(prog, "sls_sweep_inner", &err);
  if (err == CL_SUCCESS)
    kern4 = clCreateKernel(prog, "sls_sweep_caps4", &err);
  if (err != CL_SUCCESS) {
    st = SLS_ERR_BUILD;
    goto cleanup;
  }

  while (v0 < pl->count) {
    chunk_size_t cs;
    size_t nv, ii, ci, bi, si, ri, wi, oi, qi, wsi;
    size_t gsize, lsize;
    cl_uint nitems;
    int advancing = pl->mode == SLS_SWEEP_ADVANCING, correct = pl->correction, keep;
    for (keep = want_keep;; keep = 0) {
      memset(&cs, 0, sizeof cs);
      /* grow the chunk while it fits the budget */
      for (v1 = v0; v1 < pl->count; v1++) {
        chunk_size_t t = cs;
        volume_size(pl->vols[v1], &t);
        if (!fits_uint(&t, keep) || chunk_bytes(&t, v1 - v0 + 1, real, keep) > budget ||
            3 * real * (t.res > t.out ? t.res : t.out) > max_alloc || (keep && real * t.scratch > max_alloc))
          break;
        cs = t;
      }
      if (v1 > v0 || !keep)
        break;
    }
    if (v1 == v0) {
      snprintf(msg, sizeof msg, "volume %zu does not fit the device memory budget of %zu bytes", v0, budget);
      say(opt, SLS_LOG_ERROR, msg);
      st = SLS_ERR_DEVICE_MEMORY;
      goto cleanup;
    }
    nv = v1 - v0;
    if (cs.items == 0) {
      v0 = v1;
      continue;
    }
    desc = malloc(DESC * nv * sizeof *desc);
    item_vol = malloc(cs.items * sizeof *item_vol);
    item_first = malloc(nv * sizeof *item_first);
    qidx = malloc(cs.items * sizeof *qidx);
    caps = malloc(3 * cs.caps * real + 1);
    bpos = malloc(3 * cs.bpos * real + 1);
    maps = malloc(15 * cs.slots * real + 1);
    res = calloc(1, 3 * cs.res * real + real); /* buffer 7 copies one spare real */
    w = malloc(cs.w * real + 1);
    if (!desc || !item_vol || !item_first || !qidx || !caps || !bpos || !maps || !res || !w) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
    ii = ci = bi = si = ri = wi = oi = qi = wsi = 0;
    for (v = v0; v < v1; v++) {
      const sls_volume_t *vol = pl->vols[v];
      size_t L = vol->nlayers, N = vol->nnodes, B = vol->nboundary, Q = vol->ninner, s, a;
      cl_uint *d = desc + DESC * (v - v0);
      /* the volume's first node as origin: float keeps its digits for the
       * volume's own extent, not for its distance from 0 */
      const double *o = vol->source;
      d[0] = (cl_uint)oi;
      d[1] = (cl_uint)N;
      d[2] = (cl_uint)Q;
      d[3] = (cl_uint)L;
      d[4] = (cl_uint)B;
      d[5] = (cl_uint)qi;
      d[6] = (cl_uint)bi;
      d[7] = (cl_uint)si;
      d[8] = (cl_uint)ci;
      d[9] = (cl_uint)wi;
      d[10] = (cl_uint)ri;
      d[11] = (cl_uint)wsi;
      wsi += Q * B;
      /* sls_sweep_caps4 (keep) takes the inner nodes 4 at a time */
      item_first[v - v0] = (cl_uint)ii;
      for (i = 0; i < Q; i++) {
        if (!keep || i % 4 == 0)
          item_vol[ii++] = (cl_uint)(v - v0);
        qidx[qi++] = (cl_uint)vol->inner[i];
      }
      for (i = 0; i < N; i++)
        for (a = 0; a < 3; a++) {
          put(caps, 3 * (ci + i) + a, vol->source[3 * i + a] - o[a], dbl);
          put(caps, 3 * (ci + N + i) + a, vol->target[3 * i + a] - o[a], dbl);
        }
      ci += 2 * N;
      /* structure of arrays per layer: B x, B y, B z */
      for (k = 0; k <= L; k++) {
        for (i = 0; i < B; i++) {
          const double *p = sls_volume_boundary_position(vol, k, i);
          for (a = 0; a < 3; a++)
            put(bpos, 3 * bi + a * B + i, p[a] - o[a], dbl);
        }
        bi += B;
      }
      for (s = 0; s < 2 * (L - 1); s++) {
        const double *m = pl->maps + 15 * (pl->slot_off[v] + s);
        for (a = 0; a < 9; a++)
          put(maps, 15 * si + a, m[a], dbl);
        for (a = 0; a < 3; a++) {
          put(maps, 15 * si + 9 + a, m[9 + a] - o[a], dbl);
          put(maps, 15 * si + 12 + a, m[12 + a] - o[a], dbl);
        }
        si++;
      }
      for (s = 0; s < 2 * (L - 1); s++) {
        const double *e = pl->res + 3 * (pl->res_off[v] + s * B);
        for (i = 0; i < B; i++)
          for (a = 0; a < 3; a++)
            put(res, 3 * ri + a * B + i, e[3 * i + a], dbl);
        ri += B;
      }
      for (k = 0; k <= L; k++)
        put(w, wi++, pl->weights[pl->w_off[v] + k], dbl);
      oi += (L - 1) * Q;
    }
#define MKBUF(ix, flags, bytes, host)                                                              \
  do {                                                                                             \
    bufs[ix] = clCreateBuffer(ctx, (flags) | ((host) ? CL_MEM_COPY_HOST_PTR : 0), (bytes), (host), &err); \
    if (err != CL_SUCCESS) {                                                                       \
      st = (err == CL_MEM_OBJECT_ALLOCATION_FAILURE || err == CL_OUT_OF_RESOURCES ||              \
            err == CL_INVALID_BUFFER_SIZE) ? SLS_ERR_DEVICE_MEMORY : SLS_ERR_OPENCL;              \
      goto cleanup;                                                                                \
    }                                                                                              \
  } while (0)
    MKBUF(0, CL_MEM_READ_ONLY, cs.items * sizeof(cl_uint), item_vol);
    MKBUF(1, CL_MEM_READ_ONLY, nv * sizeof(cl_uint), item_first);
    MKBUF(2, CL_MEM_READ_ONLY, DESC * nv * sizeof(cl_uint), desc);
    MKBUF(3, CL_MEM_READ_ONLY, cs.items * sizeof(cl_uint), qidx);
    MKBUF(4, CL_MEM_READ_ONLY, 3 * cs.caps * real, caps);
    MKBUF(5, CL_MEM_READ_ONLY, 3 * cs.bpos * real, bpos);
    MKBUF(6, CL_MEM_READ_ONLY, 15 * cs.slots * real, maps);
    MKBUF(7, CL_MEM_READ_ONLY, 3 * cs.res * real + real, res);
    MKBUF(8, CL_MEM_READ_ONLY, cs.w * real, w);
    /* read through a mapping: no staging copy of the largest array */
    MKBUF(9, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, 3 * cs.out * real, NULL);
    MKBUF(10, CL_MEM_READ_WRITE, (keep ? cs.scratch : 1) * real, NULL);
#undef MKBUF
    nitems = (cl_uint)ii;
    if (keep) {
      err = clSetKernelArg(kern4, 0, sizeof nitems, &nitems);
      for (i = 0; i < 11 && err == CL_SUCCESS; i++)
        err = clSetKernelArg(kern4, (cl_uint)(i + 1), sizeof(cl_mem), &bufs[i]);
    } else {
      err = clSetKernelArg(kern, 0, sizeof nitems, &nitems);
      for (i = 0; i < 10 && err == CL_SUCCESS; i++)
        err = clSetKernelArg(kern, (cl_uint)(i + 1), sizeof(cl_mem), &bufs[i]);
      if (err == CL_SUCCESS)
        err = clSetKernelArg(kern, 11, sizeof advancing, &advancing);
      if (err == CL_SUCCESS)
        err = clSetKernelArg(kern, 12, sizeof correct, &correct);
      if (err == CL_SUCCESS)
        err = clSetKernelArg(kern, 13, sizeof(cl_mem), &bufs[10]);
      if (err == CL_SUCCESS)
        err = clSetKernelArg(kern, 14, sizeof keep, &keep);
    }
    gsize = ((size_t)nitems + 63) / 64 * 64;
    /* an explicit work-group size: left to itself PoCL makes the whole
     * launch one work-group (one core) when it is this small */
    lsize = sls_cl_local_size(keep ? kern4 : kern, dev, 16);
    if (err == CL_SUCCESS)
      err = clEnqueueNDRangeKernel(q, keep ? kern4 : kern, 1, NULL, &gsize, &lsize, 0, NULL, NULL);
    if (err == CL_SUCCESS)
      hout = clEnqueueMapBuffer(q, bufs[9], CL_TRUE, CL_MAP_READ, 0, 3 * cs.out * real, 0, NULL, NULL, &err);
    if (err != CL_SUCCESS) {
      snprintf(msg, sizeof msg, "sweep kernel failed: OpenCL error %d", (int)err);
      say(opt, SLS_LOG_ERROR, msg);
      st = (err == CL_MEM_OBJECT_ALLOCATION_FAILURE || err == CL_OUT_OF_RESOURCES) ? SLS_ERR_DEVICE_MEMORY
                                                                                    : SLS_ERR_OPENCL;
      goto cleanup;
    }
    for (v = v0; v < v1; v++) {
      const sls_volume_t *vol = pl->vols[v];
      size_t n = (vol->nlayers - 1) * vol->ninner, base = desc[DESC * (v - v0)];
      const double o0 = vol->source[0], o1 = vol->source[1], o2 = vol->source[2];
      double *ov = out + 3 * pl->out_off[v];
      if (dbl) {
        const double *h = (const double *)hout + 3 * base;
        for (i = 0; i < n; i++) {
          ov[3 * i] = h[3 * i] + o0;
          ov[3 * i + 1] = h[3 * i + 1] + o1;
          ov[3 * i + 2] = h[3 * i + 2] + o2;
        }
      } else {
        const float *h = (const float *)hout + 3 * base;
        for (i = 0; i < n; i++) {
          ov[3 * i] = (double)h[3 * i] + o0;
          ov[3 * i + 1] = (double)h[3 * i + 1] + o1;
          ov[3 * i + 2] = (double)h[3 * i + 2] + o2;
        }
      }
    }
    clEnqueueUnmapMemObject(q, bufs[9], hout, 0, NULL, NULL);
    hout = NULL;
    for (i = 0; i < 11; i++) {
      clReleaseMemObject(bufs[i]);
      bufs[i] = NULL;
    }
    free(desc); free(item_vol); free(item_first); free(qidx);
    free(caps); free(bpos); free(maps); free(res); free(w);
    desc = item_vol = item_first = qidx = NULL;
    caps = bpos = maps = res = w = NULL;
    v0 = v1;
  }
cleanup:
  if (hout) {
    clEnqueueUnmapMemObject(q, bufs[9], hout, 0, NULL, NULL);
    clFinish(q);
  }
  for (i = 0; i < 11; i++)
    if (bufs[i])
      clReleaseMemObject(bufs[i]);
  free(desc); free(item_vol); free(item_first); free(qidx);
  free(caps); free(bpos); free(maps); free(res); free(w);
  if (kern)
    clReleaseKernel(kern);
  if (kern4)
    clReleaseKernel(kern4);
  if (prog)
    clReleaseProgram(prog);
  free(src);
  return st;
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
