/* sweepls devices: list the OpenCL platforms and devices. */
#include "cli.h"

#include <sweepls/opencl.h>

#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls devices\n"
          "\n"
          "Lists every OpenCL device of every platform with the index that --device\n"
          "takes, its platform, name, double-precision support (cl_khr_fp64) and global\n"
          "memory.  Exit code 1 when there is no OpenCL platform or device.\n");
}

int sls_cli_devices(int argc, char **argv)
{
  sls_device_info_t *d = NULL;
  size_t n = 0, cap = 64, k;
  sls_status_t st;
  int rc = SLS_CLI_EXIT_USAGE, i;

  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return SLS_CLI_EXIT_OK;
    }
    sls_cli_error("devices: unexpected argument '%s' (see 'sweepls devices --help')", argv[i]);
    return SLS_CLI_EXIT_USAGE;
  }
  d = calloc(cap, sizeof *d);
  if (!d) {
    sls_cli_error("out of memory");
    goto cleanup;
  }
  st = sls_opencl_list_devices(d, cap, &n);
  if (st == SLS_ERR_NO_PLATFORM || (st == SLS_OK && n == 0)) {
    fprintf(stderr, "sweepls: no OpenCL platform or device found\n");
    rc = SLS_CLI_EXIT_FAILED;
    goto cleanup;
  }
  if (st != SLS_OK) {
    sls_cli_error("listing OpenCL devices failed: %s", sls_status_string(st));
    goto cleanup;
  }
  printf("%-5s %-4s %-4s %12s  %-32s %s\n", "index", "type", "fp64", "global_mem", "platform", "device");
  for (k = 0; k < n && k < cap; k++)
    printf("%-5d %-4s %-4s %8.2f GiB  %-32.32s %s\n", d[k].index, d[k].is_gpu ? "gpu" : "cpu",
           d[k].has_fp64 ? "yes" : "no", (double)d[k].global_mem_bytes / (1024.0 * 1024.0 * 1024.0), d[k].platform_name,
           d[k].device_name);
  if (n > cap)
    printf("(%zu more devices not shown)\n", n - cap);
  rc = SLS_CLI_EXIT_OK;
cleanup:
  free(d);
  return rc;
}
