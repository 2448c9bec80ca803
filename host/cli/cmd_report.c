/* sweepls report: the HTML quality report, made by the Python package
 * (python/sweepls/report.py).  This command only finds the interpreter,
 * the package and the shared library that belong to this sweepls binary
 * and replaces itself with `PYTHON -m sweepls report ARGS...`.
 *
 *   interpreter: $SWEEPLS_PYTHON, else SLS_CLI_PYTHON (CMake's SWEEPLS_PYTHON)
 *   package:     the build tree's python/ when this is the build tree's
 *                binary, else PREFIX/share/sweepls/python, PREFIX being the
 *                folder above this binary's (so a relocated install works);
 *                prepended to PYTHONPATH
 *   library:     $SWEEPLS_LIBRARY when set, else the shared library built
 *                or installed with this binary (PREFIX/lib/...) */
#define _XOPEN_SOURCE 700 /* realpath, setenv, readlink */
#include "cli.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef SLS_CLI_PYTHON
#define SLS_CLI_PYTHON "python3"
#endif

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls report MESH [-o OUT.html] [--compare OTHER ...] [--labels A,B,...]\n"
          "                      [--title T] [--backend reference|opencl|auto]\n"
          "\n"
          "Writes one self-contained HTML file (images embedded) about a .vtk, .vtu or .msh hex\n"
          "mesh: its boundary coloured by f_shape, a cut through the worst hex with the\n"
          "inverted and worst hexes marked, the f_shape histogram, min and mean f_shape per\n"
          "layer when the mesh came from a sweep, the summary table and the worst hexes.\n"
          "--compare adds other meshes of the same volume (H, F, G, or another mesher's),\n"
          "drawn on the same axes.  Runs the Python package: '%s -m sweepls report'\n"
          "(set SWEEPLS_PYTHON to use another interpreter; it needs numpy, meshio, matplotlib).\n"
          "\n"
          "  -o OUT        the HTML file (default: MESH with -report.html); written under a\n"
          "                temporary name and renamed\n"
          "  --compare     other meshes (may be given several times)\n"
          "  --labels      names of MESH and the OTHERs, comma-separated (default: file names)\n"
          "  --backend     where the qualities are computed (default: reference)\n"
          "\n"
          "exit codes: 0 written; 2 usage or input error (nothing written).\n",
          SLS_CLI_PYTHON);
}

/* The folder of this binary (exe) and 1 when it is the build tree's. */
static int exe_dir(char *exe, size_t cap)
{
  char dir[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", exe, cap - 1);
  char *slash;
  if (n <= 0)
    return -1;
  exe[n] = '\0';
  slash = strrchr(exe, '/');
  if (!slash)
    return -1;
  *slash = '\0';
#ifdef SLS_CLI_BUILD_DIR
  if (realpath(SLS_CLI_BUILD_DIR, dir) && strcmp(exe, dir) == 0)
    return 1;
#else
  (void)dir;
#endif
  return 0;
}

/* PREFIX/rel for the binary in PREFIX/bin (dir), into out. */
static const char *under_prefix(const char *dir, const char *rel, char *out, size_t cap)
{
  const char *slash = strrchr(dir, '/');
  size_t n = slash ? (size_t)(slash - dir) : 0;
  snprintf(out, cap, "%.*s/%s", (int)n, dir, rel);
  return out;
}

static int prepend_env(const char *name, const char *dir)
{
  const char *old = getenv(name);
  size_t n = strlen(dir) + (old ? strlen(old) + 1 : 0) + 1;
  char *v = malloc(n);
  int rc;
  if (!v)
    return -1;
  snprintf(v, n, "%s%s%s", dir, old && *old ? ":" : "", old && *old ? old : "");
  rc = setenv(name, v, 1);
  free(v);
  return rc;
}

int sls_cli_report(int argc, char **argv)
{
  const char *python = getenv("SWEEPLS_PYTHON");
  const char *pkg = NULL, *libpath = NULL;
  char **args, dir[PATH_MAX], pkgbuf[PATH_MAX + 64], libbuf[PATH_MAX + 64];
  int i, build = exe_dir(dir, sizeof dir);

  for (i = 1; i < argc; i++)
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return SLS_CLI_EXIT_OK;
    }
  if (!python || !*python)
    python = SLS_CLI_PYTHON;
#if defined(SLS_CLI_PY_BUILD_DIR) && defined(SLS_CLI_PY_INSTALL_REL)
  if (build >= 0)
    pkg = build ? SLS_CLI_PY_BUILD_DIR : under_prefix(dir, SLS_CLI_PY_INSTALL_REL, pkgbuf, sizeof pkgbuf);
#endif
#if defined(SLS_CLI_LIB_BUILD) && defined(SLS_CLI_LIB_INSTALL_REL)
  if (build >= 0)
    libpath = build ? SLS_CLI_LIB_BUILD : under_prefix(dir, SLS_CLI_LIB_INSTALL_REL, libbuf, sizeof libbuf);
#endif
  if (pkg && access(pkg, R_OK) == 0 && prepend_env("PYTHONPATH", pkg) != 0) {
    sls_cli_error("report: out of memory");
    return SLS_CLI_EXIT_USAGE;
  }
  if (libpath && !getenv("SWEEPLS_LIBRARY") && access(libpath, R_OK) == 0)
    setenv("SWEEPLS_LIBRARY", libpath, 1);
  args = calloc((size_t)argc + 4, sizeof *args);
  if (!args) {
    sls_cli_error("report: out of memory");
    return SLS_CLI_EXIT_USAGE;
  }
  args[0] = (char *)python;
  args[1] = "-m";
  args[2] = "sweepls";
  args[3] = "report";
  for (i = 1; i < argc; i++)
    args[3 + i] = argv[i];
  fflush(stdout);
  execvp(python, args);
  sls_cli_error("report: cannot run '%s' (%s); the report needs Python 3 with numpy, meshio and matplotlib "
                "(set SWEEPLS_PYTHON)",
                python, strerror(errno));
  free(args);
  return SLS_CLI_EXIT_USAGE;
}
