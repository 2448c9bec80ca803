#define _POSIX_C_SOURCE 200809L
#include "sls_parallel.h"

#include <pthread.h>
#include <unistd.h>

#define SLS_PAR_MAX 16

typedef struct par_job {
  void (*fn)(void *ctx, size_t i0, size_t i1);
  void *ctx;
  size_t i0, i1;
} par_job_t;

static void *par_run(void *arg)
{
  par_job_t *j = arg;
  j->fn(j->ctx, j->i0, j->i1);
  return NULL;
}

void sls_parallel_for(size_t n, size_t grain, void (*fn)(void *ctx, size_t i0, size_t i1), void *ctx)
{
  pthread_t tid[SLS_PAR_MAX];
  par_job_t job[SLS_PAR_MAX];
  int started[SLS_PAR_MAX];
  long cores = sysconf(_SC_NPROCESSORS_ONLN);
  size_t nt = cores > 1 ? (size_t)cores : 1, t;
  if (grain < 1)
    grain = 1;
  if (nt > SLS_PAR_MAX)
    nt = SLS_PAR_MAX;
  if (nt > n / grain)
    nt = n / grain;
  if (nt < 2) {
    if (n)
      fn(ctx, 0, n);
    return;
  }
  for (t = 0; t < nt; t++) {
    job[t].fn = fn;
    job[t].ctx = ctx;
    job[t].i0 = n * t / nt;
    job[t].i1 = n * (t + 1) / nt;
    /* piece 0 runs in this thread, after the others have started */
    started[t] = t > 0 && pthread_create(&tid[t], NULL, par_run, &job[t]) == 0;
  }
  for (t = 0; t < nt; t++)
    if (!started[t])
      par_run(&job[t]);
  for (t = 1; t < nt; t++)
    if (started[t])
      pthread_join(tid[t], NULL);
}
