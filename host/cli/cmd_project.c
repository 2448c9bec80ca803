/* sweepls project: read a batch, project it, write JSON Lines. */
#include "cli.h"

#include <sweepls/jsonl.h>

#include "sls_io.h"

#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls project [--functional H|F|G|H-user] [--tau X]\n"
          "                       [--backend auto|opencl|reference] [--precision double|float]\n"
          "                       [--device I] [-o OUT] [BATCH]\n"
          "\n"
          "Projects every problem of the text batch BATCH ('-' = stdin; left out = the\n"
          "built-in sample, see 'sweepls sample') and writes one JSON object per problem\n"
          "per line, in input order, to stdout or OUT (written to a temporary name in the\n"
          "same folder and renamed when complete).\n"
          "\n"
          "  --functional  H (default: automatic parameters, Table 1), F (classical fit),\n"
          "                G (Knupp's shifted fit), H-user (uX, uY from each problem's\n"
          "                'user ux uy uz vx vy vz' line)\n"
          "  --tau X       rank threshold (default 1e-6; at least 1e-3 in float)\n"
          "  --backend     auto (default: OpenCL when a device builds the kernels, else\n"
          "                the reference with a warning), opencl, reference\n"
          "  --precision   double (default) or float (OpenCL only; the reference is double)\n"
          "  --device I    OpenCL device index from 'sweepls devices'\n"
          "  -o OUT        output file\n"
          "\n"
          "exit codes: 0 every problem ok; 1 some problems non-ok (their lines are still\n"
          "written); 2 usage, input or set-up error (nothing is written under OUT).\n");
}

int sls_cli_project(int argc, char **argv)
{
  sls_cli_proj_t p;
  sls_cli_engine_t eng;
  sls_batch_t *b = NULL;
  sls_batch_view_t v;
  sls_result_t *res = NULL;
  double *mapped = NULL;
  const char *out = NULL, *path = NULL, *val;
  sls_atomic_file_t af;
  FILE *f = NULL;
  int i, m, rc = SLS_CLI_EXIT_USAGE, have_af = 0, have_eng = 0, have_path = 0;
  size_t ninner;
  sls_status_t st;

  memset(&eng, 0, sizeof eng);
  sls_cli_proj_init(&p);
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      rc = SLS_CLI_EXIT_OK;
      goto cleanup;
    }
    m = sls_cli_proj_option(argc, argv, &i, ~0u, &p);
    if (m < 0)
      goto cleanup;
    if (m > 0)
      continue;
    if ((m = sls_cli_opt(argc, argv, &i, "--output", "-o", &val)) != 0) {
      if (m < 0)
        goto cleanup;
      out = val;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("project: unknown option '%s' (see 'sweepls project --help')", argv[i]);
      goto cleanup;
    }
    if (have_path) {
      sls_cli_error("project: one BATCH only, got '%s' and '%s'", path, argv[i]);
      goto cleanup;
    }
    path = argv[i];
    have_path = 1;
  }
  if (out && !*out) {
    sls_cli_error("project: -o needs a file name");
    goto cleanup;
  }

  if (sls_cli_load_batch(path, &p, &b))
    goto cleanup;
  v = sls_batch_view(b);
  ninner = sls_batch_view_ninner(&v);
  res = calloc(v.nproblems ? v.nproblems : 1, sizeof *res);
  mapped = malloc((ninner ? 3 * ninner : 1) * sizeof *mapped);
  if (!res || !mapped) {
    sls_cli_error("out of memory for %zu problems", v.nproblems);
    goto cleanup;
  }
  if (p.opt.precision == SLS_PRECISION_FLOAT && p.backend == SLS_CLI_BACKEND_REFERENCE)
    sls_cli_warning("the reference backend computes in double; --precision float only raises tau "
                    "to at least %g",
                    SLS_FLOAT_TAU_FLOOR);
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  st = sls_cli_engine_project(&eng, &p, &v, res, mapped);
  if (st != SLS_OK) {
    sls_cli_error("%s backend: %s", sls_cli_engine_name(&eng), sls_status_string(st));
    goto cleanup;
  }

  if (out && strcmp(out, "-") != 0) {
    if (sls_atomic_open(&af, out, sls_cli_log, NULL) != SLS_OK)
      goto cleanup;
    have_af = 1;
    f = af.f;
  } else {
    f = stdout;
  }
  st = sls_jsonl_write_batch(f, b, res, mapped);
  if (have_af) {
    have_af = 0;
    if (sls_atomic_close(&af, st == SLS_OK, sls_cli_log, NULL) != SLS_OK || st != SLS_OK) {
      if (st != SLS_OK)
        sls_cli_error("%s: write failed", out);
      goto cleanup;
    }
  } else if (st != SLS_OK || fflush(stdout) != 0 || ferror(stdout)) {
    sls_cli_error("writing the output failed");
    goto cleanup;
  }
  rc = sls_results_count_failed(res, v.nproblems) ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;

cleanup:
  if (have_af)
    sls_atomic_close(&af, 0, sls_cli_log, NULL);
  if (have_eng)
    sls_cli_engine_close(&eng);
  free(res);
  free(mapped);
  sls_batch_destroy(b);
  return rc;
}
