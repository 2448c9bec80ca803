/* sweepls gen: write a built-in volume set in the volume format. */
#include "cli.h"

#include <sweepls/gen.h>
#include <sweepls/volume.h>

#include <limits.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
  const char *const *n = sls_gen_names();
  fprintf(f,
          "usage: sweepls gen NAME [--layers L] [--res R] [--count K] [--seed S] [-o FILE]\n"
          "\n"
          "Writes built-in sweep volumes in the sweepls-volume format (README.md) to\n"
          "stdout or FILE (written under a temporary name and renamed when complete).\n"
          "\n"
          "  NAME        one of:");
  for (; *n; n++)
    fprintf(f, " %s", *n);
  fprintf(f,
          "\n"
          "              paper1, paper2: the paper's two examples; twist: a cap swept along an\n"
          "              arc with rotation, scaling and uneven layers; holes: a cap with two\n"
          "              holes; bulk: K varied volumes in one file, for throughput\n"
          "  --layers L  element layers (default: per volume)\n"
          "  --res R     cells across the cap (default: per volume)\n"
          "  --count K   bulk only: number of volumes (default 10)\n"
          "  --seed S    bulk only: variation of the amplitudes\n"
          "  -o FILE     output file\n");
}

static int parse_int(const char *opt, const char *val, int lo, int *out)
{
  char *end;
  long x = strtol(val, &end, 10);
  if (end == val || *end || x < lo || x > INT_MAX) {
    sls_cli_error("%s: expected an integer >= %d, got '%s'", opt, lo, val);
    return -1;
  }
  *out = (int)x;
  return 0;
}

int sls_cli_gen(int argc, char **argv)
{
  sls_gen_params_t gp;
  sls_volume_t **vols = NULL;
  size_t count = 0, k;
  const char *name = NULL, *out = NULL, *val;
  int i, m, rc = SLS_CLI_EXIT_USAGE, seed = 0;
  sls_status_t st;

  sls_gen_params_init(&gp);
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return SLS_CLI_EXIT_OK;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--layers", NULL, &val)) != 0) {
      if (m < 0 || parse_int("--layers", val, 1, &gp.layers))
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--res", NULL, &val)) != 0) {
      if (m < 0 || parse_int("--res", val, 2, &gp.res))
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--count", NULL, &val)) != 0) {
      if (m < 0 || parse_int("--count", val, 1, &gp.count))
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--seed", NULL, &val)) != 0) {
      if (m < 0 || parse_int("--seed", val, 0, &seed))
        goto cleanup;
      gp.seed = (unsigned)seed;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--output", "-o", &val)) != 0) {
      if (m < 0)
        goto cleanup;
      out = val;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("gen: unknown option '%s' (see 'sweepls gen --help')", argv[i]);
      goto cleanup;
    }
    if (name) {
      sls_cli_error("gen: one NAME only, got '%s' and '%s'", name, argv[i]);
      goto cleanup;
    }
    name = argv[i];
  }
  if (!name) {
    sls_cli_error("gen: which volume? (see 'sweepls gen --help')");
    goto cleanup;
  }
  st = sls_gen(name, &gp, sls_cli_log, NULL, &vols, &count);
  if (st != SLS_OK) {
    sls_cli_error("gen %s: %s", name, sls_status_string(st));
    goto cleanup;
  }
  if (out && strcmp(out, "-") != 0) {
    st = sls_volume_write_file(out, vols, count, sls_cli_log, NULL);
  } else {
    for (k = 0, st = SLS_OK; k < count && st == SLS_OK; k++)
      st = sls_volume_write(stdout, vols[k]);
    if (fflush(stdout) != 0 || ferror(stdout))
      st = SLS_ERR_IO;
  }
  if (st != SLS_OK) {
    sls_cli_error("gen %s: writing failed: %s", name, sls_status_string(st));
    goto cleanup;
  }
  rc = SLS_CLI_EXIT_OK;
cleanup:
  sls_volume_list_destroy(vols, count);
  return rc;
}
