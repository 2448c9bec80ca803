/* Processes of a sweep (cli.h "processes"): MPI when the CLI is built with
 * it (SWEEPLS_HAVE_MPI) and was started by a launcher (mpirun, srun, ...),
 * else one process and every collective an identity.  MPI_Init is called
 * only when a launcher's environment is there, so that the plain command
 * never starts MPI's runtime. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifdef SWEEPLS_HAVE_MPI
#include <mpi.h>
#endif

static int launched_by_mpi(void)
{
  static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK",           "PMI_RANK", "PMI_SIZE",
                                     "MPI_LOCALNRANKS",      "MV2_COMM_WORLD_RANK", NULL};
  int k;
  const char *off = getenv("SWEEPLS_NO_MPI");
  if (off && *off && strcmp(off, "0"))
    return 0;
  for (k = 0; vars[k]; k++)
    if (getenv(vars[k]))
      return 1;
  return 0;
}

void sls_cli_par_init(sls_cli_par_t *par, int *argc, char ***argv)
{
  memset(par, 0, sizeof *par);
  par->size = par->local_size = 1;
  (void)argc, (void)argv;
#ifdef SWEEPLS_HAVE_MPI
  if (launched_by_mpi()) {
    MPI_Comm node;
    if (MPI_Init(argc, argv) != MPI_SUCCESS)
      return;
    par->mpi = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &par->rank);
    MPI_Comm_size(MPI_COMM_WORLD, &par->size);
    if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, par->rank, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
      MPI_Comm_rank(node, &par->local_rank);
      MPI_Comm_size(node, &par->local_size);
      MPI_Comm_free(&node);
    }
  }
#else
  (void)launched_by_mpi;
#endif
}

void sls_cli_par_finalize(sls_cli_par_t *par)
{
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi)
    MPI_Finalize();
#endif
  par->mpi = 0;
}

int sls_cli_par_built(void)
{
#ifdef SWEEPLS_HAVE_MPI
  return 1;
#else
  return 0;
#endif
}

int sls_cli_par_max(const sls_cli_par_t *par, int v)
{
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi) {
    int r = v;
    MPI_Allreduce(&v, &r, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return r;
  }
#endif
  (void)par;
  return v;
}

void sls_cli_par_sum(const sls_cli_par_t *par, uint64_t *v, int n)
{
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi && n > 0)
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
#endif
  (void)par, (void)v, (void)n;
}

void sls_cli_par_exscan(const sls_cli_par_t *par, const uint64_t *v, uint64_t *before, int n)
{
  int k;
  for (k = 0; k < n; k++)
    before[k] = 0;
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi && n > 0) {
    MPI_Exscan((void *)v, before, n, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
    if (par->rank == 0) /* MPI leaves rank 0's result undefined */
      for (k = 0; k < n; k++)
        before[k] = 0;
  }
#endif
  (void)par, (void)v;
}

void sls_cli_par_minmax(const sls_cli_par_t *par, double *mins, double *maxs, int n)
{
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi && n > 0) {
    MPI_Allreduce(MPI_IN_PLACE, mins, n, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, maxs, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  }
#endif
  (void)par, (void)mins, (void)maxs, (void)n;
}

void sls_cli_par_bcast(const sls_cli_par_t *par, void *buf, size_t bytes)
{
#ifdef SWEEPLS_HAVE_MPI
  if (par->mpi) {
    char *p = buf;
    while (bytes) { /* counts are int */
      int n = bytes > (size_t)1 << 30 ? 1 << 30 : (int)bytes;
      MPI_Bcast(p, n, MPI_BYTE, 0, MPI_COMM_WORLD);
      p += n;
      bytes -= (size_t)n;
    }
  }
#endif
  (void)par, (void)buf, (void)bytes;
}

/* The exact sums across ranks: normalised digits add as integers. */
static void sum_xsum(const sls_cli_par_t *par, sls_xsum_t *x)
{
#ifdef SWEEPLS_HAVE_MPI
  sls_xsum_normalize(x);
  MPI_Allreduce(MPI_IN_PLACE, x->digit, SLS_XSUM_DIGITS, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &x->nan, 3, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD); /* nan, pinf, ninf */
  sls_xsum_normalize(x);
#endif
  (void)par, (void)x;
}

void sls_cli_par_quality(const sls_cli_par_t *par, sls_quality_acc_t *a, int pass)
{
  if (!par->mpi)
    return;
  if (pass == 1) {
    uint64_t c[5 + SLS_QUALITY_BINS];
    double mins[2] = {a->f_min, a->s_min}, maxs[2] = {a->f_max, a->s_max};
    int b;
    c[0] = a->elements;
    c[1] = a->inverted;
    c[2] = a->f_nan;
    c[3] = a->s_nan;
    c[4] = a->with_shape;
    for (b = 0; b < SLS_QUALITY_BINS; b++)
      c[5 + b] = a->histogram[b];
    sls_cli_par_sum(par, c, 5 + SLS_QUALITY_BINS);
    sls_cli_par_minmax(par, mins, maxs, 2);
    a->elements = c[0];
    a->inverted = c[1];
    a->f_nan = c[2];
    a->s_nan = c[3];
    a->with_shape = c[4];
    for (b = 0; b < SLS_QUALITY_BINS; b++)
      a->histogram[b] = c[5 + b];
    a->f_min = mins[0];
    a->s_min = mins[1];
    a->f_max = maxs[0];
    a->s_max = maxs[1];
    sum_xsum(par, &a->f_sum);
    sum_xsum(par, &a->s_sum);
  } else
    sum_xsum(par, &a->f_dev2);
}

/* ---- files to remove when the process is told to stop ----------------------
 * mpirun ends the other ranks with SIGTERM when one dies: what they were
 * writing goes with them.  The names are kept in fixed buffers so that the
 * handler only calls unlink and _exit. */
#define DOOMED_MAX 24
#define DOOMED_LEN 1024
static char doomed[DOOMED_MAX][DOOMED_LEN];
static volatile sig_atomic_t ndoomed;

static void on_stop(int sig)
{
  int k;
  for (k = 0; k < ndoomed; k++)
    unlink(doomed[k]);
  (void)sig;
  _exit(SLS_CLI_EXIT_USAGE);
}

void sls_cli_par_doom(const char *path)
{
  static int installed;
  int k;
  if (!installed) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    installed = 1;
  }
  if (strlen(path) + 16 >= DOOMED_LEN || ndoomed + 11 > DOOMED_MAX)
    return;
  /* the file and the writer's temporary names next to it (sls_io.c) */
  snprintf(doomed[ndoomed], DOOMED_LEN, "%s", path);
  ndoomed++;
  for (k = 0; k < 10; k++) {
    snprintf(doomed[ndoomed], DOOMED_LEN, "%s.sls-tmp%d", path, k);
    ndoomed++;
  }
}

void sls_cli_par_spare_all(void) { ndoomed = 0; }
