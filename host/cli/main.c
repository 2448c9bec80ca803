/* sweepls CLI entry point: dispatches to one subcommand per cmd_*.c file. */
#include "cli.h"

#include <string.h>

typedef struct sls_cli_command {
  const char *name;
  int (*run)(int argc, char **argv);
  const char *summary;
} sls_cli_command_t;

/* One line per subcommand. */
static const sls_cli_command_t commands[] = {
    {"project", sls_cli_project, "project a batch of layers (JSON Lines out)"},
    {"sweep", sls_cli_sweep, "sweep volumes and gmsh models into a hexahedral mesh, with quality"},
    {"convert", sls_cli_convert, "write the volumes of gmsh models as sweepls-volume files"},
    {"check", sls_cli_check, "compare the OpenCL and reference backends on a batch or volume"},
    {"quality", sls_cli_quality, "quality summary of a .vtk or .msh hex mesh"},
    {"report", sls_cli_report, "HTML quality report of hex meshes, with pictures (Python)"},
    {"gen", sls_cli_gen, "write built-in volumes (paper1, paper2, twist, holes, bulk)"},
    {"devices", sls_cli_devices, "list the OpenCL platforms and devices"},
    {"sample", sls_cli_sample, "print the built-in sample batch"},
};

static void usage(FILE *f)
{
  size_t i;
  fprintf(f,
          "usage: sweepls COMMAND [OPTIONS] [ARGS]\n"
          "       sweepls --help | --version\n"
          "\n"
          "Batched least-squares affine projection for sweep meshing (Roca & Sarrate 2006).\n"
          "\n"
          "commands:\n");
  for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
    fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
  fprintf(f,
          "\n"
          "'sweepls COMMAND --help' describes a command.\n"
          "exit codes: 0 ok; 1 some problems have a non-ok status; 2 usage or input error.\n");
}

int main(int argc, char **argv)
{
  size_t i;
  if (argc < 2) {
    usage(stderr);
    return SLS_CLI_EXIT_USAGE;
  }
  if (sls_cli_is_help(argv[1]) || !strcmp(argv[1], "help")) {
    usage(stdout);
    return SLS_CLI_EXIT_OK;
  }
  if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
    printf("sweepls %s\n", sls_version());
    return SLS_CLI_EXIT_OK;
  }
  for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (!strcmp(argv[1], commands[i].name))
      return commands[i].run(argc - 1, argv + 1);
  sls_cli_error("unknown command '%s' (see 'sweepls --help')", argv[1]);
  return SLS_CLI_EXIT_USAGE;
}
