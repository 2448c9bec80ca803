/* The bench's stage hooks (opencl_stage.h) over the projector's run
 * (opencl_project.h), and the standalone batched SVD. */
#include <sweepls/opencl.h>

#include "opencl_stage.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

struct sls_cl_staged {
  sls_cl_run_t *run; /* NULL when nothing is staged */
  sls_result_t *results;
  double *mapped;
  size_t np, ninner;
  cl_mem svd[4]; /* a, s, u, v */
  size_t svd_n;
  int svd_double;
};

static void unstage(struct sls_cl_staged *s)
{
  sls_cl_run_free(s->run);
  s->run = NULL;
  free(s->results);
  free(s->mapped);
  s->results = NULL;
  s->mapped = NULL;
}

void sls_cl_staged_free(struct sls_cl_staged *s)
{
  int k;
  if (!s)
    return;
  unstage(s);
  for (k = 0; k < 4; k++)
    sls_cl_release(&s->svd[k]);
  free(s);
}

static struct sls_cl_staged *staged(sls_opencl_t *cl)
{
  if (!cl->staged)
    cl->staged = calloc(1, sizeof *cl->staged);
  return cl->staged;
}

static double wall_now(void)
{
  struct timespec ts;
  timespec_get(&ts, TIME_UTC);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Wait for n events; *seconds: the sum of their START..END when the queue
 * profiles, else the wall time since w0.  Releases the events. */
static sls_status_t wait_timed(sls_opencl_t *cl, cl_event *ev, size_t n, double w0, double *seconds)
{
  sls_status_t st = n ? sls_cl_check(cl, clWaitForEvents((cl_uint)n, ev), "waiting for the stage") : SLS_OK;
  double sum = 0;
  int prof = cl->profiling;
  size_t i;
  for (i = 0; i < n; i++) {
    cl_ulong t0 = 0, t1 = 0;
    if (clGetEventProfilingInfo(ev[i], CL_PROFILING_COMMAND_START, sizeof t0, &t0, NULL) != CL_SUCCESS ||
        clGetEventProfilingInfo(ev[i], CL_PROFILING_COMMAND_END, sizeof t1, &t1, NULL) != CL_SUCCESS || t1 < t0)
      prof = 0;
    sum += 1e-9 * (double)(t1 - t0);
    clReleaseEvent(ev[i]);
  }
  if (seconds)
    *seconds = prof ? sum : wall_now() - w0;
  return st;
}

sls_status_t sls_opencl_stage_upload(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt)
{
  struct sls_cl_staged *s;
  sls_options_t defaults;
  sls_status_t st;
  if (!cl || !b || !(s = staged(cl)))
    return !cl || !b ? SLS_ERR_INVALID_ARGUMENT : SLS_ERR_NO_MEMORY;
  if (!opt) {
    sls_options_init(&defaults);
    opt = &defaults;
  }
  unstage(s);
  if (b->nproblems == 0)
    return SLS_ERR_INVALID_ARGUMENT;
  s->np = b->nproblems;
  s->ninner = sls_batch_view_ninner(b);
  s->results = calloc(s->np, sizeof *s->results);
  s->mapped = calloc(3 * s->ninner + 1, sizeof *s->mapped);
  if (!s->results || !s->mapped) {
    unstage(s);
    return SLS_ERR_NO_MEMORY;
  }
  if ((st = sls_cl_run_new(cl, b, opt, s->results, s->mapped, 1, &s->run)) != SLS_OK ||
      (st = sls_cl_run_upload(s->run, 0)) != SLS_OK || (st = sls_cl_run_sync(s->run)) != SLS_OK) {
    unstage(s);
    return st;
  }
  return SLS_OK;
}

size_t sls_opencl_stage_io_bytes(const sls_opencl_t *cl)
{
  return cl && cl->staged && cl->staged->run ? sls_cl_run_io_bytes(cl->staged->run) : 0;
}

sls_status_t sls_opencl_stage_run(sls_opencl_t *cl, sls_cl_stage_t stage, double *seconds)
{
  cl_event ev[SLS_CL_RUN_MAX_EVENTS];
  size_t nev = 0;
  double w0 = wall_now();
  sls_status_t st;
  if (!cl || !cl->staged || !cl->staged->run || (int)stage < 0 || stage >= SLS_CL_STAGE_COUNT)
    return SLS_ERR_INVALID_ARGUMENT;
  st = sls_cl_run_launch(cl->staged->run, 0, stage, ev, &nev);
  if (st != SLS_OK) {
    clFinish(cl->queue);
    wait_timed(cl, ev, nev, w0, NULL);
    return st;
  }
  return wait_timed(cl, ev, nev, w0, seconds);
}

sls_status_t sls_opencl_stage_read(sls_opencl_t *cl, double *mapped, sls_status_t *status)
{
  struct sls_cl_staged *s;
  sls_status_t st;
  size_t i;
  if (!cl || !(s = cl->staged) || !s->run)
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = sls_cl_run_download(s->run, 0)) != SLS_OK || (st = sls_cl_run_finish(s->run, 0)) != SLS_OK) {
    unstage(s);
    return st;
  }
  if (mapped)
    memcpy(mapped, s->mapped, 3 * s->ninner * sizeof *mapped);
  for (i = 0; status && i < s->np; i++)
    status[i] = s->results[i].status;
  unstage(s);
  return SLS_OK;
}

/* ------------------------------------------------------------------ */
/* The standalone batched SVD                                           */

sls_status_t sls_opencl_svd3_upload(sls_opencl_t *cl, sls_precision_t precision, size_t n, const double *a)
{
  const sls_cl_program_t *prog;
  struct sls_cl_staged *s;
  sls_status_t st;
  size_t rs, i, nb[4];
  float *h = NULL;
  int k;
  if (!cl || !a || n == 0 || n > 0x7FFFFFFu || !(s = staged(cl)))
    return cl && a && n && n <= 0x7FFFFFFu ? SLS_ERR_NO_MEMORY : SLS_ERR_INVALID_ARGUMENT;
  s->svd_double = sls_cl_runs_double(cl, precision);
  if ((st = sls_cl_program(cl, SLS_CL_PROG_PROJECT, s->svd_double ? SLS_CL_DOUBLE : SLS_CL_FLOAT, &prog)) != SLS_OK)
    return st;
  rs = s->svd_double ? sizeof(double) : sizeof(float);
  s->svd_n = 0;
  nb[0] = nb[2] = nb[3] = 9 * n * rs;
  nb[1] = 3 * n * rs;
  if (!s->svd_double) {
    if (!(h = malloc(nb[0])))
      return SLS_ERR_NO_MEMORY;
    for (i = 0; i < 9 * n; i++)
      h[i] = (float)a[i];
  }
  /* the padded work-items clamp to the last matrix: no padding needed */
  for (k = 0; k < 4 && st == SLS_OK; k++) {
    sls_cl_release(&s->svd[k]);
    st = sls_cl_buffer(cl, k ? CL_MEM_WRITE_ONLY : CL_MEM_READ_ONLY, nb[k],
                       k                   ? NULL
                           : s->svd_double ? (const void *)a
                                           : (const void *)h,
                       &s->svd[k], "svd3 arrays");
  }
  free(h);
  if (st == SLS_OK)
    s->svd_n = n;
  return st;
}

sls_status_t sls_opencl_svd3_run(sls_opencl_t *cl, double *seconds)
{
  const sls_cl_program_t *prog;
  struct sls_cl_staged *s;
  cl_event ev = NULL;
  double w0 = wall_now();
  cl_uint un;
  sls_status_t st;
  if (!cl || !(s = cl->staged) || !s->svd_n)
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = sls_cl_program(cl, SLS_CL_PROG_PROJECT, s->svd_double ? SLS_CL_DOUBLE : SLS_CL_FLOAT, &prog)) != SLS_OK)
    return st;
  un = (cl_uint)s->svd_n;
  {
    cl_kernel k = prog->k[SLS_CLK_SVD3];
    const sls_cl_arg_t args[] = {SLS_CL_ARG(un), SLS_CL_ARG(s->svd[0]), SLS_CL_ARG(s->svd[1]), SLS_CL_ARG(s->svd[2]),
                                 SLS_CL_ARG(s->svd[3])};
    if ((st = sls_cl_set_args(cl, k, args, 5, "sls_svd3")) != SLS_OK ||
        (st = sls_cl_launch(cl, k, sls_cl_round_up(s->svd_n, 64), sls_cl_local_size(k, cl->dev, 64), 0, NULL, &ev,
                            "sls_svd3")) != SLS_OK)
      return st;
  }
  return wait_timed(cl, &ev, 1, w0, seconds);
}

sls_status_t sls_opencl_svd3_read(sls_opencl_t *cl, double *sv, double *u, double *v)
{
  struct sls_cl_staged *s;
  double *dst[3] = {sv, u, v};
  size_t cnt[3], i, rs;
  sls_status_t st = SLS_OK;
  float *h = NULL;
  int j;
  if (!cl || !(s = cl->staged) || !s->svd_n)
    return SLS_ERR_INVALID_ARGUMENT;
  cnt[0] = 3 * s->svd_n;
  cnt[1] = cnt[2] = 9 * s->svd_n;
  rs = s->svd_double ? sizeof(double) : sizeof(float);
  if (!s->svd_double && !(h = malloc(9 * s->svd_n * sizeof(float))))
    return SLS_ERR_NO_MEMORY;
  for (j = 0; j < 3 && st == SLS_OK; j++) {
    if (!dst[j])
      continue;
    st = sls_cl_check(cl,
                      clEnqueueReadBuffer(cl->queue, s->svd[1 + j], CL_TRUE, 0, cnt[j] * rs,
                                          s->svd_double ? (void *)dst[j] : (void *)h, 0, NULL, NULL),
                      "reading the SVDs");
    for (i = 0; st == SLS_OK && !s->svd_double && i < cnt[j]; i++)
      dst[j][i] = h[i];
  }
  free(h);
  return st;
}
