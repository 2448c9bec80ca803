/* The projector's launcher (opencl_project.h) and sls_project_opencl.
 *
 * Per chunk: sls_moments (+ _tail) and sls_combine reduce the pairs of
 * every problem to its moments, sls_solve_<functional> builds the maps,
 * sls_residual (+ _tail) sums the boundary residuals per segment, sls_apply
 * (+ _tail) maps and checks the inner points: a fixed number of launches
 * whatever the number of problems.  Device indices are 32-bit offsets
 * relative to the chunk's first problem, loop, pair and inner point.
 *
 * Coordinates: a double program reads the caller's x, y, z (in place on a
 * host-memory device) and writes the mapped points in double.  A float
 * program does the same through the FLOAT_IO_DOUBLE variant where the
 * device has fp64 and shares host memory: the kernels subtract each
 * problem's origin in double and round, so no host pass is needed.  Else
 * (no fp64, or a device with its own memory, where float halves the
 * transfers) the host shifts each problem to its first point in double
 * and rounds, on all cores, and adds the shift back afterwards; G uses
 * the x shift for y too (the kernels then see oy - ox in y's first point).
 * Either way large offsets with small features survive single precision. */
#include <sweepls/opencl.h>

#include "opencl_project.h"
#include "project_layout.h"
#include "sls_parallel.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The device buffers of a set, in the order the kernels name them. */
enum {
  PB_PROB_LOOP,
  PB_LOOP_PAIR,
  PB_PROB_INNER,
  PB_PROB_SEG,
  PB_SEG_PROB,
  PB_SEG_FIRST,
  PB_TILE_PROB,
  PB_U,
  PB_X,
  PB_Y,
  PB_Z,
  PB_OUT,
  PB_PART,
  PB_RPART,
  PB_ZBAD,
  PB_MOM,
  PB_MAP,
  PB_STATUS,
  PB_CASE,
  PB_COUNT
};
static const char *const pb_names[PB_COUNT] = {"problem loops",
                                               "loop pairs",
                                               "problem inner points",
                                               "problem segments",
                                               "segment problems",
                                               "segment firsts",
                                               "apply tiles",
                                               "user vectors",
                                               "x",
                                               "y",
                                               "z",
                                               "mapped points",
                                               "partial moments",
                                               "partial residuals",
                                               "inner point checks",
                                               "moments",
                                               "maps",
                                               "statuses",
                                               "cases"};
/* staging index of x, y, z, out */
enum { ST_X, ST_Y, ST_Z, ST_OUT, ST_COUNT };

#define SLS_NSETS 2
/* Largest element counts a chunk may have so that every 32-bit index the
 * kernels form (3 * pair, 3 * inner, ...) stays below 2^32. */
#define SLS_MAX_IDX ((size_t)0xFFFFFFFFu / 64u)
/* Pipelined transfers: chunks of about this many bytes, so that a large
 * batch has several to overlap. */
#define SLS_PIPE_CHUNK ((size_t)48 << 20)

/* Kept in the backend: the device buffers of both sets and the transfer
 * queues, reused across calls. */
struct sls_cl_project {
  sls_cl_buf_t buf[SLS_NSETS][PB_COUNT];
  cl_command_queue q_up, q_down;
};

void sls_cl_project_free(struct sls_cl_project *p)
{
  int s, b;
  if (!p)
    return;
  for (s = 0; s < SLS_NSETS; s++)
    for (b = 0; b < PB_COUNT; b++)
      sls_cl_buf_release(&p->buf[s][b]);
  if (p->q_up)
    clReleaseCommandQueue(p->q_up);
  if (p->q_down)
    clReleaseCommandQueue(p->q_down);
  free(p);
}

/* A chunk: problems [p0, p0 + np) and what they own. */
typedef struct proj_chunk {
  size_t p0, lb, ib, zb; /* first problem, loop, pair, inner point (batch indices) */
  size_t np, npad, nl, npairs, ninner;
  size_t nseg, nmain; /* pair segments; the first nmain need no clamping */
  size_t ntiles;      /* sls_apply's tiles */
} proj_chunk_t;

/* The host side of a buffer set. */
typedef struct proj_set {
  size_t chunk;       /* the chunk it holds (SIZE_MAX: none) */
  cl_uint *h[PB_U];   /* packed offsets and segments, indexed by PB_* */
  cl_uint *prob_pair; /* host only: each problem's first pair */
  void *u, *mom, *map, *rpart;
  cl_int *status, *kase, *zbad;
  void *stage[ST_COUNT];    /* x, y, z, out staging; NULL where the caller's arrays serve */
  cl_mem pinned[ST_COUNT];  /* pipelined: the pinned buffers behind stage[] */
  cl_mem wrap[ST_COUNT];    /* zero-copy: the chunk's x, y, z, out over host memory */
  cl_mem dev[PB_COUNT];     /* the buffers this chunk's kernels use */
  cl_event up, kdone, down; /* the chunk's last upload, last kernel, last download */
} proj_set_t;

struct sls_cl_run {
  sls_opencl_t *cl;
  sls_batch_view_t b;
  sls_options_t opt;
  sls_result_t *results;
  double *mapped;
  const sls_cl_program_t *prog;
  int io_double;  /* the device's x, y, z, out are double */
  int host_shift; /* float arrays, shifted and rounded by the host */
  int pipelined;
  int fn;
  double tau;
  size_t rs, ins;        /* bytes of real_t, of in_t */
  cl_uint lanes, alanes; /* work-group sizes: moments and residual; apply */
  proj_chunk_t *chunks;
  size_t nchunks, nsets;
  proj_chunk_t max; /* the largest count of each kind over the chunks */
  proj_set_t set[SLS_NSETS];
};

size_t sls_cl_run_nchunks(const sls_cl_run_t *r) { return r->nchunks; }
int sls_cl_run_pipelined(const sls_cl_run_t *r) { return r->pipelined; }
size_t sls_cl_run_io_bytes(const sls_cl_run_t *r) { return r->ins; }

/* ------------------------------------------------------------------ */
/* Planning                                                             */

static size_t prob_pairs(const sls_batch_view_t *b, size_t p)
{
  return b->pair_ptr[b->loop_ptr[p + 1]] - b->pair_ptr[b->loop_ptr[p]];
}

static size_t prob_inner(const sls_batch_view_t *b, size_t p) { return b->inner_ptr[p + 1] - b->inner_ptr[p]; }

/* Work-group size for segments of a batch whose typical problem (the
 * median of up to 1025 evenly sampled ones) has `count` elements: the
 * power of two whose segments of SLS_SEG_K per work-item come closest,
 * within [SLS_SEG_MIN_LANES (32 on a GPU, a warp), SLS_SEG_MAX_LANES]. */
/* The segment width: fixed per kind of device, never taken from the batch,
 * so that a problem's sums (and so its last bits) do not depend on which
 * other problems share its batch: a sweep in groups, on several ranks or
 * in one piece gives the same nodes.  8 lanes on a CPU device (PoCL showed
 * no trend from 8 to 64, bench/README.md), a warp of 32 on a GPU. */
static cl_uint pick_lanes(int gpu)
{
  const char *force = getenv("SWEEPLS_SEG_LANES"); /* tests: force the shape (8, 16, 32 or 64) */
  if (force && (!strcmp(force, "8") || !strcmp(force, "16") || !strcmp(force, "32") || !strcmp(force, "64")))
    return (cl_uint)atoi(force);
  return gpu ? 32 : SLS_SEG_MIN_LANES;
}

static size_t nseg_of(size_t count, cl_uint lanes) { return (count + SLS_SEG_K * lanes - 1) / (SLS_SEG_K * lanes); }

static size_t ntiles_of(size_t ninner, cl_uint alanes)
{
  return (ninner + SLS_APPLY_K * alanes - 1) / (SLS_APPLY_K * alanes);
}

/* Device bytes of a chunk (segment counts included). */
static size_t chunk_bytes(const sls_cl_run_t *r, const proj_chunk_t *c)
{
  const size_t npad = sls_cl_round_up(c->np, 64), rs = r->rs;
  return (c->np + 1) * 4 * 3 + (c->nl + 1) * 4 + npad * (6 + SLS_MF_COUNT + SLS_PF_COUNT) * rs + npad * 8 +
      c->npairs * 6 * r->ins + c->ninner * 6 * r->ins + (c->np + 1) * 4 + c->nseg * (8 + (SLS_PT_COUNT + 1) * rs) +
      ntiles_of(c->ninner, r->alanes) * 4 + 1024;
}

static int chunk_add(const sls_cl_run_t *r, proj_chunk_t *c, size_t p)
{
  const sls_batch_view_t *b = &r->b;
  c->np++;
  c->nl += b->loop_ptr[p + 1] - b->loop_ptr[p];
  c->npairs += prob_pairs(b, p);
  c->ninner += prob_inner(b, p);
  c->nseg += nseg_of(prob_pairs(b, p), r->lanes);
  c->ntiles = ntiles_of(c->ninner, r->alanes);
  return c->np <= SLS_MAX_IDX && c->nl <= SLS_MAX_IDX && c->npairs <= SLS_MAX_IDX && c->ninner <= SLS_MAX_IDX;
}

static size_t zmax(size_t a, size_t b) { return a > b ? a : b; }

static void chunk_max(proj_chunk_t *m, const proj_chunk_t *c)
{
  m->np = zmax(m->np, c->np);
  m->nl = zmax(m->nl, c->nl);
  m->npairs = zmax(m->npairs, c->npairs);
  m->ninner = zmax(m->ninner, c->ninner);
  m->nseg = zmax(m->nseg, c->nseg);
  m->ntiles = zmax(m->ntiles, c->ntiles);
}

/* Greedy runs of whole problems of at most target bytes (a problem alone
 * whenever it fits the set's budget). */
static sls_status_t plan_greedy(sls_cl_run_t *r, size_t target, size_t set_budget)
{
  const sls_batch_view_t *b = &r->b;
  size_t p0 = 0, cap = 0;
  r->nchunks = 0;
  memset(&r->max, 0, sizeof r->max);
  while (p0 < b->nproblems) {
    proj_chunk_t c, t;
    size_t p = p0;
    memset(&c, 0, sizeof c);
    c.p0 = p0;
    for (; p < b->nproblems; p++, c = t) {
      t = c;
      if (!chunk_add(r, &t, p) || (chunk_bytes(r, &t) > target && !(c.np == 0 && chunk_bytes(r, &t) <= set_budget)))
        break;
    }
    if (p == p0) {
      sls_cl_logf(r->cl, SLS_LOG_ERROR, "problem %zu does not fit the device memory budget of %zu bytes on its own", p0,
                  set_budget);
      return SLS_ERR_DEVICE_MEMORY;
    }
    if (r->nchunks == cap) {
      proj_chunk_t *n = realloc(r->chunks, (cap = cap ? 2 * cap : 16) * sizeof *n);
      if (!n)
        return SLS_ERR_NO_MEMORY;
      r->chunks = n;
    }
    r->chunks[r->nchunks++] = c;
    chunk_max(&r->max, &c);
    p0 = p;
  }
  return SLS_OK;
}

/* The buffers are sized for the largest chunk of each kind, and those
 * maxima may come from different chunks: plan again with a smaller target
 * until the sets together fit the budget. */
static sls_status_t plan(sls_cl_run_t *r, size_t budget)
{
  const size_t set_budget = budget / r->nsets;
  size_t target = set_budget, i;
  sls_status_t st = SLS_OK;
  int attempt;
  if (r->pipelined && target > SLS_PIPE_CHUNK)
    target = SLS_PIPE_CHUNK;
  for (attempt = 0; attempt < 8; attempt++) {
    size_t need;
    if ((st = plan_greedy(r, target, set_budget)) != SLS_OK)
      return st;
    need = chunk_bytes(r, &r->max);
    if (need <= set_budget)
      break;
    target = (size_t)((double)target * 0.9 * (double)set_budget / (double)need);
  }
  for (i = 0; i < r->nchunks; i++) {
    proj_chunk_t *c = &r->chunks[i];
    const sls_batch_view_t *b = &r->b;
    c->npad = sls_cl_round_up(c->np, 64);
    c->lb = b->loop_ptr[c->p0];
    c->ib = b->pair_ptr[c->lb];
    c->zb = b->inner_ptr[c->p0];
  }
  r->max.npad = sls_cl_round_up(r->max.np, 64);
  if (r->nchunks > 1)
    sls_cl_logf(r->cl, SLS_LOG_DEBUG, "batch of %zu problems split into %zu chunks (budget %zu bytes%s)",
                r->b.nproblems, r->nchunks, budget, r->pipelined ? ", pipelined" : "");
  return st;
}

/* ------------------------------------------------------------------ */
/* Buffer sets                                                          */

static sls_status_t pin_stage(sls_cl_run_t *r, proj_set_t *s, int k, size_t bytes)
{
  sls_opencl_t *cl = r->cl;
  cl_int err = CL_SUCCESS;
  sls_status_t st =
      sls_cl_buffer(cl, CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR, bytes, NULL, &s->pinned[k], "pinned staging");
  if (st != SLS_OK)
    return st;
  s->stage[k] = clEnqueueMapBuffer(cl->queue, s->pinned[k], CL_TRUE, CL_MAP_READ | CL_MAP_WRITE, 0,
                                   bytes < 8 ? 8 : bytes, 0, NULL, NULL, &err);
  return sls_cl_check(cl, s->stage[k] ? err : CL_MAP_FAILURE, "mapping pinned staging");
}

/* Staging for x, y, z, out: the float host shift writes there, and
 * pipelined transfers go through pinned memory; zero-copy double needs
 * none (the kernels use the caller's arrays). */
static sls_status_t stage_alloc(sls_cl_run_t *r, proj_set_t *s)
{
  const size_t bytes[ST_COUNT] = {3 * r->max.npairs * r->ins, 3 * r->max.npairs * r->ins, 3 * r->max.ninner * r->ins,
                                  3 * r->max.ninner * r->ins};
  sls_status_t st;
  int k;
  if (!r->host_shift && !r->pipelined)
    return SLS_OK;
  for (k = 0; k < ST_COUNT; k++) {
    if (r->pipelined)
      st = pin_stage(r, s, k, bytes[k]);
    else
      st = (s->stage[k] = malloc(bytes[k] + 8)) ? SLS_OK : SLS_ERR_NO_MEMORY;
    if (st != SLS_OK)
      return st;
  }
  return SLS_OK;
}

/* Host arrays at the largest chunk's sizes. */
static sls_status_t host_alloc(sls_cl_run_t *r, proj_set_t *s)
{
  const proj_chunk_t *m = &r->max;
  const size_t n[PB_U] = {m->np + 1, m->nl + 1, m->np + 1, m->np + 1, m->nseg, m->nseg, m->ntiles};
  int k;
  for (k = 0; k < PB_U; k++)
    if (!(s->h[k] = malloc((n[k] + 1) * sizeof(cl_uint))))
      return SLS_ERR_NO_MEMORY;
  s->prob_pair = malloc((m->np + 1) * sizeof(cl_uint));
  s->u = calloc(1, 6 * m->npad * r->rs + 8);
  s->mom = malloc(6 * m->npad * r->rs + 8);
  s->map = malloc(SLS_PF_COUNT * m->npad * r->rs + 8);
  s->rpart = malloc(m->nseg * r->rs + 8);
  s->zbad = malloc(m->npad * sizeof(cl_int) + 8);
  s->status = malloc(m->npad * sizeof(cl_int) + 8);
  s->kase = malloc(m->npad * sizeof(cl_int) + 8);
  if (!s->prob_pair || !s->u || !s->mom || !s->map || !s->rpart || !s->zbad || !s->status || !s->kase)
    return SLS_ERR_NO_MEMORY;
  return stage_alloc(r, s);
}

/* The device buffers of set si (cached in the backend, grown as needed);
 * zero-copy runs wrap x, y, z, out per chunk instead. */
static sls_status_t device_alloc(sls_cl_run_t *r, int si)
{
  const proj_chunk_t *m = &r->max;
  const size_t u = sizeof(cl_uint), rs = r->rs, ins = r->ins;
  const size_t bytes[PB_COUNT] = {(m->np + 1) * u,
                                  (m->nl + 1) * u,
                                  (m->np + 1) * u,
                                  (m->np + 1) * u,
                                  m->nseg * u,
                                  m->nseg * u,
                                  m->ntiles * u,
                                  6 * m->npad * rs,
                                  3 * m->npairs * ins,
                                  3 * m->npairs * ins,
                                  3 * m->ninner * ins,
                                  3 * m->ninner * ins,
                                  SLS_PT_COUNT * m->nseg * rs,
                                  m->nseg * rs,
                                  m->npad * u,
                                  SLS_MF_COUNT * m->npad * rs,
                                  SLS_PF_COUNT * m->npad * rs,
                                  m->npad * sizeof(cl_int),
                                  m->npad * sizeof(cl_int)};
  sls_cl_buf_t *buf = r->cl->project->buf[si];
  sls_status_t st;
  int k;
  for (k = 0; k < PB_COUNT; k++) {
    const int coords = k == PB_X || k == PB_Y || k == PB_Z || k == PB_OUT;
    if (coords && !r->pipelined)
      continue; /* zero-copy: sls_cl_buf_reserve below only for empty arrays */
    if ((st = sls_cl_buf_reserve(r->cl, &buf[k], CL_MEM_READ_WRITE, bytes[k], pb_names[k])) != SLS_OK)
      return st;
  }
  if (!r->pipelined)
    for (k = PB_X; k <= PB_OUT; k++)
      if ((st = sls_cl_buf_reserve(r->cl, &buf[k], CL_MEM_READ_WRITE, 64, pb_names[k])) != SLS_OK)
        return st;
  return SLS_OK;
}

static void release_event(cl_event *e)
{
  if (*e)
    clReleaseEvent(*e);
  *e = NULL;
}

static void release_events(proj_set_t *s)
{
  release_event(&s->up);
  release_event(&s->kdone);
  release_event(&s->down);
}

static void set_free(sls_cl_run_t *r, proj_set_t *s)
{
  int k;
  for (k = 0; k < PB_U; k++)
    free(s->h[k]);
  free(s->prob_pair);
  free(s->u);
  free(s->mom);
  free(s->map);
  free(s->rpart);
  free(s->zbad);
  free(s->status);
  free(s->kase);
  for (k = 0; k < ST_COUNT; k++) {
    if (s->pinned[k] && s->stage[k])
      clEnqueueUnmapMemObject(r->cl->queue, s->pinned[k], s->stage[k], 0, NULL, NULL);
    else
      free(s->stage[k]);
    sls_cl_release(&s->pinned[k]);
    sls_cl_release(&s->wrap[k]);
  }
  release_events(s);
  memset(s, 0, sizeof *s);
}

/* Extra in-order queues on the caller's context for pipelined transfers. */
static sls_status_t transfer_queues(sls_opencl_t *cl)
{
  struct sls_cl_project *p = cl->project;
  cl_int err = CL_SUCCESS;
  if (!p->q_up)
    p->q_up = clCreateCommandQueue(cl->ctx, cl->dev, 0, &err);
  if (err == CL_SUCCESS && !p->q_down)
    p->q_down = clCreateCommandQueue(cl->ctx, cl->dev, 0, &err);
  return sls_cl_check(cl, err, "creating the transfer queues");
}

/* ------------------------------------------------------------------ */
/* A run                                                                */

/* SWEEPLS_TRANSFER=pipeline or zero-copy overrides what the device's
 * memory suggests (for tests: either path runs on any device). */
static int pipelined_transfers(const sls_opencl_t *cl)
{
  const char *e = getenv("SWEEPLS_TRANSFER");
  if (e && strcmp(e, "pipeline") == 0)
    return 1;
  if (e && strcmp(e, "zero-copy") == 0)
    return 0;
  return !cl->host_unified;
}

static sls_status_t check_call(const sls_batch_view_t *b, const sls_options_t *opt, const sls_result_t *results,
                               const double *mapped)
{
  sls_status_t st = sls_batch_view_validate(b);
  if (st != SLS_OK)
    return st;
  if ((!results && b->nproblems) || (!mapped && sls_batch_view_ninner(b)) || !(opt->tau >= 0) ||
      (opt->functional == SLS_FUNCTIONAL_H_USER && !b->u && b->nproblems) || (int)opt->functional < 0 ||
      opt->functional > SLS_FUNCTIONAL_H_USER)
    return SLS_ERR_INVALID_ARGUMENT;
  return SLS_OK;
}

/* Program variant, arrays and transfers for this device and precision. */
static sls_status_t choose_program(sls_cl_run_t *r)
{
  sls_opencl_t *cl = r->cl;
  const int dbl = sls_cl_runs_double(cl, r->opt.precision);
  sls_options_t o2 = r->opt;
  sls_cl_variant_t v;
  r->pipelined = pipelined_transfers(cl);
  v = dbl ? SLS_CL_DOUBLE : (cl->has_fp64 && !r->pipelined ? SLS_CL_FLOAT_IO_DOUBLE : SLS_CL_FLOAT);
  r->io_double = v != SLS_CL_FLOAT;
  r->host_shift = v == SLS_CL_FLOAT;
  r->rs = dbl ? sizeof(double) : sizeof(float);
  r->ins = r->io_double ? sizeof(double) : sizeof(float);
  /* the rank threshold of the precision that really runs */
  o2.precision = dbl ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
  r->tau = sls_options_effective_tau(&o2);
  r->fn = (int)r->opt.functional;
  return sls_cl_program(cl, SLS_CL_PROG_PROJECT, v, &r->prog);
}

static sls_status_t run_alloc(sls_cl_run_t *r)
{
  sls_status_t st;
  size_t s;
  if (!r->cl->project && !(r->cl->project = calloc(1, sizeof *r->cl->project)))
    return SLS_ERR_NO_MEMORY;
  if (r->pipelined && (st = transfer_queues(r->cl)) != SLS_OK)
    return st;
  for (s = 0; s < r->nsets; s++) {
    r->set[s].chunk = SIZE_MAX;
    if ((st = host_alloc(r, &r->set[s])) != SLS_OK || (st = device_alloc(r, (int)s)) != SLS_OK)
      return st;
  }
  return SLS_OK;
}

sls_status_t sls_cl_run_new(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt,
                            sls_result_t *results, double *mapped, int one_chunk, sls_cl_run_t **out)
{
  sls_cl_run_t *r;
  sls_status_t st;
  size_t budget, max_alloc;
  *out = NULL;
  if ((st = check_call(b, opt, results, mapped)) != SLS_OK)
    return st;
  if (!(r = calloc(1, sizeof *r)))
    return SLS_ERR_NO_MEMORY;
  r->cl = cl;
  r->b = *b;
  r->opt = *opt;
  r->results = results;
  r->mapped = mapped;
  if ((st = choose_program(r)) != SLS_OK)
    goto free_run;
  r->lanes = pick_lanes(cl->is_gpu);
  r->alanes = (cl_uint)sls_cl_local_size(r->prog->k[SLS_CLK_APPLY], cl->dev, SLS_APPLY_LANES);
  /* budget = min(global / 2, max single allocation, option cap, env cap) */
  budget = sls_cl_memory_budget(cl, opt, &max_alloc);
  r->nsets = r->pipelined ? SLS_NSETS : 1;
  if ((st = plan(r, max_alloc < budget ? max_alloc : budget)) != SLS_OK)
    goto free_run;
  if (one_chunk && r->nchunks > 1) {
    sls_cl_logf(cl, SLS_LOG_ERROR, "the batch needs %zu chunks, one was asked for", r->nchunks);
    st = SLS_ERR_DEVICE_MEMORY;
    goto free_run;
  }
  if (r->nchunks < 2)
    r->nsets = 1;
  if ((st = run_alloc(r)) != SLS_OK)
    goto free_run;
  *out = r;
  return SLS_OK;
free_run:
  sls_cl_run_free(r);
  return st;
}

sls_status_t sls_cl_run_sync(sls_cl_run_t *r)
{
  const struct sls_cl_project *p = r->cl->project;
  sls_status_t st = sls_cl_check(r->cl, clFinish(r->cl->queue), "clFinish");
  if (st == SLS_OK && p && p->q_up)
    st = sls_cl_check(r->cl, clFinish(p->q_up), "clFinish (uploads)");
  if (st == SLS_OK && p && p->q_down)
    st = sls_cl_check(r->cl, clFinish(p->q_down), "clFinish (downloads)");
  return st;
}

void sls_cl_run_free(sls_cl_run_t *r)
{
  size_t s;
  if (!r)
    return;
  /* nothing may still use the caller's arrays or the staging */
  clFinish(r->cl->queue);
  if (r->cl->project && r->cl->project->q_up)
    clFinish(r->cl->project->q_up);
  if (r->cl->project && r->cl->project->q_down)
    clFinish(r->cl->project->q_down);
  for (s = 0; s < SLS_NSETS; s++)
    set_free(r, &r->set[s]);
  clFinish(r->cl->queue);
  free(r->chunks);
  free(r);
}

/* ------------------------------------------------------------------ */
/* Packing and upload                                                   */

/* Segments of SLS_SEG_K * lanes elements over each problem's range
 * [off[p], off[p + 1]) (relative offsets); prob_seg[p] is problem p's first
 * segment.  Returns the count; *nmain: how many come before the first
 * whose window (plus `extra` elements) would read past n. */
static size_t make_segments(const cl_uint *off, size_t np, cl_uint lanes, size_t n, size_t extra, cl_uint *prob_seg,
                            cl_uint *seg_prob, cl_uint *seg_first, size_t *nmain)
{
  const size_t len = SLS_SEG_K * (size_t)lanes;
  size_t p, a, k = 0;
  for (p = 0; p < np; p++) {
    prob_seg[p] = (cl_uint)k;
    for (a = off[p]; a < off[p + 1]; a += len, k++) {
      seg_prob[k] = (cl_uint)p;
      seg_first[k] = (cl_uint)a;
    }
  }
  prob_seg[np] = (cl_uint)k;
  *nmain = k;
  while (*nmain > 0 && seg_first[*nmain - 1] + len + extra > n)
    (*nmain)--;
  return k;
}

/* tile_prob[g]: the problem that owns point g * len (the last problem
 * with off[p] <= g len). */
static void make_tiles(const cl_uint *off, size_t np, size_t len, size_t n, cl_uint *tile_prob)
{
  size_t g, p = 0;
  for (g = 0; g * len < n; g++) {
    while (p + 1 < np && off[p + 1] <= g * len)
      p++;
    tile_prob[g] = (cl_uint)p;
  }
}

static void pack_offsets(const sls_cl_run_t *r, proj_chunk_t *c, proj_set_t *s)
{
  const sls_batch_view_t *b = &r->b;
  cl_uint **h = s->h, *pair_off = s->prob_pair;
  size_t p, l, k;
  for (p = 0; p <= c->np; p++) {
    h[PB_PROB_LOOP][p] = (cl_uint)(b->loop_ptr[c->p0 + p] - c->lb);
    h[PB_PROB_INNER][p] = (cl_uint)(b->inner_ptr[c->p0 + p] - c->zb);
  }
  for (l = 0; l <= c->nl; l++)
    h[PB_LOOP_PAIR][l] = (cl_uint)(b->pair_ptr[c->lb + l] - c->ib);
  for (p = 0; p <= c->np; p++)
    pair_off[p] = h[PB_LOOP_PAIR][h[PB_PROB_LOOP][p]];
  c->nseg = make_segments(pair_off, c->np, r->lanes, c->npairs, 1, h[PB_PROB_SEG], h[PB_SEG_PROB], h[PB_SEG_FIRST],
                          &c->nmain);
  make_tiles(h[PB_PROB_INNER], c->np, (size_t)SLS_APPLY_K * r->alanes, c->ninner, h[PB_TILE_PROB]);
  if (r->fn == SLS_FUNCTIONAL_H_USER) /* uX, uY plane by plane */
    for (p = 0; p < c->npad; p++)
      for (k = 0; k < 6; k++) {
        const double v = p < c->np ? b->u[6 * (c->p0 + p) + k] : 0.0;
        if (r->rs == sizeof(double))
          ((double *)s->u)[k * c->npad + p] = v;
        else
          ((float *)s->u)[k * c->npad + p] = (float)v;
      }
}

/* Work of the host passes over problems [p0, p1) of a chunk. */
typedef struct host_pass {
  const sls_cl_run_t *r;
  const proj_chunk_t *c;
  proj_set_t *s;
} host_pass_t;

/* Problem P's host shift: its first x point for x and z; for y its first
 * y point, or its first x point for G (not invariant under separate
 * translations). */
static void host_shift_of(const sls_cl_run_t *r, size_t P, double hx[3], double hy[3])
{
  const sls_batch_view_t *b = &r->b;
  const size_t q0 = b->pair_ptr[b->loop_ptr[P]];
  int a;
  for (a = 0; a < 3; a++)
    hx[a] = hy[a] = 0;
  if (prob_pairs(b, P) == 0)
    return;
  for (a = 0; a < 3; a++) {
    hx[a] = b->x[3 * q0 + a];
    hy[a] = r->fn == SLS_FUNCTIONAL_G ? b->x[3 * q0 + a] : b->y[3 * q0 + a];
  }
}

static void shift_round(void *ctx, size_t p0, size_t p1)
{
  const host_pass_t *hp = ctx;
  const sls_batch_view_t *b = &hp->r->b;
  const proj_chunk_t *c = hp->c;
  float *fx = hp->s->stage[ST_X], *fy = hp->s->stage[ST_Y], *fz = hp->s->stage[ST_Z];
  size_t p, i;
  int a;
  for (p = p0; p < p1; p++) {
    const size_t P = c->p0 + p, q0 = b->pair_ptr[b->loop_ptr[P]], q1 = b->pair_ptr[b->loop_ptr[P + 1]];
    double hx[3], hy[3];
    host_shift_of(hp->r, P, hx, hy);
    for (i = q0; i < q1; i++)
      for (a = 0; a < 3; a++) {
        fx[3 * (i - c->ib) + a] = (float)(b->x[3 * i + a] - hx[a]);
        fy[3 * (i - c->ib) + a] = (float)(b->y[3 * i + a] - hy[a]);
      }
    for (i = b->inner_ptr[P]; i < b->inner_ptr[P + 1]; i++)
      for (a = 0; a < 3; a++)
        fz[3 * (i - c->zb) + a] = (float)(b->z[3 * i + a] - hx[a]);
  }
}

/* Pipelined double: the chunk's coordinates into pinned staging. */
static void copy_in(void *ctx, size_t p0, size_t p1)
{
  const host_pass_t *hp = ctx;
  const sls_batch_view_t *b = &hp->r->b;
  const proj_chunk_t *c = hp->c;
  const size_t q0 = b->pair_ptr[b->loop_ptr[c->p0 + p0]], q1 = b->pair_ptr[b->loop_ptr[c->p0 + p1]];
  const size_t z0 = b->inner_ptr[c->p0 + p0], z1 = b->inner_ptr[c->p0 + p1];
  memcpy((double *)hp->s->stage[ST_X] + 3 * (q0 - c->ib), b->x + 3 * q0, 3 * (q1 - q0) * sizeof(double));
  memcpy((double *)hp->s->stage[ST_Y] + 3 * (q0 - c->ib), b->y + 3 * q0, 3 * (q1 - q0) * sizeof(double));
  if (z1 > z0)
    memcpy((double *)hp->s->stage[ST_Z] + 3 * (z0 - c->zb), b->z + 3 * z0, 3 * (z1 - z0) * sizeof(double));
}

/* Zero-copy: the chunk's x, y, z, out over host memory (the caller's
 * arrays, or the staging of the float host shift). */
static sls_status_t wrap_coords(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s)
{
  const sls_batch_view_t *b = &r->b;
  const size_t bytes[ST_COUNT] = {3 * c->npairs * r->ins, 3 * c->npairs * r->ins, 3 * c->ninner * r->ins,
                                  3 * c->ninner * r->ins};
  const void *host[ST_COUNT] = {b->x + 3 * c->ib, b->y + 3 * c->ib, b->z ? b->z + 3 * c->zb : NULL,
                                r->mapped ? r->mapped + 3 * c->zb : NULL};
  const int dev_index[ST_COUNT] = {PB_X, PB_Y, PB_Z, PB_OUT};
  sls_status_t st;
  int k;
  for (k = 0; k < ST_COUNT; k++) {
    const void *h = r->host_shift ? s->stage[k] : host[k];
    if (!bytes[k] || !h)
      continue; /* the cached 64-byte buffer stands in */
    st = sls_cl_buffer(r->cl, (k == ST_OUT ? CL_MEM_WRITE_ONLY : CL_MEM_READ_ONLY) | CL_MEM_USE_HOST_PTR, bytes[k], h,
                       &s->wrap[k], pb_names[dev_index[k]]);
    if (st != SLS_OK)
      return st;
    s->dev[dev_index[k]] = s->wrap[k];
  }
  return SLS_OK;
}

/* Non-blocking writes of the packed arrays (and, pipelined, the staged
 * coordinates) on q; the last one's event goes to s->up. */
static sls_status_t write_inputs(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_command_queue q)
{
  const size_t u = sizeof(cl_uint);
  size_t bytes[PB_COUNT] = {0};
  const void *host[PB_COUNT] = {NULL};
  sls_status_t st = SLS_OK;
  int k, last = -1;
  bytes[PB_PROB_LOOP] = bytes[PB_PROB_INNER] = bytes[PB_PROB_SEG] = (c->np + 1) * u;
  bytes[PB_LOOP_PAIR] = (c->nl + 1) * u;
  bytes[PB_SEG_PROB] = bytes[PB_SEG_FIRST] = c->nseg * u;
  bytes[PB_TILE_PROB] = c->ntiles * u;
  bytes[PB_U] = r->fn == SLS_FUNCTIONAL_H_USER ? 6 * c->npad * r->rs : 0;
  for (k = 0; k < PB_U; k++)
    host[k] = s->h[k];
  host[PB_U] = s->u;
  if (r->pipelined) {
    bytes[PB_X] = bytes[PB_Y] = 3 * c->npairs * r->ins;
    bytes[PB_Z] = 3 * c->ninner * r->ins;
    host[PB_X] = s->stage[ST_X];
    host[PB_Y] = s->stage[ST_Y];
    host[PB_Z] = s->stage[ST_Z];
  }
  for (k = 0; k <= PB_Z; k++)
    if (bytes[k])
      last = k;
  release_event(&s->up);
  for (k = 0; k <= last && st == SLS_OK; k++)
    if (bytes[k])
      st = sls_cl_check(
          r->cl, clEnqueueWriteBuffer(q, s->dev[k], CL_FALSE, 0, bytes[k], host[k], 0, NULL, k == last ? &s->up : NULL),
          pb_names[k]);
  return st;
}

sls_status_t sls_cl_run_upload(sls_cl_run_t *r, size_t c)
{
  proj_chunk_t *ch = &r->chunks[c];
  proj_set_t *s = &r->set[c % r->nsets];
  host_pass_t hp = {r, ch, s};
  int k;
  for (k = 0; k < PB_COUNT; k++)
    s->dev[k] = r->cl->project->buf[c % r->nsets][k].mem;
  s->chunk = c;
  pack_offsets(r, ch, s);
  if (r->host_shift)
    sls_parallel_for(ch->np, 256, shift_round, &hp);
  else if (r->pipelined)
    sls_parallel_for(ch->np, 256, copy_in, &hp);
  if (!r->pipelined) {
    sls_status_t st = wrap_coords(r, ch, s);
    if (st != SLS_OK)
      return st;
  }
  return write_inputs(r, ch, s, r->pipelined ? r->cl->project->q_up : r->cl->queue);
}

/* ------------------------------------------------------------------ */
/* Launches                                                             */

/* Enqueue k over `groups` work-groups of `lanes` (or over gsize work-items
 * when lanes is 0), after the chunk's upload when pipelined; the event
 * goes to ev[(*nev)++] when ev is given, and becomes the chunk's last
 * kernel event. */
static sls_status_t enqueue(sls_cl_run_t *r, proj_set_t *s, cl_kernel k, size_t gsize, size_t lsize, cl_event *ev,
                            size_t *nev, const char *what)
{
  cl_event e = NULL;
  sls_status_t st = sls_cl_launch(r->cl, k, gsize, lsize, s->up ? 1 : 0, &s->up, &e, what);
  if (st != SLS_OK)
    return st;
  release_event(&s->kdone);
  s->kdone = e;
  if (ev && *nev < SLS_CL_RUN_MAX_EVENTS) {
    clRetainEvent(e);
    ev[(*nev)++] = e;
  }
  return SLS_OK;
}

/* A segmented kernel: the main launch over segments [0, nmain), the
 * clamped tail over [nmain, nseg); args[0] points at *seg0, the first
 * segment of a launch. */
static sls_status_t enqueue_segments(sls_cl_run_t *r, proj_set_t *s, cl_kernel main, cl_kernel tail, size_t nmain,
                                     size_t nseg, cl_uint lanes, cl_uint *seg0, const sls_cl_arg_t *args, size_t nargs,
                                     cl_event *ev, size_t *nev, const char *what)
{
  sls_status_t st;
  *seg0 = 0;
  if (nmain &&
      ((st = sls_cl_set_args(r->cl, main, args, nargs, what)) != SLS_OK ||
       (st = enqueue(r, s, main, nmain * lanes, lanes, ev, nev, what)) != SLS_OK))
    return st;
  *seg0 = (cl_uint)nmain;
  if (nseg > nmain &&
      ((st = sls_cl_set_args(r->cl, tail, args, nargs, what)) != SLS_OK ||
       (st = enqueue(r, s, tail, (nseg - nmain) * lanes, lanes, ev, nev, what)) != SLS_OK))
    return st;
  return SLS_OK;
}

static sls_status_t launch_moments(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_event *ev, size_t *nev)
{
  const cl_uint nseg = (cl_uint)c->nseg, npairs = (cl_uint)c->npairs, np = (cl_uint)c->np;
  const cl_uint stride = (cl_uint)c->npad, lanes = r->lanes;
  const cl_mem *d = s->dev;
  cl_uint seg0 = 0;
  const sls_cl_arg_t seg[] = {SLS_CL_ARG(seg0),
                              SLS_CL_ARG(nseg),
                              SLS_CL_ARG(npairs),
                              SLS_CL_ARG(d[PB_SEG_PROB]),
                              SLS_CL_ARG(d[PB_SEG_FIRST]),
                              SLS_CL_ARG(d[PB_PROB_LOOP]),
                              SLS_CL_ARG(d[PB_LOOP_PAIR]),
                              SLS_CL_ARG(d[PB_X]),
                              SLS_CL_ARG(d[PB_Y]),
                              SLS_CL_ARG(d[PB_PART]),
                              /* local memory: see kernels/moments.cl */
                              {22 * SLS_SEG_MAX_LANES * r->rs, NULL},
                              {8 * r->rs, NULL},
                              {3 * (SLS_SEG_K * SLS_SEG_MAX_LANES + 1) * r->rs, NULL},
                              {3 * (SLS_SEG_K * SLS_SEG_MAX_LANES + 1) * r->rs, NULL}};
  const sls_cl_arg_t comb[] = {SLS_CL_ARG(np),
                               SLS_CL_ARG(stride),
                               SLS_CL_ARG(nseg),
                               SLS_CL_ARG(lanes),
                               SLS_CL_ARG(d[PB_PROB_LOOP]),
                               SLS_CL_ARG(d[PB_LOOP_PAIR]),
                               SLS_CL_ARG(d[PB_PROB_SEG]),
                               SLS_CL_ARG(d[PB_SEG_FIRST]),
                               SLS_CL_ARG(d[PB_X]),
                               SLS_CL_ARG(d[PB_Y]),
                               SLS_CL_ARG(d[PB_PART]),
                               SLS_CL_ARG(d[PB_MOM]),
                               SLS_CL_ARG(d[PB_STATUS])};
  cl_kernel k = r->prog->k[SLS_CLK_COMBINE];
  sls_status_t st = enqueue_segments(r, s, r->prog->k[SLS_CLK_MOMENTS], r->prog->k[SLS_CLK_MOMENTS_TAIL], c->nmain,
                                     c->nseg, lanes, &seg0, seg, sizeof seg / sizeof seg[0], ev, nev, "sls_moments");
  if (st != SLS_OK || (st = sls_cl_set_args(r->cl, k, comb, sizeof comb / sizeof comb[0], "sls_combine")) != SLS_OK)
    return st;
  return enqueue(r, s, k, c->npad, sls_cl_local_size(k, r->cl->dev, 64), ev, nev, "sls_combine");
}

static sls_status_t launch_solve(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_event *ev, size_t *nev)
{
  const cl_uint stride = (cl_uint)c->npad;
  const double tau_d = r->tau;
  const float tau_f = (float)r->tau;
  const cl_mem *d = s->dev;
  cl_kernel k = r->prog->k[SLS_CLK_SOLVE_H + r->fn];
  const sls_cl_arg_t args[] = {
      SLS_CL_ARG(stride),
      r->rs == sizeof(double) ? (sls_cl_arg_t)SLS_CL_ARG(tau_d) : (sls_cl_arg_t)SLS_CL_ARG(tau_f),
      SLS_CL_ARG(d[PB_MOM]),
      SLS_CL_ARG(d[PB_U]),
      SLS_CL_ARG(d[PB_STATUS]),
      SLS_CL_ARG(d[PB_CASE]),
      SLS_CL_ARG(d[PB_MAP])};
  sls_status_t st = sls_cl_set_args(r->cl, k, args, sizeof args / sizeof args[0], "sls_solve");
  /* the solve runs unguarded over the padded range (records are padded) */
  return st != SLS_OK ? st : enqueue(r, s, k, c->npad, sls_cl_local_size(k, r->cl->dev, 64), ev, nev, "sls_solve");
}

static sls_status_t launch_residual(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_event *ev, size_t *nev)
{
  const cl_uint nseg = (cl_uint)c->nseg, npairs = (cl_uint)c->npairs, stride = (cl_uint)c->npad;
  const cl_mem *d = s->dev;
  cl_uint seg0 = 0;
  const sls_cl_arg_t args[] = {SLS_CL_ARG(seg0),
                               SLS_CL_ARG(nseg),
                               SLS_CL_ARG(npairs),
                               SLS_CL_ARG(stride),
                               SLS_CL_ARG(d[PB_SEG_PROB]),
                               SLS_CL_ARG(d[PB_SEG_FIRST]),
                               SLS_CL_ARG(d[PB_PROB_LOOP]),
                               SLS_CL_ARG(d[PB_LOOP_PAIR]),
                               SLS_CL_ARG(d[PB_X]),
                               SLS_CL_ARG(d[PB_Y]),
                               SLS_CL_ARG(d[PB_MAP]),
                               SLS_CL_ARG(d[PB_RPART]),
                               {SLS_SEG_MAX_LANES * r->rs, NULL}};
  return enqueue_segments(r, s, r->prog->k[SLS_CLK_RESIDUAL], r->prog->k[SLS_CLK_RESIDUAL_TAIL], c->nmain, c->nseg,
                          r->lanes, &seg0, args, sizeof args / sizeof args[0], ev, nev, "sls_residual");
}

/* The flags start at 0; sls_apply only ever stores 1 into them. */
static sls_status_t launch_apply(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_event *ev, size_t *nev)
{
  const cl_uint ninner = (cl_uint)c->ninner, stride = (cl_uint)c->npad;
  const cl_int zero = 0;
  const cl_mem *d = s->dev;
  cl_kernel k = r->prog->k[SLS_CLK_APPLY];
  const sls_cl_arg_t args[] = {SLS_CL_ARG(ninner),          SLS_CL_ARG(stride),          SLS_CL_ARG(d[PB_TILE_PROB]),
                               SLS_CL_ARG(d[PB_PROB_LOOP]), SLS_CL_ARG(d[PB_LOOP_PAIR]), SLS_CL_ARG(d[PB_PROB_INNER]),
                               SLS_CL_ARG(d[PB_X]),         SLS_CL_ARG(d[PB_Y]),         SLS_CL_ARG(d[PB_Z]),
                               SLS_CL_ARG(d[PB_STATUS]),    SLS_CL_ARG(d[PB_MAP]),       SLS_CL_ARG(d[PB_OUT]),
                               SLS_CL_ARG(d[PB_ZBAD])};
  sls_status_t st = sls_cl_check(r->cl,
                                 clEnqueueFillBuffer(r->cl->queue, d[PB_ZBAD], &zero, sizeof zero, 0,
                                                     c->npad * sizeof zero, s->up ? 1 : 0, &s->up, NULL),
                                 "clearing the inner point checks");
  if (st != SLS_OK || !c->ntiles ||
      (st = sls_cl_set_args(r->cl, k, args, sizeof args / sizeof args[0], "sls_apply")) != SLS_OK)
    return st;
  return enqueue(r, s, k, c->ntiles * r->alanes, r->alanes, ev, nev, "sls_apply");
}

sls_status_t sls_cl_run_launch(sls_cl_run_t *r, size_t c, sls_cl_stage_t stage, cl_event *ev, size_t *nev)
{
  const proj_chunk_t *ch = &r->chunks[c];
  proj_set_t *s = &r->set[c % r->nsets];
  const int all = stage == SLS_CL_STAGE_ALL;
  size_t n0 = 0;
  sls_status_t st = SLS_OK;
  if (!nev)
    nev = &n0;
  *nev = 0;
  if ((all || stage == SLS_CL_STAGE_MOMENTS) && (st = launch_moments(r, ch, s, ev, nev)) != SLS_OK)
    return st;
  if ((all || stage == SLS_CL_STAGE_SOLVE) && (st = launch_solve(r, ch, s, ev, nev)) != SLS_OK)
    return st;
  if ((all || stage == SLS_CL_STAGE_RESIDUAL) && (st = launch_residual(r, ch, s, ev, nev)) != SLS_OK)
    return st;
  if ((all || stage == SLS_CL_STAGE_APPLY) && (st = launch_apply(r, ch, s, ev, nev)) != SLS_OK)
    return st;
  return st;
}

/* ------------------------------------------------------------------ */
/* Download and unpack                                                  */

/* Reads of the results on q after the chunk's last kernel; zero-copy: the
 * mapped points are made visible by mapping the wrapped output (a no-op
 * copy on host memory) and the last step blocks. */
static sls_status_t read_results(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s, cl_command_queue q)
{
  const size_t bytes[] = {
      6 * c->npad * r->rs, SLS_PF_COUNT * c->npad * r->rs, c->np * sizeof(cl_int), c->np * sizeof(cl_int),
      c->nseg * r->rs,     c->np * sizeof(cl_int),         3 * c->ninner * r->ins};
  const int dev[] = {PB_MOM, PB_MAP, PB_STATUS, PB_CASE, PB_RPART, PB_ZBAD, PB_OUT};
  void *host[] = {s->mom, s->map, s->status, s->kase, s->rpart, s->zbad, s->stage[ST_OUT]};
  const int nread = r->pipelined ? 7 : 6;
  sls_status_t st = SLS_OK;
  int k, last = 0;
  for (k = 0; k < nread; k++)
    if (bytes[k])
      last = k;
  release_event(&s->down);
  for (k = 0; k < nread && st == SLS_OK; k++)
    if (bytes[k])
      st = sls_cl_check(r->cl,
                        clEnqueueReadBuffer(q, s->dev[dev[k]], CL_FALSE, 0, bytes[k], host[k], s->kdone ? 1 : 0,
                                            s->kdone ? &s->kdone : NULL, k == last ? &s->down : NULL),
                        pb_names[dev[k]]);
  return st;
}

static sls_status_t sync_wrapped_output(sls_cl_run_t *r, const proj_chunk_t *c, proj_set_t *s)
{
  cl_int err = CL_SUCCESS;
  void *m;
  sls_status_t st;
  if (!s->wrap[ST_OUT])
    return sls_cl_check(r->cl, clFinish(r->cl->queue), "clFinish");
  m = clEnqueueMapBuffer(r->cl->queue, s->wrap[ST_OUT], CL_TRUE, CL_MAP_READ, 0, 3 * c->ninner * r->ins, 0, NULL, NULL,
                         &err);
  if ((st = sls_cl_check(r->cl, m ? err : CL_MAP_FAILURE, "mapping the mapped points")) != SLS_OK)
    return st;
  st = sls_cl_check(r->cl, clEnqueueUnmapMemObject(r->cl->queue, s->wrap[ST_OUT], m, 0, NULL, NULL),
                    "unmapping the mapped points");
  return st != SLS_OK ? st : sls_cl_check(r->cl, clFinish(r->cl->queue), "clFinish");
}

sls_status_t sls_cl_run_download(sls_cl_run_t *r, size_t c)
{
  const proj_chunk_t *ch = &r->chunks[c];
  proj_set_t *s = &r->set[c % r->nsets];
  sls_status_t st = read_results(r, ch, s, r->pipelined ? r->cl->project->q_down : r->cl->queue);
  if (st != SLS_OK || r->pipelined)
    return st;
  return sync_wrapped_output(r, ch, s);
}

/* Field f of record plane array a (real_t of rs bytes), problem p. */
static double field(const void *a, size_t rs, size_t f, size_t stride, size_t p)
{
  return rs == sizeof(double) ? ((const double *)a)[f * stride + p] : (double)((const float *)a)[f * stride + p];
}

/* The frames the device's p, cX (fx) and q, cY (fy) are relative to: the
 * problem's first points; under the float host shift of G, y was shifted
 * by the first x point, and the device's first y is what rounding made of
 * the rest. */
static void frames_of(const sls_cl_run_t *r, size_t P, double fx[3], double fy[3])
{
  const sls_batch_view_t *b = &r->b;
  const size_t q0 = b->pair_ptr[b->loop_ptr[P]];
  int a;
  for (a = 0; a < 3; a++) {
    fx[a] = b->x[3 * q0 + a];
    fy[a] = r->host_shift && r->fn == SLS_FUNCTIONAL_G
        ? b->x[3 * q0 + a] + (double)(float)(b->y[3 * q0 + a] - b->x[3 * q0 + a])
        : b->y[3 * q0 + a];
  }
}

/* Problem p of the chunk: its result from the records. */
static void unpack_problem(const sls_cl_run_t *r, const proj_chunk_t *c, const proj_set_t *s, size_t p)
{
  const size_t P = c->p0 + p, rs = r->rs, st = c->npad;
  sls_result_t *res = &r->results[P];
  double fx[3], fy[3], pp[3], qq[3], sum = 0;
  size_t k, a;
  memset(res, 0, sizeof *res);
  res->status = (sls_status_t)s->status[p];
  res->kase = (sls_case_t)s->kase[p];
  if (res->status != SLS_OK)
    return;
  frames_of(r, P, fx, fy);
  for (k = 0; k < 9; k++)
    res->A[k] = field(s->map, rs, SLS_PF_A + k, st, p);
  for (a = 0; a < 3; a++) {
    res->cX[a] = fx[a] + field(s->mom, rs, SLS_MF_CX + a, st, p);
    res->cY[a] = fy[a] + field(s->mom, rs, SLS_MF_CY + a, st, p);
    /* H-user: the caller's vectors as given, not their device rounding */
    res->uX[a] = r->fn == SLS_FUNCTIONAL_H_USER ? r->b.u[6 * P + a] : field(s->map, rs, SLS_PF_UX + a, st, p);
    res->uY[a] = r->fn == SLS_FUNCTIONAL_H_USER ? r->b.u[6 * P + 3 + a] : field(s->map, rs, SLS_PF_UY + a, st, p);
    res->sigma[a] = field(s->map, rs, SLS_PF_SIGMA + a, st, p);
    pp[a] = fx[a] + field(s->map, rs, SLS_PF_P + a, st, p);
    qq[a] = fy[a] + field(s->map, rs, SLS_PF_Q + a, st, p);
  }
  /* t = q - A p, in double from the unshifted p and q */
  for (a = 0; a < 3; a++)
    res->t[a] = qq[a] - (res->A[3 * a] * pp[0] + res->A[3 * a + 1] * pp[1] + res->A[3 * a + 2] * pp[2]);
  for (k = s->h[PB_PROB_SEG][p]; k < s->h[PB_PROB_SEG][p + 1]; k++)
    sum += field(s->rpart, rs, 0, 0, k);
  res->rms = sqrt(sum / (double)prob_pairs(&r->b, P));
}

/* The mapped points of problems [p0, p1) out of the staging: the float
 * host shift added back, or the pipelined double copy. */
static void copy_out(void *ctx, size_t p0, size_t p1)
{
  const host_pass_t *hp = ctx;
  const sls_cl_run_t *r = hp->r;
  const proj_chunk_t *c = hp->c;
  const size_t z0 = r->b.inner_ptr[c->p0 + p0], z1 = r->b.inner_ptr[c->p0 + p1];
  size_t p, i;
  int a;
  if (!r->host_shift) {
    if (z1 > z0)
      memcpy(r->mapped + 3 * z0, (const double *)hp->s->stage[ST_OUT] + 3 * (z0 - c->zb),
             3 * (z1 - z0) * sizeof(double));
    return;
  }
  for (p = p0; p < p1; p++) {
    const size_t P = c->p0 + p;
    double hx[3], hy[3];
    host_shift_of(r, P, hx, hy);
    for (i = r->b.inner_ptr[P]; i < r->b.inner_ptr[P + 1]; i++)
      for (a = 0; a < 3; a++)
        r->mapped[3 * i + a] = (double)((const float *)hp->s->stage[ST_OUT])[3 * (i - c->zb) + a] + hy[a];
  }
}

/* A problem with a NaN or Inf inner point: bad_value (unless it has too
 * few points, which the reference says first), all its points NaN. */
static void mark_bad_inner(const sls_cl_run_t *r, const proj_chunk_t *c, const proj_set_t *s)
{
  size_t p, i;
  for (p = 0; p < c->np; p++) {
    sls_result_t *res = &r->results[c->p0 + p];
    if (!s->zbad[p] || res->status == SLS_TOO_FEW_POINTS)
      continue;
    memset(res, 0, sizeof *res);
    res->status = SLS_BAD_VALUE;
    for (i = 3 * r->b.inner_ptr[c->p0 + p]; i < 3 * r->b.inner_ptr[c->p0 + p + 1]; i++)
      r->mapped[i] = NAN;
  }
}

sls_status_t sls_cl_run_finish(sls_cl_run_t *r, size_t c)
{
  const proj_chunk_t *ch = &r->chunks[c];
  proj_set_t *s = &r->set[c % r->nsets];
  host_pass_t hp = {r, ch, s};
  size_t p;
  int k;
  if (s->down && clWaitForEvents(1, &s->down) != CL_SUCCESS)
    return sls_cl_check(r->cl, CL_INVALID_EVENT_WAIT_LIST, "waiting for the results");
  for (p = 0; p < ch->np; p++)
    unpack_problem(r, ch, s, p);
  if (ch->ninner && (r->host_shift || r->pipelined))
    sls_parallel_for(ch->np, 256, copy_out, &hp);
  if (ch->ninner)
    mark_bad_inner(r, ch, s);
  for (k = 0; k < ST_COUNT; k++)
    sls_cl_release(&s->wrap[k]);
  release_events(s);
  s->chunk = SIZE_MAX;
  return SLS_OK;
}

/* ------------------------------------------------------------------ */
/* The public call                                                      */

/* Chunk by chunk; pipelined, chunk c is finished after chunk c+1 has been
 * enqueued, so that the host's unpacking and the transfers overlap the
 * kernels. */
static sls_status_t run_all(sls_cl_run_t *r)
{
  size_t c;
  sls_status_t st = SLS_OK;
  for (c = 0; c < r->nchunks && st == SLS_OK; c++) {
    if ((st = sls_cl_run_upload(r, c)) != SLS_OK ||
        (st = sls_cl_run_launch(r, c, SLS_CL_STAGE_ALL, NULL, NULL)) != SLS_OK ||
        (st = sls_cl_run_download(r, c)) != SLS_OK)
      break;
    if (r->nsets == 1)
      st = sls_cl_run_finish(r, c);
    else if (c > 0)
      st = sls_cl_run_finish(r, c - 1);
  }
  if (st == SLS_OK && r->nsets > 1 && r->nchunks > 0)
    st = sls_cl_run_finish(r, r->nchunks - 1);
  return st;
}

/* The call's own log callback (opt->log), when it has one, takes over from
 * the backend's for the duration of the call. */
sls_status_t sls_project_opencl(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt,
                                sls_result_t *results, double *mapped)
{
  sls_options_t defaults;
  sls_cl_log_scope_t scope;
  sls_cl_run_t *r = NULL;
  sls_status_t st;
  if (!cl || !b)
    return SLS_ERR_INVALID_ARGUMENT;
  if (!opt) {
    sls_options_init(&defaults);
    opt = &defaults;
  }
  if (b->nproblems == 0)
    return check_call(b, opt, results, mapped);
  sls_cl_log_enter(cl, opt->log, opt->log_user, &scope);
  if ((st = sls_cl_run_new(cl, b, opt, results, mapped, 0, &r)) == SLS_OK)
    st = run_all(r);
  sls_cl_run_free(r);
  sls_cl_log_leave(cl, &scope);
  return st;
}
