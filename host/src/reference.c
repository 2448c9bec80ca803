/* Reference backend: scalar C in double, following the paper literally.
 *
 * Route (deliberately different from the kernels, which work from the 3x3
 * moments): the m x 3 matrix of centred source points is decomposed by
 * one-sided (Hestenes) Jacobi, A_F is assembled by eq. 12 from that SVD,
 * A_F is decomposed by the same one-sided Jacobi, and Table 1 picks uX, uY.
 * G and H-user are solved as the literal least-squares problems (the m x 3
 * matrix of shifted points, and the (m+1) x 3 matrix with the row uX).
 * Nothing here is shared with kernels/.
 */
#include <sweepls/sweepls.h>

#include "reference_internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Convergence of one-sided Jacobi: columns count as orthogonal when
 * |c_p . c_q| <= JACOBI_EPS * |c_p| |c_q|. */
#define JACOBI_EPS (4.0 * DBL_EPSILON)
#define JACOBI_MAX_SWEEPS 60

typedef struct ref_ws {
  size_t cap;  /* points */
  double *col; /* 3 columns of cap + 1 entries: the matrix being orthogonalised */
  double *xh;  /* 3 * cap: centred x */
  double *yh;  /* 3 * cap: centred y */
} ref_ws_t;

static int ws_reserve(ref_ws_t *ws, size_t m)
{
  double *c, *x, *y;
  if (m <= ws->cap)
    return 0;
  if (m > ((size_t)-1) / (4 * sizeof(double)) - 1)
    return -1;
  c = realloc(ws->col, 3 * (m + 1) * sizeof(double));
  if (!c)
    return -1;
  ws->col = c;
  x = realloc(ws->xh, 3 * m * sizeof(double));
  if (!x)
    return -1;
  ws->xh = x;
  y = realloc(ws->yh, 3 * m * sizeof(double));
  if (!y)
    return -1;
  ws->yh = y;
  ws->cap = m;
  return 0;
}

/* One-sided Jacobi on an n x 3 matrix held as three columns col[k*stride ..].
 * On return the columns hold M V (mutually orthogonal), w[k] their norms,
 * sorted so that w[0] >= w[1] >= w[2]; V is row-major 3x3 with the right
 * singular vectors as columns. */
static void svd_onesided(double *col, size_t n, size_t stride, double w[3], double V[9])
{
  static const int P[3] = {0, 0, 1}, Q[3] = {1, 2, 2};
  int sweep, k, a, b;
  size_t i;
  memset(V, 0, 9 * sizeof(double));
  V[0] = V[4] = V[8] = 1.0;
  for (sweep = 0; sweep < JACOBI_MAX_SWEEPS; sweep++) {
    int rotated = 0;
    for (k = 0; k < 3; k++) {
      double *cp = col + (size_t)P[k] * stride, *cq = col + (size_t)Q[k] * stride;
      double alpha = 0, beta = 0, gamma = 0, zeta, t, cs, sn;
      for (i = 0; i < n; i++) {
        alpha += cp[i] * cp[i];
        beta += cq[i] * cq[i];
        gamma += cp[i] * cq[i];
      }
      if (gamma == 0.0 || fabs(gamma) <= JACOBI_EPS * sqrt(alpha) * sqrt(beta))
        continue;
      rotated = 1;
      zeta = (beta - alpha) / (2.0 * gamma);
      t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + hypot(1.0, zeta));
      cs = 1.0 / hypot(1.0, t);
      sn = cs * t;
      for (i = 0; i < n; i++) {
        double u = cp[i], v = cq[i];
        cp[i] = cs * u - sn * v;
        cq[i] = sn * u + cs * v;
      }
      for (i = 0; i < 3; i++) {
        double u = V[3 * i + P[k]], v = V[3 * i + Q[k]];
        V[3 * i + P[k]] = cs * u - sn * v;
        V[3 * i + Q[k]] = sn * u + cs * v;
      }
    }
    if (!rotated)
      break;
  }
  for (k = 0; k < 3; k++) {
    double s = 0;
    for (i = 0; i < n; i++)
      s += col[(size_t)k * stride + i] * col[(size_t)k * stride + i];
    w[k] = sqrt(s);
  }
  /* sort descending: three compare-and-swaps */
  for (a = 0; a < 2; a++)
    for (b = 0; b < 2 - a; b++)
      if (w[b] < w[b + 1]) {
        double tw = w[b];
        w[b] = w[b + 1];
        w[b + 1] = tw;
        for (i = 0; i < n; i++) {
          double tc = col[(size_t)b * stride + i];
          col[(size_t)b * stride + i] = col[(size_t)(b + 1) * stride + i];
          col[(size_t)(b + 1) * stride + i] = tc;
        }
        for (i = 0; i < 3; i++) {
          double tv = V[3 * i + b];
          V[3 * i + b] = V[3 * i + b + 1];
          V[3 * i + b + 1] = tv;
        }
      }
}

static int rank_of(const double w[3], double tau)
{
  int k, r = 0;
  if (!(w[0] > 0))
    return 0;
  for (k = 0; k < 3; k++)
    r += w[k] > tau * w[0];
  return r;
}

/* Minimum-norm least squares: given the n x 3 source matrix S (rows s_i, in
 * col as three columns of stride `stride`, destroyed) and the n targets
 * T (rows t_i + toff, 3 doubles each, row stride 3, toff optional, plus
 * one optional extra row `textra` for row n-1 when non-NULL), returns A = T^T S^{+T}, i.e. the A
 * minimising sum |t_i - A s_i|^2, eq. 12: A = T U W+ V^T = sum_k (T b_k / w_k^2) v_k^T
 * with b_k = S v_k.  Singular values of S go to w; its rank (rule tau) is
 * returned. */
static int lsq_fit(double *col, size_t n, size_t stride, const double *T, const double *toff, const double *textra,
                   double tau, double A[9], double w[3])
{
  double V[9];
  int r, k, a, c;
  size_t i;
  svd_onesided(col, n, stride, w, V);
  r = rank_of(w, tau);
  memset(A, 0, 9 * sizeof(double));
  for (k = 0; k < r; k++) {
    const double *bk = col + (size_t)k * stride;
    double tb[3] = {0, 0, 0};
    size_t nt = textra ? n - 1 : n;
    for (i = 0; i < nt; i++)
      for (a = 0; a < 3; a++)
        tb[a] += (toff ? T[3 * i + a] + toff[a] : T[3 * i + a]) * bk[i];
    if (textra)
      for (a = 0; a < 3; a++)
        tb[a] += textra[a] * bk[n - 1];
    for (a = 0; a < 3; a++)
      for (c = 0; c < 3; c++)
        A[3 * a + c] += tb[a] / (w[k] * w[k]) * V[3 * c + k];
  }
  return r;
}

/* SVD of a 3x3 matrix M = U diag(w) V^T by one-sided Jacobi on its columns.
 * U's third column is completed as u1 x u2 when w3 is (numerically) zero,
 * so U is always orthogonal when rank >= 2. */
static void svd3_ref(const double M[9], double tau, double U[9], double w[3], double V[9])
{
  double col[9];
  int k, a;
  for (a = 0; a < 3; a++)
    for (k = 0; k < 3; k++)
      col[3 * k + a] = M[3 * a + k]; /* column k, row a */
  svd_onesided(col, 3, 3, w, V);
  for (k = 0; k < 3; k++)
    for (a = 0; a < 3; a++)
      U[3 * a + k] = w[k] > 0 ? col[3 * k + a] / w[k] : 0.0;
  if (!(w[2] > tau * w[0]) && w[1] > tau * w[0]) {
    U[2] = U[3] * U[7] - U[6] * U[4];
    U[5] = U[6] * U[1] - U[0] * U[7];
    U[8] = U[0] * U[4] - U[3] * U[1];
  }
}

void sls_reference_svd3(const double M[9], double tau, double U[9], double w[3], double V[9])
{
  svd3_ref(M, tau, U, w, V);
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void cross3(const double *a, const double *b, double *o)
{
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

static void matvec3(const double A[9], const double v[3], double o[3])
{
  int r;
  for (r = 0; r < 3; r++)
    o[r] = A[3 * r] * v[0] + A[3 * r + 1] * v[1] + A[3 * r + 2] * v[2];
}

static int all_finite(const double *v, size_t n)
{
  size_t i;
  for (i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return 0;
  return 1;
}

/* Pseudo-area (Definition 3) of the multi-loop from centred points, and the
 * loop scale (1/m) sum |p_i|^2 that the zero test is measured against. */
static void pseudo_area(const sls_batch_view_t *b, size_t p, const double *ph, size_t first, double a[3], double *scale)
{
  size_t l, i, m = 0;
  double s = 0;
  a[0] = a[1] = a[2] = 0;
  for (l = b->loop_ptr[p]; l < b->loop_ptr[p + 1]; l++) {
    size_t s0 = b->pair_ptr[l] - first, s1 = b->pair_ptr[l + 1] - first;
    for (i = s0; i < s1; i++) {
      size_t j = (i + 1 < s1) ? i + 1 : s0;
      double c[3];
      cross3(ph + 3 * i, ph + 3 * j, c);
      a[0] += c[0];
      a[1] += c[1];
      a[2] += c[2];
      s += dot3(ph + 3 * i, ph + 3 * i);
      m++;
    }
  }
  *scale = m ? s / (double)m : 0.0;
}

static void normalise(const double *a, double *n)
{
  double len = sqrt(dot3(a, a));
  n[0] = a[0] / len;
  n[1] = a[1] / len;
  n[2] = a[2] / len;
}

static void fail(sls_result_t *r, sls_status_t st)
{
  sls_case_t k = (st == SLS_DEGENERATE && r->kase == SLS_CASE_3C) ? SLS_CASE_3C : SLS_CASE_NONE;
  memset(r, 0, sizeof *r);
  r->status = st;
  r->kase = k;
}

/* The frame of one problem: its first points x0, y0 (x, y point at them),
 * the centroids' offsets from them, Knupp's shift. */
typedef struct ref_frame {
  const double *x, *y;
  size_t m, first;
  double mx[3], my[3]; /* cX - x0, cY - y0 */
  double d[3];         /* cY - cX */
} ref_frame_t;

/* The map phi(z) = A (z - cc) + ee of a problem, with what its residual and
 * its inner points need: pr = cc - x0, and the offsets of the fit's points,
 * x - cc = x^ + off_x, y - ee = y^ + off_y. */
typedef struct ref_map {
  double A[9], cc[3], ee[3], pr[3], off_x[3], off_y[3];
} ref_map_t;

/* too_few_points, bad_value or ok, in the reference's order. */
static sls_status_t check_input(const sls_batch_view_t *b, const sls_options_t *opt, size_t p, const ref_frame_t *f)
{
  const size_t nz = b->inner_ptr[p + 1] - b->inner_ptr[p];
  size_t l;
  if (b->loop_ptr[p + 1] == b->loop_ptr[p] || f->m < 3)
    return SLS_TOO_FEW_POINTS;
  for (l = b->loop_ptr[p]; l < b->loop_ptr[p + 1]; l++)
    if (b->pair_ptr[l + 1] - b->pair_ptr[l] < 3)
      return SLS_TOO_FEW_POINTS;
  if (!all_finite(f->x, 3 * f->m) || !all_finite(f->y, 3 * f->m) ||
      (nz && !all_finite(b->z + 3 * b->inner_ptr[p], 3 * nz)) ||
      (opt->functional == SLS_FUNCTIONAL_H_USER && (!b->u || !all_finite(b->u + 6 * p, 6))))
    return SLS_BAD_VALUE;
  return SLS_OK;
}

/* Centroids as first point + mean offset, so large offsets cost nothing;
 * Knupp's shift cY - cX in the shifted frame too: the first points'
 * difference (exact for nearby layers) plus the mean offsets, never the
 * difference of two large centroids; and the centred points as
 * (x - x0) - (cX - x0): x - cX with the rounded absolute centroid would
 * carry its rounding, eps |cX|, into every point. */
static void centre(ref_frame_t *f, ref_ws_t *ws, sls_result_t *r)
{
  const double *x = f->x, *y = f->y;
  size_t i;
  int a;
  for (a = 0; a < 3; a++) {
    double sx = 0, sy = 0;
    for (i = 0; i < f->m; i++) {
      sx += x[3 * i + a] - x[a];
      sy += y[3 * i + a] - y[a];
    }
    f->mx[a] = sx / (double)f->m;
    f->my[a] = sy / (double)f->m;
    r->cX[a] = x[a] + f->mx[a];
    r->cY[a] = y[a] + f->my[a];
    f->d[a] = (y[a] - x[a]) + (f->my[a] - f->mx[a]);
  }
  for (i = 0; i < f->m; i++)
    for (a = 0; a < 3; a++) {
      ws->xh[3 * i + a] = (x[3 * i + a] - x[a]) - f->mx[a];
      ws->yh[3 * i + a] = (y[3 * i + a] - y[a]) - f->my[a];
    }
}

/* Table 1, STEP 3 and 4: uX, uY from the pseudo-normals (3a) or the SVD of
 * A_F (3b), then A = A_F (I - uX uX^T) + uY uX^T. */
static sls_status_t fit_h(const sls_batch_view_t *b, size_t p, const ref_ws_t *ws, const ref_frame_t *f, double tau,
                          const double AF[9], const double UF[9], const double VF[9], int rF, sls_result_t *r,
                          ref_map_t *mp)
{
  double aX[3], aY[3], sX, sY, nX[3], nY[3], ux[3], uy[3];
  int a, c;
  if (rF <= 1) {
    r->kase = SLS_CASE_3C;
    return SLS_DEGENERATE;
  }
  pseudo_area(b, p, ws->xh, f->first, aX, &sX);
  pseudo_area(b, p, ws->yh, f->first, aY, &sY);
  if (!(sqrt(dot3(aX, aX)) > tau * sX) || !(sqrt(dot3(aY, aY)) > tau * sY))
    return SLS_NO_PSEUDO_NORMAL;
  normalise(aX, nX);
  normalise(aY, nY);
  if (rF == 3) { /* STEP 3a */
    memcpy(ux, nX, sizeof ux);
    memcpy(uy, nY, sizeof uy);
    r->kase = SLS_CASE_3A;
  } else { /* STEP 3b: kernel of A_F and the complement of its range */
    double sx, sy;
    for (a = 0; a < 3; a++) {
      ux[a] = VF[3 * a + 2];
      uy[a] = UF[3 * a + 2];
    }
    sx = dot3(ux, nX);
    sy = dot3(uy, nY);
    if (fabs(sx) < SLS_ORIENTATION_MIN || fabs(sy) < SLS_ORIENTATION_MIN)
      return SLS_NO_ORIENTATION;
    for (a = 0; a < 3; a++) {
      ux[a] = sx < 0 ? -ux[a] : ux[a];
      uy[a] = sy < 0 ? -uy[a] : uy[a];
    }
    r->kase = SLS_CASE_3B;
  }
  /* STEP 4: A = A_F (I - uX uX^T) + uY uX^T */
  for (a = 0; a < 3; a++) {
    double afu = AF[3 * a] * ux[0] + AF[3 * a + 1] * ux[1] + AF[3 * a + 2] * ux[2];
    for (c = 0; c < 3; c++)
      mp->A[3 * a + c] = AF[3 * a + c] - afu * ux[c] + uy[a] * ux[c];
  }
  memcpy(r->uX, ux, sizeof ux);
  memcpy(r->uY, uy, sizeof uy);
  return SLS_OK;
}

/* G (eq. 7): the least squares of y~ = y^ + d on x~ = x^ + d. */
static sls_status_t fit_g(ref_ws_t *ws, const ref_frame_t *f, double tau, sls_result_t *r, ref_map_t *mp)
{
  double wG[3], UG[9], VG[9];
  size_t i;
  int a;
  for (a = 0; a < 3; a++)
    for (i = 0; i < f->m; i++)
      ws->col[(size_t)a * f->m + i] = ws->xh[3 * i + a] + f->d[a];
  if (lsq_fit(ws->col, f->m, f->m, ws->yh, f->d, NULL, tau, mp->A, wG) < 3)
    return SLS_SINGULAR;
  svd3_ref(mp->A, tau, UG, wG, VG);
  memcpy(r->sigma, wG, sizeof wG);
  /* phi_G(z) = A_G (z - 2cX + cY) + cX; the offsets of the fit's points
   * from cc and ee are d itself */
  for (a = 0; a < 3; a++) {
    mp->cc[a] = r->cX[a] - f->d[a];
    mp->ee[a] = r->cX[a];
    mp->pr[a] = f->mx[a] - f->d[a];
    mp->off_x[a] = mp->off_y[a] = f->d[a];
  }
  r->kase = SLS_CASE_G;
  return SLS_OK;
}

/* H with the caller's uX, uY (eq. 8): the least squares over the m pairs
 * plus the pair (uX, uY). */
static sls_status_t fit_hu(const sls_batch_view_t *b, size_t p, ref_ws_t *ws, const ref_frame_t *f, double tau,
                           sls_result_t *r, ref_map_t *mp)
{
  const double *ux = b->u + 6 * p, *uy = b->u + 6 * p + 3;
  const size_t m = f->m;
  double wH[3];
  size_t i;
  int a;
  for (a = 0; a < 3; a++) {
    for (i = 0; i < m; i++)
      ws->col[(size_t)a * (m + 1) + i] = ws->xh[3 * i + a];
    ws->col[(size_t)a * (m + 1) + m] = ux[a];
  }
  if (lsq_fit(ws->col, m + 1, m + 1, ws->yh, NULL, uy, tau, mp->A, wH) < 3)
    return SLS_SINGULAR;
  memcpy(r->uX, ux, 3 * sizeof(double));
  memcpy(r->uY, uy, 3 * sizeof(double));
  r->kase = SLS_CASE_H_USER;
  return SLS_OK;
}

/* t, the RMS residual and the mapped inner points of a map. */
static void finish(const sls_batch_view_t *b, size_t p, const ref_ws_t *ws, const ref_frame_t *f, const ref_map_t *mp,
                   sls_result_t *r, double *mapped)
{
  const size_t nz = b->inner_ptr[p + 1] - b->inner_ptr[p];
  double Ac[3], sum = 0;
  size_t i;
  int a;
  memcpy(r->A, mp->A, sizeof r->A);
  matvec3(mp->A, mp->cc, Ac);
  for (a = 0; a < 3; a++)
    r->t[a] = mp->ee[a] - Ac[a];
  for (i = 0; i < f->m; i++) {
    double dx[3], Adx[3];
    for (a = 0; a < 3; a++)
      dx[a] = ws->xh[3 * i + a] + mp->off_x[a];
    matvec3(mp->A, dx, Adx);
    for (a = 0; a < 3; a++) {
      double e = ws->yh[3 * i + a] + mp->off_y[a] - Adx[a];
      sum += e * e;
    }
  }
  r->rms = sqrt(sum / (double)f->m);
  /* inner points: A (z - cc) + ee, with z - cc = (z - x0) - (cc - x0):
   * the differences first, so that large offsets cancel exactly */
  for (i = 0; i < nz; i++) {
    const double *z = b->z + 3 * (b->inner_ptr[p] + i);
    double *o = mapped + 3 * (b->inner_ptr[p] + i), dz[3];
    for (a = 0; a < 3; a++)
      dz[a] = (z[a] - f->x[a]) - mp->pr[a];
    matvec3(mp->A, dz, o);
    for (a = 0; a < 3; a++)
      o[a] += mp->ee[a];
  }
  r->status = SLS_OK;
}

/* One problem.  Returns -1 on allocation failure, else 0 (outcome in r). */
static int project_one(const sls_batch_view_t *b, const sls_options_t *opt, double tau, size_t p, ref_ws_t *ws,
                       sls_result_t *r, double *mapped)
{
  ref_frame_t f;
  ref_map_t mp;
  double AF[9], wX[3], UF[9], wF[3], VF[9];
  sls_status_t st;
  size_t i;
  int a, rF;
  memset(r, 0, sizeof *r);
  f.first = b->pair_ptr[b->loop_ptr[p]];
  f.m = b->pair_ptr[b->loop_ptr[p + 1]] - f.first;
  f.x = b->x + 3 * f.first;
  f.y = b->y + 3 * f.first;
  if ((st = check_input(b, opt, p, &f)) != SLS_OK) {
    fail(r, st);
    return 0;
  }
  if (ws_reserve(ws, f.m + 1))
    return -1;
  centre(&f, ws, r);
  /* STEP 1: A_F = Y^ U W+ V^T from the SVD of the m x 3 matrix X^^T */
  for (a = 0; a < 3; a++)
    for (i = 0; i < f.m; i++)
      ws->col[(size_t)a * f.m + i] = ws->xh[3 * i + a];
  lsq_fit(ws->col, f.m, f.m, ws->yh, NULL, NULL, tau, AF, wX);
  /* STEP 2: SVD of A_F */
  svd3_ref(AF, tau, UF, wF, VF);
  rF = rank_of(wF, tau);
  memcpy(r->sigma, wF, sizeof wF);
  memcpy(mp.A, AF, sizeof AF);
  memcpy(mp.cc, r->cX, sizeof mp.cc);
  memcpy(mp.ee, r->cY, sizeof mp.ee);
  memcpy(mp.pr, f.mx, sizeof mp.pr);
  memset(mp.off_x, 0, sizeof mp.off_x);
  memset(mp.off_y, 0, sizeof mp.off_y);
  switch (opt->functional) {
  case SLS_FUNCTIONAL_F:
    r->kase = SLS_CASE_F;
    st = rF <= 1 ? SLS_DEGENERATE : SLS_OK;
    break;
  case SLS_FUNCTIONAL_H: st = fit_h(b, p, ws, &f, tau, AF, UF, VF, rF, r, &mp); break;
  case SLS_FUNCTIONAL_G: st = fit_g(ws, &f, tau, r, &mp); break;
  case SLS_FUNCTIONAL_H_USER: st = fit_hu(b, p, ws, &f, tau, r, &mp); break;
  default: st = SLS_ERR_INVALID_ARGUMENT;
  }
  if (st != SLS_OK)
    fail(r, st);
  else
    finish(b, p, ws, &f, &mp, r, mapped);
  return 0;
}

sls_status_t sls_project_reference(const sls_batch_view_t *b, const sls_options_t *opt, sls_result_t *results,
                                   double *mapped)
{
  sls_options_t defaults;
  ref_ws_t ws = {0, NULL, NULL, NULL};
  sls_status_t st = SLS_OK;
  double tau;
  size_t p, j;

  if (!opt) {
    sls_options_init(&defaults);
    opt = &defaults;
  }
  st = sls_batch_view_validate(b);
  if (st != SLS_OK)
    goto cleanup;
  if ((!results && b->nproblems) || (!mapped && sls_batch_view_ninner(b)) || !(opt->tau >= 0) ||
      (opt->functional == SLS_FUNCTIONAL_H_USER && !b->u && b->nproblems)) {
    st = SLS_ERR_INVALID_ARGUMENT;
    goto cleanup;
  }
  tau = sls_options_effective_tau(opt);
  for (p = 0; p < b->nproblems; p++) {
    sls_result_t *r = &results[p];
    if (project_one(b, opt, tau, p, &ws, r, mapped)) {
      st = SLS_ERR_NO_MEMORY;
      goto cleanup;
    }
    if (r->status != SLS_OK)
      for (j = 3 * b->inner_ptr[p]; j < 3 * b->inner_ptr[p + 1]; j++)
        mapped[j] = NAN;
  }
cleanup:
  free(ws.col);
  free(ws.xh);
  free(ws.yh);
  return st;
}
