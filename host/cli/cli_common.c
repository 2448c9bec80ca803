/* sweepls CLI: messages, option parsing, input and backend selection. */
#include "cli.h"

#include <sweepls/opencl.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static int verbose(void)
{
  const char *v = getenv("SWEEPLS_VERBOSE");
  return v && *v && strcmp(v, "0") != 0;
}

/* While auto mode probes OpenCL, the library's messages are held back
 * (the last warning or error is kept) so that a fallback says one thing. */
#define HELD_MAX 4
static int held_back;
static int held_n;
static sls_log_level_t held_level[HELD_MAX];
static char held_msg[HELD_MAX][256];

void sls_cli_log(void *user, sls_log_level_t level, const char *msg)
{
  const char *what;
  (void)user;
  if (held_back && !verbose()) {
    if (level >= SLS_LOG_WARNING) {
      int k = held_n < HELD_MAX ? held_n++ : HELD_MAX - 1;
      held_level[k] = level;
      snprintf(held_msg[k], sizeof held_msg[k], "%s", msg);
    }
    return;
  }
  switch (level) {
  case SLS_LOG_ERROR: what = "error"; break;
  case SLS_LOG_WARNING: what = "warning"; break;
  case SLS_LOG_INFO: what = "info"; break;
  default: what = "debug"; break;
  }
  if (level < SLS_LOG_WARNING && !verbose())
    return;
  fprintf(stderr, "sweepls: %s: %s\n", what, msg);
}

static void vmsg(const char *what, const char *fmt, va_list ap)
{
  fprintf(stderr, "sweepls: %s: ", what);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
}

void sls_cli_error(const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vmsg("error", fmt, ap);
  va_end(ap);
}

void sls_cli_warning(const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vmsg("warning", fmt, ap);
  va_end(ap);
}

int sls_cli_is_help(const char *arg) { return !strcmp(arg, "--help") || !strcmp(arg, "-h"); }

int sls_cli_opt(int argc, char **argv, int *i, const char *name, const char *short_name, const char **value)
{
  const char *a = argv[*i];
  size_t n = strlen(name);
  if (!strcmp(a, name) || (short_name && !strcmp(a, short_name))) {
    if (*i + 1 >= argc) {
      sls_cli_error("option %s needs a value (see --help)", a);
      return -1;
    }
    *value = argv[++*i];
    return 1;
  }
  if (!strncmp(a, name, n) && a[n] == '=') {
    *value = a + n + 1;
    return 1;
  }
  return 0;
}

void sls_cli_proj_init(sls_cli_proj_t *p)
{
  sls_options_init(&p->opt);
  p->opt.log = sls_cli_log;
  p->opt.log_user = NULL;
  p->backend = SLS_CLI_BACKEND_AUTO;
  p->device = -1;
}

int sls_cli_proj_option(int argc, char **argv, int *i, unsigned allowed, sls_cli_proj_t *p)
{
  const char *v;
  char *end;
  int m;
  if ((allowed & SLS_CLI_OPT_FUNCTIONAL) && (m = sls_cli_opt(argc, argv, i, "--functional", NULL, &v)) != 0) {
    if (m < 0)
      return -1;
    if (!strcmp(v, "H"))
      p->opt.functional = SLS_FUNCTIONAL_H;
    else if (!strcmp(v, "F"))
      p->opt.functional = SLS_FUNCTIONAL_F;
    else if (!strcmp(v, "G"))
      p->opt.functional = SLS_FUNCTIONAL_G;
    else if (!strcmp(v, "H-user"))
      p->opt.functional = SLS_FUNCTIONAL_H_USER;
    else {
      sls_cli_error("--functional: expected H, F, G or H-user, got '%s'", v);
      return -1;
    }
    return 1;
  }
  if ((allowed & SLS_CLI_OPT_TAU) && (m = sls_cli_opt(argc, argv, i, "--tau", NULL, &v)) != 0) {
    if (m < 0)
      return -1;
    errno = 0;
    p->opt.tau = strtod(v, &end);
    if (end == v || *end || errno || !isfinite(p->opt.tau) || p->opt.tau < 0 || p->opt.tau >= 1) {
      sls_cli_error("--tau: expected a number in [0, 1), got '%s'", v);
      return -1;
    }
    return 1;
  }
  if ((allowed & SLS_CLI_OPT_BACKEND) && (m = sls_cli_opt(argc, argv, i, "--backend", NULL, &v)) != 0) {
    if (m < 0)
      return -1;
    if (!strcmp(v, "auto"))
      p->backend = SLS_CLI_BACKEND_AUTO;
    else if (!strcmp(v, "opencl"))
      p->backend = SLS_CLI_BACKEND_OPENCL;
    else if (!strcmp(v, "reference"))
      p->backend = SLS_CLI_BACKEND_REFERENCE;
    else {
      sls_cli_error("--backend: expected auto, opencl or reference, got '%s'", v);
      return -1;
    }
    return 1;
  }
  if ((allowed & SLS_CLI_OPT_PRECISION) && (m = sls_cli_opt(argc, argv, i, "--precision", NULL, &v)) != 0) {
    if (m < 0)
      return -1;
    if (!strcmp(v, "double"))
      p->opt.precision = SLS_PRECISION_DOUBLE;
    else if (!strcmp(v, "float"))
      p->opt.precision = SLS_PRECISION_FLOAT;
    else {
      sls_cli_error("--precision: expected double or float, got '%s'", v);
      return -1;
    }
    return 1;
  }
  if ((allowed & SLS_CLI_OPT_DEVICE) && (m = sls_cli_opt(argc, argv, i, "--device", NULL, &v)) != 0) {
    long d;
    if (m < 0)
      return -1;
    errno = 0;
    d = strtol(v, &end, 10);
    if (end == v || *end || errno || d < 0 || d > 1000000) {
      sls_cli_error("--device: expected a device index (see 'sweepls devices'), got '%s'", v);
      return -1;
    }
    p->device = (int)d;
    return 1;
  }
  return 0;
}

int sls_cli_load_batch(const char *path, const sls_cli_proj_t *p, sls_batch_t **out)
{
  char err[512];
  unsigned flags = p->opt.functional == SLS_FUNCTIONAL_H_USER ? SLS_BATCH_READ_REQUIRE_USER : 0;
  sls_status_t st;
  if (path)
    st = sls_batch_read_path(path, flags, out, err, sizeof err);
  else
    st = sls_batch_read_memory(sls_cli_sample_batch, strlen(sls_cli_sample_batch), SLS_CLI_SAMPLE_NAME, flags, out, err,
                               sizeof err);
  if (st != SLS_OK) {
    sls_cli_error("%s", err[0] ? err : sls_status_string(st));
    return 1;
  }
  return 0;
}

/* Opens device `device` (-1: the library's pick) and builds the kernels. */
static sls_status_t try_device(sls_cli_engine_t *e, const sls_cli_proj_t *p, int device, char *why, size_t whylen)
{
  sls_status_t st = sls_opencl_new_auto(device, sls_cli_log, NULL, &e->cl);
  if (st != SLS_OK) {
    e->cl = NULL;
    snprintf(why, whylen, "%s", st == SLS_ERR_NO_PLATFORM ? "no OpenCL platform or device" : sls_status_string(st));
    return st;
  }
  st = sls_opencl_build(e->cl, p->opt.precision);
  if (st != SLS_OK) {
    snprintf(why, whylen, "the kernels did not build on '%s' (%s)", sls_opencl_device_name(e->cl),
             sls_status_string(st));
    sls_opencl_destroy(e->cl);
    e->cl = NULL;
  }
  return st;
}

static int open_opencl(sls_cli_engine_t *e, const sls_cli_proj_t *p, char *why, size_t whylen)
{
  sls_status_t st = try_device(e, p, p->device, why, whylen);
  sls_device_info_t info[16];
  size_t n = 0, k;
  /* auto with no --device: the library's pick did not build, so try the
   * other devices in turn before giving up on OpenCL. */
  if (st != SLS_OK && st != SLS_ERR_NO_PLATFORM && p->backend == SLS_CLI_BACKEND_AUTO && p->device < 0 &&
      sls_opencl_list_devices(info, 16, &n) == SLS_OK) {
    for (k = 0; k < n && k < 16 && st != SLS_OK; k++)
      st = try_device(e, p, info[k].index, why, whylen);
  }
  if (st != SLS_OK && st != SLS_ERR_NO_PLATFORM && held_n > 0 && strlen(why) + 3 < whylen) {
    strncat(why, ": ", whylen - strlen(why) - 1);
    strncat(why, held_msg[held_n - 1], whylen - strlen(why) - 1);
  }
  return st != SLS_OK;
}

int sls_cli_engine_open(sls_cli_engine_t *e, const sls_cli_proj_t *p)
{
  char why[512];
  int rc;
  why[0] = '\0';
  e->cl = NULL;
  e->fell_back = 0;
  if (p->backend == SLS_CLI_BACKEND_REFERENCE)
    return 0;
  held_back = p->backend == SLS_CLI_BACKEND_AUTO;
  held_n = 0;
  rc = open_opencl(e, p, why, sizeof why);
  held_back = 0;
  if (rc == 0) {
    /* It works: say what was said on the way (e.g. "no fp64, using float"). */
    int k;
    for (k = 0; k < held_n; k++)
      sls_cli_log(NULL, held_level[k], held_msg[k]);
    return 0;
  }
  if (p->backend == SLS_CLI_BACKEND_OPENCL) {
    sls_cli_error("OpenCL backend unavailable: %s", why);
    return 1;
  }
  sls_cli_warning("OpenCL backend unavailable (%s); using the reference backend", why);
  e->fell_back = 1;
  return 0;
}

sls_status_t sls_cli_engine_project(sls_cli_engine_t *e, const sls_cli_proj_t *p, const sls_batch_view_t *v,
                                    sls_result_t *results, double *mapped)
{
  sls_status_t st;
  if (e->cl) {
    st = sls_project_opencl(e->cl, v, &p->opt, results, mapped);
    if (st == SLS_OK || p->backend != SLS_CLI_BACKEND_AUTO)
      return st;
    sls_cli_warning("OpenCL backend failed (%s); using the reference backend", sls_status_string(st));
    sls_opencl_destroy(e->cl);
    e->cl = NULL;
    e->fell_back = 1;
  }
  return sls_project_reference(v, &p->opt, results, mapped);
}

void sls_cli_engine_close(sls_cli_engine_t *e)
{
  if (e->cl)
    sls_opencl_destroy(e->cl);
  e->cl = NULL;
}

const char *sls_cli_engine_name(const sls_cli_engine_t *e) { return e->cl ? "opencl" : "reference"; }
