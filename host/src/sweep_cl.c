/* The sweep's launcher (kernels/sweep.cl): the inner-node pass of a plan,
 * chunk by chunk of volumes (each chunk fits the device memory budget):
 * plan a chunk, pack it, upload it, launch one kernel, read the inner
 * nodes back.  The descriptor, map slots and buffers are named in
 * kernels/sweep_layout.h, which the kernels share. */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "opencl_layer.h"
#include "sweep_internal.h"
#include "sweep_layout.h"

/* Element counts of a chunk of volumes, per packed array. */
typedef struct chunk_size {
  size_t items, caps, bpos, slots, res, w, out, scratch;
} chunk_size_t;

/* A chunk: volumes [v0, v1) of the plan. */
typedef struct sweep_chunk {
  size_t v0, v1;
  chunk_size_t cs;
  int keep; /* caps mode with correction keeps each inner node's weights */
  int dbl;
  size_t real; /* bytes of a real */
} sweep_chunk_t;

/* Host arrays of one chunk, in the order of enum sls_sweep_buf. */
typedef struct sweep_pack {
  void *arr[SLS_SB_COUNT];
  size_t bytes[SLS_SB_COUNT];
  size_t nitems;
} sweep_pack_t;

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
  return real *
      (3 * c->caps + 3 * c->bpos + SLS_SM_COUNT * c->slots + 3 * c->res + c->w + 3 * c->out + (keep ? c->scratch : 0)) +
      sizeof(cl_uint) * (SLS_SD_COUNT * nvol + 2 * c->items + nvol + c->items);
}

/* Every index the kernel forms stays a 32-bit value. */
static int fits_uint(const chunk_size_t *c, int keep)
{
  return c->items < UINT_MAX && c->caps < UINT_MAX / 3 && c->bpos < UINT_MAX / 3 &&
      c->slots < UINT_MAX / SLS_SM_COUNT && c->res < UINT_MAX / 3 && c->out < UINT_MAX / 3 &&
      (!keep || c->scratch < UINT_MAX);
}

/* Grow the chunk from ch->v0 while it fits; without the kept weights when
 * not even one volume fits with them.  SLS_ERR_DEVICE_MEMORY when one
 * volume alone does not fit. */
static sls_status_t plan_chunk(sls_opencl_t *cl, const sls_sweep_plan_t *pl, size_t budget, size_t max_alloc,
                               sweep_chunk_t *ch)
{
  const int want_keep = pl->mode == SLS_SWEEP_CAPS && pl->correction;
  for (ch->keep = want_keep;; ch->keep = 0) {
    memset(&ch->cs, 0, sizeof ch->cs);
    for (ch->v1 = ch->v0; ch->v1 < pl->count; ch->v1++) {
      chunk_size_t t = ch->cs;
      volume_size(pl->vols[ch->v1], &t);
      if (!fits_uint(&t, ch->keep) || chunk_bytes(&t, ch->v1 - ch->v0 + 1, ch->real, ch->keep) > budget ||
          3 * ch->real * (t.res > t.out ? t.res : t.out) > max_alloc || (ch->keep && ch->real * t.scratch > max_alloc))
        break;
      ch->cs = t;
    }
    if (ch->v1 > ch->v0 || !ch->keep)
      break;
  }
  if (ch->v1 > ch->v0)
    return SLS_OK;
  sls_cl_logf(cl, SLS_LOG_ERROR, "volume %zu does not fit the device memory budget of %zu bytes", ch->v0, budget);
  return SLS_ERR_DEVICE_MEMORY;
}

static void pack_free(sweep_pack_t *pk)
{
  int b;
  for (b = 0; b < SLS_SB_COUNT; b++)
    free(pk->arr[b]);
  memset(pk, 0, sizeof *pk);
}

static sls_status_t pack_alloc(sweep_pack_t *pk, const sweep_chunk_t *ch)
{
  const chunk_size_t *c = &ch->cs;
  const size_t nv = ch->v1 - ch->v0, u = sizeof(cl_uint), r = ch->real;
  int b;
  memset(pk, 0, sizeof *pk);
  pk->bytes[SLS_SB_ITEM_VOL] = c->items * u;
  pk->bytes[SLS_SB_ITEM_FIRST] = nv * u;
  pk->bytes[SLS_SB_DESC] = SLS_SD_COUNT * nv * u;
  pk->bytes[SLS_SB_QIDX] = c->items * u;
  pk->bytes[SLS_SB_CAPS] = 3 * c->caps * r;
  pk->bytes[SLS_SB_BPOS] = 3 * c->bpos * r;
  pk->bytes[SLS_SB_MAPS] = SLS_SM_COUNT * c->slots * r;
  pk->bytes[SLS_SB_RES] = 3 * c->res * r;
  pk->bytes[SLS_SB_WEIGHTS] = c->w * r;
  /* 8 spare bytes: a buffer is never smaller than 8 bytes (sls_cl_buffer) */
  for (b = 0; b < SLS_SB_NODES; b++)
    if (!(pk->arr[b] = calloc(1, pk->bytes[b] + 8))) {
      pack_free(pk);
      return SLS_ERR_NO_MEMORY;
    }
  /* the output and the scratch live on the device only */
  pk->bytes[SLS_SB_NODES] = 3 * c->out * r;
  pk->bytes[SLS_SB_SCRATCH] = (ch->keep ? c->scratch : 1) * r;
  return SLS_OK;
}

static void put(void *arr, size_t i, double x, int dbl)
{
  if (dbl)
    ((double *)arr)[i] = x;
  else
    ((float *)arr)[i] = (float)x;
}

/* Running offsets into the packed arrays while volumes are added. */
typedef struct pack_at {
  size_t item, cap, bpos, slot, res, w, out, qidx, scratch;
} pack_at_t;

/* Volume v's descriptor, work-items, caps, boundary blocks, maps,
 * residuals and weights.  Coordinates are relative to the volume's first
 * source node: float keeps its digits for the volume's own extent, not for
 * its distance from 0. */
static void pack_volume(sweep_pack_t *pk, const sweep_chunk_t *ch, const sls_sweep_plan_t *pl, size_t v, pack_at_t *at)
{
  const sls_volume_t *vol = pl->vols[v];
  const size_t L = vol->nlayers, N = vol->nnodes, B = vol->nboundary, Q = vol->ninner;
  const double *o = vol->source;
  const int dbl = ch->dbl;
  cl_uint *d = (cl_uint *)pk->arr[SLS_SB_DESC] + SLS_SD_COUNT * (v - ch->v0);
  size_t i, k, s, a;
  d[SLS_SD_OUT] = (cl_uint)at->out;
  d[SLS_SD_N] = (cl_uint)N;
  d[SLS_SD_Q] = (cl_uint)Q;
  d[SLS_SD_L] = (cl_uint)L;
  d[SLS_SD_B] = (cl_uint)B;
  d[SLS_SD_QIDX] = (cl_uint)at->qidx;
  d[SLS_SD_BPOS] = (cl_uint)at->bpos;
  d[SLS_SD_MAPS] = (cl_uint)at->slot;
  d[SLS_SD_CAPS] = (cl_uint)at->cap;
  d[SLS_SD_WEIGHTS] = (cl_uint)at->w;
  d[SLS_SD_RES] = (cl_uint)at->res;
  d[SLS_SD_SCRATCH] = (cl_uint)at->scratch;
  at->scratch += Q * B;
  /* sls_sweep_caps4 (keep) takes the inner nodes 4 at a time */
  ((cl_uint *)pk->arr[SLS_SB_ITEM_FIRST])[v - ch->v0] = (cl_uint)at->item;
  for (i = 0; i < Q; i++) {
    if (!ch->keep || i % 4 == 0)
      ((cl_uint *)pk->arr[SLS_SB_ITEM_VOL])[at->item++] = (cl_uint)(v - ch->v0);
    ((cl_uint *)pk->arr[SLS_SB_QIDX])[at->qidx++] = (cl_uint)vol->inner[i];
  }
  for (i = 0; i < N; i++)
    for (a = 0; a < 3; a++) {
      put(pk->arr[SLS_SB_CAPS], 3 * (at->cap + i) + a, vol->source[3 * i + a] - o[a], dbl);
      put(pk->arr[SLS_SB_CAPS], 3 * (at->cap + N + i) + a, vol->target[3 * i + a] - o[a], dbl);
    }
  at->cap += 2 * N;
  for (k = 0; k <= L; k++, at->bpos += B)
    for (i = 0; i < B; i++) {
      const double *p = sls_volume_boundary_position(vol, k, i);
      for (a = 0; a < 3; a++)
        put(pk->arr[SLS_SB_BPOS], 3 * at->bpos + a * B + i, p[a] - o[a], dbl);
    }
  for (s = 0; s < 2 * (L - 1); s++, at->slot++) {
    const double *m = pl->maps + SLS_SM_COUNT * (pl->slot_off[v] + s);
    for (a = 0; a < 9; a++)
      put(pk->arr[SLS_SB_MAPS], SLS_SM_COUNT * at->slot + SLS_SM_A + a, m[SLS_SM_A + a], dbl);
    for (a = 0; a < 3; a++) {
      put(pk->arr[SLS_SB_MAPS], SLS_SM_COUNT * at->slot + SLS_SM_C + a, m[SLS_SM_C + a] - o[a], dbl);
      put(pk->arr[SLS_SB_MAPS], SLS_SM_COUNT * at->slot + SLS_SM_E + a, m[SLS_SM_E + a] - o[a], dbl);
    }
  }
  for (s = 0; s < 2 * (L - 1); s++, at->res += B) {
    const double *e = pl->res + 3 * (pl->res_off[v] + s * B);
    for (i = 0; i < B; i++)
      for (a = 0; a < 3; a++)
        put(pk->arr[SLS_SB_RES], 3 * at->res + a * B + i, e[3 * i + a], dbl);
  }
  for (k = 0; k <= L; k++)
    put(pk->arr[SLS_SB_WEIGHTS], at->w++, pl->weights[pl->w_off[v] + k], dbl);
  at->out += (L - 1) * Q;
}

static void pack_chunk(sweep_pack_t *pk, const sweep_chunk_t *ch, const sls_sweep_plan_t *pl)
{
  pack_at_t at;
  size_t v;
  memset(&at, 0, sizeof at);
  for (v = ch->v0; v < ch->v1; v++)
    pack_volume(pk, ch, pl, v, &at);
  pk->nitems = at.item;
}

/* The device buffers of a chunk: inputs copied from the pack, the output
 * read-write (the second direction adds into it) and read through a
 * mapping, so that the largest array needs no staging copy. */
static sls_status_t upload(sls_opencl_t *cl, const sweep_pack_t *pk, cl_mem *bufs)
{
  static const char *const names[SLS_SB_COUNT] = {"item volumes",  "item firsts",     "descriptors", "inner nodes",
                                                  "caps",          "boundary blocks", "maps",        "residuals",
                                                  "layer weights", "sweep output",    "kept weights"};
  sls_status_t st = SLS_OK;
  int b;
  for (b = 0; b < SLS_SB_COUNT && st == SLS_OK; b++) {
    const int in = b < SLS_SB_NODES;
    const cl_mem_flags fl = in ? CL_MEM_READ_ONLY
        : b == SLS_SB_NODES    ? CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR
                               : CL_MEM_READ_WRITE;
    st = sls_cl_buffer(cl, fl, pk->bytes[b], in ? pk->arr[b] : NULL, &bufs[b], names[b]);
  }
  return st;
}

static sls_status_t launch(sls_opencl_t *cl, const sls_cl_program_t *prog, const sls_sweep_plan_t *pl,
                           const sweep_chunk_t *ch, const sweep_pack_t *pk, const cl_mem *bufs)
{
  const int advancing = pl->mode == SLS_SWEEP_ADVANCING, correct = pl->correction, keep = ch->keep;
  const cl_uint nitems = (cl_uint)pk->nitems;
  cl_kernel k = prog->k[keep ? SLS_CLK_SWEEP_CAPS4 : SLS_CLK_SWEEP_INNER];
  sls_cl_arg_t args[1 + SLS_SB_COUNT + 3];
  size_t n = 0, gsize, lsize;
  int b;
  sls_status_t st;
  args[n++] = (sls_cl_arg_t)SLS_CL_ARG(nitems);
  for (b = 0; b < SLS_SB_COUNT; b++)
    args[n++] = (sls_cl_arg_t)SLS_CL_ARG(bufs[b]);
  if (!keep) {
    args[n++] = (sls_cl_arg_t)SLS_CL_ARG(advancing);
    args[n++] = (sls_cl_arg_t)SLS_CL_ARG(correct);
    args[n++] = (sls_cl_arg_t)SLS_CL_ARG(keep);
  }
  if ((st = sls_cl_set_args(cl, k, args, n, "the sweep kernel")) != SLS_OK)
    return st;
  gsize = sls_cl_round_up(pk->nitems, 64);
  /* an explicit work-group size: left to itself PoCL makes the whole
   * launch one work-group (one core) when it is this small */
  lsize = sls_cl_local_size(k, cl->dev, 16);
  return sls_cl_launch(cl, k, gsize, lsize, 0, NULL, NULL, "the sweep kernel");
}

/* Map the output, add each volume's origin back into out, unmap. */
static sls_status_t download(sls_opencl_t *cl, const sweep_chunk_t *ch, const sweep_pack_t *pk,
                             const sls_sweep_plan_t *pl, cl_mem nodes, double *out)
{
  const cl_uint *desc = pk->arr[SLS_SB_DESC];
  cl_int err = CL_SUCCESS;
  void *h = clEnqueueMapBuffer(cl->queue, nodes, CL_TRUE, CL_MAP_READ, 0, pk->bytes[SLS_SB_NODES], 0, NULL, NULL, &err);
  sls_status_t st = sls_cl_check(cl, h ? err : CL_MAP_FAILURE, "mapping the sweep output");
  size_t v, i;
  int a;
  if (st != SLS_OK)
    return st;
  for (v = ch->v0; v < ch->v1; v++) {
    const sls_volume_t *vol = pl->vols[v];
    const size_t n = 3 * (vol->nlayers - 1) * vol->ninner, base = 3 * (size_t)desc[SLS_SD_COUNT * (v - ch->v0)];
    double *ov = out + 3 * pl->out_off[v];
    for (i = 0; i < n; i += 3)
      for (a = 0; a < 3; a++)
        ov[i + a] =
            (ch->dbl ? ((const double *)h)[base + i + a] : (double)((const float *)h)[base + i + a]) + vol->source[a];
  }
  st = sls_cl_check(cl, clEnqueueUnmapMemObject(cl->queue, nodes, h, 0, NULL, NULL), "unmapping the sweep output");
  if (st == SLS_OK)
    st = sls_cl_check(cl, clFinish(cl->queue), "clFinish");
  return st;
}

/* One chunk: pack, upload, launch, download. */
static sls_status_t run_chunk(sls_opencl_t *cl, const sls_cl_program_t *prog, const sls_sweep_plan_t *pl,
                              const sweep_chunk_t *ch, double *out)
{
  sweep_pack_t pk;
  cl_mem bufs[SLS_SB_COUNT] = {NULL};
  sls_status_t st;
  int b;
  if ((st = pack_alloc(&pk, ch)) != SLS_OK)
    return st;
  pack_chunk(&pk, ch, pl);
  if ((st = upload(cl, &pk, bufs)) != SLS_OK)
    goto release_buffers;
  if ((st = launch(cl, prog, pl, ch, &pk, bufs)) != SLS_OK)
    goto release_buffers;
  st = download(cl, ch, &pk, pl, bufs[SLS_SB_NODES], out);
release_buffers:
  if (st != SLS_OK)
    clFinish(cl->queue); /* nothing may still use the buffers */
  for (b = 0; b < SLS_SB_COUNT; b++)
    sls_cl_release(&bufs[b]);
  pack_free(&pk);
  return st;
}

sls_status_t sls_sweep_inner_cl(sls_opencl_t *cl, const sls_sweep_plan_t *pl, const sls_options_t *opt, double *out)
{
  const sls_cl_program_t *prog;
  sls_cl_log_scope_t scope;
  sweep_chunk_t ch;
  size_t budget, max_alloc;
  sls_status_t st;
  if (!cl || !pl || !opt || (!out && pl->count))
    return SLS_ERR_INVALID_ARGUMENT;
  sls_cl_log_enter(cl, opt->log, opt->log_user, &scope);
  memset(&ch, 0, sizeof ch);
  ch.dbl = sls_cl_runs_double(cl, opt->precision);
  ch.real = ch.dbl ? sizeof(double) : sizeof(float);
  if ((st = sls_cl_program(cl, SLS_CL_PROG_SWEEP, ch.dbl ? SLS_CL_DOUBLE : SLS_CL_FLOAT, &prog)) != SLS_OK)
    goto leave;
  budget = sls_cl_memory_budget(cl, opt, &max_alloc);
  for (ch.v0 = 0; ch.v0 < pl->count; ch.v0 = ch.v1) {
    if ((st = plan_chunk(cl, pl, budget, max_alloc, &ch)) != SLS_OK)
      break;
    if (ch.cs.items && (st = run_chunk(cl, prog, pl, &ch, out)) != SLS_OK)
      break;
  }
leave:
  sls_cl_log_leave(cl, &scope);
  return st;
}
