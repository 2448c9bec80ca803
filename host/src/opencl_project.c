/* TEMPORARY port of the old projector onto the OpenCL layer (replaced by
 * the segmented kernels in the next commits). */
#include <sweepls/opencl.h>
#include <sweepls/sweepls.h>

#include "opencl_layer.h"
#include "opencl_internal.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Mirrors of the record layouts in kernels/moments.cl: per-problem fields
 * are stored plane by plane, field k of problem p at [k * stride + p] with
 * stride = the chunk's padded problem count. */
#define SLS_MOM_FIELDS 30
#define SLS_MAP_FIELDS 25

/* one solve kernel per functional (in the order of sls_functional_t), so
 * that the functional is a compile-time constant inside it */
enum { K_MOMENTS, K_SOLVE_H, K_SOLVE_F, K_SOLVE_G, K_SOLVE_HU, K_RESIDUAL, K_APPLY, K_COUNT };
static const char *const kernel_names[K_COUNT] = {"sls_moments", "sls_solve_h", "sls_solve_f",
                                                  "sls_solve_g", "sls_solve_hu", "sls_residual",
                                                  "sls_apply"};

enum {
  B_PROB_LOOP, B_LOOP_PAIR, B_PROB_INNER, B_OWNER, B_X, B_Y, B_Z, B_U,
  B_MOM, B_MAP, B_STATUS, B_CASE, B_OUT, B_COUNT
};


struct sls_cl_project {
  cl_mem buf[B_COUNT];
  size_t cap[B_COUNT];
};
struct sls_cl_staged {
  const sls_cl_program_t *st_prog;
  size_t st_np, st_ninner;
  int st_fn;
  double st_tau;
  double *st_shift;
  cl_uint *st_owner;
  cl_mem svd_buf[4];
  size_t svd_n;
  int svd_isd;
};
void sls_cl_project_free(struct sls_cl_project *p)
{
  int i;
  if (!p) return;
  for (i = 0; i < B_COUNT; i++) if (p->buf[i]) clReleaseMemObject(p->buf[i]);
  free(p);
}
void sls_cl_staged_free(struct sls_cl_staged *s)
{
  int i;
  if (!s) return;
  for (i = 0; i < 4; i++) if (s->svd_buf[i]) clReleaseMemObject(s->svd_buf[i]);
  free(s->st_shift); free(s->st_owner); free(s);
}
static int ensure_state(sls_opencl_t *cl)
{
  if (!cl->project) cl->project = calloc(1, sizeof *cl->project);
  if (!cl->staged) cl->staged = calloc(1, sizeof *cl->staged);
  return cl->project && cl->staged;
}
#define cl_logf sls_cl_logf
#define map_mem_error sls_cl_status
static cl_mem wrap_host(sls_opencl_t *cl, cl_mem_flags flags, const void *ptr, size_t bytes, cl_int *err)
{
  return clCreateBuffer(cl->ctx, flags | CL_MEM_USE_HOST_PTR, bytes ? bytes : 8, (void *)ptr, err);
}
static sls_status_t get_program(sls_opencl_t *cl, sls_precision_t precision, const sls_cl_program_t **outp)
{
  if (!ensure_state(cl)) return SLS_ERR_NO_MEMORY;
  return sls_cl_program(cl, SLS_CL_PROG_PROJECT, sls_cl_runs_double(cl, precision) ? SLS_CL_DOUBLE : SLS_CL_FLOAT, outp);
}
typedef struct chunk_sizes {
  size_t np, nl, npairs, ninner;
} chunk_sizes_t;

static size_t chunk_bytes(const chunk_sizes_t *c, size_t rs)
{
  const size_t npad = (c->np + 15) / 16 * 16;
  return (c->np + 1) * 4 * 2 + (c->nl + 1) * 4 + c->ninner * 4 /* offsets, owner */
         + c->npairs * 6 * rs + c->ninner * 6 * rs        /* x, y; z, out */
         + npad * (6 + SLS_MOM_FIELDS + SLS_MAP_FIELDS) * rs + npad * 8;
}

/* Largest element counts a chunk may have so that every 32-bit index the
 * kernels form (3 * pair, 3 * inner, ...) stays below 2^32. */
#define SLS_MAX_IDX ((size_t)0xFFFFFFFFu / 64u)

static sls_status_t ensure_buffer(sls_opencl_t *cl, int which, size_t bytes)
{
  cl_int err = CL_SUCCESS;
  if (bytes == 0)
    bytes = 64;
  if (cl->project->buf[which] && cl->project->cap[which] >= bytes)
    return SLS_OK;
  if (cl->project->buf[which])
    clReleaseMemObject(cl->project->buf[which]);
  cl->project->buf[which] = NULL;
  cl->project->cap[which] = 0;
  cl->project->buf[which] = clCreateBuffer(cl->ctx, CL_MEM_READ_WRITE, bytes, NULL, &err);
  if (!cl->project->buf[which] || err != CL_SUCCESS) {
    cl->project->buf[which] = NULL;
    cl_logf(cl, SLS_LOG_ERROR, "clCreateBuffer(%zu bytes) failed (%d)", bytes, (int)err);
    return map_mem_error(err);
  }
  cl->project->cap[which] = bytes;
  return SLS_OK;
}

static size_t pad16(size_t n) { return (n + 15) / 16 * 16; }

/* The argument lists of the four projector kernels, shared by the batch
 * path and the bench's stage hooks; b is indexed by B_* (the batch path
 * passes its zero-copy wrappers in place of the cached buffers). */
typedef struct karg {
  size_t size;
  const void *val;
} karg_t;
#define KA(x) {sizeof(x), &(x)}

static cl_int set_args(cl_kernel k, const karg_t *a, size_t n)
{
  size_t i;
  cl_int err = CL_SUCCESS;
  for (i = 0; i < n && err == CL_SUCCESS; i++)
    err = clSetKernelArg(k, (cl_uint)i, a[i].size, a[i].val);
  return err;
}

static cl_int args_moments(cl_kernel k, const cl_uint *np, const cl_uint *stride, const cl_mem *b)
{
  const karg_t a[] = {KA(*np), KA(*stride), KA(b[B_PROB_LOOP]), KA(b[B_LOOP_PAIR]), KA(b[B_PROB_INNER]),
                      KA(b[B_X]), KA(b[B_Y]), KA(b[B_Z]), KA(b[B_MOM]), KA(b[B_STATUS])};
  return set_args(k, a, sizeof a / sizeof a[0]);
}

static cl_int args_solve(cl_kernel k, const cl_uint *stride, int is_double, const double *tau_d, const float *tau_f,
                         const cl_mem *b)
{
  const karg_t a[] = {KA(*stride), is_double ? (karg_t)KA(*tau_d) : (karg_t)KA(*tau_f), KA(b[B_MOM]), KA(b[B_U]),
                      KA(b[B_STATUS]), KA(b[B_CASE]), KA(b[B_MAP])};
  return set_args(k, a, sizeof a / sizeof a[0]);
}

static cl_int args_residual(cl_kernel k, const cl_uint *np, const cl_uint *stride, const cl_mem *b)
{
  const karg_t a[] = {KA(*np), KA(*stride), KA(b[B_PROB_LOOP]), KA(b[B_LOOP_PAIR]), KA(b[B_X]), KA(b[B_Y]),
                      KA(b[B_STATUS]), KA(b[B_MAP])};
  return set_args(k, a, sizeof a / sizeof a[0]);
}

static cl_int args_apply(cl_kernel k, const cl_uint *ninner, const cl_uint *stride, const cl_mem *b)
{
  const karg_t a[] = {KA(*ninner), KA(*stride), KA(b[B_OWNER]), KA(b[B_Z]), KA(b[B_STATUS]), KA(b[B_MAP]),
                      KA(b[B_OUT])};
  return set_args(k, a, sizeof a / sizeof a[0]);
}

#define CL_TRY(call, what)                                                                         \
  do {                                                                                             \
    cl_int err_ = (call);                                                                          \
    if (err_ != CL_SUCCESS) {                                                                      \
      cl_logf(cl, SLS_LOG_ERROR, "%s failed (%d)", what, (int)err_);                               \
      st = map_mem_error(err_);                                                                    \
      goto cleanup;                                                                                \
    }                                                                                              \
  } while (0)

static sls_status_t project_chunks(sls_opencl_t *cl, const sls_batch_view_t *b,
                                   const sls_options_t *opt, sls_result_t *results,
                                   double *mapped);

/* The call's own log callback (opt->log), when it has one, takes over from
 * the backend's for the duration of the call. */
sls_status_t sls_project_opencl(sls_opencl_t *cl, const sls_batch_view_t *b,
                                const sls_options_t *opt, sls_result_t *results, double *mapped)
{
  sls_log_fn saved_log;
  void *saved_user;
  sls_status_t st;
  if (!cl)
    return SLS_ERR_INVALID_ARGUMENT;
  saved_log = cl->log;
  saved_user = cl->log_user;
  if (opt && opt->log) {
    cl->log = opt->log;
    cl->log_user = opt->log_user;
  }
  st = project_chunks(cl, b, opt, results, mapped);
  cl->log = saved_log;
  cl->log_user = saved_user;
  return st;
}

static sls_status_t project_chunks(sls_opencl_t *cl, const sls_batch_view_t *b,
                                   const sls_options_t *opt, sls_result_t *results,
                                   double *mapped)
{
  sls_options_t defaults;
  const sls_cl_program_t *prog = NULL;
  sls_status_t st = SLS_OK;
  size_t rs, budget, P, p0, maxnp = 0, maxnl = 0, maxpairs = 0, maxinner = 0;
  size_t *chunk_end = NULL, nchunks = 0, capchunks = 0, c;
  cl_uint *h_pl = NULL, *h_lp = NULL, *h_pi = NULL, *h_own = NULL;
  float *h_x = NULL, *h_y = NULL, *h_z = NULL;
  void *h_u = NULL;
  double *h_shift = NULL;
  void *h_mom = NULL, *h_map = NULL, *h_out = NULL;
  cl_mem zc_x = NULL, zc_y = NULL, zc_z = NULL, zc_o = NULL;
  int *h_status = NULL, *h_case = NULL;
  double tau;
  int isd;
  cl_int fn;

  if (!opt) {
    sls_options_init(&defaults);
    opt = &defaults;
  }
  if (!cl)
    return SLS_ERR_INVALID_ARGUMENT;
  st = sls_batch_view_validate(b);
  if (st != SLS_OK)
    return st;
  P = b->nproblems;
  if ((!results && P) || (!mapped && sls_batch_view_ninner(b)) || !(opt->tau >= 0) ||
      (opt->functional == SLS_FUNCTIONAL_H_USER && !b->u && P) || (int)opt->functional < 0 ||
      opt->functional > SLS_FUNCTIONAL_H_USER)
    return SLS_ERR_INVALID_ARGUMENT;
  if (P == 0)
    return SLS_OK;
  st = get_program(cl, opt->precision, &prog);
  if (st != SLS_OK)
    return st;
  isd = prog->is_double;
  rs = isd ? sizeof(double) : sizeof(float);
  {
    /* the rank threshold of the precision that really runs */
    sls_options_t o2 = *opt;
    o2.precision = isd ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
    tau = sls_options_effective_tau(&o2);
  }
  fn = (cl_int)opt->functional;

  /* budget = min(global/2, max single allocation, option cap, env cap) */
  {
    size_t max_alloc;
    budget = sls_cl_memory_budget(cl, opt, &max_alloc);
    if (max_alloc < budget)
      budget = max_alloc;
  }

  /* Plan the chunks: greedy runs of whole problems.  The buffers are sized
   * for the largest chunk of each kind, and those maxima may come from
   * different chunks, so re-plan with a smaller target until the buffers
   * together fit the budget. */
  {
    size_t target = budget;
    int attempt;
    for (attempt = 0; attempt < 8; attempt++) {
      chunk_sizes_t mx;
      size_t need;
      nchunks = 0;
      maxnp = maxnl = maxpairs = maxinner = 0;
      p0 = 0;
      while (p0 < P) {
        chunk_sizes_t cs = {0, 0, 0, 0};
        size_t p = p0;
        while (p < P) {
          chunk_sizes_t t = cs;
          size_t nl = b->loop_ptr[p + 1] - b->loop_ptr[p];
          t.np++;
          t.nl += nl;
          t.npairs += b->pair_ptr[b->loop_ptr[p + 1]] - b->pair_ptr[b->loop_ptr[p]];
          t.ninner += b->inner_ptr[p + 1] - b->inner_ptr[p];
          const size_t tb = chunk_bytes(&t, rs);
          /* a problem alone is taken whenever it fits the real budget */
          if ((tb > target && !(cs.np == 0 && tb <= budget)) || t.np > SLS_MAX_IDX ||
              t.nl > SLS_MAX_IDX || t.npairs > SLS_MAX_IDX || t.ninner > SLS_MAX_IDX)
            break;
          cs = t;
          p++;
        }
        if (p == p0) {
          cl_logf(cl, SLS_LOG_ERROR,
                  "problem %zu does not fit the device memory budget of %zu bytes on its own", p0,
                  budget);
          st = SLS_ERR_DEVICE_MEMORY;
          goto cleanup;
        }
        if (nchunks == capchunks) {
          size_t nc = capchunks ? 2 * capchunks : 16;
          size_t *t = realloc(chunk_end, nc * sizeof *t);
          if (!t) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          chunk_end = t;
          capchunks = nc;
        }
        chunk_end[nchunks++] = p;
        if (cs.np > maxnp) maxnp = cs.np;
        if (cs.nl > maxnl) maxnl = cs.nl;
        if (cs.npairs > maxpairs) maxpairs = cs.npairs;
        if (cs.ninner > maxinner) maxinner = cs.ninner;
        p0 = p;
      }
      mx.np = maxnp;
      mx.nl = maxnl;
      mx.npairs = maxpairs;
      mx.ninner = maxinner;
      need = chunk_bytes(&mx, rs);
      if (need <= budget)
        break;
      target = (size_t)((double)target * 0.9 * (double)budget / (double)need);
    }
  }
  if (nchunks > 1)
    cl_logf(cl, SLS_LOG_DEBUG, "batch of %zu problems split into %zu chunks (budget %zu bytes)", P,
            nchunks, budget);

  /* device buffers at the largest chunk's sizes, host staging likewise */
  if ((st = ensure_buffer(cl, B_PROB_LOOP, (maxnp + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_PROB_INNER, (maxnp + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_LOOP_PAIR, (maxnl + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_OWNER, maxinner * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_X, maxpairs * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_Y, maxpairs * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_Z, maxinner * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_OUT, maxinner * 3 * rs)) != SLS_OK ||
      /* the solve kernel runs unguarded over the padded range */
      (st = ensure_buffer(cl, B_U, pad16(maxnp) * 6 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_MOM, pad16(maxnp) * SLS_MOM_FIELDS * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_MAP, pad16(maxnp) * SLS_MAP_FIELDS * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_STATUS, pad16(maxnp) * sizeof(cl_int))) != SLS_OK ||
      (st = ensure_buffer(cl, B_CASE, pad16(maxnp) * sizeof(cl_int))) != SLS_OK)
    goto cleanup;
  h_pl = malloc((maxnp + 1) * sizeof *h_pl);
  h_pi = malloc((maxnp + 1) * sizeof *h_pi);
  h_lp = malloc((maxnl + 1) * sizeof *h_lp);
  h_own = malloc((maxinner + 1) * sizeof *h_own);
  h_mom = malloc(pad16(maxnp) * SLS_MOM_FIELDS * rs + 1);
  h_map = malloc(pad16(maxnp) * SLS_MAP_FIELDS * rs + 1);
  h_u = malloc(pad16(maxnp) * 6 * rs + 1);
  h_status = malloc(maxnp * sizeof *h_status + 1);
  h_case = malloc(maxnp * sizeof *h_case + 1);
  if (!h_pl || !h_pi || !h_lp || !h_own || !h_mom || !h_map || !h_u || !h_status || !h_case) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if (!isd) {
    h_x = malloc(maxpairs * 3 * sizeof(float) + 1);
    h_y = malloc(maxpairs * 3 * sizeof(float) + 1);
    h_z = malloc(maxinner * 3 * sizeof(float) + 1);
    h_shift = malloc(maxnp * 6 * sizeof(double) + 1);
    if (!h_x || !h_y || !h_z || !h_shift) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
  }
  if (!isd || !mapped) {
    h_out = malloc(maxinner * 3 * rs + 1);
    if (!h_out) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
  }

  p0 = 0;
  for (c = 0; c < nchunks; c++) {
    const size_t pe = chunk_end[c], np = pe - p0;
    const size_t lb = b->loop_ptr[p0], le = b->loop_ptr[pe];
    const size_t ib = b->pair_ptr[lb], ie = b->pair_ptr[le];
    const size_t zb = b->inner_ptr[p0], ze = b->inner_ptr[pe];
    const size_t nl = le - lb, npairs = ie - ib, ninner = ze - zb;
    const size_t npad = pad16(np);
    cl_uint u_np = (cl_uint)np, u_ninner = (cl_uint)ninner, u_stride = (cl_uint)npad;
    size_t p, i, l, gsz;
    /* double on a host-memory device: the kernels work on the caller's
     * arrays directly (zc_*); otherwise on the cached device buffers */
    const int zc = cl->host_unified && npairs && (isd ? mapped != NULL : h_out != NULL);
    cl_mem bx = cl->project->buf[B_X], by = cl->project->buf[B_Y], bz = cl->project->buf[B_Z], bo = cl->project->buf[B_OUT];

    for (p = 0; p <= np; p++) {
      h_pl[p] = (cl_uint)(b->loop_ptr[p0 + p] - lb);
      h_pi[p] = (cl_uint)(b->inner_ptr[p0 + p] - zb);
    }
    for (l = 0; l <= nl; l++)
      h_lp[l] = (cl_uint)(b->pair_ptr[lb + l] - ib);
    for (p = 0; p < np; p++)
      for (i = h_pi[p]; i < h_pi[p + 1]; i++)
        h_own[i] = (cl_uint)p;

    CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_PROB_LOOP], CL_FALSE, 0, (np + 1) * 4, h_pl,
                                0, NULL, NULL), "write problem offsets");
    CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_PROB_INNER], CL_FALSE, 0, (np + 1) * 4, h_pi,
                                0, NULL, NULL), "write inner offsets");
    CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_LOOP_PAIR], CL_FALSE, 0, (nl + 1) * 4, h_lp,
                                0, NULL, NULL), "write loop offsets");
    if (ninner)
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_OWNER], CL_FALSE, 0, ninner * 4, h_own, 0,
                                  NULL, NULL), "write owners");

    if (!isd) {
      /* float: shift each problem to its first point in double, then round */
      for (p = 0; p < np; p++) {
        const size_t q0 = ib + h_lp[h_pl[p]], q1 = ib + h_lp[h_pl[p + 1]];
        double *sh = h_shift + 6 * p;
        int a;
        for (a = 0; a < 6; a++)
          sh[a] = 0;
        if (q1 > q0)
          for (a = 0; a < 3; a++) {
            sh[a] = b->x[3 * q0 + a];
            sh[3 + a] = fn == SLS_FUNCTIONAL_G ? b->x[3 * q0 + a] : b->y[3 * q0 + a];
          }
        for (i = q0; i < q1; i++)
          for (a = 0; a < 3; a++) {
            h_x[3 * (i - ib) + a] = (float)(b->x[3 * i + a] - sh[a]);
            h_y[3 * (i - ib) + a] = (float)(b->y[3 * i + a] - sh[3 + a]);
          }
        for (i = b->inner_ptr[p0 + p]; i < b->inner_ptr[p0 + p + 1]; i++)
          for (a = 0; a < 3; a++)
            h_z[3 * (i - zb) + a] = (float)(b->z[3 * i + a] - sh[a]);
      }
    }
    {
      const void *sx_ = isd ? (const void *)(b->x + 3 * ib) : (const void *)h_x;
      const void *sy_ = isd ? (const void *)(b->y + 3 * ib) : (const void *)h_y;
      const void *sz_ = isd ? (const void *)(b->z + 3 * zb) : (const void *)h_z;
      void *so_ = isd ? (void *)(mapped + 3 * zb) : h_out;
      if (zc) {
        cl_int e1 = CL_SUCCESS, e2 = CL_SUCCESS, e3 = CL_SUCCESS, e4 = CL_SUCCESS;
        zc_x = wrap_host(cl, CL_MEM_READ_ONLY, sx_, npairs * 3 * rs, &e1);
        zc_y = wrap_host(cl, CL_MEM_READ_ONLY, sy_, npairs * 3 * rs, &e2);
        if (ninner) {
          zc_z = wrap_host(cl, CL_MEM_READ_ONLY, sz_, ninner * 3 * rs, &e3);
          zc_o = wrap_host(cl, CL_MEM_WRITE_ONLY, so_, ninner * 3 * rs, &e4);
        }
        if (e1 != CL_SUCCESS || e2 != CL_SUCCESS || e3 != CL_SUCCESS || e4 != CL_SUCCESS) {
          cl_logf(cl, SLS_LOG_ERROR, "wrapping host arrays failed (%d %d %d %d)", (int)e1, (int)e2, (int)e3,
                  (int)e4);
          st = map_mem_error(e1 != CL_SUCCESS ? e1 : e2 != CL_SUCCESS ? e2 : e3 != CL_SUCCESS ? e3 : e4);
          goto cleanup;
        }
        bx = zc_x;
        by = zc_y;
        if (ninner) {
          bz = zc_z;
          bo = zc_o;
        }
      } else {
        if (npairs) {
          CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_X], CL_FALSE, 0, npairs * 3 * rs, sx_, 0, NULL, NULL),
                 "write x");
          CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Y], CL_FALSE, 0, npairs * 3 * rs, sy_, 0, NULL, NULL),
                 "write y");
        }
        if (ninner)
          CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Z], CL_FALSE, 0, ninner * 3 * rs, sz_, 0, NULL, NULL),
                 "write z");
      }
    }
    if (fn == SLS_FUNCTIONAL_H_USER) {
      /* uX, uY plane by plane (6 values a problem: a small copy) */
      int a;
      for (p = 0; p < npad; p++)
        for (a = 0; a < 6; a++) {
          double v = p < np ? b->u[6 * (p0 + p) + a] : 0.0;
          if (isd)
            ((double *)h_u)[a * npad + p] = v;
          else
            ((float *)h_u)[a * npad + p] = (float)v;
        }
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_U], CL_FALSE, 0, npad * 6 * rs, h_u, 0,
                                  NULL, NULL), "write u");
    }

    /* the four kernels, on the cached buffers or the zero-copy wrappers */
    {
      cl_mem use[B_COUNT];
      double tau_d = tau;
      float tau_f = (float)tau;
      memcpy(use, cl->project->buf, sizeof use);
      use[B_X] = bx;
      use[B_Y] = by;
      use[B_Z] = bz;
      use[B_OUT] = bo;
      gsz = pad16(np);
      CL_TRY(args_moments(prog->k[SLS_CLK_MOMENTS], &u_np, &u_stride, use), "set sls_moments args");
      CL_TRY(clEnqueueNDRangeKernel(cl->queue, prog->k[SLS_CLK_MOMENTS], 1, NULL, &gsz, NULL, 0, NULL, NULL),
             "launch sls_moments");
      CL_TRY(args_solve(prog->k[SLS_CLK_SOLVE_H + fn], &u_stride, isd, &tau_d, &tau_f, use), "set sls_solve args");
      CL_TRY(clEnqueueNDRangeKernel(cl->queue, prog->k[SLS_CLK_SOLVE_H + fn], 1, NULL, &gsz, NULL, 0, NULL, NULL),
             "launch sls_solve");
      CL_TRY(args_residual(prog->k[SLS_CLK_RESIDUAL], &u_np, &u_stride, use), "set sls_residual args");
      CL_TRY(clEnqueueNDRangeKernel(cl->queue, prog->k[SLS_CLK_RESIDUAL], 1, NULL, &gsz, NULL, 0, NULL, NULL),
             "launch sls_residual");
      if (ninner) {
        gsz = pad16(ninner);
        CL_TRY(args_apply(prog->k[SLS_CLK_APPLY], &u_ninner, &u_stride, use), "set sls_apply args");
        CL_TRY(clEnqueueNDRangeKernel(cl->queue, prog->k[SLS_CLK_APPLY], 1, NULL, &gsz, NULL, 0, NULL, NULL),
               "launch sls_apply");
      }
    }

    /* read back; the last read is blocking, and the queue is in order, so
     * after it every write of this chunk has completed too and the host
     * staging can be reused */
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_MOM], CL_FALSE, 0, npad * 6 * rs, h_mom, 0,
                               NULL, NULL), "read centroids");
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_MAP], CL_FALSE, 0, npad * SLS_MAP_FIELDS * rs,
                               h_map, 0, NULL, NULL), "read maps");
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_CASE], CL_FALSE, 0, np * sizeof(cl_int),
                               h_case, 0, NULL, NULL), "read cases");
    if (ninner && !zc) {
      void *dst = (isd && mapped) ? (void *)(mapped + 3 * zb) : h_out;
      CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_OUT], CL_FALSE, 0, ninner * 3 * rs, dst, 0,
                                 NULL, NULL), "read mapped points");
    }
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_STATUS], CL_TRUE, 0, np * sizeof(cl_int),
                               h_status, 0, NULL, NULL), "read statuses");
    if (zc_o) {
      /* mapping a USE_HOST_PTR buffer is what makes the kernel's writes
       * visible in the caller's array (a no-op copy on host memory) */
      cl_int e = CL_SUCCESS;
      void *mp_ = clEnqueueMapBuffer(cl->queue, zc_o, CL_TRUE, CL_MAP_READ, 0, ninner * 3 * rs, 0, NULL,
                                     NULL, &e);
      if (e != CL_SUCCESS || !mp_) {
        cl_logf(cl, SLS_LOG_ERROR, "mapping the mapped points failed (%d)", (int)e);
        st = map_mem_error(e);
        goto cleanup;
      }
      CL_TRY(clEnqueueUnmapMemObject(cl->queue, zc_o, mp_, 0, NULL, NULL), "unmap mapped points");
      CL_TRY(clFinish(cl->queue), "finish");
    }
    if (zc) {
      cl_mem *zs[4] = {&zc_x, &zc_y, &zc_z, &zc_o};
      int zi;
      for (zi = 0; zi < 4; zi++)
        if (*zs[zi]) {
          clReleaseMemObject(*zs[zi]);
          *zs[zi] = NULL;
        }
    }

    for (p = 0; p < np; p++) {
      sls_result_t *r = &results[p0 + p];
      double mom[6], mp[SLS_MAP_FIELDS], sx[3] = {0, 0, 0}, sy[3] = {0, 0, 0};
      int a, k;
      for (k = 0; k < 6; k++)
        mom[k] = isd ? ((const double *)h_mom)[k * npad + p] : ((const float *)h_mom)[k * npad + p];
      for (k = 0; k < SLS_MAP_FIELDS; k++)
        mp[k] = isd ? ((const double *)h_map)[k * npad + p] : ((const float *)h_map)[k * npad + p];
      if (!isd) {
        for (a = 0; a < 3; a++) {
          sx[a] = h_shift[6 * p + a];
          sy[a] = h_shift[6 * p + 3 + a];
        }
      }
      memset(r, 0, sizeof *r);
      r->status = (sls_status_t)h_status[p];
      r->kase = (sls_case_t)h_case[p];
      if (r->status != SLS_OK)
        continue;
      for (k = 0; k < 9; k++)
        r->A[k] = mp[k];
      for (a = 0; a < 3; a++) {
        /* sy is the frame of q (the y shift, or the x shift for G) */
        r->cX[a] = mom[a] + sx[a];
        r->cY[a] = mom[3 + a] + sy[a];
        /* H-user: the caller's vectors as given, not their device rounding */
        r->uX[a] = fn == SLS_FUNCTIONAL_H_USER ? b->u[6 * (p0 + p) + a] : mp[15 + a];
        r->uY[a] = fn == SLS_FUNCTIONAL_H_USER ? b->u[6 * (p0 + p) + 3 + a] : mp[18 + a];
        r->sigma[a] = mp[21 + a];
      }
      {
        /* t = q - A p, in double on the host from the unshifted p, q */
        double pp[3], qq[3];
        for (a = 0; a < 3; a++) {
          pp[a] = mp[9 + a] + sx[a];
          qq[a] = mp[12 + a] + sy[a];
        }
        for (a = 0; a < 3; a++)
          r->t[a] = qq[a] - (r->A[3 * a] * pp[0] + r->A[3 * a + 1] * pp[1] + r->A[3 * a + 2] * pp[2]);
      }
      r->rms = mp[24];
    }
    if (ninner && mapped && !isd) {
      const float *fo = (const float *)h_out;
      for (p = 0; p < np; p++) {
        const double *sh = h_shift + 6 * p;
        for (i = h_pi[p]; i < h_pi[p + 1]; i++) {
          int a;
          for (a = 0; a < 3; a++)
            mapped[3 * (zb + i) + a] = (double)fo[3 * i + a] + sh[3 + a];
        }
      }
    }
    p0 = pe;
  }

cleanup:
  if (zc_x || zc_y || zc_z || zc_o)
    clFinish(cl->queue); /* nothing may still use the caller's arrays */
  if (zc_x)
    clReleaseMemObject(zc_x);
  if (zc_y)
    clReleaseMemObject(zc_y);
  if (zc_z)
    clReleaseMemObject(zc_z);
  if (zc_o)
    clReleaseMemObject(zc_o);
  free(chunk_end);
  free(h_pl);
  free(h_pi);
  free(h_lp);
  free(h_own);
  free(h_x);
  free(h_y);
  free(h_z);
  free(h_u);
  free(h_shift);
  free(h_mom);
  free(h_map);
  free(h_out);
  free(h_status);
  free(h_case);
  return st;
}

/* ------------------------------------------------------------------ */
/* Stage-by-stage hooks for sweepls-bench (opencl_internal.h).  They pack
 * a batch exactly as project_chunks packs one chunk and launch the same
 * kernels with the same arguments; only the split into calls differs. */


static double wall_now(void)
{
  struct timespec ts;
  timespec_get(&ts, TIME_UTC);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Enqueue a 1-D kernel of global size gsz, wait, and time it. */
static sls_status_t timed_launch(sls_opencl_t *cl, cl_kernel k, size_t gsz, double *seconds)
{
  cl_event ev = NULL;
  cl_ulong t0 = 0, t1 = 0;
  sls_status_t st = SLS_OK;
  double w0 = wall_now();
  CL_TRY(clEnqueueNDRangeKernel(cl->queue, k, 1, NULL, &gsz, NULL, 0, NULL, &ev), "launch stage");
  CL_TRY(clWaitForEvents(1, &ev), "wait for stage");
  if (seconds) {
    if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, NULL) == CL_SUCCESS &&
        clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, NULL) == CL_SUCCESS &&
        t1 >= t0)
      *seconds = 1e-9 * (double)(t1 - t0);
    else
      *seconds = wall_now() - w0;
  }
cleanup:
  if (ev)
    clReleaseEvent(ev);
  return st;
}

sls_status_t sls_opencl_stage_upload(sls_opencl_t *cl, const sls_batch_view_t *b,
                                     const sls_options_t *opt)
{
  sls_options_t defaults, o2;
  const sls_cl_program_t *prog = NULL;
  sls_status_t st;
  size_t P, nl, npairs, ninner, npad, rs, p, i, l;
  chunk_sizes_t cs;
  cl_uint *h_pl = NULL, *h_pi = NULL, *h_lp = NULL;
  float *h_x = NULL, *h_y = NULL, *h_z = NULL;
  void *h_u = NULL;
  int isd, fn;

  if (!cl)
    return SLS_ERR_INVALID_ARGUMENT;
  if (!opt) {
    sls_options_init(&defaults);
    opt = &defaults;
  }
  cl->staged->st_prog = NULL;
  if ((st = sls_batch_view_validate(b)) != SLS_OK)
    return st;
  P = b->nproblems;
  fn = (int)opt->functional;
  if (P == 0 || fn < 0 || fn > SLS_FUNCTIONAL_H_USER || (fn == SLS_FUNCTIONAL_H_USER && !b->u))
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = get_program(cl, opt->precision, &prog)) != SLS_OK)
    return st;
  isd = prog->is_double;
  rs = isd ? sizeof(double) : sizeof(float);
  o2 = *opt;
  o2.precision = isd ? SLS_PRECISION_DOUBLE : SLS_PRECISION_FLOAT;
  nl = b->loop_ptr[P];
  npairs = b->pair_ptr[nl];
  ninner = b->inner_ptr[P];
  npad = pad16(P);
  cs.np = P;
  cs.nl = nl;
  cs.npairs = npairs;
  cs.ninner = ninner;
  {
    unsigned long long bud = cl->global_mem ? cl->global_mem / 2 : (1ull << 30);
    if (cl->max_alloc && cl->max_alloc < bud)
      bud = cl->max_alloc;
    if (chunk_bytes(&cs, rs) > bud || P > SLS_MAX_IDX || nl > SLS_MAX_IDX ||
        npairs > SLS_MAX_IDX || ninner > SLS_MAX_IDX) {
      cl_logf(cl, SLS_LOG_ERROR, "staged batch needs more than one chunk");
      return SLS_ERR_DEVICE_MEMORY;
    }
  }
  free(cl->staged->st_shift);
  free(cl->staged->st_owner);
  cl->staged->st_shift = NULL;
  cl->staged->st_owner = malloc((ninner + 1) * sizeof *cl->staged->st_owner);
  h_pl = malloc((P + 1) * sizeof *h_pl);
  h_pi = malloc((P + 1) * sizeof *h_pi);
  h_lp = malloc((nl + 1) * sizeof *h_lp);
  h_u = malloc(npad * 6 * rs + 1);
  if (!cl->staged->st_owner || !h_pl || !h_pi || !h_lp || !h_u) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if ((st = ensure_buffer(cl, B_PROB_LOOP, (P + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_PROB_INNER, (P + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_LOOP_PAIR, (nl + 1) * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_OWNER, ninner * 4)) != SLS_OK ||
      (st = ensure_buffer(cl, B_X, npairs * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_Y, npairs * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_Z, ninner * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_OUT, ninner * 3 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_U, npad * 6 * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_MOM, npad * SLS_MOM_FIELDS * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_MAP, npad * SLS_MAP_FIELDS * rs)) != SLS_OK ||
      (st = ensure_buffer(cl, B_STATUS, npad * sizeof(cl_int))) != SLS_OK ||
      (st = ensure_buffer(cl, B_CASE, npad * sizeof(cl_int))) != SLS_OK)
    goto cleanup;
  for (p = 0; p <= P; p++) {
    h_pl[p] = (cl_uint)b->loop_ptr[p];
    h_pi[p] = (cl_uint)b->inner_ptr[p];
  }
  for (l = 0; l <= nl; l++)
    h_lp[l] = (cl_uint)b->pair_ptr[l];
  for (p = 0; p < P; p++)
    for (i = h_pi[p]; i < h_pi[p + 1]; i++)
      cl->staged->st_owner[i] = (cl_uint)p;
  CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_PROB_LOOP], CL_TRUE, 0, (P + 1) * 4, h_pl, 0,
                              NULL, NULL), "write problem offsets");
  CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_PROB_INNER], CL_TRUE, 0, (P + 1) * 4, h_pi, 0,
                              NULL, NULL), "write inner offsets");
  CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_LOOP_PAIR], CL_TRUE, 0, (nl + 1) * 4, h_lp, 0,
                              NULL, NULL), "write loop offsets");
  if (ninner)
    CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_OWNER], CL_TRUE, 0, ninner * 4, cl->staged->st_owner,
                                0, NULL, NULL), "write owners");
  if (isd) {
    if (npairs) {
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_X], CL_TRUE, 0, npairs * 3 * rs, b->x, 0,
                                  NULL, NULL), "write x");
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Y], CL_TRUE, 0, npairs * 3 * rs, b->y, 0,
                                  NULL, NULL), "write y");
    }
    if (ninner)
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Z], CL_TRUE, 0, ninner * 3 * rs, b->z, 0,
                                  NULL, NULL), "write z");
  } else {
    /* the per-problem shift of project_chunks */
    cl->staged->st_shift = calloc(6 * P, sizeof(double));
    h_x = malloc(npairs * 3 * sizeof(float) + 1);
    h_y = malloc(npairs * 3 * sizeof(float) + 1);
    h_z = malloc(ninner * 3 * sizeof(float) + 1);
    if (!cl->staged->st_shift || !h_x || !h_y || !h_z) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
    for (p = 0; p < P; p++) {
      const size_t q0 = b->pair_ptr[b->loop_ptr[p]], q1 = b->pair_ptr[b->loop_ptr[p + 1]];
      double *sh = cl->staged->st_shift + 6 * p;
      int a;
      if (q1 > q0)
        for (a = 0; a < 3; a++) {
          sh[a] = b->x[3 * q0 + a];
          sh[3 + a] = fn == SLS_FUNCTIONAL_G ? b->x[3 * q0 + a] : b->y[3 * q0 + a];
        }
      for (i = q0; i < q1; i++)
        for (a = 0; a < 3; a++) {
          h_x[3 * i + a] = (float)(b->x[3 * i + a] - sh[a]);
          h_y[3 * i + a] = (float)(b->y[3 * i + a] - sh[3 + a]);
        }
      for (i = b->inner_ptr[p]; i < b->inner_ptr[p + 1]; i++)
        for (a = 0; a < 3; a++)
          h_z[3 * i + a] = (float)(b->z[3 * i + a] - sh[a]);
    }
    if (npairs) {
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_X], CL_TRUE, 0, npairs * 3 * rs, h_x, 0,
                                  NULL, NULL), "write x");
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Y], CL_TRUE, 0, npairs * 3 * rs, h_y, 0,
                                  NULL, NULL), "write y");
    }
    if (ninner)
      CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_Z], CL_TRUE, 0, ninner * 3 * rs, h_z, 0,
                                  NULL, NULL), "write z");
  }
  {
    int a;
    for (p = 0; p < npad; p++)
      for (a = 0; a < 6; a++) {
        double v = (fn == SLS_FUNCTIONAL_H_USER && p < P) ? b->u[6 * p + a] : 0.0;
        if (isd)
          ((double *)h_u)[a * npad + p] = v;
        else
          ((float *)h_u)[a * npad + p] = (float)v;
      }
    CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->project->buf[B_U], CL_TRUE, 0, npad * 6 * rs, h_u, 0, NULL,
                                NULL), "write u");
  }
  cl->staged->st_prog = prog;
  cl->staged->st_np = P;
  cl->staged->st_ninner = ninner;
  cl->staged->st_fn = fn;
  cl->staged->st_tau = sls_options_effective_tau(&o2);
cleanup:
  free(h_pl);
  free(h_pi);
  free(h_lp);
  free(h_u);
  free(h_x);
  free(h_y);
  free(h_z);
  return st;
}

sls_status_t sls_opencl_stage_run(sls_opencl_t *cl, sls_cl_stage_t stage, double *seconds)
{
  sls_status_t st = SLS_OK;
  cl_uint u_np, u_ninner, u_stride;
  cl_kernel k;
  if (!cl || !cl->staged->st_prog)
    return SLS_ERR_INVALID_ARGUMENT;
  u_np = (cl_uint)cl->staged->st_np;
  u_ninner = (cl_uint)cl->staged->st_ninner;
  u_stride = (cl_uint)pad16(cl->staged->st_np);
  switch (stage) {
  case SLS_CL_STAGE_MOMENTS:
    k = cl->staged->st_prog->k[SLS_CLK_MOMENTS];
    CL_TRY(args_moments(k, &u_np, &u_stride, cl->project->buf), "set sls_moments args");
    return timed_launch(cl, k, pad16(cl->staged->st_np), seconds);
  case SLS_CL_STAGE_SOLVE: {
    double tau_d = cl->staged->st_tau;
    float tau_f = (float)cl->staged->st_tau;
    k = cl->staged->st_prog->k[SLS_CLK_SOLVE_H + cl->staged->st_fn];
    CL_TRY(args_solve(k, &u_stride, cl->staged->st_prog->is_double, &tau_d, &tau_f, cl->project->buf), "set sls_solve args");
    return timed_launch(cl, k, pad16(cl->staged->st_np), seconds);
  }
  case SLS_CL_STAGE_RESIDUAL:
    k = cl->staged->st_prog->k[SLS_CLK_RESIDUAL];
    CL_TRY(args_residual(k, &u_np, &u_stride, cl->project->buf), "set sls_residual args");
    return timed_launch(cl, k, pad16(cl->staged->st_np), seconds);
  case SLS_CL_STAGE_APPLY:
    if (!cl->staged->st_ninner) {
      if (seconds)
        *seconds = 0;
      return SLS_OK;
    }
    k = cl->staged->st_prog->k[SLS_CLK_APPLY];
    CL_TRY(args_apply(k, &u_ninner, &u_stride, cl->project->buf), "set sls_apply args");
    return timed_launch(cl, k, pad16(cl->staged->st_ninner), seconds);
  default:
    return SLS_ERR_INVALID_ARGUMENT;
  }
cleanup:
  return st;
}

sls_status_t sls_opencl_stage_read(sls_opencl_t *cl, double *mapped, sls_status_t *status)
{
  sls_status_t st = SLS_OK;
  size_t rs, i;
  void *h = NULL;
  cl_int *hs = NULL;
  if (!cl || !cl->staged->st_prog)
    return SLS_ERR_INVALID_ARGUMENT;
  rs = cl->staged->st_prog->is_double ? sizeof(double) : sizeof(float);
  if (mapped && cl->staged->st_ninner) {
    h = cl->staged->st_prog->is_double ? (void *)mapped : malloc(cl->staged->st_ninner * 3 * rs);
    if (!h)
      return SLS_ERR_NO_MEMORY;
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_OUT], CL_TRUE, 0, cl->staged->st_ninner * 3 * rs, h, 0,
                               NULL, NULL), "read mapped points");
    if (!cl->staged->st_prog->is_double)
      for (i = 0; i < cl->staged->st_ninner; i++) {
        const double *sh = cl->staged->st_shift + 6 * cl->staged->st_owner[i];
        int a;
        for (a = 0; a < 3; a++)
          mapped[3 * i + a] = (double)((const float *)h)[3 * i + a] + sh[3 + a];
      }
  }
  if (status) {
    hs = malloc(cl->staged->st_np * sizeof *hs + 1);
    if (!hs) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->project->buf[B_STATUS], CL_TRUE, 0, cl->staged->st_np * sizeof *hs, hs,
                               0, NULL, NULL), "read statuses");
    for (i = 0; i < cl->staged->st_np; i++)
      status[i] = (sls_status_t)hs[i];
  }
cleanup:
  if (h != (void *)mapped)
    free(h);
  free(hs);
  return st;
}

sls_status_t sls_opencl_svd3_upload(sls_opencl_t *cl, sls_precision_t precision, size_t n,
                                    const double *a)
{
  const sls_cl_program_t *prog = NULL;
  sls_status_t st;
  cl_int err = CL_SUCCESS;
  size_t rs, i, nb[4];
  void *h = NULL;
  int slot, j;
  if (!cl || !a || n == 0 || n > SLS_MAX_IDX)
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = get_program(cl, precision, &prog)) != SLS_OK)
    return st;
  slot = prog->is_double;
  rs = slot ? sizeof(double) : sizeof(float);
  cl->staged->svd_n = 0;
  nb[0] = 9 * n * rs;
  nb[1] = 3 * n * rs;
  nb[2] = nb[3] = 9 * n * rs;
  for (j = 0; j < 4; j++) {
    if (cl->staged->svd_buf[j])
      clReleaseMemObject(cl->staged->svd_buf[j]);
    /* the padded work-items clamp to the last matrix: no padding needed */
    cl->staged->svd_buf[j] = clCreateBuffer(cl->ctx, CL_MEM_READ_WRITE, nb[j], NULL, &err);
    if (!cl->staged->svd_buf[j] || err != CL_SUCCESS) {
      cl->staged->svd_buf[j] = NULL;
      return map_mem_error(err);
    }
  }
  if (!slot) {
    h = malloc(nb[0]);
    if (!h)
      return SLS_ERR_NO_MEMORY;
    for (i = 0; i < 9 * n; i++)
      ((float *)h)[i] = (float)a[i];
  }
  CL_TRY(clEnqueueWriteBuffer(cl->queue, cl->staged->svd_buf[0], CL_TRUE, 0, nb[0], slot ? (const void *)a : h,
                              0, NULL, NULL), "write matrices");
  cl->staged->svd_n = n;
  cl->staged->svd_isd = slot;
cleanup:
  free(h);
  return st;
}

sls_status_t sls_opencl_svd3_run(sls_opencl_t *cl, double *seconds)
{
  sls_status_t st = SLS_OK;
  cl_kernel k;
  cl_uint un;
  int j;
  if (!cl || !cl->staged->svd_n)
    return SLS_ERR_INVALID_ARGUMENT;
  k = cl->prog[SLS_CL_PROG_PROJECT][cl->staged->svd_isd ? SLS_CL_DOUBLE : SLS_CL_FLOAT].k[SLS_CLK_SVD3];
  un = (cl_uint)cl->staged->svd_n;
  CL_TRY(clSetKernelArg(k, 0, sizeof un, &un), "set arg");
  for (j = 0; j < 4; j++)
    CL_TRY(clSetKernelArg(k, (cl_uint)(1 + j), sizeof(cl_mem), &cl->staged->svd_buf[j]), "set arg");
  return timed_launch(cl, k, pad16(cl->staged->svd_n), seconds);
cleanup:
  return st;
}

sls_status_t sls_opencl_svd3_read(sls_opencl_t *cl, double *s, double *u, double *v)
{
  sls_status_t st = SLS_OK;
  double *dst[3];
  size_t cnt[3], i, rs;
  void *h = NULL;
  int j;
  if (!cl || !cl->staged->svd_n)
    return SLS_ERR_INVALID_ARGUMENT;
  dst[0] = s;
  dst[1] = u;
  dst[2] = v;
  cnt[0] = 3 * cl->staged->svd_n;
  cnt[1] = cnt[2] = 9 * cl->staged->svd_n;
  rs = cl->staged->svd_isd ? sizeof(double) : sizeof(float);
  if (!cl->staged->svd_isd && !(h = malloc(9 * cl->staged->svd_n * sizeof(float))))
    return SLS_ERR_NO_MEMORY;
  for (j = 0; j < 3; j++) {
    if (!dst[j])
      continue;
    CL_TRY(clEnqueueReadBuffer(cl->queue, cl->staged->svd_buf[1 + j], CL_TRUE, 0, cnt[j] * rs,
                               cl->staged->svd_isd ? (void *)dst[j] : h, 0, NULL, NULL), "read svd");
    if (!cl->staged->svd_isd)
      for (i = 0; i < cnt[j]; i++)
        dst[j][i] = ((const float *)h)[i];
  }
cleanup:
  free(h);
  return st;
}
