/* sweepls CLI: what the subcommands share.
 *
 * Adding a subcommand: write cmd_NAME.c with `int sls_cli_NAME(int argc,
 * char **argv)` (argv[0] is the command name), declare it below and add
 * one line to the table in main.c. */
#ifndef SLS_CLI_H
#define SLS_CLI_H

#include <sweepls/sweepls.h>
#include <sweepls/batch_io.h>
#include <sweepls/mesh_io.h>
#include <sweepls/model.h>
#include <sweepls/msh.h>
#include <sweepls/sweep.h>

#include <sweepls/mesh_stream.h>
#include <sweepls/quality.h>

#include <stdint.h>
#include <stdio.h>

/* Exit codes of every command. */
#define SLS_CLI_EXIT_OK 0     /* every problem ok */
#define SLS_CLI_EXIT_FAILED 1 /* some problems non-ok (lines still written) */
#define SLS_CLI_EXIT_USAGE 2  /* usage, input or set-up error; nothing half-written */

/* ---- commands ------------------------------------------------------ */
int sls_cli_project(int argc, char **argv);
int sls_cli_check(int argc, char **argv);
int sls_cli_devices(int argc, char **argv);
int sls_cli_sample(int argc, char **argv);
int sls_cli_sweep(int argc, char **argv);
int sls_cli_quality(int argc, char **argv);
int sls_cli_gen(int argc, char **argv);
int sls_cli_convert(int argc, char **argv);
int sls_cli_report(int argc, char **argv); /* runs python -m sweepls report */
/* check on volumes and models (cmd_check.c): both backends, node and quality diffs */
int sls_cli_check_volume(int argc, char **argv);

/* ---- built-in sample batch (cli_sample.c) -------------------------- */
extern const char sls_cli_sample_batch[];
#define SLS_CLI_SAMPLE_NAME "<built-in sample>"

/* ---- messages ------------------------------------------------------ */
/* The library's log callback: "sweepls: warning: ..." on stderr.  Debug
 * and info messages only when SWEEPLS_VERBOSE is set. */
void sls_cli_log(void *user, sls_log_level_t level, const char *msg);
void sls_cli_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
void sls_cli_warning(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* ---- option parsing ------------------------------------------------ */
/* Matches argv[*i] against "--name VALUE", "--name=VALUE" or (when short_name
 * is not NULL) "-o VALUE".  Returns 1 and sets *value (advancing *i past a
 * separate value) when it matches, 0 when not, -1 (after a message) when
 * the value is missing. */
int sls_cli_opt(int argc, char **argv, int *i, const char *name, const char *short_name, const char **value);
int sls_cli_is_help(const char *arg); /* "--help" or "-h" */

typedef enum sls_cli_backend_kind {
  SLS_CLI_BACKEND_AUTO = 0,
  SLS_CLI_BACKEND_OPENCL,
  SLS_CLI_BACKEND_REFERENCE
} sls_cli_backend_kind_t;

/* Options shared by the commands that project. */
typedef struct sls_cli_proj {
  sls_options_t opt;
  sls_cli_backend_kind_t backend;
  int device; /* -1: the library's pick */
} sls_cli_proj_t;

void sls_cli_proj_init(sls_cli_proj_t *p);
/* Which of the shared options a command takes. */
enum {
  SLS_CLI_OPT_FUNCTIONAL = 1u << 0,
  SLS_CLI_OPT_TAU = 1u << 1,
  SLS_CLI_OPT_BACKEND = 1u << 2,
  SLS_CLI_OPT_PRECISION = 1u << 3,
  SLS_CLI_OPT_DEVICE = 1u << 4
};
/* 1: consumed argv[*i] (and its value); 0: not one of these; -1: bad value
 * (message printed). */
int sls_cli_proj_option(int argc, char **argv, int *i, unsigned allowed, sls_cli_proj_t *p);

/* ---- input --------------------------------------------------------- */
/* Reads path ("-" = stdin, NULL = the built-in sample).  Prints the error
 * and returns non-zero on failure. */
int sls_cli_load_batch(const char *path, const sls_cli_proj_t *p, sls_batch_t **out);

/* ---- backends ------------------------------------------------------ */
typedef struct sls_cli_engine {
  struct sls_opencl *cl; /* NULL: the reference backend */
  int fell_back;         /* auto fell back to the reference (warned once) */
} sls_cli_engine_t;

/* Opens the backend asked for: auto tries OpenCL (a device that builds the
 * kernels) and else falls back to the reference with one warning.
 * Returns 0, or non-zero after printing an error. */
int sls_cli_engine_open(sls_cli_engine_t *e, const sls_cli_proj_t *p);
/* Projects the batch; in auto mode a failing OpenCL call falls back to the
 * reference (one warning).  Returns the whole-call status. */
sls_status_t sls_cli_engine_project(sls_cli_engine_t *e, const sls_cli_proj_t *p, const sls_batch_view_t *v,
                                    sls_result_t *results, double *mapped);
void sls_cli_engine_close(sls_cli_engine_t *e);
const char *sls_cli_engine_name(const sls_cli_engine_t *e);

/* ---- volumes to sweep (cli_sweep.c) -------------------------------- */
/* 1 when path is a volume file or a gmsh model (first line $MeshFormat). */
int sls_cli_file_is_volume(const char *path);

typedef struct sls_cli_model {
  const char *path;
  sls_msh_t *msh;     /* as read, until prepared */
  sls_model_t *model; /* prepared */
  size_t first;       /* its volumes' place among the inputs */
  size_t *index;      /* [model->nvolumes]: a volume's index in v[], or (size_t)-1 when not swept */
} sls_cli_model_t;

typedef struct sls_cli_inputs {
  sls_volume_t **v; /* every volume to sweep, in the order of the inputs */
  const char **src; /* the file each came from */
  long *model;      /* the model (index into models) owning it, or -1 (owned here) */
  size_t n, cap;
  sls_cli_model_t *models;
  size_t nmodels;
  size_t nfailed; /* model volumes that could not be prepared (named on stderr) */
} sls_cli_inputs_t;

/* Reads the files (volume files and gmsh models) and the built-in set gen
 * (or paper2 when there is no file).  Prints the error and returns -1 on failure. */
int sls_cli_inputs_read(sls_cli_inputs_t *in, char **files, size_t nfiles, const char *gen);
/* Prepares the models (their made caps use e's backend; auto falls back
 * to the reference) and adds their ready volumes; names the others. */
int sls_cli_inputs_prepare(sls_cli_inputs_t *in, sls_cli_engine_t *e, const sls_cli_proj_t *p);
void sls_cli_inputs_free(sls_cli_inputs_t *in);
/* With models: the one conforming mesh (sls_model_output of each model,
 * then the other volumes as their own entities). */
sls_status_t sls_cli_inputs_mesh(const sls_cli_inputs_t *in, const sls_sweep_result_t *r, sls_msh_t **out);

/* --mode and --correction: 1 consumed, 0 not ours, -1 bad (printed). */
int sls_cli_sweep_option(int argc, char **argv, int *i, sls_sweep_options_t *so);
/* The swept mesh of the volumes that succeeded, renumbered compactly;
 * steal != 0 and every volume swept: r's arrays move into the mesh. */
sls_hexmesh_t *sls_cli_ok_mesh(sls_sweep_result_t *r, int steal);
/* f_shape and shape of every hex: the kernel with a device, else the
 * reference; auto falls back on a kernel failure. */
sls_status_t sls_cli_mesh_quality(sls_cli_engine_t *e, const sls_cli_proj_t *p, sls_hexmesh_t *m);

/* ---- processes (cli_par.c) ------------------------------------------ */
/* One process, or the ranks of an MPI run: MPI only when the CLI was built
 * with it and a launcher (mpirun) started the process; SWEEPLS_NO_MPI=1
 * keeps it off.  Every collective is an identity in one process. */
typedef struct sls_cli_par {
  int mpi;                    /* MPI is initialised */
  int rank, size;             /* in the world */
  int local_rank, local_size; /* on this node */
} sls_cli_par_t;

void sls_cli_par_init(sls_cli_par_t *par, int *argc, char ***argv);
void sls_cli_par_finalize(sls_cli_par_t *par);
int sls_cli_par_built(void); /* 1 when built with MPI */
/* The largest v over the ranks (every rank gets it). */
int sls_cli_par_max(const sls_cli_par_t *par, int v);
/* v[0..n) summed over the ranks, in place. */
void sls_cli_par_sum(const sls_cli_par_t *par, uint64_t *v, int n);
/* before[k]: the sum of v[k] over the ranks before this one. */
void sls_cli_par_exscan(const sls_cli_par_t *par, const uint64_t *v, uint64_t *before, int n);
void sls_cli_par_minmax(const sls_cli_par_t *par, double *mins, double *maxs, int n);
/* bytes from rank 0 to every rank. */
void sls_cli_par_bcast(const sls_cli_par_t *par, void *buf, size_t bytes);
/* A quality summary's pass 1 (counts, extremes, sums) or pass 2 (2: the
 * deviations) merged over the ranks, exactly. */
void sls_cli_par_quality(const sls_cli_par_t *par, sls_quality_acc_t *a, int pass);
/* Remove path (and the writers' temporary names next to it) if the process
 * is stopped by SIGTERM, SIGINT or SIGHUP (mpirun stopping a failed run). */
void sls_cli_par_doom(const char *path);
void sls_cli_par_spare_all(void);

/* ---- bounded-memory sweeps (cli_stream.c) --------------------------- */
/* What cmd_sweep hands to the streamed sweep. */
typedef struct sls_cli_sweep_args {
  char **files;
  size_t nfiles;
  const char *out, *qjson;
  uint64_t budget;  /* bytes */
  int budget_given; /* --memory was given */
  sls_cli_proj_t *p;
  sls_sweep_options_t *so;
} sls_cli_sweep_args_t;

/* "64M", "2G", "1500000" (k, M, G, T: powers of 1024) into *bytes; 0 when good. */
int sls_cli_parse_size(const char *s, uint64_t *bytes);
/* The default --memory: half the machine's memory, shared by the ranks on the node. */
uint64_t sls_cli_default_budget(const sls_cli_par_t *par);
/* Sweeps volume files in groups that fit a->budget; with several ranks,
 * each its share.  Returns the exit code. */
int sls_cli_sweep_stream(const sls_cli_sweep_args_t *a, const sls_cli_par_t *par);
/* The in-memory sweep of inputs already read (cmd_sweep.c): summary,
 * --quality-json and the mesh, as without a budget.  Returns the exit code. */
int sls_cli_sweep_in_memory(sls_cli_inputs_t *in, sls_cli_engine_t *eng, const sls_cli_sweep_args_t *a);
/* The pieces of -o OUT.pvtu: OUT's stem + "_<r>.vtu" in OUT's folder;
 * name: the piece as the index names it (relative), path: as opened. */
void sls_cli_piece_name(const char *out, int r, const char *ext, char *name, size_t namecap, char *path,
                        size_t pathcap);
/* The summary line of a sweep. */
void sls_cli_print_summary(size_t nvolumes, size_t nfailed, size_t nproblems, int models, size_t made, size_t nnodes,
                           size_t nhex, const sls_cli_engine_t *eng, const sls_cli_proj_t *p,
                           const sls_sweep_options_t *so);
/* Writes a mesh in memory to out (.vtk, .vtu, .msh, .pvtu: one piece and its index). */
sls_status_t sls_cli_write_hexmesh(const char *out, const sls_hexmesh_t *mesh);

#endif
