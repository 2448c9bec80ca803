/* sweepls check: run the OpenCL and the reference backends on one batch
 * and report the largest differences per output field.
 *
 * A value v of the OpenCL backend passes against the reference value r when
 *     |v - r| <= tol * max(|r|, S)
 * where S is the field's scale in its problem (see README.md, "check"):
 * the problem's size L = max |coordinate| of its points for lengths (cX, cY,
 * rms), L * max(1, |A|max) for t and the mapped inner points, |A|max for
 * A, sigma_1 for sigma and 1 for the unit vectors uX, uY.  The reported
 * "rel" is |v - r| / max(|r|, S). */
#include "cli.h"

#include <sweepls/opencl.h>

#include <sweepls/sweep.h>

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CHECK_TOL_DOUBLE 1e-9
#define CHECK_TOL_FLOAT 1e-3

enum { F_A, F_T, F_CX, F_CY, F_UX, F_UY, F_SIGMA, F_RMS, F_INNER, F_COUNT };
static const char *const field_names[F_COUNT] = {"A", "t", "cX", "cY", "uX", "uY", "sigma", "rms", "inner"};

typedef struct field_stat {
  size_t count;
  double max_abs, max_rel;
  size_t worst; /* problem of max_rel */
  int seen_worst;
} field_stat_t;

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls check [--functional H|F|G|H-user] [--tau X] [--precision double|float]\n"
          "                     [--device I] [--tol X] [BATCH]\n"
          "\n"
          "Runs the OpenCL and the reference backends on the same batch ('-' = stdin; left\n"
          "out = the built-in sample) and prints, for every output field, the largest\n"
          "absolute and relative difference, and the problems whose status or case differ.\n"
          "A value passes when |opencl - ref| <= tol * max(|ref|, S), S the field's scale\n"
          "in its problem (README.md).  Default tol: %g in double, %g in float.\n"
          "\n"
          "exit codes: 0 everything within tolerance; 1 some difference exceeds it or a\n"
          "status or case differs; 2 usage or input error, or no usable OpenCL device.\n",
          CHECK_TOL_DOUBLE, CHECK_TOL_FLOAT);
}

static void compare(field_stat_t *fs, size_t p, const double *v, const double *r, size_t n, double scale, double tol,
                    int *fail)
{
  size_t k;
  double d, rel;
  if (!(scale > DBL_MIN))
    scale = DBL_MIN;
  for (k = 0; k < n; k++) {
    d = fabs(v[k] - r[k]);
    if (isnan(d))
      d = INFINITY;
    rel = d / fmax(fabs(r[k]), scale);
    fs->count++;
    if (d > fs->max_abs)
      fs->max_abs = d;
    if (!fs->seen_worst || rel > fs->max_rel) {
      fs->max_rel = rel;
      fs->worst = p;
      fs->seen_worst = 1;
    }
    if (!(d <= tol * fmax(fabs(r[k]), scale)))
      *fail = 1;
  }
}

/* max |coordinate| of a problem's points (pairs and inner points). */
static double problem_size(const sls_batch_view_t *v, size_t p)
{
  size_t i, j, i0 = v->pair_ptr[v->loop_ptr[p]], i1 = v->pair_ptr[v->loop_ptr[p + 1]];
  double s = 0;
  for (i = i0; i < i1; i++)
    for (j = 0; j < 3; j++)
      s = fmax(s, fmax(fabs(v->x[3 * i + j]), fabs(v->y[3 * i + j])));
  for (i = v->inner_ptr[p]; i < v->inner_ptr[p + 1]; i++)
    for (j = 0; j < 3; j++)
      s = fmax(s, fabs(v->z[3 * i + j]));
  return s > 0 ? s : 1.0;
}

static const char *functional_name(sls_functional_t f)
{
  switch (f) {
  case SLS_FUNCTIONAL_F: return "F";
  case SLS_FUNCTIONAL_G: return "G";
  case SLS_FUNCTIONAL_H_USER: return "H-user";
  default: return "H";
  }
}

/* Every field of problem k (ok and of the same case in both backends),
 * each against its scale S (README.md). */
static void compare_problem(const sls_batch_view_t *v, size_t k, const sls_result_t *a, const sls_result_t *r,
                            const double *mc, const double *mr, double tol, field_stat_t *fs, int *fail)
{
  double len = problem_size(v, k), amax = 0;
  size_t q = v->inner_ptr[k + 1] - v->inner_ptr[k];
  int i;
  for (i = 0; i < 9; i++)
    amax = fmax(amax, fabs(r->A[i]));
  compare(&fs[F_A], k, a->A, r->A, 9, amax, tol, &fail[F_A]);
  compare(&fs[F_T], k, a->t, r->t, 3, len * fmax(1.0, amax), tol, &fail[F_T]);
  compare(&fs[F_CX], k, a->cX, r->cX, 3, len, tol, &fail[F_CX]);
  compare(&fs[F_CY], k, a->cY, r->cY, 3, len, tol, &fail[F_CY]);
  if (r->kase != SLS_CASE_F && r->kase != SLS_CASE_G) {
    compare(&fs[F_UX], k, a->uX, r->uX, 3, 1.0, tol, &fail[F_UX]);
    compare(&fs[F_UY], k, a->uY, r->uY, 3, 1.0, tol, &fail[F_UY]);
  }
  compare(&fs[F_SIGMA], k, a->sigma, r->sigma, 3, r->sigma[0], tol, &fail[F_SIGMA]);
  compare(&fs[F_RMS], k, &a->rms, &r->rms, 1, len, tol, &fail[F_RMS]);
  if (q)
    compare(&fs[F_INNER], k, mc + 3 * v->inner_ptr[k], mr + 3 * v->inner_ptr[k], 3 * q, len * fmax(1.0, amax), tol,
            &fail[F_INNER]);
}

/* BATCH, --tol and the shared options; returns -1 (printed), 0, or 1 for --help. */
static int parse_check_args(int argc, char **argv, sls_cli_proj_t *p, const char **path, double *tol)
{
  const char *val;
  int i, m;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      return 1;
    }
    m = sls_cli_proj_option(argc, argv, &i,
                            SLS_CLI_OPT_FUNCTIONAL | SLS_CLI_OPT_TAU | SLS_CLI_OPT_PRECISION | SLS_CLI_OPT_DEVICE, p);
    if (m < 0)
      return -1;
    if (m > 0)
      continue;
    if ((m = sls_cli_opt(argc, argv, &i, "--tol", NULL, &val)) != 0) {
      char *end;
      if (m < 0)
        return -1;
      *tol = strtod(val, &end);
      if (end == val || *end || !(*tol > 0) || !isfinite(*tol)) {
        sls_cli_error("--tol: expected a positive number, got '%s'", val);
        return -1;
      }
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("check: unknown option '%s' (see 'sweepls check --help')", argv[i]);
      return -1;
    }
    if (*path) {
      sls_cli_error("check: one BATCH only, got '%s' and '%s'", *path, argv[i]);
      return -1;
    }
    *path = argv[i];
  }
  return 0;
}

int sls_cli_check(int argc, char **argv)
{
  sls_cli_proj_t p;
  sls_cli_engine_t eng;
  sls_batch_t *b = NULL;
  sls_batch_view_t v;
  sls_result_t *rc_res = NULL, *rr_res = NULL;
  double *mc = NULL, *mr = NULL, tol = -1;
  const char *path = NULL;
  field_stat_t fs[F_COUNT];
  int fail[F_COUNT];
  int i, m, rc = SLS_CLI_EXIT_USAGE, have_eng = 0, any_fail = 0, is_float;
  size_t ninner, k, status_mis = 0, case_mis = 0, compared = 0, first_mis = 0;
  sls_status_t st;

  memset(&eng, 0, sizeof eng);
  memset(fs, 0, sizeof fs);
  memset(fail, 0, sizeof fail);
  sls_cli_proj_init(&p);
  p.backend = SLS_CLI_BACKEND_OPENCL;
  if ((m = parse_check_args(argc, argv, &p, &path, &tol)) != 0) {
    rc = m > 0 ? SLS_CLI_EXIT_OK : SLS_CLI_EXIT_USAGE;
    goto cleanup;
  }
  if (sls_cli_file_is_volume(path)) {
    if (tol > 0)
      sls_cli_warning("--tol applies to batches; a volume check uses its own tolerances");
    rc = sls_cli_check_volume(argc, argv);
    goto cleanup;
  }
  if (sls_cli_load_batch(path, &p, &b))
    goto cleanup;
  v = sls_batch_view(b);
  ninner = sls_batch_view_ninner(&v);
  rc_res = calloc(v.nproblems ? v.nproblems : 1, sizeof *rc_res);
  rr_res = calloc(v.nproblems ? v.nproblems : 1, sizeof *rr_res);
  mc = calloc(ninner ? 3 * ninner : 1, sizeof *mc);
  mr = calloc(ninner ? 3 * ninner : 1, sizeof *mr);
  if (!rc_res || !rr_res || !mc || !mr) {
    sls_cli_error("out of memory for %zu problems", v.nproblems);
    goto cleanup;
  }
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  is_float = p.opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng.cl);
  if (tol < 0)
    tol = is_float ? CHECK_TOL_FLOAT : CHECK_TOL_DOUBLE;
  st = sls_cli_engine_project(&eng, &p, &v, rc_res, mc);
  if (st != SLS_OK) {
    sls_cli_error("opencl backend: %s", sls_status_string(st));
    goto cleanup;
  }
  st = sls_project_reference(&v, &p.opt, rr_res, mr);
  if (st != SLS_OK) {
    sls_cli_error("reference backend: %s", sls_status_string(st));
    goto cleanup;
  }

  for (k = 0; k < v.nproblems; k++) {
    const sls_result_t *a = &rc_res[k], *r = &rr_res[k];
    if (a->status != r->status || (a->status == SLS_OK && a->kase != r->kase)) {
      size_t *cnt = a->status != r->status ? &status_mis : &case_mis;
      if (!status_mis && !case_mis)
        first_mis = k;
      (*cnt)++;
      continue;
    }
    if (a->status != SLS_OK)
      continue;
    compared++;
    compare_problem(&v, k, a, r, mc, mr, tol, fs, fail);
  }

  printf("sweepls check: %zu problems, functional %s, tau %g; opencl on '%s' (%s) against the "
         "reference (double)\n",
         v.nproblems, functional_name(p.opt.functional), p.opt.tau, sls_opencl_device_name(eng.cl),
         is_float ? "float" : "double");
  printf("pass when |opencl - ref| <= tol * max(|ref|, S), tol = %g; rel = |opencl - ref| / "
         "max(|ref|, S)\n",
         tol);
  printf("%-6s %10s %12s %12s  %-8s %s\n", "field", "values", "max_abs", "max_rel", "verdict", "worst problem");
  for (i = 0; i < F_COUNT; i++) {
    any_fail |= fail[i];
    printf("%-6s %10zu %12.3e %12.3e  %-8s %s\n", field_names[i], fs[i].count, fs[i].max_abs, fs[i].max_rel,
           fail[i] ? "FAIL" : "ok", fs[i].seen_worst && fs[i].max_rel > 0 ? sls_batch_name(b, fs[i].worst) : "-");
  }
  printf("problems compared: %zu (both ok, same case)\n", compared);
  printf("status mismatches: %zu\n", status_mis);
  printf("case mismatches: %zu\n", case_mis);
  if (status_mis || case_mis) {
    any_fail = 1;
    printf("first mismatch: problem '%s': opencl %s/%s, reference %s/%s\n", sls_batch_name(b, first_mis),
           sls_status_string(rc_res[first_mis].status), sls_case_string(rc_res[first_mis].kase),
           sls_status_string(rr_res[first_mis].status), sls_case_string(rr_res[first_mis].kase));
  }
  printf("result: %s\n", any_fail ? "FAIL" : "PASS");
  rc = any_fail ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;

cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  free(rc_res);
  free(rr_res);
  free(mc);
  free(mr);
  sls_batch_destroy(b);
  return rc;
}

/* ---- check VOLUME: both backends sweep the same volumes ---------------- */

/* Tolerances of `check VOLUME`, relative to the volume's size (its
 * bounding-box diagonal) for node positions, absolute for the qualities
 * (which are in [0, 1]).  Double: both routes agree to ~1e-13 of the size
 * on the generated volumes; 1e-9 leaves room for worse-conditioned fits.
 * Float: the kernels round every coordinate to 24 bits after shifting to
 * the volume's first node (6e-8 of the size) and the layer fits lose up
 * to ~1e-6 of the size; paper2 shows 8e-8; 1e-5 of the size bounds that.  A position
 * error e moves a quality by about e / h (h the element size, ~size/res),
 * so the quality tolerances are the node ones times 100. */
#define VCHECK_NODE_DOUBLE 1e-9
#define VCHECK_NODE_FLOAT 1e-5
#define VCHECK_QUALITY_DOUBLE 1e-7
#define VCHECK_QUALITY_FLOAT 1e-3

/* The largest node difference of the volumes both backends swept,
 * relative to each volume's size (bounding-box diagonal) into *dn (its
 * volume in *worst); returns the count of status mismatches (printed). */
static int node_diff(const sls_cli_inputs_t *set, const sls_sweep_result_t *rc_, const sls_sweep_result_t *rr,
                     double *dn, size_t *worst)
{
  size_t v, i;
  int k, mism = 0;
  for (v = 0; v < set->n; v++) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, size = 0;
    if (rc_->status[v] != rr->status[v]) {
      mism++;
      printf("volume %zu '%s': status opencl %s, reference %s\n", v, set->v[v]->name, sls_status_string(rc_->status[v]),
             sls_status_string(rr->status[v]));
      continue;
    }
    if (rr->status[v] != SLS_OK)
      continue;
    for (i = rr->node_off[v]; i < rr->node_off[v + 1]; i++)
      for (k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], rr->nodes[3 * i + k]);
        hi[k] = fmax(hi[k], rr->nodes[3 * i + k]);
      }
    for (k = 0; k < 3; k++)
      size += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    size = sqrt(size);
    for (i = 3 * rr->node_off[v]; i < 3 * rr->node_off[v + 1]; i++) {
      double d = fabs(rc_->nodes[i] - rr->nodes[i]) / (size > 0 ? size : 1);
      if (!(d <= *dn)) {
        *dn = isnan(d) ? INFINITY : d;
        *worst = v;
      }
    }
  }
  return mism;
}

/* The options of a volume check; -1 on a bad one (printed). */
static int parse_volume_args(int argc, char **argv, sls_cli_proj_t *p, sls_sweep_options_t *so, char **files,
                             size_t *nfiles, const char **gen)
{
  const char *val;
  int k, m;
  for (k = 1; k < argc; k++) {
    if ((m = sls_cli_proj_option(argc, argv, &k,
                                 SLS_CLI_OPT_FUNCTIONAL | SLS_CLI_OPT_TAU | SLS_CLI_OPT_PRECISION | SLS_CLI_OPT_DEVICE,
                                 p)) != 0 ||
        (m = sls_cli_sweep_option(argc, argv, &k, so)) != 0) {
      if (m < 0)
        return -1;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &k, "--gen", NULL, &val)) != 0) {
      if (m < 0)
        return -1;
      *gen = val;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &k, "--tol", NULL, &val)) != 0) {
      if (m < 0)
        return -1;
      continue; /* batches only; sls_cli_check has warned */
    }
    if (argv[k][0] == '-' && argv[k][1] != '\0') {
      sls_cli_error("check: unknown option '%s' for a volume (see 'sweepls check --help')", argv[k]);
      return -1;
    }
    files[(*nfiles)++] = argv[k];
  }
  return 0;
}

int sls_cli_check_volume(int argc, char **argv)
{
  sls_cli_proj_t p, pref;
  sls_cli_engine_t eng, ref;
  sls_sweep_options_t so;
  sls_sweep_result_t *rc_ = NULL, *rr = NULL;
  sls_hexmesh_t *mc = NULL, *mr = NULL;
  sls_cli_inputs_t set;
  char **files = NULL;
  const char *gen = NULL;
  size_t nfiles = 0, i, worst_v = 0;
  int rc = SLS_CLI_EXIT_USAGE, have_eng = 0, is_float, mism = 0;
  double dn = 0, df = 0, ds = 0, ntol, qtol;

  memset(&eng, 0, sizeof eng);
  memset(&ref, 0, sizeof ref);
  memset(&set, 0, sizeof set);
  sls_cli_proj_init(&p);
  sls_sweep_options_init(&so);
  files = calloc((size_t)argc + 1, sizeof *files);
  if (!files)
    goto cleanup;
  if (parse_volume_args(argc, argv, &p, &so, files, &nfiles, &gen))
    goto cleanup;
  if (sls_cli_inputs_read(&set, files, nfiles, gen))
    goto cleanup;
  p.backend = SLS_CLI_BACKEND_OPENCL;
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  /* a model's made caps come from the device; both sweeps take the same volumes */
  if (sls_cli_inputs_prepare(&set, &eng, &p))
    goto cleanup;
  pref = p;
  pref.backend = SLS_CLI_BACKEND_REFERENCE;
  is_float = p.opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng.cl);
  ntol = is_float ? VCHECK_NODE_FLOAT : VCHECK_NODE_DOUBLE;
  qtol = is_float ? VCHECK_QUALITY_FLOAT : VCHECK_QUALITY_DOUBLE;
  so.proj = p.opt;
  if (sls_sweep(set.v, set.n, &so, eng.cl, &rc_) != SLS_OK || sls_sweep(set.v, set.n, &so, NULL, &rr) != SLS_OK) {
    sls_cli_error("check: a sweep failed as a whole");
    goto cleanup;
  }
  mism = node_diff(&set, rc_, rr, &dn, &worst_v);
  mc = sls_cli_ok_mesh(rc_, 0);
  mr = sls_cli_ok_mesh(rr, 0);
  if (!mc || !mr || mc->nhex != mr->nhex) {
    sls_cli_error("check: the two meshes differ in size");
    goto cleanup;
  }
  if (sls_cli_mesh_quality(&eng, &p, mc) != SLS_OK || sls_cli_mesh_quality(&ref, &pref, mr) != SLS_OK) {
    sls_cli_error("check: quality failed");
    goto cleanup;
  }
  for (i = 0; i < mr->nhex; i++) {
    double a = fabs(mc->f_shape[i] - mr->f_shape[i]), b = fabs(mc->shape[i] - mr->shape[i]);
    df = (a > df || isnan(a)) ? (isnan(a) ? INFINITY : a) : df;
    ds = (b > ds || isnan(b)) ? (isnan(b) ? INFINITY : b) : ds;
  }
  printf("sweepls check: %zu volume(s), %zu hexes; opencl on '%s' (%s) against the reference (double)\n", set.n,
         mr->nhex, sls_opencl_device_name(eng.cl), is_float ? "float" : "double");
  printf("%-8s %12s %10s  %s\n", "field", "max_diff", "tol", "verdict");
  printf("%-8s %12.3e %10.1e  %s   (relative to the volume's size; worst volume %zu)\n", "nodes", dn, ntol,
         dn <= ntol ? "ok" : "FAIL", worst_v);
  printf("%-8s %12.3e %10.1e  %s\n", "f_shape", df, qtol, df <= qtol ? "ok" : "FAIL");
  printf("%-8s %12.3e %10.1e  %s\n", "shape", ds, qtol, ds <= qtol ? "ok" : "FAIL");
  printf("status mismatches: %d\n", mism);
  rc = (dn <= ntol && df <= qtol && ds <= qtol && !mism) ? SLS_CLI_EXIT_OK : SLS_CLI_EXIT_FAILED;
  printf("result: %s\n", rc == SLS_CLI_EXIT_OK ? "PASS" : "FAIL");
cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_sweep_result_destroy(rc_);
  sls_sweep_result_destroy(rr);
  sls_hexmesh_destroy(mc);
  sls_hexmesh_destroy(mr);
  sls_cli_inputs_free(&set);
  free(files);
  return rc;
}
