/* Built-in volumes (gen): topology and the geometric properties each one
 * is built to have (ALGORITHM.md 4). */
#include <sweepls/gen.h>

#include "sls_test.h"

/* twice the signed area of loop l in the xy plane */
static double loop_area_xy(const sls_volume_t *v, size_t l)
{
  double a = 0;
  size_t i, b0 = v->loop_ptr[l], b1 = v->loop_ptr[l + 1];
  for (i = b0; i < b1; i++) {
    const double *p = v->source + 3 * v->loop_nodes[i];
    const double *q = v->source + 3 * v->loop_nodes[i + 1 < b1 ? i + 1 : b0];
    a += p[0] * q[1] - p[1] * q[0];
  }
  return a;
}

static sls_volume_t **gen1(const char *name, int res, int layers, size_t *n)
{
  sls_gen_params_t p;
  sls_volume_t **v = NULL;
  sls_status_t st;
  sls_gen_params_init(&p);
  p.res = res;
  p.layers = layers;
  st = sls_gen(name, &p, sls_test_log, NULL, &v, n);
  CHECK(st == SLS_OK, "gen %s: %s", name, sls_status_string(st));
  return v;
}

int main(void)
{
  const char *const *names = sls_gen_names();
  sls_volume_t **v;
  size_t n, i, k, b;

  /* every generator: analysed, finite layers, the layer count asked for */
  for (i = 0; names[i]; i++) {
    v = gen1(names[i], 6, 4, &n);
    CHECK(v && n >= 1, "%s", names[i]);
    for (k = 0; v && k < n; k++) {
      CHECK(v[k]->nlayers == 4 && v[k]->boundary && sls_volume_check_layers(v[k], sls_test_log, NULL) == SLS_OK,
            "%s volume %zu", names[i], k);
      CHECK(v[k]->nboundary + v[k]->ninner == v[k]->nnodes, "counts");
    }
    sls_volume_list_destroy(v, n);
  }

  /* holes: one outer loop and two holes, the holes clockwise */
  v = gen1("holes", 10, 5, &n);
  if (v) {
    const sls_volume_t *h = v[0];
    CHECK(h->nloops == 3, "holes: %zu loops", h->nloops);
    if (h->nloops == 3) {
      /* 10 x 10 cells on [-1,1]^2, holes of 2 x 2 cells: outer loop 40 nodes, 8 per hole */
      CHECK(h->loop_ptr[1] == 40 && h->loop_ptr[2] - h->loop_ptr[1] == 8 && h->loop_ptr[3] - h->loop_ptr[2] == 8,
            "loop sizes");
      CHECK_CLOSE(loop_area_xy(h, 0), 8.0, 1e-12, 0);
      CHECK_CLOSE(loop_area_xy(h, 1), -2.0 * 0.16, 1e-12, 0);
      CHECK_CLOSE(loop_area_xy(h, 2), -2.0 * 0.16, 1e-12, 0);
    }
    CHECK(h->nquads == 100 - 8, "holes quads %zu", h->nquads);
  }
  sls_volume_list_destroy(v, n);

  /* paper1: loops mirror about the mid plane (z_0 + z_L = H for every
   * boundary node), the mid loop planar, both caps bulge the same way */
  v = gen1("paper1", 10, 10, &n);
  if (v) {
    const sls_volume_t *p = v[0];
    double H = p->target[3 * p->boundary[0] + 2] + p->source[3 * p->boundary[0] + 2];
    double zmid = sls_volume_boundary_position(p, 5, 0)[2], spread = 0, center_s, center_t;
    size_t c = p->inner[p->ninner / 2];
    for (b = 0; b < p->nboundary; b++) {
      const double *s0 = sls_volume_boundary_position(p, 0, b), *s1 = sls_volume_boundary_position(p, 10, b);
      CHECK_CLOSE(s0[2] + s1[2], H, 1e-12, 0);
      spread = fmax(spread, fabs(sls_volume_boundary_position(p, 5, b)[2] - zmid));
    }
    CHECK(spread < 1e-12, "mid loop not planar: %g", spread);
    CHECK_CLOSE(zmid, H / 2, 1e-12, 0);
    /* the corner loop is non-planar on the source: the saddle */
    CHECK(fabs(p->source[3 * 0 + 2] - p->source[3 * 10 + 2]) > 0.1, "source loop planar?");
    /* centre node (0,0): bulge of both caps points +z relative to its loop's plane through the centre */
    center_s = p->source[3 * c + 2];
    center_t = p->target[3 * c + 2] - H;
    CHECK(center_s > 0.1 && center_t > 0.1, "bulges %g %g", center_s, center_t);
  }
  sls_volume_list_destroy(v, n);

  /* paper2: planar caps; inner loops bent alternately along the sweep on the side u = +1.5 */
  v = gen1("paper2", 16, 16, &n);
  if (v) {
    const sls_volume_t *p = v[0];
    double h = 2.0 / 16, prev = 0;
    size_t mid = SIZE_MAX;
    for (b = 0; b < p->nboundary; b++) {
      const double *s0 = p->source + 3 * p->boundary[b];
      CHECK(s0[2] == 0.0 && p->target[3 * p->boundary[b] + 2] == 16 * h, "caps' boundary planar");
      if (fabs(s0[0] - 1.5) < 1e-12 && fabs(s0[1]) < 1e-12)
        mid = b;
    }
    CHECK(mid != SIZE_MAX, "side midpoint");
    for (k = 1; mid != SIZE_MAX && k < 16; k++) {
      double dev = sls_volume_boundary_position(p, k, mid)[2] - (double)k * h;
      CHECK(fabs(dev) > 0.05 * h && fabs(dev) < 0.1 * h, "layer %zu bend %g", k, dev);
      CHECK(k == 1 || dev * prev < 0, "layer %zu bend does not alternate", k);
      prev = dev;
    }
    CHECK(p->source[3 * p->inner[p->ninner / 2] + 2] > h, "bulge above one layer spacing");
  }
  sls_volume_list_destroy(v, n);

  /* twist: uneven layers (arc-length steps grow along the sweep), scaled target */
  v = gen1("twist", 8, 8, &n);
  if (v) {
    const sls_volume_t *p = v[0];
    double d1 = 0, d2 = 0;
    const double *a0 = sls_volume_boundary_position(p, 0, 0), *a1 = sls_volume_boundary_position(p, 1, 0);
    const double *a7 = sls_volume_boundary_position(p, 7, 0), *a8 = sls_volume_boundary_position(p, 8, 0);
    for (k = 0; k < 3; k++) {
      d1 += (a1[k] - a0[k]) * (a1[k] - a0[k]);
      d2 += (a8[k] - a7[k]) * (a8[k] - a7[k]);
    }
    CHECK(d2 > 2.0 * d1, "layers not uneven: %g %g", d1, d2);
  }
  sls_volume_list_destroy(v, n);

  /* bulk: K volumes, about 1 M hexes for K = 100 with the defaults */
  {
    sls_gen_params_t p;
    size_t hexes = 0;
    sls_gen_params_init(&p);
    p.count = 100;
    CHECK(sls_gen("bulk", &p, sls_test_log, NULL, &v, &n) == SLS_OK && n == 100, "bulk");
    for (k = 0; k < n; k++)
      hexes += v[k]->nquads * v[k]->nlayers;
    printf("bulk 100: %zu hexes\n", hexes);
    CHECK(hexes > 900000 && hexes < 1300000, "bulk hexes %zu", hexes);
    sls_volume_list_destroy(v, n);
  }

  /* bad parameters and names */
  {
    sls_gen_params_t p;
    sls_gen_params_init(&p);
    p.res = 1;
    CHECK(sls_gen("paper1", &p, NULL, NULL, &v, &n) == SLS_ERR_INVALID_ARGUMENT, "res 1");
    CHECK(sls_gen("nosuch", NULL, NULL, NULL, &v, &n) == SLS_ERR_INVALID_ARGUMENT, "unknown");
  }
  return sls_test_report("test_gen");
}
