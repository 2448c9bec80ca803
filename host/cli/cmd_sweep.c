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
          "                     [--precision double|float] [--device I]\n"
          "                     [-o MESH] [--quality-json FILE] [--gen NAME] [VOLUME|MODEL.msh ...]\n"
          "\n"
          "Sweeps every volume of every input in one run: all layer fits in one batch, all\n"
          "inner nodes in one pass.  An input is a sweepls-volume file or a gmsh model (a\n"
          "boundary mesh, MSH 4.1 ASCII or binary or 2.2: every 3-D entity is swept from its\n"
          "surfaces in the physical group \"source\" (or \"source:NAME\") to those in\n"
          "\"target\" (or \"target:NAME\") along its other, structured-quad surfaces; a\n"
          "target that is not meshed like the source is made).  With no input and no --gen:\n"
          "the built-in paper2 volume.  Prints the element count, the inverted count and the\n"
          "f_shape statistics with a 20-bin histogram.\n"
          "\n"
          "  --mode        caps (default: weighted projection from both caps) or advancing\n"
          "  --correction  on (default: inverse squared distance boundary correction) or off\n"
          "  --functional  H (default), F or G; --tau, --backend, --precision, --device as\n"
          "                for 'sweepls project'\n"
          "  -o MESH       write the mesh: .vtk (legacy 4.2), .vtu or .msh (gmsh 4.1), with\n"
          "                f_shape and shape (and, with models, volume) as cell data in the\n"
          "                VTK formats; .msh: the mesh alone, with models the whole model\n"
          "                (input nodes and tags kept, surface quads, physical groups)\n"
          "  --quality-json FILE  write the quality summary as JSON\n"
          "  --gen NAME    sweep a built-in volume set (see 'sweepls gen --help')\n"
          "\n"
          "exit codes: 0 every volume swept; 1 some volumes failed (named on stderr; the\n"
          "others are written); 2 usage, input or set-up error (nothing written).\n");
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
  sls_hexmesh_t wm = *mesh;
  char ext[16];
  sls_path_ext(out, ext, sizeof ext);
  if (!strcmp(ext, ".msh")) {
    if (model_mesh)
      return sls_msh_write_file(out, model_mesh, sls_cli_log, NULL);
    wm.f_shape = wm.shape = NULL;
  }
  return sls_hexmesh_write(out, &wm, sls_cli_log, NULL);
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

static void print_summary(const sls_cli_inputs_t *in, size_t nfailed, size_t nproblems,
                          const sls_hexmesh_t *mesh, const sls_cli_engine_t *eng, const sls_cli_proj_t *p,
                          const sls_sweep_options_t *so)
{
  size_t k, made = 0;
  for (k = 0; k < in->nmodels; k++)
    made += in->models[k].model->nmade;
  printf("sweepls sweep: %zu volume(s), %zu failed; %zu layer fits", in->n + in->nfailed, nfailed, nproblems);
  if (in->nmodels)
    printf("; %zu target cap(s) made", made);
  printf("; %zu nodes, %zu hexes; backend %s%s, functional %s, mode %s, correction %s\n", mesh->nnodes, mesh->nhex,
         sls_cli_engine_name(eng),
         eng->cl ? (p->opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng->cl) ? " (float)" : " (double)")
                 : "",
         p->opt.functional == SLS_FUNCTIONAL_F ? "F" : p->opt.functional == SLS_FUNCTIONAL_G ? "G" : "H",
         so->mode == SLS_SWEEP_ADVANCING ? "advancing" : "caps", so->correction ? "on" : "off");
}

/* What `sweep` was asked for. */
typedef struct sweep_args {
  sls_cli_proj_t p;
  sls_sweep_options_t so;
  const char *out, *qjson, *gen;
  char **files;
  size_t nfiles;
} sweep_args_t;

/* An option with a value into *dst (sls_cli_opt's return). */
static int string_opt(int argc, char **argv, int *i, const char *name, const char *short_name, const char **dst)
{
  const char *val;
  int m = sls_cli_opt(argc, argv, i, name, short_name, &val);
  if (m > 0)
    *dst = val;
  return m;
}

/* Returns -1 (usage error, printed), 0 to go on, 1 for --help (printed). */
static int parse_args(int argc, char **argv, sweep_args_t *a)
{
  int i, m;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return 1;
    }
    if ((m = sls_cli_proj_option(argc, argv, &i, ~0u, &a->p)) != 0 ||
        (m = sls_cli_sweep_option(argc, argv, &i, &a->so)) != 0) {
      if (m < 0)
        return -1;
      continue;
    }
    if ((m = string_opt(argc, argv, &i, "--output", "-o", &a->out)) != 0 ||
        (m = string_opt(argc, argv, &i, "--quality-json", NULL, &a->qjson)) != 0 ||
        (m = string_opt(argc, argv, &i, "--gen", NULL, &a->gen)) != 0) {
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
  if (a->p.opt.functional == SLS_FUNCTIONAL_H_USER) {
    sls_cli_error("sweep: --functional H-user needs per-layer uX, uY; use H, F or G");
    return -1;
  }
  if (a->out) {
    char ext[16];
    sls_path_ext(a->out, ext, sizeof ext);
    if (strcmp(ext, ".vtk") && strcmp(ext, ".vtu") && strcmp(ext, ".msh")) {
      sls_cli_error("-o %s: the extension must be .vtk, .vtu or .msh", a->out);
      return -1;
    }
  }
  return 0;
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

int sls_cli_sweep(int argc, char **argv)
{
  sweep_args_t a;
  sls_cli_engine_t eng;
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t *mesh = NULL;
  sls_msh_t *model_mesh = NULL;
  sls_quality_summary_t qs;
  sls_cli_inputs_t in;
  progress_state_t ps = {0, 0};
  size_t nfailed = 0, nproblems = 0;
  int rc = SLS_CLI_EXIT_USAGE, have_eng = 0, m;
  sls_status_t st;

  memset(&a, 0, sizeof a);
  memset(&eng, 0, sizeof eng);
  memset(&in, 0, sizeof in);
  sls_cli_proj_init(&a.p);
  sls_sweep_options_init(&a.so);
  if (!(a.files = calloc((size_t)argc + 1, sizeof *a.files)))
    goto cleanup;
  if ((m = parse_args(argc, argv, &a)) != 0) {
    rc = m > 0 ? SLS_CLI_EXIT_OK : SLS_CLI_EXIT_USAGE;
    goto cleanup;
  }
  if (sls_cli_inputs_read(&in, a.files, a.nfiles, a.gen) || sls_cli_engine_open(&eng, &a.p))
    goto cleanup;
  have_eng = 1;
  if (sls_cli_inputs_prepare(&in, &eng, &a.p))
    goto cleanup;
  ps.tty = isatty(STDERR_FILENO);
  a.so.proj = a.p.opt;
  a.so.progress = on_progress;
  a.so.progress_user = &ps;
  if ((st = run_sweep(&eng, &a.p, &in, &a.so, &r)) != SLS_OK) {
    sls_cli_error("sweep (%s backend): %s", sls_cli_engine_name(&eng), sls_status_string(st));
    goto cleanup;
  }
  nfailed = report_failures(&in, r) + in.nfailed;
  nproblems = r->nproblems;
  if (build_mesh(&in, &r, &mesh, &model_mesh) != SLS_OK) {
    sls_cli_error("out of memory for the mesh");
    goto cleanup;
  }
  if ((st = sls_cli_mesh_quality(&eng, &a.p, mesh)) != SLS_OK) {
    sls_cli_error("quality: %s", sls_status_string(st));
    goto cleanup;
  }
  if (sls_quality_summarize(mesh->f_shape, mesh->shape, mesh->nhex, &qs) != SLS_OK) {
    sls_cli_error("quality summary failed");
    goto cleanup;
  }
  print_summary(&in, nfailed, nproblems, mesh, &eng, &a.p, &a.so);
  sls_quality_print(stdout, &qs);
  fflush(stdout);
  if (a.qjson && sls_quality_write_json_file(a.qjson, &qs, sls_cli_log, NULL) != SLS_OK)
    goto cleanup;
  if (a.out && write_mesh(a.out, mesh, model_mesh) != SLS_OK)
    goto cleanup;
  rc = nfailed ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;
cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_sweep_result_destroy(r);
  sls_hexmesh_destroy(mesh);
  sls_msh_destroy(model_mesh);
  sls_cli_inputs_free(&in);
  free(a.files);
  return rc;
}
