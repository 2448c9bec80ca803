/* OpenCL backend against the scalar reference on a large mixed batch.
 *
 * usage: test_opencl_vs_reference [NPROBLEMS [NSUB]]
 *   NPROBLEMS (default 100000) mixed problems are projected with H in double
 *   and in float; the first NSUB (default 20000) also with F, G and H-user.
 *
 * Per field, |x - ref| <= atol + rtol |ref|, every tolerance relative to the
 * problem's own size, because the batch spans scales 1e-6 .. 1e6:
 *   Lx, Ly  bounding-box diagonals of the problem's X and Y points;
 *   eps     2.2e-16 (double) or 1.2e-7 (float);
 *   kappa   the conditioning of what is compared, plus off = |c| / L (the
 *           reference centres at its rounded centroid, so its centred points
 *           carry an absolute error eps |c|: offsets up to 1e7 times the
 *           size show up as 1e-9 relative differences in double):
 *           F, G, H-user: cond^2, cond = w1 / (smallest retained singular
 *             value) of the matrix the fit inverts (X, the G point matrix, X
 *             with the user row): the kernels go through the covariance
 *             (normal equations), which squares the condition, the reference
 *             through one-sided Jacobi on the points.
 *           H case 3a: 1 + sqrt(m) s / |a| (uX, uY are the pseudo-normals, sums
 *             of m cross products of size s); STEP 4 replaces the weak
 *             direction of a near-planar X, so cond(X) does not enter.
 *           H case 3b: cond(X)^2 sigma1/sigma2 (uX is the kernel vector of
 *             A_F, as good as A_F over the gap).
 *           sigma: cond(X)^2 (cond of the G matrix for G) + off.
 *   cX, cY           atol = C_c eps (L + |c|) + 4 sqrt(m) eps L, C_c = 8: both
 *                    backends anchor the sum at the first point; what is left is
 *                    the rounding of the mean and of the offset |c| itself, and
 *                    of the sum of m offsets of size L, which the backends add in
 *                    different orders (the reference in sequence, the kernels by
 *                    segments and trees): a random walk of about sqrt(m) eps L
 *                    (16 eps L measured for m = 1863).
 *   A                atol = C_A eps kappa max(|A_ref|max, Ly/Lx), C_A = 256 double,
 *                    128 float: the 3x3 work (three Jacobi decompositions of
 *                    24 rotations, products) costs tens of ulps; 32 (double)
 *                    and 37 (float) units of eps kappa were the largest seen
 *                    on 100 000 problems, so the constants leave a margin of
 *                    3 to 8.
 *   phi at 4 points  cX and cX + Lx e_k: atol = C_A eps kappa Ly, plus
 *                    8 eps_double (|phi_ref| + |t_ref|) for the rounding of the
 *                    offsets themselves (this is where t is checked: t alone
 *                    is dominated by the offsets).
 * Also checked: chunking (a small device memory cap, by option and by
 * SWEEPLS_DEVICE_MEM_CAP, gives bit-identical results; a cap below one
 * problem gives device_memory), and the standalone sls_svd3 kernel on random
 * full-rank, rank-2, rank-1 and zero matrices by its invariants: descending
 * non-negative s, orthonormal U and V, A = U diag(s) V^T to 64 eps s1.
 *   uX, uY           atol = C_u eps kappa (H; unit vectors), C_u eps for H-user
 *                    (the caller's vectors, returned as given).
 *   sigma            atol = C_s eps kappa_sigma sigma1_ref: singular values of a
 *                    3x3 matrix, absolute accuracy relative to sigma1.
 *   rms              atol = C_A eps kappa Ly (residuals are differences of
 *                    quantities of size Ly).
 *   mapped inner     atol = C_A eps kappa Ly.
 *   status, case     must be equal, except where a decision quantity of the
 *                    problem (w3/w1 or w2/w1 of X, sigma3/sigma1 or
 *                    sigma2/sigma1 of A_F, |a|/(tau s) of X or Y, |uX.nX|,
 *                    |uY.nY| against 1e-3) lies within a factor 4 of its
 *                    threshold: there the two backends may round either
 *                    way.  These are counted and reported, not failed.
 * Float: the reference runs with the same options (precision float), so
 * both use tau_eff = 1e-3.  The largest difference of each field, in units
 * of its tolerance and absolutely, is printed with the wall times.
 */
#define _POSIX_C_SOURCE 200112L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sweepls/opencl.h>
#include <sweepls/sweepls.h>

#include "reference_internal.h"
#include "sls_kernels.h"
#include "sls_testgen.h"

enum { F_CX, F_CY, F_A, F_PHI, F_U, F_SIGMA, F_RMS, F_INNER, F_COUNT };
static const char *const field_names[F_COUNT] = {"cX", "cY", "A", "phi(t)", "uX/uY", "sigma", "rms", "inner"};

typedef struct worst {
  double ratio[F_COUNT]; /* max |d| / tol */
  double absd[F_COUNT];  /* max |d| / size (relative difference) */
  size_t where[F_COUNT], where_abs[F_COUNT];
  size_t violations, compared, status_mismatch, status_near, both_fail;
} worst_t;

static double now_s(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void log_cb(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  if (level >= SLS_LOG_WARNING)
    fprintf(stderr, "[sweepls] %s\n", msg);
}

/* --- independent small helpers for the decision quantities ----------- */

static void jacobi_eig(double a[3][3], double l[3])
{
  int sweep, p, q, k;
  for (sweep = 0; sweep < 30; sweep++) {
    double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
    if (off == 0)
      break;
    for (p = 0; p < 2; p++)
      for (q = p + 1; q < 3; q++) {
        double th, t, c, s;
        if (a[p][q] == 0)
          continue;
        th = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        t = (th >= 0 ? 1 : -1) / (fabs(th) + sqrt(th * th + 1));
        c = 1 / sqrt(t * t + 1);
        s = t * c;
        for (k = 0; k < 3; k++) { /* columns */
          double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (k = 0; k < 3; k++) { /* rows */
          double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
      }
  }
  l[0] = a[0][0];
  l[1] = a[1][1];
  l[2] = a[2][2];
  /* sort descending */
  for (p = 0; p < 2; p++)
    for (q = p + 1; q < 3; q++)
      if (l[q] > l[p]) {
        double t = l[p];
        l[p] = l[q];
        l[q] = t;
      }
}

typedef struct probinfo {
  double Lx, Ly;
  size_t m;
  double wX[3];    /* singular values of the centred X */
  double wN[3];    /* of the G point matrix (x~) */
  double wU[3];    /* of X augmented with the user uX */
  double aXr, aYr; /* |a| / s */
  double nX[3], nY[3];
} probinfo_t;

static void sv_from_cov(double S[3][3], double w[3])
{
  double l[3];
  int k;
  jacobi_eig(S, l);
  for (k = 0; k < 3; k++)
    w[k] = sqrt(l[k] > 0 ? l[k] : 0);
}

static void info_of(const sls_batch_view_t *b, size_t p, probinfo_t *pi)
{
  size_t i0 = b->pair_ptr[b->loop_ptr[p]], i1 = b->pair_ptr[b->loop_ptr[p + 1]], m = i1 - i0, i, l;
  double cx[3] = {0, 0, 0}, cy[3] = {0, 0, 0}, lo[2][3], hi[2][3], S[3][3], ax[3] = {0, 0, 0}, ay[3] = {0, 0, 0},
         sx = 0, sy = 0, d[3];
  int a, c;
  memset(pi, 0, sizeof *pi);
  pi->m = m;
  if (m == 0)
    return;
  for (a = 0; a < 3; a++) {
    lo[0][a] = hi[0][a] = b->x[3 * i0 + a];
    lo[1][a] = hi[1][a] = b->y[3 * i0 + a];
  }
  for (i = i0; i < i1; i++)
    for (a = 0; a < 3; a++) {
      double xv = b->x[3 * i + a], yv = b->y[3 * i + a];
      cx[a] += xv - b->x[3 * i0 + a];
      cy[a] += yv - b->y[3 * i0 + a];
      if (xv < lo[0][a])
        lo[0][a] = xv;
      if (xv > hi[0][a])
        hi[0][a] = xv;
      if (yv < lo[1][a])
        lo[1][a] = yv;
      if (yv > hi[1][a])
        hi[1][a] = yv;
    }
  for (a = 0; a < 3; a++) {
    cx[a] = b->x[3 * i0 + a] + cx[a] / (double)m;
    cy[a] = b->y[3 * i0 + a] + cy[a] / (double)m;
    pi->Lx += (hi[0][a] - lo[0][a]) * (hi[0][a] - lo[0][a]);
    pi->Ly += (hi[1][a] - lo[1][a]) * (hi[1][a] - lo[1][a]);
    d[a] = cy[a] - cx[a];
  }
  pi->Lx = sqrt(pi->Lx);
  pi->Ly = sqrt(pi->Ly);
  memset(S, 0, sizeof S);
  for (l = b->loop_ptr[p]; l < b->loop_ptr[p + 1]; l++) {
    size_t s0 = b->pair_ptr[l], s1 = b->pair_ptr[l + 1];
    for (i = s0; i < s1; i++) {
      size_t j = i + 1 < s1 ? i + 1 : s0;
      double hx[3], hy[3], gx[3], gy[3];
      for (a = 0; a < 3; a++) {
        hx[a] = b->x[3 * i + a] - cx[a];
        gx[a] = b->x[3 * j + a] - cx[a];
        hy[a] = b->y[3 * i + a] - cy[a];
        gy[a] = b->y[3 * j + a] - cy[a];
      }
      for (a = 0; a < 3; a++)
        for (c = 0; c < 3; c++)
          S[a][c] += hx[a] * hx[c];
      ax[0] += hx[1] * gx[2] - hx[2] * gx[1];
      ax[1] += hx[2] * gx[0] - hx[0] * gx[2];
      ax[2] += hx[0] * gx[1] - hx[1] * gx[0];
      ay[0] += hy[1] * gy[2] - hy[2] * gy[1];
      ay[1] += hy[2] * gy[0] - hy[0] * gy[2];
      ay[2] += hy[0] * gy[1] - hy[1] * gy[0];
      sx += hx[0] * hx[0] + hx[1] * hx[1] + hx[2] * hx[2];
      sy += hy[0] * hy[0] + hy[1] * hy[1] + hy[2] * hy[2];
    }
  }
  sx /= (double)m;
  sy /= (double)m;
  {
    double na = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    double nb = sqrt(ay[0] * ay[0] + ay[1] * ay[1] + ay[2] * ay[2]);
    pi->aXr = sx > 0 ? na / sx : 0;
    pi->aYr = sy > 0 ? nb / sy : 0;
    for (a = 0; a < 3; a++) {
      pi->nX[a] = na > 0 ? ax[a] / na : 0;
      pi->nY[a] = nb > 0 ? ay[a] / nb : 0;
    }
  }
  {
    double T[3][3], U[3][3];
    memcpy(T, S, sizeof T);
    memcpy(U, S, sizeof U);
    for (a = 0; a < 3; a++)
      for (c = 0; c < 3; c++) {
        T[a][c] += (double)m * d[a] * d[c];
        if (b->u)
          U[a][c] += b->u[6 * p + a] * b->u[6 * p + c];
      }
    sv_from_cov(S, pi->wX);
    sv_from_cov(T, pi->wN);
    sv_from_cov(U, pi->wU);
  }
}

/* within a factor f of the threshold thr (either side) */
static int near_thr(double v, double thr, double f) { return v >= thr / f && v <= thr * f; }

static int ratio_near(const double w[3], double tau, double f)
{
  return w[0] > 0 && (near_thr(w[1] / w[0], tau, f) || near_thr(w[2] / w[0], tau, f));
}

static double cond_of(const double w[3], double tau)
{
  int k;
  for (k = 2; k >= 1; k--)
    if (w[k] > tau * w[0])
      return w[0] / w[k];
  return 1;
}

static double maxabs9(const double *a)
{
  double m = 0;
  int k;
  for (k = 0; k < 9; k++)
    if (fabs(a[k]) > m)
      m = fabs(a[k]);
  return m;
}

static void note(worst_t *w, int f, double d, double tol, double size, size_t p)
{
  double r = tol > 0 ? d / tol : (d > 0 ? INFINITY : 0);
  if (!(d <= tol)) /* NaN counts as a violation */
    w->violations++;
  if (!(r <= w->ratio[f])) {
    if (!(r <= w->ratio[f]) && (isnan(r) || r > w->ratio[f])) {
      w->ratio[f] = isnan(r) ? INFINITY : r;
      w->where[f] = p;
    }
  }
  if (size > 0 && d / size > w->absd[f]) {
    w->absd[f] = d / size;
    w->where_abs[f] = p;
  }
}

static void compare(const sls_batch_t *bt, const sls_batch_view_t *b, const probinfo_t *info, sls_functional_t fn,
                    int is_float, const sls_result_t *ro, const sls_result_t *rr, const double *mo, const double *mr,
                    worst_t *w, int verbose)
{
  const double eps = is_float ? 1.1920929e-7 : 2.220446049250313e-16;
  const double tau = is_float ? 1e-3 : 1e-6;
  const double Cc = 8, CA = is_float ? 128 : 256, Cs = CA, Cu = CA;
  size_t p, j, printed = 0;
  int a, k;
  memset(w, 0, sizeof *w);
  for (p = 0; p < b->nproblems; p++) {
    const sls_result_t *o = &ro[p], *r = &rr[p];
    const probinfo_t *pi = &info[p];
    double kappa = 1, ksig = 1, ku = 1, sA, tol;
    if (o->status != r->status || o->kase != r->kase) {
      int nearq = 0;
      const double f = 4;
      nearq |= ratio_near(pi->wX, tau, f);
      if (fn == SLS_FUNCTIONAL_G)
        nearq |= ratio_near(pi->wN, tau, f);
      if (fn == SLS_FUNCTIONAL_H_USER)
        nearq |= ratio_near(pi->wU, tau, f);
      nearq |= ratio_near(r->sigma, tau, f) || ratio_near(o->sigma, tau, f);
      if (fn == SLS_FUNCTIONAL_H) {
        nearq |= near_thr(pi->aXr, tau, f) || near_thr(pi->aYr, tau, f);
        for (k = 0; k < 2; k++) {
          const sls_result_t *s = k ? o : r;
          if (s->kase == SLS_CASE_3B) {
            double dx = 0, dy = 0;
            for (a = 0; a < 3; a++) {
              dx += s->uX[a] * pi->nX[a];
              dy += s->uY[a] * pi->nY[a];
            }
            nearq |= near_thr(fabs(dx), SLS_ORIENTATION_MIN, f) || near_thr(fabs(dy), SLS_ORIENTATION_MIN, f);
          }
        }
        /* no_orientation is decided on the 3b vectors; a backend that did
         * not reach 3b has none: use the test's own nX against the kernel
         * direction of whichever backend has it (above) */
        if (o->status == SLS_NO_ORIENTATION || r->status == SLS_NO_ORIENTATION)
          nearq |= 0;
      }
      if (nearq) {
        w->status_near++;
      } else {
        w->status_mismatch++;
        w->violations++;
        if (verbose && printed++ < 10)
          fprintf(stderr, "  status/case mismatch at %zu (%s): opencl %s/%s, reference %s/%s\n", p,
                  sls_batch_name(bt, p), sls_status_string(o->status), sls_case_string(o->kase),
                  sls_status_string(r->status), sls_case_string(r->kase));
      }
      continue;
    }
    if (r->status != SLS_OK) {
      w->both_fail++;
      continue;
    }
    w->compared++;
    {
      /* Conditioning.  condX, condN, condU: w1 over the smallest retained
       * singular value of X, of the G point matrix and of X with the user
       * row; the covariance route loses eps * cond^2 in the weak direction.
       * off: offset over size; the reference centres at its rounded
       * centroid, so its centred points carry eps |c| absolute error. */
      double condX = cond_of(pi->wX, tau), condN = cond_of(pi->wN, tau), condU = cond_of(pi->wU, tau);
      double kfit, off = 0;
      for (a = 0; a < 3; a++) {
        if (pi->Lx > 0)
          off = fmax(off, fabs(r->cX[a]) / pi->Lx);
        if (pi->Ly > 0)
          off = fmax(off, fabs(r->cY[a]) / pi->Ly);
      }
      if (fn == SLS_FUNCTIONAL_F)
        kfit = condX * condX;
      else if (fn == SLS_FUNCTIONAL_G)
        kfit = condN * condN;
      else if (fn == SLS_FUNCTIONAL_H_USER)
        kfit = condU * condU;
      else if (r->kase == SLS_CASE_3A)
        /* uX = nX: the pseudo-area is a sum of m cross products of size s */
        kfit = 1 + sqrt((double)pi->m) * fmax(pi->aXr > 0 ? 1 / pi->aXr : 0, pi->aYr > 0 ? 1 / pi->aYr : 0);
      else
        /* 3b: uX is the kernel of A_F, as good as A_F over the gap s2/s1 */
        kfit = condX * condX * (r->sigma[1] > 0 ? r->sigma[0] / r->sigma[1] : 1);
      kappa = kfit + off;
      ku = fn == SLS_FUNCTIONAL_H ? kappa : 1;
      ksig = (fn == SLS_FUNCTIONAL_G ? condN * condN : condX * condX) + off;
    }
    for (a = 0; a < 3; a++) {
      const double sq = 4 * sqrt((double)pi->m);
      note(w, F_CX, fabs(o->cX[a] - r->cX[a]), Cc * eps * (pi->Lx + fabs(r->cX[a])) + sq * eps * pi->Lx, pi->Lx, p);
      note(w, F_CY, fabs(o->cY[a] - r->cY[a]), Cc * eps * (pi->Ly + fabs(r->cY[a])) + sq * eps * pi->Ly, pi->Ly, p);
    }
    sA = maxabs9(r->A);
    if (pi->Lx > 0 && pi->Ly / pi->Lx > sA)
      sA = pi->Ly / pi->Lx;
    tol = CA * eps * kappa * sA;
    for (k = 0; k < 9; k++)
      note(w, F_A, fabs(o->A[k] - r->A[k]), tol, sA, p);
    /* phi at cX and cX + Lx e_k */
    for (k = 0; k < 4; k++) {
      double z[3], po[3], pr[3];
      for (a = 0; a < 3; a++)
        z[a] = r->cX[a] + (k > 0 && a == k - 1 ? pi->Lx : 0);
      for (a = 0; a < 3; a++) {
        po[a] = o->t[a] + o->A[3 * a] * z[0] + o->A[3 * a + 1] * z[1] + o->A[3 * a + 2] * z[2];
        pr[a] = r->t[a] + r->A[3 * a] * z[0] + r->A[3 * a + 1] * z[1] + r->A[3 * a + 2] * z[2];
      }
      /* rounding of t and A z themselves (size of the offsets) adds eps |t| */
      for (a = 0; a < 3; a++)
        note(w, F_PHI, fabs(po[a] - pr[a]),
             CA * eps * kappa * pi->Ly + 8 * 2.220446049250313e-16 * (fabs(pr[a]) + fabs(r->t[a])), pi->Ly, p);
    }
    for (a = 0; a < 3; a++) {
      note(w, F_U, fabs(o->uX[a] - r->uX[a]), Cu * eps * ku, 1, p);
      note(w, F_U, fabs(o->uY[a] - r->uY[a]), Cu * eps * ku, 1, p);
      note(w, F_SIGMA, fabs(o->sigma[a] - r->sigma[a]), Cs * eps * ksig * r->sigma[0], r->sigma[0], p);
    }
    note(w, F_RMS, fabs(o->rms - r->rms), CA * eps * kappa * pi->Ly, pi->Ly, p);
    for (j = 3 * b->inner_ptr[p]; j < 3 * b->inner_ptr[p + 1]; j++)
      note(w, F_INNER, fabs(mo[j] - mr[j]), CA * eps * kappa * pi->Ly + 8 * 2.220446049250313e-16 * fabs(mr[j]), pi->Ly,
           p);
  }
}

static int run_case(sls_opencl_t *cl, const sls_batch_t *bt, const sls_batch_view_t *b, const probinfo_t *info,
                    sls_functional_t fn, int is_float)
{
  static const char *const fnames[] = {"H", "F", "G", "H-user"};
  sls_options_t opt;
  sls_result_t *ro = NULL, *rr = NULL;
  double *mo = NULL, *mr = NULL, t0, t_ocl, t_ref;
  size_t nin = sls_batch_view_ninner(b), k;
  worst_t w;
  int rc = 1, f;
  sls_status_t st;

  sls_options_init(&opt);
  opt.functional = fn;
  opt.precision = is_float ? SLS_PRECISION_FLOAT : SLS_PRECISION_DOUBLE;
  opt.log = log_cb;
  ro = calloc(b->nproblems, sizeof *ro);
  rr = calloc(b->nproblems, sizeof *rr);
  mo = calloc(3 * nin + 1, sizeof *mo);
  mr = calloc(3 * nin + 1, sizeof *mr);
  if (!ro || !rr || !mo || !mr) {
    fprintf(stderr, "out of memory\n");
    goto cleanup;
  }
  t0 = now_s();
  st = sls_project_opencl(cl, b, &opt, ro, mo);
  t_ocl = now_s() - t0;
  if (st != SLS_OK) {
    fprintf(stderr, "sls_project_opencl: %s\n", sls_status_string(st));
    goto cleanup;
  }
  t0 = now_s();
  st = sls_project_reference(b, &opt, rr, mr);
  t_ref = now_s() - t0;
  if (st != SLS_OK) {
    fprintf(stderr, "sls_project_reference: %s\n", sls_status_string(st));
    goto cleanup;
  }
  compare(bt, b, info, fn, is_float, ro, rr, mo, mr, &w, 1);
  {
    size_t ncase[8] = {0}, nst[8] = {0};
    for (k = 0; k < b->nproblems; k++) {
      ncase[rr[k].kase < 8 ? rr[k].kase : 0]++;
      nst[rr[k].status < 8 ? rr[k].status : 0]++;
    }
    printf("%s %-6s: %zu problems (%zu compared, %zu both non-ok), opencl %.3f s, reference %.3f s\n",
           is_float ? "float " : "double", fnames[fn], b->nproblems, w.compared, w.both_fail, t_ocl, t_ref);
    printf("   reference cases: 3a %zu 3b %zu 3c %zu F %zu G %zu H-user %zu none %zu; statuses:", ncase[SLS_CASE_3A],
           ncase[SLS_CASE_3B], ncase[SLS_CASE_3C], ncase[SLS_CASE_F], ncase[SLS_CASE_G], ncase[SLS_CASE_H_USER],
           ncase[SLS_CASE_NONE]);
    for (k = 0; k <= SLS_SINGULAR; k++)
      if (nst[k])
        printf(" %s %zu", sls_status_string((sls_status_t)k), nst[k]);
    printf("\n   status/case mismatches: %zu near a threshold (allowed), %zu elsewhere\n", w.status_near,
           w.status_mismatch);
    for (f = 0; f < F_COUNT; f++)
      printf("   %-7s max |d|/size %.3e (%s)  max |d|/tol %.3f (%s)\n", field_names[f], w.absd[f],
             w.absd[f] > 0 ? sls_batch_name(bt, w.where_abs[f]) : "-", w.ratio[f],
             w.ratio[f] > 0 ? sls_batch_name(bt, w.where[f]) : "-");
  }
  if (w.violations) {
    fprintf(stderr, "FAIL: %zu violation(s) for %s %s\n", w.violations, is_float ? "float" : "double", fnames[fn]);
    goto cleanup;
  }
  rc = 0;
cleanup:
  free(ro);
  free(rr);
  free(mo);
  free(mr);
  return rc;
}

/* Chunking must not change any result: per-problem work is independent. */
static int check_chunking(sls_opencl_t *cl, const sls_batch_view_t *b)
{
  sls_options_t opt;
  sls_result_t *r0 = NULL, *r1 = NULL;
  double *m0 = NULL, *m1 = NULL;
  size_t nin = sls_batch_view_ninner(b), n = b->nproblems;
  int rc = 1, pass;
  sls_status_t st;
  sls_options_init(&opt);
  opt.log = log_cb;
  r0 = calloc(n, sizeof *r0);
  r1 = calloc(n, sizeof *r1);
  m0 = calloc(3 * nin + 1, sizeof *m0);
  m1 = calloc(3 * nin + 1, sizeof *m1);
  if (!r0 || !r1 || !m0 || !m1)
    goto cleanup;
  for (pass = 0; pass < 2; pass++) {
    opt.precision = pass ? SLS_PRECISION_FLOAT : SLS_PRECISION_DOUBLE;
    opt.device_mem_cap = 0;
    if ((st = sls_project_opencl(cl, b, &opt, r0, m0)) != SLS_OK) {
      fprintf(stderr, "chunking: unchunked run failed: %s\n", sls_status_string(st));
      goto cleanup;
    }
    opt.device_mem_cap = 200 * 1024;
    memset(r1, 0xff, n * sizeof *r1);
    if ((st = sls_project_opencl(cl, b, &opt, r1, m1)) != SLS_OK || memcmp(r0, r1, n * sizeof *r0) != 0 ||
        memcmp(m0, m1, 3 * nin * sizeof *m0) != 0) {
      fprintf(stderr, "chunking: device_mem_cap 200k changed the results (%s)\n", sls_status_string(st));
      goto cleanup;
    }
    opt.device_mem_cap = 0;
    setenv("SWEEPLS_DEVICE_MEM_CAP", "0.3M", 1);
    memset(r1, 0xff, n * sizeof *r1);
    st = sls_project_opencl(cl, b, &opt, r1, m1);
    unsetenv("SWEEPLS_DEVICE_MEM_CAP");
    if (st != SLS_OK || memcmp(r0, r1, n * sizeof *r0) != 0 || memcmp(m0, m1, 3 * nin * sizeof *m0) != 0) {
      fprintf(stderr, "chunking: SWEEPLS_DEVICE_MEM_CAP=0.3M changed the results (%s)\n", sls_status_string(st));
      goto cleanup;
    }
  }
  opt.precision = SLS_PRECISION_DOUBLE;
  opt.device_mem_cap = 256; /* below any problem with a few pairs */
  st = sls_project_opencl(cl, b, &opt, r1, m1);
  if (st != SLS_ERR_DEVICE_MEMORY) {
    fprintf(stderr, "chunking: a 256-byte cap gave %s, expected device_memory\n", sls_status_string(st));
    goto cleanup;
  }
  printf("chunking: %zu problems identical with 200 KiB and 0.3 MiB caps (double, float); "
         "256 B cap -> device_memory\n",
         n);
  rc = 0;
cleanup:
  free(r0);
  free(r1);
  free(m0);
  free(m1);
  return rc;
}

/* The standalone batched SVD kernel, by invariants: in double the exact
 * Jacobi route, in float the approximate one of kernels/svd3.cl, whose
 * singular values are also compared with the reference's double SVD of the
 * same (float-rounded) matrices.  Tolerances, relative to s1: double
 * 64 eps for the reconstruction and the orthogonality; float 64 eps_float
 * (7.6e-6) for both and 16 eps_float for the singular values (measured:
 * see the printed line and docs/ALGORITHM.md). */
static int check_svd3(sls_opencl_t *cl, int dbl)
{
  static const char *const files[] = {"common.cl", "linalg3.cl", "svd3.cl", NULL};
  const size_t n = 20000;
  const size_t rs = dbl ? sizeof(double) : sizeof(float);
  const double eps = dbl ? 2.220446049250313e-16 : 1.1920929e-7;
  cl_context ctx = sls_opencl_context(cl);
  cl_command_queue q = sls_opencl_queue(cl);
  cl_device_id dev = sls_opencl_device(cl);
  cl_program prog = NULL;
  cl_kernel k = NULL;
  cl_mem ba = NULL, bs = NULL, bu = NULL, bv = NULL;
  double *A = NULL, *S = NULL, *U = NULL, *V = NULL;
  void *hbuf = NULL;
  char *src = NULL;
  const char *missing = NULL;
  cl_int err;
  sls_testgen_rng_t rng;
  size_t i, bad = 0, gsz;
  double worst_rec = 0, worst_orth = 0, worst_sv = 0;
  cl_uint un = (cl_uint)n;
  int rc = 1, a, c, j;

  A = malloc(9 * n * sizeof *A);
  S = malloc(3 * n * sizeof *S);
  U = malloc(9 * n * sizeof *U);
  V = malloc(9 * n * sizeof *V);
  hbuf = malloc(9 * n * rs);
  src = sls_kernels_concat(files, &missing);
  if (!A || !S || !U || !V || !hbuf || !src)
    goto cleanup;
  sls_testgen_seed(&rng, 77);
  for (i = 0; i < n; i++) {
    double *m = A + 9 * i, sc = pow(10.0, -6 + 12 * sls_testgen_uniform01(&rng));
    int type = (int)(i % 5);
    double g[18];
    for (j = 0; j < 18; j++)
      g[j] = 2 * sls_testgen_uniform01(&rng) - 1;
    for (a = 0; a < 3; a++)
      for (c = 0; c < 3; c++) {
        double v = 0;
        if (type <= 1)
          v = g[3 * a + c]; /* full rank */
        else if (type == 2)
          v = g[a] * g[3 + c] + g[6 + a] * g[9 + c]; /* rank 2 */
        else if (type == 3)
          v = g[a] * g[3 + c]; /* rank 1 */
        m[3 * a + c] = sc * v; /* type 4: zero */
        if (type == 4)
          m[3 * a + c] = 0;
      }
    for (j = 0; j < 9; j++) { /* the kernel takes planes: entry j of matrix i at j n + i */
      if (dbl)
        ((double *)hbuf)[j * n + i] = m[j];
      else {
        ((float *)hbuf)[j * n + i] = (float)m[j];
        m[j] = (float)m[j];
      }
    }
  }
  {
    const char *s = src;
    prog = clCreateProgramWithSource(ctx, 1, &s, NULL, &err);
  }
  if (!prog || clBuildProgram(prog, 1, &dev, dbl ? "-DSLS_DOUBLE=1" : "", NULL, NULL) != CL_SUCCESS)
    goto fail_cl;
  k = clCreateKernel(prog, "sls_svd3", &err);
  ba = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, 9 * n * rs, hbuf, &err);
  bs = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, 3 * n * rs, NULL, &err);
  bu = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, 9 * n * rs, NULL, &err);
  bv = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, 9 * n * rs, NULL, &err);
  if (!k || !ba || !bs || !bu || !bv)
    goto fail_cl;
  gsz = (n + 15) / 16 * 16;
  if (clSetKernelArg(k, 0, sizeof un, &un) != CL_SUCCESS || clSetKernelArg(k, 1, sizeof ba, &ba) != CL_SUCCESS ||
      clSetKernelArg(k, 2, sizeof bs, &bs) != CL_SUCCESS || clSetKernelArg(k, 3, sizeof bu, &bu) != CL_SUCCESS ||
      clSetKernelArg(k, 4, sizeof bv, &bv) != CL_SUCCESS ||
      clEnqueueNDRangeKernel(q, k, 1, NULL, &gsz, NULL, 0, NULL, NULL) != CL_SUCCESS)
    goto fail_cl;
#define SLS_READ_BACK(buf, dst, cnt)                                                                                   \
  do {                                                                                                                 \
    size_t z_;                                                                                                         \
    if (clEnqueueReadBuffer(q, buf, CL_TRUE, 0, (cnt)*rs, hbuf, 0, NULL, NULL) != CL_SUCCESS)                          \
      goto fail_cl;                                                                                                    \
    for (z_ = 0; z_ < (cnt); z_++)                                                                                     \
      (dst)[z_] = dbl ? ((double *)hbuf)[z_] : ((float *)hbuf)[z_];                                                    \
  } while (0)
  SLS_READ_BACK(bs, S, 3 * n);
  SLS_READ_BACK(bu, U, 9 * n);
  SLS_READ_BACK(bv, V, 9 * n);
#undef SLS_READ_BACK
  for (i = 0; i < n; i++) {
    const double *m = A + 9 * i;
    double s[3], u[9], v[9], amax = 0, rec = 0, orth = 0;
    for (j = 0; j < 3; j++)
      s[j] = S[j * n + i];
    for (j = 0; j < 9; j++) {
      u[j] = U[j * n + i];
      v[j] = V[j * n + i];
    }
    for (j = 0; j < 9; j++)
      amax = fmax(amax, fabs(m[j]));
    if (!(s[0] >= s[1] && s[1] >= s[2] && s[2] >= 0) || s[0] > 3 * amax + 1e-300) {
      if (bad++ < 5)
        fprintf(stderr, "svd3: matrix %zu: singular values %g %g %g not descending\n", i, s[0], s[1], s[2]);
    }
    for (a = 0; a < 3; a++)
      for (c = 0; c < 3; c++) {
        double r = 0, ou = 0, ov = 0;
        for (j = 0; j < 3; j++) {
          r += u[3 * a + j] * s[j] * v[3 * c + j];
          ou += u[3 * j + a] * u[3 * j + c];
          ov += v[3 * j + a] * v[3 * j + c];
        }
        rec = fmax(rec, fabs(r - m[3 * a + c]));
        orth = fmax(orth, fmax(fabs(ou - (a == c)), fabs(ov - (a == c))));
      }
    if (s[0] > 0)
      worst_rec = fmax(worst_rec, rec / s[0]);
    worst_orth = fmax(worst_orth, orth);
    if (!dbl) {
      double ru[9], rw[3], rv[9], d = 0;
      sls_reference_svd3(m, 1e-6, ru, rw, rv);
      for (j = 0; j < 3; j++)
        d = fmax(d, fabs(s[j] - rw[j]));
      if (rw[0] > 0)
        worst_sv = fmax(worst_sv, d / rw[0]);
      if (!(d <= 16 * eps * rw[0]) && bad++ < 5)
        fprintf(stderr, "svd3: matrix %zu (type %d): singular values off by %g (s1 %g)\n", i, (int)(i % 5), d, rw[0]);
    }
    if (!(rec <= 64 * eps * s[0]) || !(orth <= 64 * eps)) {
      if (bad++ < 5)
        fprintf(stderr, "svd3: matrix %zu (type %d): |A - U S V^T| = %g (s1 %g), orthogonality %g\n", i, (int)(i % 5),
                rec, s[0], orth);
    }
  }
  printf("sls_svd3 (%s): %zu matrices, max |A - U S V^T|/s1 = %.3g, max orthogonality error %.3g",
         dbl ? "double" : "float", n, worst_rec, worst_orth);
  if (!dbl)
    printf(", max |s_k - s_k(double reference)|/s1 = %.3g", worst_sv);
  printf(", %zu bad\n", bad);
  rc = bad ? 1 : 0;
  goto cleanup;
fail_cl:
  fprintf(stderr, "svd3: OpenCL failure\n");
cleanup:
  if (ba)
    clReleaseMemObject(ba);
  if (bs)
    clReleaseMemObject(bs);
  if (bu)
    clReleaseMemObject(bu);
  if (bv)
    clReleaseMemObject(bv);
  if (k)
    clReleaseKernel(k);
  if (prog)
    clReleaseProgram(prog);
  free(A);
  free(S);
  free(U);
  free(V);
  free(hbuf);
  free(src);
  return rc;
}

int main(int argc, char **argv)
{
  size_t n = 100000, nsub = 20000, p;
  sls_batch_t *bt = NULL;
  sls_batch_view_t v, vs;
  sls_opencl_t *cl = NULL;
  probinfo_t *info = NULL;
  sls_status_t st;
  int fails = 0, prec;
  double t0 = now_s(), tg;

  if (argc > 1)
    n = (size_t)strtoull(argv[1], NULL, 10);
  if (argc > 2)
    nsub = (size_t)strtoull(argv[2], NULL, 10);
  if (nsub > n)
    nsub = n;
  st = sls_opencl_new_auto(-1, log_cb, NULL, &cl);
  if (st == SLS_ERR_NO_PLATFORM) {
    fprintf(stderr, "no OpenCL device: skipping\n");
    return 77;
  }
  if (st != SLS_OK) {
    fprintf(stderr, "OpenCL set-up failed: %s\n", sls_status_string(st));
    return 1;
  }
  printf("device: %s (fp64 %s)\n", sls_opencl_device_name(cl), sls_opencl_has_fp64(cl) ? "yes" : "no");
  if (sls_batch_new(&bt) != SLS_OK || sls_testgen_mixed(bt, n, 20261213u) != SLS_OK) {
    fprintf(stderr, "generator failed\n");
    fails++;
    goto cleanup;
  }
  v = sls_batch_view(bt);
  info = calloc(n ? n : 1, sizeof *info);
  if (!info) {
    fails++;
    goto cleanup;
  }
  for (p = 0; p < n; p++)
    info_of(&v, p, &info[p]);
  tg = now_s() - t0;
  printf("generated %zu problems, %zu pairs, %zu inner points in %.2f s\n", n, sls_batch_view_npairs(&v),
         sls_batch_view_ninner(&v), tg);
  vs = v;
  vs.nproblems = nsub;
  for (prec = 0; prec < 2; prec++) {
    if (prec == 0 && !sls_opencl_has_fp64(cl)) {
      printf("device has no fp64: double comparisons skipped\n");
      continue;
    }
    fails += run_case(cl, bt, &v, info, SLS_FUNCTIONAL_H, prec);
    if (nsub) {
      fails += run_case(cl, bt, &vs, info, SLS_FUNCTIONAL_F, prec);
      fails += run_case(cl, bt, &vs, info, SLS_FUNCTIONAL_G, prec);
      fails += run_case(cl, bt, &vs, info, SLS_FUNCTIONAL_H_USER, prec);
    }
  }
  {
    sls_batch_view_t vc = v;
    vc.nproblems = n < 3000 ? n : 3000;
    fails += check_chunking(cl, &vc);
  }
  fails += (sls_opencl_has_fp64(cl) ? check_svd3(cl, 1) : 0) + check_svd3(cl, 0);
  printf("total wall time %.2f s\n", now_s() - t0);
cleanup:
  free(info);
  sls_batch_destroy(bt);
  sls_opencl_destroy(cl);
  if (fails) {
    fprintf(stderr, "test_opencl_vs_reference: %d configuration(s) failed\n", fails);
    return 1;
  }
  printf("test_opencl_vs_reference: all configurations within tolerance\n");
  return 0;
}
