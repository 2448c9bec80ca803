/* sweepls quality: the quality summary of a hex mesh in .vtk or .msh,
 * whoever wrote it. */
#include "cli.h"

#include <sweepls/mesh_io.h>
#include <sweepls/quality.h>

#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls quality [--json FILE] MESH\n"
          "\n"
          "Reads a hexahedral mesh (.vtk legacy ASCII, or .msh gmsh 4.1/2.2 ASCII; other\n"
          "cell types are skipped) and prints the element count, the inverted count\n"
          "(f_shape = 0), min/max/mean/std of Knupp's f_shape, min/max/mean of Verdict's\n"
          "shape and a 20-bin histogram of f_shape over [0, 1].\n"
          "\n"
          "  --json FILE  also write the summary as JSON\n"
          "\n"
          "exit codes: 0 ok; 2 usage or input error.\n");
}

int sls_cli_quality(int argc, char **argv)
{
  sls_hexmesh_t *m = NULL;
  sls_quality_summary_t qs;
  const char *path = NULL, *json = NULL, *val;
  double *f = NULL, *s = NULL;
  int i, k, rc = SLS_CLI_EXIT_USAGE;

  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return SLS_CLI_EXIT_OK;
    }
    if ((k = sls_cli_opt(argc, argv, &i, "--json", NULL, &val)) != 0) {
      if (k < 0)
        goto cleanup;
      json = val;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("quality: unknown option '%s' (see 'sweepls quality --help')", argv[i]);
      goto cleanup;
    }
    if (path) {
      sls_cli_error("quality: one MESH only, got '%s' and '%s'", path, argv[i]);
      goto cleanup;
    }
    path = argv[i];
  }
  if (!path) {
    sls_cli_error("quality: which mesh? (see 'sweepls quality --help')");
    goto cleanup;
  }
  if (sls_hexmesh_read(path, sls_cli_log, NULL, &m) != SLS_OK)
    goto cleanup; /* the reader named the file and line */
  f = malloc((m->nhex ? m->nhex : 1) * sizeof *f);
  s = malloc((m->nhex ? m->nhex : 1) * sizeof *s);
  if (!f || !s) {
    sls_cli_error("out of memory for %zu hexes", m->nhex);
    goto cleanup;
  }
  if (sls_hex_quality_reference(m->nodes, m->nnodes, m->hex, m->nhex, f, s) != SLS_OK ||
      sls_quality_summarize(f, s, m->nhex, &qs) != SLS_OK) {
    sls_cli_error("%s: quality failed", path);
    goto cleanup;
  }
  printf("sweepls quality: %s: %zu nodes, %zu hexes\n", path, m->nnodes, m->nhex);
  sls_quality_print(stdout, &qs);
  if (json && sls_quality_write_json_file(json, &qs, sls_cli_log, NULL) != SLS_OK)
    goto cleanup;
  rc = SLS_CLI_EXIT_OK;
cleanup:
  free(f);
  free(s);
  sls_hexmesh_destroy(m);
  return rc;
}
