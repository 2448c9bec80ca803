/* sweepls sample: print the built-in sample batch. */
#include "cli.h"

#include <string.h>

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls sample\n"
          "\n"
          "Prints the built-in sample batch (what 'sweepls project' reads when no BATCH\n"
          "is given) in the text batch format, as a starting point for your own.\n");
}

int sls_cli_sample(int argc, char **argv)
{
  int i;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return SLS_CLI_EXIT_OK;
    }
    sls_cli_error("sample: unexpected argument '%s'", argv[i]);
    return SLS_CLI_EXIT_USAGE;
  }
  fputs(sls_cli_sample_batch, stdout);
  if (fflush(stdout) != 0 || ferror(stdout)) {
    sls_cli_error("writing the output failed");
    return SLS_CLI_EXIT_USAGE;
  }
  return SLS_CLI_EXIT_OK;
}
