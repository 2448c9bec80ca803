/* Status names, case names, options defaults. */
#include <sweepls/sweepls.h>

#include <stddef.h>

static const char *const status_names[SLS_STATUS_COUNT] = {
    [SLS_OK] = "ok",
    [SLS_TOO_FEW_POINTS] = "too_few_points",
    [SLS_BAD_VALUE] = "bad_value",
    [SLS_DEGENERATE] = "degenerate",
    [SLS_NO_PSEUDO_NORMAL] = "no_pseudo_normal",
    [SLS_NO_ORIENTATION] = "no_orientation",
    [SLS_SINGULAR] = "singular",
    [SLS_ERR_INVALID_ARGUMENT] = "invalid_argument",
    [SLS_ERR_NO_MEMORY] = "no_memory",
    [SLS_ERR_PARSE] = "parse_error",
    [SLS_ERR_IO] = "io_error",
    [SLS_ERR_NO_PLATFORM] = "no_platform",
    [SLS_ERR_BUILD] = "build_failed",
    [SLS_ERR_DEVICE_MEMORY] = "device_memory",
    [SLS_ERR_OPENCL] = "opencl_error",
    [SLS_ERR_UNSUPPORTED] = "unsupported",
};

const char *sls_version(void) { return SLS_VERSION_STRING; }

const char *sls_status_string(sls_status_t s)
{
  if ((int)s < 0 || s >= SLS_STATUS_COUNT || !status_names[s])
    return "unknown_status";
  return status_names[s];
}

int sls_status_is_per_problem(sls_status_t s) { return (int)s >= 0 && s <= SLS_SINGULAR; }

const char *sls_case_string(sls_case_t c)
{
  switch (c) {
  case SLS_CASE_3A: return "3a";
  case SLS_CASE_3B: return "3b";
  case SLS_CASE_3C: return "3c";
  case SLS_CASE_F: return "F";
  case SLS_CASE_G: return "G";
  case SLS_CASE_H_USER: return "H-user";
  default: return "";
  }
}

void sls_options_init(sls_options_t *opt)
{
  if (!opt)
    return;
  opt->functional = SLS_FUNCTIONAL_H;
  opt->tau = 1e-6;
  opt->precision = SLS_PRECISION_DOUBLE;
  opt->log = NULL;
  opt->log_user = NULL;
  opt->device_mem_cap = 0;
}

double sls_options_effective_tau(const sls_options_t *opt)
{
  double tau = opt ? opt->tau : 1e-6;
  if (opt && opt->precision == SLS_PRECISION_FLOAT && tau < SLS_FLOAT_TAU_FLOOR)
    tau = SLS_FLOAT_TAU_FLOOR;
  return tau;
}

size_t sls_results_count_failed(const sls_result_t *r, size_t n)
{
  size_t i, k = 0;
  for (i = 0; i < n; i++)
    k += r[i].status != SLS_OK;
  return k;
}
