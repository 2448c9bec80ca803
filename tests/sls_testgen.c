/* Deterministic random problems; see sls_testgen.h. */
#include "sls_testgen.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *const kind_names[SLS_TG_KIND_COUNT] = {"nonplanar", "planarX", "planarY", "planarXY",  "nearAbove",
                                                          "nearBelow", "holes",   "rigid",   "collinear", "figure8",
                                                          "noOrient",  "tooFew",  "badValue"};

void sls_testgen_seed(sls_testgen_rng_t *r, uint64_t seed) { r->s = seed ^ 0x9E3779B97F4A7C15ull; }

uint64_t sls_testgen_next(sls_testgen_rng_t *r)
{
  uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double sls_testgen_uniform01(sls_testgen_rng_t *r)
{
  return (double)(sls_testgen_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

static double unif(sls_testgen_rng_t *r, double a, double b) { return a + (b - a) * sls_testgen_uniform01(r); }

static double gauss(sls_testgen_rng_t *r)
{
  double u1 = sls_testgen_uniform01(r), u2 = sls_testgen_uniform01(r);
  if (u1 < 1e-300)
    u1 = 1e-300;
  return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

const char *sls_testgen_kind_name(sls_testgen_kind_t k)
{
  return ((int)k >= 0 && k < SLS_TG_KIND_COUNT) ? kind_names[k] : "unknown";
}

int sls_testgen_kind_of(const char *name)
{
  int k;
  if (!name)
    return -1;
  for (k = 0; k < SLS_TG_KIND_COUNT; k++) {
    size_t n = strlen(kind_names[k]);
    if (strncmp(name, kind_names[k], n) == 0 && name[n] == '_')
      return k;
  }
  return -1;
}

/* Random rotation from a random unit quaternion. */
static void rand_rotation(sls_testgen_rng_t *r, double R[9])
{
  double q0 = gauss(r), q1 = gauss(r), q2 = gauss(r), q3 = gauss(r);
  double n = sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
  q0 /= n;
  q1 /= n;
  q2 /= n;
  q3 /= n;
  R[0] = 1 - 2 * (q2 * q2 + q3 * q3);
  R[1] = 2 * (q1 * q2 - q0 * q3);
  R[2] = 2 * (q1 * q3 + q0 * q2);
  R[3] = 2 * (q1 * q2 + q0 * q3);
  R[4] = 1 - 2 * (q1 * q1 + q3 * q3);
  R[5] = 2 * (q2 * q3 - q0 * q1);
  R[6] = 2 * (q1 * q3 - q0 * q2);
  R[7] = 2 * (q2 * q3 + q0 * q1);
  R[8] = 1 - 2 * (q1 * q1 + q2 * q2);
}

static void mat_vec(const double M[9], const double v[3], double o[3])
{
  int a;
  for (a = 0; a < 3; a++)
    o[a] = M[3 * a] * v[0] + M[3 * a + 1] * v[1] + M[3 * a + 2] * v[2];
}

static void mat_mul(const double A[9], const double B[9], double C[9])
{
  int r, c;
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++)
      C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

static void unit_tilt(sls_testgen_rng_t *r, const double R[9], double out[3])
{
  double l[3] = {0.3 * gauss(r), 0.3 * gauss(r), 1.0}, n;
  mat_vec(R, l, out);
  n = sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
  out[0] /= n;
  out[1] /= n;
  out[2] /= n;
}

typedef struct shape {
  double bu, bv;   /* semi-axes */
  double wob, wph; /* radius wobble amplitude and phase */
  int wk;          /* wobble frequency */
  double hx, hy;   /* bump amplitudes for X and Y (0 = planar) */
  double hph;      /* bump phase */
  double tilt;     /* extra h = tilt * cos(theta) term (NO_ORIENT) */
  int exact;       /* uniform theta grid, pure ellipse */
} shape_t;

#define TG_MAX_LOOPS 4

sls_status_t sls_testgen_problem(sls_batch_t *b, sls_testgen_kind_t kind, size_t m, size_t q, size_t index,
                                 sls_testgen_rng_t *rng)
{
  char name[64];
  shape_t sh;
  double R0[9], R1[9], E[9], M[9], o[3], oy[3], s, sy, noise = 0, ratio;
  size_t nl = 1, cnt[TG_MAX_LOOPS], i, l, total;
  double cu[TG_MAX_LOOPS], cv[TG_MAX_LOOPS], rad[TG_MAX_LOOPS];
  int dir[TG_MAX_LOOPS];
  double lx[3 * 64], ly[3 * 64];
  sls_status_t st;
  int a, affine = 1, bad_at = -1;

  memset(&sh, 0, sizeof sh);
  sh.bu = 1.0;
  sh.bv = unif(rng, 0.3, 1.0);
  sh.wob = unif(rng, 0, 0.25);
  sh.wph = unif(rng, 0, 2 * M_PI);
  sh.wk = 2 + (int)(sls_testgen_next(rng) % 4);
  sh.hph = unif(rng, 0, 2 * M_PI);
  {
    double amp = unif(rng, 0.1, 0.8);
    sh.hx = amp;
    sh.hy = amp * unif(rng, 0.5, 1.5);
  }
  switch (kind) {
  case SLS_TG_PLANAR_X: sh.hx = 0; break;
  case SLS_TG_PLANAR_Y: sh.hy = 0; break;
  case SLS_TG_PLANAR_XY:
  case SLS_TG_COLLINEAR: sh.hx = sh.hy = 0; break;
  case SLS_TG_FIGURE8:
    /* an even uniform grid makes the two lobes cancel exactly */
    sh.hx = sh.hy = 0;
    sh.exact = 1;
    m += m & 1;
    if (m < 6)
      m = 6;
    break;
  case SLS_TG_NEAR_ABOVE:
  case SLS_TG_NEAR_BELOW:
    /* on a uniform grid of n >= 5 angles cos(2 theta) is orthogonal to 1,
     * cos theta and sin theta, so for the pure ellipse (bu = 1 >= bv) the
     * singular values of the centred X are sqrt(n/2) (1, bv, h) exactly:
     * w3/w1 = h */
    sh.exact = 1;
    sh.bv = unif(rng, 0.5, 0.9);
    sh.hx = sh.hy = kind == SLS_TG_NEAR_ABOVE ? 5e-6 : 2e-7;
    if (m < 8)
      m = 8;
    break;
  case SLS_TG_NO_ORIENT:
    /* Y = X with its u coordinate dropped (a rank-2 map whose kernel e_u is
     * almost in X's plane: the small tilt makes |uX.nX| about 1e-4) */
    sh.hy = sh.hx = 0.2;
    sh.tilt = 1e-4;
    sh.wob = 0;
    sh.bv = 1.0;
    if (m < 12)
      m = 12;
    break;
  case SLS_TG_RIGID:
    affine = 0;
    sh.hy = sh.hx;
    break;
  default: break;
  }
  if (m < 3 && kind != SLS_TG_TOO_FEW)
    m = 3;

  /* loops */
  cnt[0] = m;
  cu[0] = cv[0] = 0;
  rad[0] = 1;
  dir[0] = 1;
  if (kind == SLS_TG_HOLES) {
    size_t nh = 1 + (size_t)(sls_testgen_next(rng) % 3), rest;
    if (m < 8 + 3 * nh)
      m = 8 + 3 * nh;
    sh.wob = 0;
    nl = 1 + nh;
    rest = m / 2;
    cnt[0] = m - rest;
    for (l = 1; l < nl; l++) {
      cnt[l] = rest / nh + (l <= rest % nh ? 1 : 0);
      rad[l] = 0.12;
      dir[l] = -1;
      cu[l] = 0.5 * cos(2 * M_PI * (double)l / (double)nh);
      cv[l] = 0.5 * sh.bv * sin(2 * M_PI * (double)l / (double)nh);
    }
  }
  if (kind == SLS_TG_TOO_FEW) {
    if (sls_testgen_next(rng) & 1) {
      cnt[0] = 2;
    } else {
      nl = 2;
      cnt[0] = m < 3 ? 3 : m;
      cnt[1] = 2;
      rad[1] = 0.1;
      dir[1] = -1;
      cu[1] = cv[1] = 0;
    }
  }

  /* placement */
  s = pow(10.0, unif(rng, -6, 6));
  if (sls_testgen_uniform01(rng) < 0.3)
    s = pow(10.0, unif(rng, -1, 1));
  rand_rotation(rng, R0);
  rand_rotation(rng, R1);
  ratio = (kind == SLS_TG_NEAR_ABOVE || kind == SLS_TG_NEAR_BELOW) ? 1e5 : 1e7;
  {
    double mag = sls_testgen_uniform01(rng) < 0.3 ? 0.0 : pow(10.0, unif(rng, -1, 6));
    double g[3] = {gauss(rng), gauss(rng), gauss(rng)};
    double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (mag > s * ratio)
      mag = s * ratio;
    for (a = 0; a < 3; a++)
      o[a] = mag * g[a] / gn;
  }
  /* the next layer: offset along the local normal by a fraction of the size */
  {
    double lo[3] = {unif(rng, -0.2, 0.2), unif(rng, -0.2, 0.2), unif(rng, 0.1, 2.0)}, w[3];
    mat_vec(R0, lo, w);
    for (a = 0; a < 3; a++)
      oy[a] = o[a] + s * w[a];
  }
  sy = affine ? s * unif(rng, 0.5, 2.0) : s;
  for (a = 0; a < 9; a++)
    E[a] = (a % 4 == 0) ? 1.0 : 0.0;
  if (affine)
    for (a = 0; a < 9; a++)
      E[a] += unif(rng, -0.2, 0.2);
  if (kind == SLS_TG_NO_ORIENT) {
    for (a = 0; a < 9; a++)
      E[a] = 0;
    E[4] = E[8] = 1; /* drops u */
    memcpy(R1, R0, sizeof R1);
    sy = s;
  }
  /* X = o + s R0 L, Y = oy + sy R1 E L' (L, L' the local loops) */
  mat_mul(R1, E, M);
  if (kind == SLS_TG_NONPLANAR || kind == SLS_TG_PLANAR_X || kind == SLS_TG_PLANAR_Y || kind == SLS_TG_PLANAR_XY ||
      kind == SLS_TG_HOLES)
    noise = pow(10.0, unif(rng, -10, -4));
  if (kind == SLS_TG_BAD_VALUE)
    bad_at = (int)(sls_testgen_next(rng) % 3);

  snprintf(name, sizeof name, "%s_%zu", sls_testgen_kind_name(kind), index);
  if ((st = sls_batch_begin_problem(b, name)) != SLS_OK)
    return st;
  total = 0;
  for (l = 0; l < nl; l++) {
    size_t done = 0;
    if ((st = sls_batch_begin_loop(b)) != SLS_OK)
      return st;
    /* points are made in blocks of 64 to bound the local arrays */
    while (done < cnt[l]) {
      size_t n = cnt[l], k0 = done, blk = n - done < 64 ? n - done : 64, j;
      for (j = 0; j < blk; j++) {
        size_t idx = k0 + j;
        double th = 2 * M_PI * ((double)idx + (sh.exact ? 0.0 : unif(rng, -0.3, 0.3))) / (double)n;
        double rr, u, v, hb;
        th *= dir[l];
        rr = sh.exact ? 1.0 : 1.0 + sh.wob * sin(sh.wk * th + sh.wph);
        u = cu[l] + rad[l] * rr * sh.bu * cos(th);
        v = cv[l] + rad[l] * rr * sh.bv * sin(th);
        if (kind == SLS_TG_FIGURE8) {
          u = cos(th);
          v = 0.5 * sin(2 * th);
        } else if (kind == SLS_TG_COLLINEAR) {
          v = 0;
          u = cos(th) + 0.1 * cos(3 * th);
        }
        hb = sh.exact ? cos(2 * th) : sin(2 * th + sh.hph);
        if (nl > 1 && !sh.exact)
          hb = sin(2 * atan2(v, u) + sh.hph) * (u * u + v * v);
        lx[3 * j] = u;
        lx[3 * j + 1] = v;
        lx[3 * j + 2] = sh.hx * hb + sh.tilt * cos(th);
        ly[3 * j] = u + noise * gauss(rng);
        ly[3 * j + 1] = v + noise * gauss(rng);
        ly[3 * j + 2] = sh.hy * hb + sh.tilt * cos(th) + ((sh.hy != 0) ? noise * gauss(rng) : 0.0);
      }
      for (j = 0; j < blk; j++) {
        double X[3], Y[3], w[3];
        mat_vec(R0, lx + 3 * j, w);
        for (a = 0; a < 3; a++)
          X[a] = o[a] + s * w[a];
        mat_vec(M, ly + 3 * j, w);
        for (a = 0; a < 3; a++)
          Y[a] = oy[a] + sy * w[a];
        if (bad_at >= 0 && total == cnt[0] / 2) {
          if (bad_at == 0)
            X[1] = NAN;
          else if (bad_at == 1)
            Y[2] = INFINITY;
        }
        if ((st = sls_batch_add_pair(b, X, Y)) != SLS_OK)
          return st;
        total++;
      }
      done += blk;
    }
  }
  for (i = 0; i < q; i++) {
    double lz[3], w[3], Z[3];
    double th = unif(rng, 0, 2 * M_PI), rr = 0.7 * sqrt(sls_testgen_uniform01(rng));
    lz[0] = rr * cos(th);
    lz[1] = rr * sh.bv * sin(th);
    lz[2] = sh.hx * rr * rr * sin(2 * th + sh.hph);
    mat_vec(R0, lz, w);
    for (a = 0; a < 3; a++)
      Z[a] = o[a] + s * w[a];
    if (bad_at == 2 && i == 0)
      Z[0] = NAN;
    if ((st = sls_batch_add_inner(b, Z)) != SLS_OK)
      return st;
  }
  if (bad_at == 2 && q == 0) {
    double Z[3] = {NAN, 0, 0};
    if ((st = sls_batch_add_inner(b, Z)) != SLS_OK)
      return st;
  }
  {
    double ux[3], uy[3];
    unit_tilt(rng, R0, ux);
    unit_tilt(rng, R1, uy);
    if ((st = sls_batch_set_user_u(b, ux, uy)) != SLS_OK)
      return st;
  }
  return SLS_OK;
}

static size_t draw_m(sls_testgen_rng_t *r)
{
  double u = sls_testgen_uniform01(r);
  if (u < 0.70)
    return 3 + (size_t)(sls_testgen_next(r) % 30);
  if (u < 0.97)
    return 33 + (size_t)(sls_testgen_next(r) % 224);
  return 257 + (size_t)(sls_testgen_next(r) % 1744);
}

sls_status_t sls_testgen_mixed(sls_batch_t *b, size_t nproblems, uint64_t seed)
{
  /* weights per kind, out of 1000 */
  static const int weight[SLS_TG_KIND_COUNT] = {220, 120, 100, 120, 60, 60, 100, 100, 30, 30, 30, 15, 15};
  sls_testgen_rng_t rng;
  size_t p;
  sls_status_t st;
  if (!b)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_testgen_seed(&rng, seed);
  for (p = 0; p < nproblems; p++) {
    int k = 0, u = (int)(sls_testgen_next(&rng) % 1000), acc = 0;
    size_t q;
    for (k = 0; k < SLS_TG_KIND_COUNT - 1; k++) {
      acc += weight[k];
      if (u < acc)
        break;
    }
    q = (size_t)(sls_testgen_next(&rng) % 9);
    st = sls_testgen_problem(b, (sls_testgen_kind_t)k, draw_m(&rng), q, p, &rng);
    if (st != SLS_OK)
      return st;
  }
  return SLS_OK;
}

sls_status_t sls_testgen_uniform(sls_batch_t *b, size_t nproblems, size_t m, size_t q, uint64_t seed)
{
  sls_testgen_rng_t rng;
  size_t p;
  sls_status_t st;
  if (!b)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_testgen_seed(&rng, seed);
  for (p = 0; p < nproblems; p++) {
    st = sls_testgen_problem(b, SLS_TG_NONPLANAR, m, q, p, &rng);
    if (st != SLS_OK)
      return st;
  }
  return SLS_OK;
}
