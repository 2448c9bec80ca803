/* sweepls convert: the volumes a gmsh model sweeps, as sweepls-volume 1
 * (the source cap, the target cap matched or made, the layers' boundary
 * nodes), so that a model can be swept, checked or shared as a volume file. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls convert [--tau X] [--backend auto|opencl|reference] [--precision double|float]\n"
          "                       [--device I] -o OUT MODEL.msh ...\n"
          "\n"
          "Writes the volumes of gmsh models (see 'sweepls sweep --help') in the\n"
          "sweepls-volume format: per volume its source cap, its target cap (matched, or\n"
          "made with the projection and the backend asked for) and its layers' boundary\n"
          "nodes.  Sweeping OUT gives the nodes that sweeping the models gives.\n"
          "\n"
          "exit codes: 0 every volume written; 1 some volumes could not be prepared (named\n"
          "on stderr; the others are written); 2 usage or input error (nothing written).\n");
}

int sls_cli_convert(int argc, char **argv)
{
  sls_cli_proj_t p;
  sls_cli_engine_t eng;
  sls_cli_inputs_t in;
  const char *out = NULL, *val;
  char **files = NULL;
  size_t nfiles = 0, k;
  int i, m, rc = SLS_CLI_EXIT_USAGE, have_eng = 0;

  memset(&eng, 0, sizeof eng);
  memset(&in, 0, sizeof in);
  sls_cli_proj_init(&p);
  files = calloc((size_t)argc + 1, sizeof *files);
  if (!files)
    goto cleanup;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      rc = SLS_CLI_EXIT_OK;
      goto cleanup;
    }
    if ((m = sls_cli_proj_option(argc, argv, &i,
                                 SLS_CLI_OPT_TAU | SLS_CLI_OPT_BACKEND | SLS_CLI_OPT_PRECISION | SLS_CLI_OPT_DEVICE,
                                 &p)) != 0) {
      if (m < 0)
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--output", "-o", &val)) != 0) {
      if (m < 0)
        goto cleanup;
      out = val;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("convert: unknown option '%s' (see 'sweepls convert --help')", argv[i]);
      goto cleanup;
    }
    if (!sls_msh_file_is_msh(argv[i])) {
      sls_cli_error("convert: %s is not a gmsh model (its first line is not $MeshFormat)", argv[i]);
      goto cleanup;
    }
    files[nfiles++] = argv[i];
  }
  if (!out || !nfiles) {
    sls_cli_error("convert: %s (see 'sweepls convert --help')", out ? "no MODEL.msh given" : "-o OUT is required");
    goto cleanup;
  }
  if (sls_cli_inputs_read(&in, files, nfiles, NULL) < 0)
    goto cleanup;
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  if (sls_cli_inputs_prepare(&in, &eng, &p))
    goto cleanup;
  for (k = 0; k < in.n; k++)
    if (in.model[k] < 0) /* a volume file's volume: convert takes models only */
      goto cleanup;
  if (sls_volume_write_file(out, in.v, in.n, sls_cli_log, NULL) != SLS_OK)
    goto cleanup;
  rc = in.nfailed ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;
cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_cli_inputs_free(&in);
  free(files);
  return rc;
}
