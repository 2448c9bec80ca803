/* Minimal test helpers: checks that count failures, closeness with
 * |x - ref| <= atol + rtol |ref|, and a backend switch so one test source
 * runs against the reference or the OpenCL backend. */
#ifndef SLS_TEST_H
#define SLS_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sweepls/opencl.h>
#include <sweepls/sweepls.h>

#define SLS_TEST_SKIP 77
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int sls_test_failures = 0;

#define CHECK(cond, ...)                                                                                               \
  do {                                                                                                                 \
    if (!(cond)) {                                                                                                     \
      fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond);                                         \
      fprintf(stderr, __VA_ARGS__);                                                                                    \
      fputc('\n', stderr);                                                                                             \
      sls_test_failures++;                                                                                             \
    }                                                                                                                  \
  } while (0)

static inline int sls_close(double x, double ref, double atol, double rtol)
{
  return fabs(x - ref) <= atol + rtol * fabs(ref);
}

#define CHECK_CLOSE(x, ref, atol, rtol)                                                                                \
  CHECK(sls_close((x), (ref), (atol), (rtol)), "%s = %.17g, expected %.17g (atol %g, rtol %g)", #x, (double)(x),       \
        (double)(ref), (double)(atol), (double)(rtol))

/* Row-major rotation by angle about axis (Rodrigues). */
static inline void sls_test_rotation(const double axis[3], double angle, double R[9])
{
  double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = cos(angle), s = sin(angle), C = 1 - c;
  R[0] = c + x * x * C;
  R[1] = x * y * C - z * s;
  R[2] = x * z * C + y * s;
  R[3] = y * x * C + z * s;
  R[4] = c + y * y * C;
  R[5] = y * z * C - x * s;
  R[6] = z * x * C - y * s;
  R[7] = z * y * C + x * s;
  R[8] = c + z * z * C;
}

typedef enum { SLS_TB_REFERENCE, SLS_TB_OPENCL } sls_test_backend_t;

typedef struct {
  sls_test_backend_t kind;
  sls_opencl_t *cl;
} sls_test_ctx_t;

static void sls_test_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  if (level >= SLS_LOG_WARNING)
    fprintf(stderr, "[log %d] %s\n", (int)level, msg);
}

/* argv[1] == "opencl" selects the OpenCL backend; exits 77 without a device. */
static inline void sls_test_init(sls_test_ctx_t *ctx, int argc, char **argv)
{
  memset(ctx, 0, sizeof *ctx);
  if (argc > 1 && strcmp(argv[1], "opencl") == 0) {
    sls_status_t st;
    ctx->kind = SLS_TB_OPENCL;
    st = sls_opencl_new_auto(-1, sls_test_log, NULL, &ctx->cl);
    if (st == SLS_ERR_NO_PLATFORM) {
      fprintf(stderr, "no OpenCL device: skipping\n");
      exit(SLS_TEST_SKIP);
    }
    if (st != SLS_OK) {
      fprintf(stderr, "OpenCL set-up failed: %s\n", sls_status_string(st));
      exit(1);
    }
  }
}

static inline void sls_test_done(sls_test_ctx_t *ctx) { sls_opencl_destroy(ctx->cl); }

static inline sls_status_t sls_test_project(sls_test_ctx_t *ctx, const sls_batch_view_t *b, const sls_options_t *opt,
                                            sls_result_t *res, double *mapped)
{
  if (ctx->kind == SLS_TB_OPENCL)
    return sls_project_opencl(ctx->cl, b, opt, res, mapped);
  return sls_project_reference(b, opt, res, mapped);
}

static inline int sls_test_report(const char *name)
{
  if (sls_test_failures) {
    fprintf(stderr, "%s: %d check(s) failed\n", name, sls_test_failures);
    return 1;
  }
  printf("%s: all checks passed\n", name);
  return 0;
}

#endif
