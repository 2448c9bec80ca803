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
int sls_cli_opt(int argc, char **argv, int *i, const char *name, const char *short_name,
                const char **value);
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
sls_status_t sls_cli_engine_project(sls_cli_engine_t *e, const sls_cli_proj_t *p,
                                    const sls_batch_view_t *v, sls_result_t *results,
                                    double *mapped);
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
  size_t nfailed;   /* model volumes that could not be prepared (named on stderr) */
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

#endif
