/* Test helper: a hex mesh from a volume without the projector (inner nodes
 * blended linearly between the caps, boundary nodes from the layers), in
 * the numbering (node (k, j) = k*N + j; hexes by layer, then quad),
 * with the reference quality as cell data. */
#ifndef SLS_TESTMESH_H
#define SLS_TESTMESH_H

#include <sweepls/mesh_io.h>
#include <sweepls/quality.h>
#include <sweepls/volume.h>

static inline sls_hexmesh_t *sls_testmesh_from_volume(const sls_volume_t *v)
{
  sls_hexmesh_t *m = NULL;
  size_t N = v->nnodes, L = v->nlayers, k, j, q, c;
  if (sls_hexmesh_new(N * (L + 1), v->nquads * L, 1, &m) != SLS_OK)
    return NULL;
  for (k = 0; k <= L; k++)
    for (j = 0; j < N; j++) {
      double *p = m->nodes + 3 * (k * N + j);
      size_t b = v->boundary_index[j];
      if (b != SLS_NOT_BOUNDARY) {
        const double *s = sls_volume_boundary_position(v, k, b);
        for (c = 0; c < 3; c++)
          p[c] = s[c];
      } else {
        double t = (double)k / (double)L;
        for (c = 0; c < 3; c++)
          p[c] = (1 - t) * v->source[3 * j + c] + t * v->target[3 * j + c];
      }
    }
  for (k = 0; k < L; k++)
    for (q = 0; q < v->nquads; q++) {
      size_t *h = m->hex + 8 * (k * v->nquads + q);
      for (c = 0; c < 4; c++) {
        h[c] = k * N + v->quads[4 * q + c];
        h[c + 4] = (k + 1) * N + v->quads[4 * q + c];
      }
    }
  if (sls_hex_quality_reference(m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape) != SLS_OK) {
    sls_hexmesh_destroy(m);
    return NULL;
  }
  return m;
}

#endif
