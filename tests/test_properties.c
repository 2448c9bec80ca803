/* The properties of ALGORITHM.md, one check group each:
 *   rigid motions reproduced in case 3a and in case 3b; Prop. 1; Lemmas 8, 9;
 *   F reproduces exact affine data (and H maps nX to nY instead);
 *   translation invariance at 1e6 offsets; pseudo-area independent of the
 *   origin and of the loop's starting point; multi-loop caps with holes;
 *   every non-ok status provoked on purpose.
 * Usage: test_properties [reference|opencl]
 *
 * Tolerances.  The data below are well conditioned (singular values of the
 * centred point sets within a factor ~10 of each other, coordinates O(1)),
 * so both routes are accurate to a few hundred ulps: the reference (one-sided
 * Jacobi on the points) to ~1e-14, the OpenCL route (eigen-decomposition of
 * the moments, which squares the condition number) to ~1e-13.  We allow
 * TOL = 1e-10 absolute on O(1) quantities (matrix entries, unit vectors,
 * mapped points of an O(1) cap), three orders above what either route shows,
 * and scale it with the data where the data are not O(1).
 */
#include "sls_test.h"

static const double TOL = 1e-10;

/* ---- small deterministic generator ---- */
static unsigned long long rng_state = 0x9e3779b97f4a7c15ULL;
static double urand(void) /* [0, 1) */
{
  unsigned long long z = (rng_state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

static void affine(const double M[9], const double t[3], const double p[3], double o[3])
{
  int r;
  for (r = 0; r < 3; r++)
    o[r] = M[3 * r] * p[0] + M[3 * r + 1] * p[1] + M[3 * r + 2] * p[2] + t[r];
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* A closed loop of n points: radius-modulated ellipse in the xy-plane with a
 * height h(theta) = bump*cos(2 theta) + tilt*sin(theta); sense +1 CCW about
 * +z, -1 CW.  Offset (cx, cy) and size r. */
static void loop_points(double *out, int n, double cx, double cy, double r, double bump, double sense)
{
  int i;
  for (i = 0; i < n; i++) {
    double th = sense * 2.0 * M_PI * i / n;
    double rr = r * (1.0 + 0.15 * cos(3 * th));
    out[3 * i] = cx + rr * cos(th);
    out[3 * i + 1] = cy + 0.8 * rr * sin(th);
    out[3 * i + 2] = r * bump * cos(2 * th);
  }
}

/* Add one problem with nloops loops of the points in pts (counts in cnt),
 * targets y = M x + t, and inner points inner (nin of them). */
static void add_problem(sls_batch_t *b, const double *pts, const int *cnt, int nloops, const double M[9],
                        const double t[3], const double *inner, int nin)
{
  int l, i, k = 0;
  sls_batch_begin_problem(b, NULL);
  for (l = 0; l < nloops; l++) {
    sls_batch_begin_loop(b);
    for (i = 0; i < cnt[l]; i++, k++) {
      double y[3];
      affine(M, t, pts + 3 * k, y);
      sls_batch_add_pair(b, pts + 3 * k, y);
    }
  }
  for (i = 0; i < nin; i++)
    sls_batch_add_inner(b, inner + 3 * i);
}

typedef struct {
  sls_batch_t *b;
  sls_result_t *res;
  double *mapped;
} run_t;

static void run(sls_test_ctx_t *ctx, run_t *r, sls_functional_t f)
{
  sls_options_t opt;
  sls_batch_view_t v = sls_batch_view(r->b);
  sls_status_t st;
  sls_options_init(&opt);
  opt.functional = f;
  opt.log = sls_test_log;
  r->res = calloc(v.nproblems ? v.nproblems : 1, sizeof *r->res);
  r->mapped = calloc(3 * sls_batch_view_ninner(&v) + 1, sizeof(double));
  st = sls_test_project(ctx, &v, &opt, r->res, r->mapped);
  CHECK(st == SLS_OK, "project returned %s", sls_status_string(st));
}

static void run_free(run_t *r)
{
  sls_batch_destroy(r->b);
  free(r->res);
  free(r->mapped);
  memset(r, 0, sizeof *r);
}

static void check_map(const sls_result_t *r, const double M[9], const double t[3], double tol, const char *what)
{
  int k;
  for (k = 0; k < 9; k++)
    CHECK(sls_close(r->A[k], M[k], tol, 0), "%s: A[%d] = %.17g, expected %.17g", what, k, r->A[k], M[k]);
  for (k = 0; k < 3; k++)
    CHECK(sls_close(r->t[k], t[k], tol, tol), "%s: t[%d] = %.17g, expected %.17g", what, k, r->t[k], t[k]);
}

/* ---- the properties ---- */

static void test_rigid(sls_test_ctx_t *ctx, double bump, sls_case_t want, const char *what)
{
  double pts[3 * 40], inner[3 * 7], R[9], t[3] = {0.3, -1.2, 2.5}, axis[3] = {0.3, -0.5, 0.8};
  int cnt[1] = {40}, i;
  run_t r = {0};
  loop_points(pts, 40, 0.1, -0.2, 1.0, bump, 1);
  for (i = 0; i < 7; i++) {
    inner[3 * i] = 0.5 * cos(i);
    inner[3 * i + 1] = 0.4 * sin(1.3 * i);
    inner[3 * i + 2] = 0.2 * (i - 3) / 3.0 + 0.1;
  }
  sls_test_rotation(axis, 0.7, R);
  sls_batch_new(&r.b);
  add_problem(r.b, pts, cnt, 1, R, t, inner, 7);
  run(ctx, &r, SLS_FUNCTIONAL_H);
  CHECK(r.res[0].status == SLS_OK, "%s: status %s", what, sls_status_string(r.res[0].status));
  CHECK(r.res[0].kase == want, "%s: case %s", what, sls_case_string(r.res[0].kase));
  check_map(&r.res[0], R, t, TOL, what);
  CHECK(r.res[0].rms <= TOL, "%s: rms %g", what, r.res[0].rms);
  for (i = 0; i < 7; i++) {
    double e[3];
    int a;
    affine(R, t, inner + 3 * i, e);
    for (a = 0; a < 3; a++)
      CHECK(sls_close(r.mapped[3 * i + a], e[a], TOL, 0), "%s: inner %d[%d] %.17g vs %.17g", what, i, a,
            r.mapped[3 * i + a], e[a]);
  }
  /* A_F of a rigid motion: singular values 1, 1, 1; of a planar X: 1, 1, 0 */
  for (i = 0; i < 3; i++) {
    double ws = (i == 2 && want == SLS_CASE_3B) ? 0.0 : 1.0;
    CHECK(sls_close(r.res[0].sigma[i], ws, TOL, 0), "%s: sigma[%d] = %.17g", what, i, r.res[0].sigma[i]);
  }
  run_free(&r);
}

/* Inverse of a 3x3 by cofactors (independent of both backends). */
static int inv3(const double M[9], double I[9])
{
  double det =
      M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
  if (det == 0)
    return -1;
  I[0] = (M[4] * M[8] - M[5] * M[7]) / det;
  I[1] = (M[2] * M[7] - M[1] * M[8]) / det;
  I[2] = (M[1] * M[5] - M[2] * M[4]) / det;
  I[3] = (M[5] * M[6] - M[3] * M[8]) / det;
  I[4] = (M[0] * M[8] - M[2] * M[6]) / det;
  I[5] = (M[2] * M[3] - M[0] * M[5]) / det;
  I[6] = (M[3] * M[7] - M[4] * M[6]) / det;
  I[7] = (M[1] * M[6] - M[0] * M[7]) / det;
  I[8] = (M[0] * M[4] - M[1] * M[3]) / det;
  return 0;
}

/* Prop. 1: X planar (tilted plane, known normal), Y an arbitrary non-planar
 * perturbation; STEP 4's A equals (Syx + uY uX^T)(Sxx + uX uX^T)^-1 computed
 * here from the raw points.  Also Lemma 8 (uX = +normal of X), and H-user
 * with the same uX, uY gives the same A. */
static void test_prop1_lemma8(sls_test_ctx_t *ctx)
{
  enum { N = 30 };
  double pts[3 * N], Q[9], zero[3] = {0, 0, 0}, axis[3] = {1, 2, 0.5}, n[3];
  double Sxx[9] = {0}, Syx[9] = {0}, cx[3] = {0}, cy[3] = {0}, ys[3 * N];
  double L[9], Rm[9], Ri[9] = {0}, AH[9];
  int i, a, c;
  run_t r = {0};
  loop_points(pts, N, 0, 0, 1.0, 0.0, 1); /* planar z = 0, CCW about +z */
  sls_test_rotation(axis, 0.9, Q);
  for (i = 0; i < N; i++) { /* tilt the plane: x <- Q x + shift */
    double p[3] = {pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]}, s[3] = {1, 2, 3};
    affine(Q, s, p, pts + 3 * i);
  }
  n[0] = Q[2];
  n[1] = Q[5];
  n[2] = Q[8]; /* Q e_z: the unit normal, oriented by the loop */
  sls_batch_new(&r.b);
  sls_batch_begin_problem(r.b, "prop1");
  sls_batch_begin_loop(r.b);
  for (i = 0; i < N; i++) {
    double *x = pts + 3 * i, *y = ys + 3 * i;
    y[0] = 1.5 * x[0] + 0.2 * x[1] + 0.1 * sin(3.0 * i);
    y[1] = -0.3 * x[0] + 0.9 * x[1] + 0.4 * x[2] + 0.05 * cos(5.0 * i);
    y[2] = 0.2 * x[0] + 1.1 * x[2] + 0.3 + 0.2 * cos(2.0 * M_PI * i / N * 2);
    sls_batch_add_pair(r.b, x, y);
  }
  run(ctx, &r, SLS_FUNCTIONAL_H);
  CHECK(r.res[0].status == SLS_OK && r.res[0].kase == SLS_CASE_3B, "prop1: status %s case %s",
        sls_status_string(r.res[0].status), sls_case_string(r.res[0].kase));
  /* Lemma 8 */
  for (a = 0; a < 3; a++)
    CHECK(sls_close(r.res[0].uX[a], n[a], TOL, 0), "lemma8: uX[%d] = %.17g, normal %.17g", a, r.res[0].uX[a], n[a]);
  /* closed form */
  for (i = 0; i < N; i++)
    for (a = 0; a < 3; a++) {
      cx[a] += pts[3 * i + a] / N;
      cy[a] += ys[3 * i + a] / N;
    }
  for (i = 0; i < N; i++)
    for (a = 0; a < 3; a++)
      for (c = 0; c < 3; c++) {
        Sxx[3 * a + c] += (pts[3 * i + a] - cx[a]) * (pts[3 * i + c] - cx[c]);
        Syx[3 * a + c] += (ys[3 * i + a] - cy[a]) * (pts[3 * i + c] - cx[c]);
      }
  for (a = 0; a < 3; a++)
    for (c = 0; c < 3; c++) {
      L[3 * a + c] = Syx[3 * a + c] + r.res[0].uY[a] * r.res[0].uX[c];
      Rm[3 * a + c] = Sxx[3 * a + c] + r.res[0].uX[a] * r.res[0].uX[c];
    }
  CHECK(inv3(Rm, Ri) == 0, "prop1: singular normal matrix");
  for (a = 0; a < 3; a++)
    for (c = 0; c < 3; c++)
      AH[3 * a + c] = L[3 * a] * Ri[c] + L[3 * a + 1] * Ri[3 + c] + L[3 * a + 2] * Ri[6 + c];
  for (a = 0; a < 9; a++)
    CHECK(sls_close(r.res[0].A[a], AH[a], TOL, TOL), "prop1: A[%d] = %.17g, closed form %.17g", a, r.res[0].A[a],
          AH[a]);
  /* H-user with the automatic uX, uY reproduces it (eq. 8 route) */
  {
    run_t u = {0};
    double ux[3], uy[3];
    memcpy(ux, r.res[0].uX, sizeof ux);
    memcpy(uy, r.res[0].uY, sizeof uy);
    sls_batch_new(&u.b);
    sls_batch_begin_problem(u.b, "user");
    sls_batch_begin_loop(u.b);
    for (i = 0; i < N; i++)
      sls_batch_add_pair(u.b, pts + 3 * i, ys + 3 * i);
    sls_batch_set_user_u(u.b, ux, uy);
    run(ctx, &u, SLS_FUNCTIONAL_H_USER);
    CHECK(u.res[0].status == SLS_OK && u.res[0].kase == SLS_CASE_H_USER, "h-user: %s",
          sls_status_string(u.res[0].status));
    for (a = 0; a < 9; a++)
      CHECK(sls_close(u.res[0].A[a], AH[a], TOL, TOL), "h-user: A[%d] = %.17g, closed form %.17g", a, u.res[0].A[a],
            AH[a]);
    run_free(&u);
  }
  (void)zero;
  run_free(&r);
}

/* Lemma 9: X non-planar, Y planar (plane with normal m) => case 3b, uY = +m. */
static void test_lemma9(sls_test_ctx_t *ctx)
{
  enum { N = 36 };
  double pts[3 * N], P[9], t[3] = {0.5, 0.5, -2}, Q[9], axis[3] = {-1, 0.3, 0.7}, mvec[3];
  int cnt[1] = {N}, a;
  run_t r = {0};
  loop_points(pts, N, 0.2, 0.1, 1.0, 0.4, 1);
  /* Y = Q * diag-ish map that flattens z, then rotated: planar with normal Q e_z */
  sls_test_rotation(axis, 1.1, Q);
  {
    double F[9] = {1.2, 0.3, 0.5, -0.1, 0.8, 0.7, 0, 0, 0}; /* range in the xy-plane */
    int i, j, k;
    for (i = 0; i < 3; i++)
      for (j = 0; j < 3; j++) {
        P[3 * i + j] = 0;
        for (k = 0; k < 3; k++)
          P[3 * i + j] += Q[3 * i + k] * F[3 * k + j];
      }
  }
  mvec[0] = Q[2];
  mvec[1] = Q[5];
  mvec[2] = Q[8];
  /* the orientation: Y's loop is the image of a CCW loop under the in-plane
   * map [[1.2,0.3],[-0.1,0.8]] (det > 0), so its pseudo-normal is +Q e_z */
  sls_batch_new(&r.b);
  add_problem(r.b, pts, cnt, 1, P, t, NULL, 0);
  run(ctx, &r, SLS_FUNCTIONAL_H);
  CHECK(r.res[0].status == SLS_OK && r.res[0].kase == SLS_CASE_3B, "lemma9: status %s case %s",
        sls_status_string(r.res[0].status), sls_case_string(r.res[0].kase));
  for (a = 0; a < 3; a++)
    CHECK(sls_close(r.res[0].uY[a], mvec[a], TOL, 0), "lemma9: uY[%d] = %.17g, normal %.17g", a, r.res[0].uY[a],
          mvec[a]);
  CHECK(dot3(r.res[0].uX, r.res[0].uX) > 1 - TOL, "lemma9: uX not unit");
  run_free(&r);
}

/* F reproduces exact affine data; H instead sends nX to nY (no offset scaling). */
static void test_affine(sls_test_ctx_t *ctx)
{
  enum { N = 25 };
  double pts[3 * N], M[9] = {1.3, 0.2, -0.4, 0.1, 0.7, 0.3, -0.2, 0.5, 1.9}, t[3] = {4, -3, 2};
  double inner[3] = {0.1, 0.2, 0.05}, e[3];
  int cnt[1] = {N}, a;
  run_t r = {0};
  loop_points(pts, N, 0, 0, 1.0, 0.5, 1);
  sls_batch_new(&r.b);
  add_problem(r.b, pts, cnt, 1, M, t, inner, 1);
  add_problem(r.b, pts, cnt, 1, M, t, inner, 1);
  {
    sls_options_t opt;
    sls_batch_view_t v = sls_batch_view(r.b);
    sls_result_t res[2];
    double mapped[6];
    sls_options_init(&opt);
    opt.functional = SLS_FUNCTIONAL_F;
    CHECK(sls_test_project(ctx, &v, &opt, res, mapped) == SLS_OK, "F call");
    CHECK(res[0].status == SLS_OK && res[0].kase == SLS_CASE_F, "F: %s", sls_status_string(res[0].status));
    check_map(&res[0], M, t, TOL, "F exact affine");
    CHECK(res[0].rms <= TOL, "F rms %g", res[0].rms);
    affine(M, t, inner, e);
    for (a = 0; a < 3; a++)
      CHECK_CLOSE(mapped[a], e[a], TOL, 0);
    CHECK(res[0].uX[0] == 0 && res[0].uY[2] == 0, "F has no uX, uY");
    /* H: A uX = uY with |uY| = 1, and A differs from M along nX */
    opt.functional = SLS_FUNCTIONAL_H;
    CHECK(sls_test_project(ctx, &v, &opt, res, mapped) == SLS_OK, "H call");
    CHECK(res[0].status == SLS_OK && res[0].kase == SLS_CASE_3A, "H: %s %s", sls_status_string(res[0].status),
          sls_case_string(res[0].kase));
    {
      double Au[3];
      for (a = 0; a < 3; a++)
        Au[a] =
            res[0].A[3 * a] * res[0].uX[0] + res[0].A[3 * a + 1] * res[0].uX[1] + res[0].A[3 * a + 2] * res[0].uX[2];
      for (a = 0; a < 3; a++)
        CHECK(sls_close(Au[a], res[0].uY[a], TOL, 0), "H: (A uX)[%d] = %.17g vs uY %.17g", a, Au[a], res[0].uY[a]);
      CHECK(res[0].rms > 1e-3, "H must not reproduce a general affine map exactly (rms %g)", res[0].rms);
    }
  }
  run_free(&r);
}

/* Translation invariance at 1e6 offsets, for H, F and G; and the pseudo-area
 * does not depend on the origin nor on where the loop starts. */
static void test_translation(sls_test_ctx_t *ctx)
{
  enum { N = 32 };
  static const sls_functional_t fs[3] = {SLS_FUNCTIONAL_H, SLS_FUNCTIONAL_F, SLS_FUNCTIONAL_G};
  double pts[3 * N], sh[3 * N], rot[3 * N], M[9] = {1.1, 0.1, 0, -0.2, 0.9, 0.2, 0.05, 0, 1.2}, t[3] = {0.5, 0.3, 1.5};
  double inner[6] = {0.1, 0.2, 0.1, -0.3, 0.1, 0.0}, inner_sh[6];
  double off[3] = {1e6, -1e6, 1e6};
  int cnt[1] = {N}, i, a, f;
  loop_points(pts, N, 0, 0, 1.0, 0.3, 1);
  for (i = 0; i < N; i++)
    for (a = 0; a < 3; a++) {
      sh[3 * i + a] = pts[3 * i + a] + off[a];
      rot[3 * i + a] = pts[3 * ((i + 11) % N) + a]; /* same loop, another start */
    }
  for (i = 0; i < 6; i++)
    inner_sh[i] = inner[i] + off[i % 3];
  for (f = 0; f < 3; f++) {
    run_t r = {0};
    double toff[3], Moff[3];
    sls_batch_new(&r.b);
    add_problem(r.b, pts, cnt, 1, M, t, inner, 2);
    /* shifted problem: x + off, y + off (the same affine map conjugated) */
    for (a = 0; a < 3; a++)
      Moff[a] = M[3 * a] * off[0] + M[3 * a + 1] * off[1] + M[3 * a + 2] * off[2];
    for (a = 0; a < 3; a++)
      toff[a] = t[a] + off[a] - Moff[a];
    add_problem(r.b, sh, cnt, 1, M, toff, inner_sh, 2);
    add_problem(r.b, rot, cnt, 1, M, t, inner, 2);
    run(ctx, &r, fs[f]);
    for (i = 0; i < 3; i++)
      CHECK(r.res[i].status == SLS_OK, "translation f=%d problem %d: %s", f, i, sls_status_string(r.res[i].status));
    for (a = 0; a < 9; a++) {
      /* at 1e6 the coordinates carry ~1e-10 of absolute rounding; the map of
       * an O(1) loop is then good to ~1e-10 / 1 relative */
      CHECK(sls_close(r.res[1].A[a], r.res[0].A[a], 1e-8, 0), "translation f=%d: A[%d] %.17g vs %.17g", f, a,
            r.res[1].A[a], r.res[0].A[a]);
      CHECK(sls_close(r.res[2].A[a], r.res[0].A[a], TOL, 0), "start point f=%d: A[%d] %.17g vs %.17g", f, a,
            r.res[2].A[a], r.res[0].A[a]);
    }
    for (i = 0; i < 6; i++) {
      CHECK(sls_close(r.mapped[6 + i] - off[i % 3], r.mapped[i], 1e-8, 0), "translation f=%d: inner %d: %.17g vs %.17g",
            f, i, r.mapped[6 + i] - off[i % 3], r.mapped[i]);
      CHECK(sls_close(r.mapped[12 + i], r.mapped[i], TOL, 0), "start point f=%d: inner %d", f, i);
    }
    if (fs[f] == SLS_FUNCTIONAL_H)
      for (a = 0; a < 3; a++) { /* case 3a: uX is the pseudo-normal */
        CHECK(sls_close(r.res[1].uX[a], r.res[0].uX[a], 1e-8, 0), "pseudo-normal moved with the origin");
        CHECK(sls_close(r.res[2].uX[a], r.res[0].uX[a], TOL, 0), "pseudo-normal depends on the start point");
      }
    run_free(&r);
  }
}

/* Multi-loop caps: an outer CCW loop and two CW holes.  A planar cap moved
 * rigidly is reproduced (case 3b), a non-planar one too (case 3a), and the
 * pseudo-normal of the planar multi-loop is +z (outer minus holes). */
static void test_holes(sls_test_ctx_t *ctx)
{
  enum { NO = 48, NH = 12 };
  double pts[3 * (NO + 2 * NH)], R[9], t[3] = {1, 2, 3}, axis[3] = {0.2, 1, -0.4};
  double inner[6] = {0.0, 0.6, 0.0, 0.6, 0.0, 0.0};
  int cnt[3] = {NO, NH, NH}, pass;
  sls_test_rotation(axis, -0.6, R);
  for (pass = 0; pass < 2; pass++) {
    double bump = pass ? 0.2 : 0.0;
    run_t r = {0};
    int a, i;
    loop_points(pts, NO, 0, 0, 2.0, bump, 1);
    loop_points(pts + 3 * NO, NH, -0.8, 0, 0.3, bump, -1);
    loop_points(pts + 3 * (NO + NH), NH, 0.8, 0, 0.3, bump, -1);
    sls_batch_new(&r.b);
    add_problem(r.b, pts, cnt, 3, R, t, inner, 2);
    {
      double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
      add_problem(r.b, pts, cnt, 3, I, zero, NULL, 0);
    }
    run(ctx, &r, SLS_FUNCTIONAL_H);
    CHECK(r.res[0].status == SLS_OK, "holes: %s", sls_status_string(r.res[0].status));
    CHECK(r.res[0].kase == (pass ? SLS_CASE_3A : SLS_CASE_3B), "holes pass %d: case %s", pass,
          sls_case_string(r.res[0].kase));
    check_map(&r.res[0], R, t, TOL, "holes rigid");
    for (i = 0; i < 2; i++) {
      double e[3];
      affine(R, t, inner + 3 * i, e);
      for (a = 0; a < 3; a++)
        CHECK_CLOSE(r.mapped[3 * i + a], e[a], TOL, 0);
    }
    /* identity problem: uX is the pseudo-normal; for the planar multi-loop it is +z */
    if (!pass)
      CHECK(r.res[1].uX[2] > 1 - TOL, "holes: pseudo-normal %g %g %g, expected +z", r.res[1].uX[0], r.res[1].uX[1],
            r.res[1].uX[2]);
    run_free(&r);
  }
}

/* Every non-ok status, provoked on purpose, in one batch with good problems
 * between them that must come out right. */
static void test_statuses(sls_test_ctx_t *ctx)
{
  enum { N = 20 };
  double pts[3 * N], I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0}, t[3] = {0, 0, 1};
  double line[3 * N], same[3 * N], eight[3 * N], nanp[3 * N], P[9];
  int cnt[1] = {N}, i, two[2] = {N - 2, 2}, three[1] = {2};
  sls_result_t res[16];
  double mapped[3 * 64];
  sls_batch_t *b;
  sls_batch_view_t v;
  sls_options_t opt;
  loop_points(pts, N, 0, 0, 1.0, 0.0, 1);
  for (i = 0; i < N; i++) {
    double th = 2 * M_PI * i / N;
    line[3 * i] = i;
    line[3 * i + 1] = 2.0 * i;
    line[3 * i + 2] = -1.0 * i;
    same[3 * i] = 1;
    same[3 * i + 1] = 2;
    same[3 * i + 2] = 3;
    eight[3 * i] = sin(th);
    eight[3 * i + 1] = sin(2 * th);
    eight[3 * i + 2] = 0; /* figure eight */
    memcpy(nanp + 3 * i, pts + 3 * i, 3 * sizeof(double));
  }
  nanp[7] = NAN;
  sls_batch_new(&b);
  add_problem(b, pts, cnt, 1, I, t, pts, 1);    /* 0 ok */
  add_problem(b, pts, three, 1, I, t, NULL, 0); /* 1 too_few_points: 2 pairs */
  add_problem(b, pts, two, 2, I, t, NULL, 0);   /* 2 too_few_points: a loop of 2 */
  add_problem(b, nanp, cnt, 1, I, t, NULL, 0);  /* 3 bad_value: NaN */
  add_problem(b, line, cnt, 1, I, t, NULL, 0);  /* 4 degenerate: collinear */
  add_problem(b, same, cnt, 1, I, t, NULL, 0);  /* 5 degenerate: coincident */
  add_problem(b, eight, cnt, 1, I, t, NULL, 0); /* 6 no_pseudo_normal */
  {                                             /* 7 no_orientation: kernel of A_F in X's plane */
    double xs[3 * N];
    for (i = 0; i < N; i++) {
      double th = 2 * M_PI * i / N;
      xs[3 * i] = cos(th);
      xs[3 * i + 1] = sin(th);
      xs[3 * i + 2] = 0.5 * cos(2 * th);
    }
    memset(P, 0, sizeof P);
    P[0] = 1;
    P[4] = 1;
    P[5] = 5000; /* y = (x1, x2 + 5000 x3, 0): ker = (0,-5000,1)/|.| */
    add_problem(b, xs, cnt, 1, P, zero, NULL, 0);
  }
  add_problem(b, pts, cnt, 1, I, t, pts + 3, 1); /* 8 ok */
  {                                              /* 9 bad_value: Inf inner point */
    double inf[3] = {INFINITY, 0, 0};
    add_problem(b, pts, cnt, 1, I, t, inf, 1);
  }
  {                      /* 10, 11 bad_value: a NaN among 20 inner */
    double in20[3 * 20]; /* points, early and in the last one (the */
    int w;               /* kernel scans them 8 values at a time) */
    for (w = 0; w < 2; w++) {
      for (i = 0; i < 60; i++)
        in20[i] = 0.01 * i;
      in20[w ? 58 : 16] = NAN;
      add_problem(b, pts, cnt, 1, I, t, in20, 20);
    }
  }
  v = sls_batch_view(b);
  sls_options_init(&opt);
  CHECK(sls_test_project(ctx, &v, &opt, res, mapped) == SLS_OK, "status batch call");
  {
    static const sls_status_t want[12] = {SLS_OK,         SLS_TOO_FEW_POINTS, SLS_TOO_FEW_POINTS,   SLS_BAD_VALUE,
                                          SLS_DEGENERATE, SLS_DEGENERATE,     SLS_NO_PSEUDO_NORMAL, SLS_NO_ORIENTATION,
                                          SLS_OK,         SLS_BAD_VALUE,      SLS_BAD_VALUE,        SLS_BAD_VALUE};
    for (i = 0; i < 12; i++)
      CHECK(res[i].status == want[i], "problem %d: status %s, expected %s", i, sls_status_string(res[i].status),
            sls_status_string(want[i]));
    CHECK(res[4].kase == SLS_CASE_3C, "collinear: case %s", sls_case_string(res[4].kase));
  }
  /* the good problems are right despite their neighbours */
  check_map(&res[0], I, t, TOL, "ok among bad (0)");
  check_map(&res[8], I, t, TOL, "ok among bad (8)");
  CHECK_CLOSE(mapped[2], pts[2] + 1, TOL, 0);
  CHECK_CLOSE(mapped[3 + 2], pts[5] + 1, TOL, 0);
  CHECK(isnan(mapped[6]), "inner point of a bad problem is NaN");
  /* singular: G with a planar X and cY = cX; H-user with uX in the plane of X */
  {
    sls_batch_t *g;
    double R[9], axis[3] = {0, 0, 1}, ux[3] = {1, 0, 0}, uy[3] = {0, 0, 1};
    sls_test_rotation(axis, 0.4, R); /* rotation about the centroid (origin): cY = cX */
    sls_batch_new(&g);
    add_problem(g, pts, cnt, 1, R, zero, NULL, 0);
    sls_batch_set_user_u(g, ux, uy);
    v = sls_batch_view(g);
    opt.functional = SLS_FUNCTIONAL_G;
    CHECK(sls_test_project(ctx, &v, &opt, res, mapped) == SLS_OK, "G call");
    CHECK(res[0].status == SLS_SINGULAR, "G: status %s, expected singular", sls_status_string(res[0].status));
    opt.functional = SLS_FUNCTIONAL_H_USER;
    CHECK(sls_test_project(ctx, &v, &opt, res, mapped) == SLS_OK, "H-user call");
    CHECK(res[0].status == SLS_SINGULAR, "H-user: status %s, expected singular", sls_status_string(res[0].status));
    sls_batch_destroy(g);
  }
  sls_batch_destroy(b);
}

int main(int argc, char **argv)
{
  sls_test_ctx_t ctx;
  sls_options_t o;
  sls_test_init(&ctx, argc, argv);
  (void)urand;
  test_rigid(&ctx, 0.35, SLS_CASE_3A, "rigid 3a");
  test_rigid(&ctx, 0.0, SLS_CASE_3B, "rigid 3b");
  test_prop1_lemma8(&ctx);
  test_lemma9(&ctx);
  test_affine(&ctx);
  test_translation(&ctx);
  test_holes(&ctx);
  test_statuses(&ctx);
  sls_options_init(&o);
  o.precision = SLS_PRECISION_FLOAT;
  CHECK(sls_options_effective_tau(&o) == 1e-3, "float tau floor");
  sls_test_done(&ctx);
  return sls_test_report(ctx.kind == SLS_TB_OPENCL ? "test_properties opencl" : "test_properties reference");
}
