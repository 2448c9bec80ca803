/* Built-in sweep volumes. */
#include <sweepls/gen.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { G_PAPER1, G_PAPER2, G_TWIST, G_HOLES, G_ROTATED };

typedef struct shape {
  int kind;
  int nx, ny; /* cells */
  int L;
  double u0, u1, v0, v1;   /* cap parameter domain */
  double h;                /* cell size */
  double H;                /* sweep length */
  double A, C, eps;        /* amplitudes (meaning per kind) */
  double theta, omega, s1; /* twist: arc angle, rotation, final scale */
  double tilt;             /* holes: target plane slope in x */
  double offset[3];        /* placement (bulk) */
} shape_t;

static const char *const gen_names[] = {"paper1", "paper2", "twist", "holes", "bulk", "rotated", NULL};

void sls_gen_params_init(sls_gen_params_t *p)
{
  if (!p)
    return;
  p->layers = 0;
  p->res = 0;
  p->count = 0;
  p->seed = 1;
}

const char *const *sls_gen_names(void) { return gen_names; }

/* layer parameter t_k in [0, 1] */
static double layer_t(const shape_t *s, int k)
{
  double x = (double)k / s->L;
  if (s->kind == G_TWIST)
    return 0.5 * x * (1.0 + x);
  return x;
}

/* Position of cap point (u, v) on layer k; boundary: on the cap boundary. */
static void position(const shape_t *s, int k, double u, double v, int on_side_u1, double out[3])
{
  double t = layer_t(s, k);
  int cap = (k == 0 || k == s->L);
  switch (s->kind) {
  case G_PAPER1: {
    double bump = (1.0 - u * u) * (1.0 - v * v);
    out[0] = u;
    out[1] = v;
    out[2] = t * s->H + (1.0 - 2.0 * t) * s->A * u * v + (cap ? s->C * bump : 0.0);
    break;
  }
  case G_PAPER2: {
    double bu = 0.5 * (1.0 + cos(M_PI * u / s->u1)), bv = 0.5 * (1.0 + cos(M_PI * v / s->v1));
    double vv = v / s->v1;
    out[0] = u;
    out[1] = v;
    out[2] = t * s->H + (cap ? s->C * bu * bv : 0.0);
    if (!cap && on_side_u1)
      out[2] += ((k % 2) ? 1.0 : -1.0) * s->eps * (1.0 - vv * vv);
    break;
  }
  case G_TWIST: {
    double bump = (1.0 - u * u) * (1.0 - v * v);
    double w = cap ? s->C * bump : 0.0; /* offset along the path tangent */
    double a = s->theta * t, Rp = s->H / s->theta;
    double P[3] = {Rp * (1.0 - cos(a)), 0.0, Rp * sin(a)};
    double T[3] = {sin(a), 0.0, cos(a)}, e1[3] = {cos(a), 0.0, -sin(a)}, e2[3] = {0.0, 1.0, 0.0};
    double r = s->omega * t, sc = 1.0 + (s->s1 - 1.0) * t;
    double ur = sc * (u * cos(r) - v * sin(r)), vr = sc * (u * sin(r) + v * cos(r));
    int i;
    for (i = 0; i < 3; i++)
      out[i] = P[i] + ur * e1[i] + vr * e2[i] + w * T[i];
    break;
  }
  case G_ROTATED: { /* the unit square turned about the axis x = -1, z = 0 (along y) */
    double a = s->theta * t, r = u + 1.0;
    out[0] = -1.0 + r * cos(a);
    out[1] = v;
    out[2] = -r * sin(a);
    break;
  }
  default: {                                            /* G_HOLES: linking sides ruled, (1-t) S + t T */
    double bump = s->C * (1.0 - u * u) * (1.0 - v * v); /* lifts the holes' loops */
    double ru = u * cos(s->omega) - v * sin(s->omega), rv = u * sin(s->omega) + v * cos(s->omega);
    out[0] = (1.0 - t) * u + t * ru;
    out[1] = (1.0 - t) * v + t * rv;
    out[2] = bump + t * (s->H + s->tilt * u);
    break;
  }
  }
  out[0] += s->offset[0];
  out[1] += s->offset[1];
  out[2] += s->offset[2];
}

static int cell_present(const shape_t *s, int i, int j)
{
  if (s->kind != G_HOLES)
    return 1;
  {
    int n5 = s->nx / 5;
    int jin = j >= 2 * n5 && j < 3 * n5;
    int h1 = i >= n5 && i < 2 * n5, h2 = i >= 3 * n5 && i < 4 * n5;
    return !(jin && (h1 || h2));
  }
}

static sls_status_t build(const shape_t *s, const char *name, sls_log_fn log, void *user, sls_volume_t **out)
{
  sls_status_t st = SLS_OK;
  size_t nxp = (size_t)s->nx + 1, nyp = (size_t)s->ny + 1, nq = 0, nn = 0, i, j, q, b;
  size_t *id = NULL;
  double *uu = NULL, *vv = NULL;
  int *side = NULL;
  sls_volume_t *v = NULL;

  id = malloc(nxp * nyp * sizeof *id);
  if (!id) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  for (i = 0; i < nxp * nyp; i++)
    id[i] = SIZE_MAX;
  for (j = 0; j < (size_t)s->ny; j++)
    for (i = 0; i < (size_t)s->nx; i++)
      if (cell_present(s, (int)i, (int)j)) {
        nq++;
        id[j * nxp + i] = id[(j + 1) * nxp + i] = id[j * nxp + i + 1] = id[(j + 1) * nxp + i + 1] = 0;
      }
  for (i = 0; i < nxp * nyp; i++)
    if (id[i] == 0)
      id[i] = nn++;
  st = sls_volume_new(name, nn, nq, (size_t)s->L, &v);
  if (st != SLS_OK)
    goto cleanup;
  uu = malloc(nn * sizeof *uu);
  vv = malloc(nn * sizeof *vv);
  side = malloc(nn * sizeof *side);
  if (!uu || !vv || !side) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  for (j = 0; j < nyp; j++)
    for (i = 0; i < nxp; i++) {
      size_t n = id[j * nxp + i];
      if (n == SIZE_MAX)
        continue;
      uu[n] = s->u0 + (s->u1 - s->u0) * (double)i / s->nx;
      vv[n] = s->v0 + (s->v1 - s->v0) * (double)j / s->ny;
      side[n] = (i == nxp - 1);
      if (i == nxp - 1)
        uu[n] = s->u1; /* exact, so that the bump vanishes on the side */
      if (j == nyp - 1)
        vv[n] = s->v1;
      if (i == 0)
        uu[n] = s->u0;
      if (j == 0)
        vv[n] = s->v0;
    }
  q = 0;
  for (j = 0; j < (size_t)s->ny; j++)
    for (i = 0; i < (size_t)s->nx; i++)
      if (cell_present(s, (int)i, (int)j)) {
        /* counter-clockwise in (u, v): normal +z, the sweep direction */
        v->quads[4 * q + 0] = id[j * nxp + i];
        v->quads[4 * q + 1] = id[j * nxp + i + 1];
        v->quads[4 * q + 2] = id[(j + 1) * nxp + i + 1];
        v->quads[4 * q + 3] = id[(j + 1) * nxp + i];
        q++;
      }
  for (i = 0; i < nn; i++) {
    position(s, 0, uu[i], vv[i], side[i], v->source + 3 * i);
    position(s, s->L, uu[i], vv[i], side[i], v->target + 3 * i);
  }
  st = sls_volume_analyse(v, log, user);
  if (st != SLS_OK)
    goto cleanup;
  for (j = 1; j < (size_t)s->L; j++)
    for (b = 0; b < v->nboundary; b++) {
      size_t n = v->boundary[b];
      position(s, (int)j, uu[n], vv[n], side[n], v->layers + 3 * ((j - 1) * v->nboundary + b));
    }
  *out = v;
  v = NULL;
cleanup:
  sls_volume_destroy(v);
  free(id);
  free(uu);
  free(vv);
  free(side);
  return st;
}

/* Shape of a kind at resolution res (cells across) and L layers; f scales
 * the amplitudes (1 for the named volumes). */
static void make_shape(shape_t *s, int kind, int res, int L, double f)
{
  memset(s, 0, sizeof *s);
  s->kind = kind;
  s->L = L;
  switch (kind) {
  case G_PAPER1:
    s->nx = s->ny = res;
    s->u0 = s->v0 = -1.0;
    s->u1 = s->v1 = 1.0;
    s->h = 2.0 / res;
    s->H = L * s->h;
    s->A = 0.15 * f;
    s->C = 0.4 * f;
    break;
  case G_PAPER2:
    s->nx = (int)lround(1.5 * res);
    s->ny = res;
    s->u0 = -1.5;
    s->u1 = 1.5;
    s->v0 = -1.0;
    s->v1 = 1.0;
    s->h = 2.0 / res;
    s->H = L * s->h;
    s->C = 1.2 * s->h * f;
    s->eps = 0.08 * s->h * f;
    break;
  case G_TWIST:
    s->nx = s->ny = res;
    s->u0 = s->v0 = -1.0;
    s->u1 = s->v1 = 1.0;
    s->h = 2.0 / res;
    s->H = L * s->h; /* arc length */
    s->C = 0.15 * f;
    s->theta = M_PI / 4.0 * f;
    s->omega = M_PI / 4.0 * f;
    s->s1 = 1.0 - 0.3 * f;
    break;
  case G_ROTATED: /* the benchmark's volume: what gmsh extrudes by rotation */
    s->nx = s->ny = res;
    s->u0 = s->v0 = 0.0;
    s->u1 = s->v1 = 1.0;
    s->h = 1.0 / res;
    s->theta = M_PI / 2.0;
    break;
  default: /* G_HOLES */
    res = 5 * ((res + 4) / 5);
    s->nx = s->ny = res;
    s->u0 = s->v0 = -1.0;
    s->u1 = s->v1 = 1.0;
    s->h = 2.0 / res;
    s->H = L * s->h;
    s->tilt = 0.15 * f;
    s->C = 0.3 * f;
    s->omega = M_PI / 12.0 * f; /* target turned by 15 degrees about the sweep axis */
    break;
  }
}

sls_status_t sls_gen(const char *name, const sls_gen_params_t *p, sls_log_fn log, void *log_user, sls_volume_t ***vols,
                     size_t *count)
{
  sls_status_t st = SLS_OK;
  sls_gen_params_t def;
  sls_volume_t **list = NULL;
  size_t n = 0, k;
  int kind = -1, bulk = 0, res, L, K;
  shape_t s;

  if (!name || !vols || !count)
    return SLS_ERR_INVALID_ARGUMENT;
  *vols = NULL;
  *count = 0;
  if (!p) {
    sls_gen_params_init(&def);
    p = &def;
  }
  if (!strcmp(name, "paper1"))
    kind = G_PAPER1;
  else if (!strcmp(name, "paper2"))
    kind = G_PAPER2;
  else if (!strcmp(name, "twist"))
    kind = G_TWIST;
  else if (!strcmp(name, "holes"))
    kind = G_HOLES;
  else if (!strcmp(name, "bulk"))
    bulk = 1;
  else if (!strcmp(name, "rotated"))
    kind = G_ROTATED;
  else {
    sls_io_logf(log, log_user, SLS_LOG_ERROR,
                "unknown volume '%s' (known: paper1, paper2, twist, holes, bulk, rotated)", name);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  res = p->res ? p->res : (bulk ? 20 : kind == G_PAPER2 ? 16 : kind == G_ROTATED ? 100 : 10);
  L = p->layers ? p->layers : (bulk ? 25 : kind == G_PAPER2 ? 16 : kind == G_ROTATED ? 100 : 10);
  K = bulk ? (p->count ? p->count : 10) : 1;
  if (res < 2 || L < 1 || K < 1 || res > 10000 || L > 100000 ||
      (double)(res + 1) * (1.5 * res + 1) * (L + 1) * K > 1e8) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR,
                "gen %s: bad parameters (res %d, layers %d, count %d): need res >= 2, layers >= 1, "
                "count >= 1 and at most 10^8 nodes",
                name, res, L, K);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  list = calloc((size_t)K, sizeof *list);
  if (!list)
    return SLS_ERR_NO_MEMORY;
  {
    unsigned rng = p->seed * 2654435761u + 12345u;
    for (k = 0; k < (size_t)K; k++) {
      char nm[64];
      if (bulk) {
        double f;
        rng = rng * 1664525u + 1013904223u;
        f = 0.7 + 0.6 * (double)(rng >> 8) / 16777216.0; /* amplitudes x [0.7, 1.3) */
        make_shape(&s, (int)(k % 4), res, L, f);
        s.offset[0] = 4.0 * (double)k;
        snprintf(nm, sizeof nm, "bulk%zu-%s", k, gen_names[k % 4]);
      } else {
        make_shape(&s, kind, res, L, 1.0);
        snprintf(nm, sizeof nm, "%s", name);
      }
      st = build(&s, nm, log, log_user, &list[k]);
      if (st != SLS_OK)
        goto cleanup;
      n++;
    }
  }
  *vols = list;
  *count = n;
  list = NULL;
cleanup:
  if (list)
    sls_volume_list_destroy(list, n);
  return st;
}
