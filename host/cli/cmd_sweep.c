/* sweepls sweep: volumes and gmsh models -> hexahedral mesh + quality report. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <sweepls/quality.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sls_io.h"

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls sweep [--mode caps|advancing] [--correction on|off]\n"
          "                     [--functional H|F|G] [--tau X] [--backend auto|opencl|reference]\n"
          "                     [--precision double|float] [--device I] [--memory SIZE]\n"
          "                     [-o MESH] [--quality-json FILE] [--gen NAME] [VOLUME|MODEL.msh ...]\n"
          "       mpirun -n R sweepls sweep ... VOLUME ... -o MESH.pvtu|MESH.msh\n"
          "\n"
          "Sweeps every volume of every input: the layer fits of a group of volumes in one\n"
          "batch, its inner nodes in one pass.  An input is a sweepls-volume file or a gmsh\n"
          "model (a boundary mesh, MSH 4.1 ASCII or binary or 2.2: every 3-D entity is swept\n"
          "from its surfaces in the physical group \"source\" (or \"source:NAME\") to those in\n"
          "\"target\" (or \"target:NAME\") along its other, structured-quad surfaces; a\n"
          "target that is not meshed like the source is made).  With no input and no --gen:\n"
          "the built-in paper2 volume.  Prints the element count, the inverted count and the\n"
          "f_shape statistics with a 20-bin histogram.\n"
          "\n"
          "  --mode        caps (default: weighted projection from both caps) or advancing\n"
          "  --correction  on (default: inverse squared distance boundary correction) or off\n"
          "  --functional  H (default), F or G; --tau, --backend, --precision, --device as\n"
          "                for 'sweepls project'\n"
          "  --memory SIZE volume files are read, swept and spilled in groups that fit SIZE\n"
          "                (512M, 2G; default: half the machine's memory, shared by the ranks\n"
          "                on a node); the output does not depend on it.  A gmsh model is\n"
          "                swept whole, in memory\n"
          "  -o MESH       write the mesh: .vtk (legacy 4.2), .vtu, .pvtu (.vtu pieces\n"
          "                MESH_<r>.vtu, one per rank, and their index) or .msh (gmsh 4.1;\n"
          "                under mpirun one file per rank, MESH_<r>.msh, r = 1..R, in\n"
          "                gmsh's partitioned layout), with f_shape and shape (and, with\n"
          "                models, volume) as cell data in the VTK formats; .msh: the mesh\n"
          "                alone, with models the whole model (input nodes and tags kept,\n"
          "                surface quads, physical groups)\n"
          "  --quality-json FILE  write the quality summary as JSON\n"
          "  --gen NAME    sweep a built-in volume set (see 'sweepls gen --help')\n"
          "\n"
          "Under mpirun the volumes of the files are split across the ranks by their hex\n"
          "counts; the summary is reduced exactly and equals the one-process summary.\n"
          "exit codes: 0 every volume swept; 1 some volumes failed (named on stderr; the\n"
          "others are written); 2 usage, input, set-up or output error (nothing written).\n");
}

typedef struct progress_state {
  int tty;
  double last;
} progress_state_t;

static void on_progress(void *user, const char *stage, double fraction)
{
  progress_state_t *ps = user;
  if (!ps->tty)
    return;
  if (fraction < 1.0 && fraction - ps->last < 0.01 && fraction > 0)
    return;
  ps->last = fraction >= 1.0 ? 0.0 : fraction;
  fprintf(stderr, "\rsweepls: %-6s %3.0f%%%s", stage, 100.0 * fraction, fraction >= 1.0 ? "\n" : "");
  fflush(stderr);
}

static sls_status_t run_sweep(sls_cli_engine_t *e, const sls_cli_proj_t *p, const sls_cli_inputs_t *s,
                              const sls_sweep_options_t *so, sls_sweep_result_t **r)
{
  sls_status_t st = sls_sweep(s->v, s->n, so, e->cl, r);
  if (st == SLS_OK || !e->cl || p->backend != SLS_CLI_BACKEND_AUTO)
    return st;
  sls_cli_warning("OpenCL sweep failed (%s); using the reference backend", sls_status_string(st));
  sls_opencl_destroy(e->cl);
  e->cl = NULL;
  e->fell_back = 1;
  return sls_sweep(s->v, s->n, so, NULL, r);
}

/* Writes the mesh: a run with models writes its conforming model mesh as
 * .msh; otherwise .msh gets the hexes alone, as gmsh writes them (the
 * quality is in the summary, --quality-json and the VTK formats, and as
 * $ElementData it would add 40% to the file and to the writing time). */
static sls_status_t write_mesh(const char *out, const sls_hexmesh_t *mesh, const sls_msh_t *model_mesh)
{
  char ext[16];
  sls_path_ext(out, ext, sizeof ext);
  if (!strcmp(ext, ".msh") && model_mesh)
    return sls_msh_write_file(out, model_mesh, sls_cli_log, NULL);
  return sls_cli_write_hexmesh(out, mesh);
}

/* The volumes whose layer fits failed, named; returns their count. */
static size_t report_failures(const sls_cli_inputs_t *in, const sls_sweep_result_t *r)
{
  size_t v, n = 0;
  for (v = 0; v < in->n; v++)
    if (r->status[v] != SLS_OK) {
      n++;
      sls_cli_error("%s: volume %zu '%s': the layer fit to layer %zu failed: %s; volume left out", in->src[v], v,
                    in->v[v]->name, r->failed_layer[v], sls_status_string(r->status[v]));
    }
  return n;
}

/* The hexes of the run (and, with models, the one conforming model mesh);
 * the sweep result is freed once the model mesh holds what is needed. */
static sls_status_t build_mesh(const sls_cli_inputs_t *in, sls_sweep_result_t **r, sls_hexmesh_t **mesh,
                               sls_msh_t **model_mesh)
{
  sls_status_t st;
  if (!in->nmodels)
    return (*mesh = sls_cli_ok_mesh(*r, 1)) ? SLS_OK : SLS_ERR_NO_MEMORY;
  if ((st = sls_cli_inputs_mesh(in, *r, model_mesh)) != SLS_OK || (st = sls_msh_hexmesh(*model_mesh, mesh)) != SLS_OK)
    return st;
  sls_sweep_result_destroy(*r);
  *r = NULL;
  return SLS_OK;
}

int sls_cli_sweep_in_memory(sls_cli_inputs_t *in, sls_cli_engine_t *eng, const sls_cli_sweep_args_t *a)
{
  sls_sweep_options_t so = *a->so;
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t *mesh = NULL;
  sls_msh_t *model_mesh = NULL;
  sls_quality_summary_t qs;
  progress_state_t ps = {0, 0};
  size_t nfailed = 0, nproblems = 0, k, made = 0;
  int rc = SLS_CLI_EXIT_USAGE;
  sls_status_t st;

  ps.tty = isatty(STDERR_FILENO);
  so.proj = a->p->opt;
  so.progress = on_progress;
  so.progress_user = &ps;
  st = run_sweep(eng, a->p, in, &so, &r);
  if (st != SLS_OK) {
    sls_cli_error("sweep (%s backend): %s", sls_cli_engine_name(eng), sls_status_string(st));
    goto cleanup;
  }
  nfailed = report_failures(in, r) + in->nfailed;
  nproblems = r->nproblems;
  if (build_mesh(in, &r, &mesh, &model_mesh) != SLS_OK) {
    sls_cli_error("out of memory for the mesh");
    goto cleanup;
  }
  if ((st = sls_cli_mesh_quality(eng, a->p, mesh)) != SLS_OK) {
    sls_cli_error("quality: %s", sls_status_string(st));
    goto cleanup;
  }
  if (sls_quality_summarize(mesh->f_shape, mesh->shape, mesh->nhex, &qs) != SLS_OK) {
    sls_cli_error("quality summary failed");
    goto cleanup;
  }
  for (k = 0; k < in->nmodels; k++)
    made += in->models[k].model->nmade;
  sls_cli_print_summary(in->n + in->nfailed, nfailed, nproblems, in->nmodels ? 1 : 0, made, mesh->nnodes, mesh->nhex,
                        eng, a->p, &so);
  sls_quality_print(stdout, &qs);
  fflush(stdout);
  if (a->qjson && sls_quality_write_json_file(a->qjson, &qs, sls_cli_log, NULL) != SLS_OK)
    goto cleanup;
  if (a->out && write_mesh(a->out, mesh, model_mesh) != SLS_OK)
    goto cleanup;
  rc = nfailed ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;
cleanup:
  sls_sweep_result_destroy(r);
  sls_hexmesh_destroy(mesh);
  sls_msh_destroy(model_mesh);
  return rc;
}

/* Inputs that stream: volume files only (a gmsh model is one unit: its
 * volumes depend on each other through made caps and shared faces). */
static int streamable(char **files, size_t nfiles, const char *gen)
{
  size_t f;
  if (gen || nfiles == 0)
    return 0;
  for (f = 0; f < nfiles; f++)
    if (!strcmp(files[f], "-") || sls_msh_file_is_msh(files[f]))
      return 0;
  return 1;
}

/* A run with models or built-in volumes, in memory (on rank 0 alone under MPI). */
static int sweep_whole(const sls_cli_sweep_args_t *a, const char *gen, const sls_cli_par_t *par)
{
  sls_cli_engine_t eng;
  sls_cli_inputs_t in;
  int rc = SLS_CLI_EXIT_USAGE, have_eng = 0;
  memset(&eng, 0, sizeof eng);
  memset(&in, 0, sizeof in);
  if (par->rank == 0) {
    if (par->size > 1)
      sls_cli_warning("gmsh models and built-in volumes are swept as one unit: by rank 0 alone, written as "
                      "without MPI");
    else if (a->budget_given)
      sls_cli_warning("--memory: a run with gmsh models or built-in volumes is swept whole, in memory");
    if (sls_cli_inputs_read(&in, a->files, a->nfiles, gen))
      goto done;
    if (sls_cli_engine_open(&eng, a->p))
      goto done;
    have_eng = 1;
    if (sls_cli_inputs_prepare(&in, &eng, a->p))
      goto done;
    rc = sls_cli_sweep_in_memory(&in, &eng, a);
  }
done:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_cli_inputs_free(&in);
  sls_cli_par_bcast(par, &rc, sizeof rc);
  return rc;
}

static int check_output(const char *out, const sls_cli_par_t *par)
{
  char ext[16];
  if (!out)
    return 0;
  sls_path_ext(out, ext, sizeof ext);
  if (strcmp(ext, ".vtk") && strcmp(ext, ".vtu") && strcmp(ext, ".msh") && strcmp(ext, ".pvtu")) {
    if (par->rank == 0)
      sls_cli_error("-o %s: the extension must be .vtk, .vtu, .msh or .pvtu", out);
    return -1;
  }
  if (par->size > 1 && (!strcmp(ext, ".vtk") || !strcmp(ext, ".vtu"))) {
    if (par->rank == 0)
      sls_cli_error("-o %s: with %d ranks the mesh is written in pieces: use .pvtu (a .vtu piece per rank and "
                    "its index) or .msh (gmsh's partitioned files)",
                    out, par->size);
    return -1;
  }
  return 0;
}

/* What `sweep` was asked for, besides a's fields. */
typedef struct sweep_opts {
  sls_cli_proj_t p;
  sls_sweep_options_t so;
  const char *gen, *memory;
} sweep_opts_t;

/* An option with a value into *dst (sls_cli_opt's return). */
static int string_opt(int argc, char **argv, int *i, const char *name, const char *short_name, const char **dst)
{
  const char *val;
  int m = sls_cli_opt(argc, argv, i, name, short_name, &val);
  if (m > 0)
    *dst = val;
  return m;
}

/* Returns -1 (usage error, printed), 0 to go on, 1 for --help (printed on rank 0). */
static int parse_args(int argc, char **argv, const sls_cli_par_t *par, sls_cli_sweep_args_t *a, sweep_opts_t *o)
{
  int i, m;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      if (par->rank == 0)
        usage(stdout);
      return 1;
    }
    if ((m = sls_cli_proj_option(argc, argv, &i, ~0u, &o->p)) != 0 ||
        (m = sls_cli_sweep_option(argc, argv, &i, &o->so)) != 0) {
      if (m < 0)
        return -1;
      continue;
    }
    if ((m = string_opt(argc, argv, &i, "--output", "-o", &a->out)) != 0 ||
        (m = string_opt(argc, argv, &i, "--quality-json", NULL, &a->qjson)) != 0 ||
        (m = string_opt(argc, argv, &i, "--gen", NULL, &o->gen)) != 0 ||
        (m = string_opt(argc, argv, &i, "--memory", NULL, &o->memory)) != 0) {
      if (m < 0)
        return -1;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("sweep: unknown option '%s' (see 'sweepls sweep --help')", argv[i]);
      return -1;
    }
    a->files[a->nfiles++] = argv[i];
  }
  if (o->p.opt.functional == SLS_FUNCTIONAL_H_USER) {
    sls_cli_error("sweep: --functional H-user needs per-layer uX, uY; use H, F or G");
    return -1;
  }
  if (o->memory) {
    if (sls_cli_parse_size(o->memory, &a->budget) || a->budget == 0) {
      sls_cli_error("--memory: expected a size such as 512M or 2G, got '%s'", o->memory);
      return -1;
    }
    a->budget_given = 1;
  } else
    a->budget = sls_cli_default_budget(par);
  return check_output(a->out, par);
}

int sls_cli_sweep(int argc, char **argv)
{
  sweep_opts_t o;
  sls_cli_sweep_args_t a;
  sls_cli_par_t par;
  int m, rc = SLS_CLI_EXIT_USAGE;

  sls_cli_par_init(&par, &argc, &argv);
  memset(&a, 0, sizeof a);
  memset(&o, 0, sizeof o);
  sls_cli_proj_init(&o.p);
  sls_sweep_options_init(&o.so);
  a.p = &o.p;
  a.so = &o.so;
  if (!(a.files = calloc((size_t)argc + 1, sizeof *a.files)))
    goto cleanup;
  if ((m = parse_args(argc, argv, &par, &a, &o)) != 0) {
    rc = m > 0 ? SLS_CLI_EXIT_OK : SLS_CLI_EXIT_USAGE;
    goto cleanup;
  }
  if (streamable(a.files, a.nfiles, o.gen))
    rc = sls_cli_sweep_stream(&a, &par);
  else
    rc = sweep_whole(&a, o.gen, &par);
cleanup:
  free(a.files);
  sls_cli_par_finalize(&par);
  return rc;
}
