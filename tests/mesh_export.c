/* Writes a generated hex mesh (twist, linearly blended inner nodes, so the
 * hexes have varied shapes) as PREFIX.vtk, PREFIX.vtu and PREFIX.msh with
 * f_shape and shape, for the Python cross-checks (meshio, vtkMeshQuality). */
#include <sweepls/gen.h>

#include "sls_test.h"
#include "sls_testmesh.h"

int main(int argc, char **argv)
{
  sls_gen_params_t gp;
  sls_volume_t **v = NULL;
  size_t n = 0, i;
  sls_hexmesh_t *m;
  const char *ext[3] = {".vtk", ".vtu", ".msh"};
  char path[4096];
  int e;
  if (argc < 2)
    return 2;
  sls_gen_params_init(&gp);
  gp.res = 8;
  gp.layers = 6;
  if (sls_gen("twist", &gp, sls_test_log, NULL, &v, &n) != SLS_OK)
    return 1;
  m = sls_testmesh_from_volume(v[0]);
  if (!m)
    return 1;
  /* perturb the inner nodes so that qualities spread over [0, 1] */
  for (i = 0; i < m->nnodes; i++)
    if (v[0]->boundary_index[i % v[0]->nnodes] == SLS_NOT_BOUNDARY)
      m->nodes[3 * i] += 0.05 * sin(7.0 * (double)i);
  sls_hex_quality_reference(m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape);
  for (e = 0; e < 3; e++) {
    snprintf(path, sizeof path, "%s%s", argv[1], ext[e]);
    if (sls_hexmesh_write(path, m, sls_test_log, NULL) != SLS_OK)
      return 1;
  }
  printf("%zu %zu\n", m->nnodes, m->nhex);
  sls_hexmesh_destroy(m);
  sls_volume_list_destroy(v, n);
  return 0;
}
