/* libFuzzer target: the .msh readers.  The same bytes go to the hex mesh
 * reader (sls_hexmesh_read_msh_stream) and to the gmsh model reader
 * (sls_msh_read_memory: $Entities, $PhysicalNames, $Periodic, binary
 * blocks); a model read is prepared, swept and assembled on the reference
 * backend, so that roles, side walks, target matching and made caps see
 * the fuzzer's data too.  Whatever is read must index only nodes it has. */
#define _POSIX_C_SOURCE 200809L /* fmemopen, before any system header */
#include <sweepls/mesh_io.h>
#include <sweepls/model.h>

#include <stdlib.h>

#include "fuzz_common.h"

static void check_msh(const sls_msh_t *m)
{
  size_t b, i;
  for (b = 0; b < m->nblocks; b++)
    for (i = 0; i < m->blocks[b].count * m->blocks[b].nper; i++)
      if (m->blocks[b].nodes[i] >= m->nnodes)
        abort();
}

static void sweep_model(sls_msh_t *msh)
{
  sls_model_t *M = NULL;
  sls_volume_t **vols = NULL;
  size_t *index = NULL, v, n = 0;
  sls_sweep_result_t *r = NULL;
  sls_msh_t *out = NULL;
  sls_hexmesh_t *h = NULL;
  sls_options_t o;
  sls_sweep_options_t so;
  sls_options_init(&o);
  o.log = sls_fuzz_log;
  if (sls_model_prepare(msh, &o, NULL, &M) != SLS_OK)
    return; /* msh is the model's, destroyed with it */
  vols = malloc((M->nvolumes + 1) * sizeof *vols);
  index = malloc((M->nvolumes + 1) * sizeof *index);
  if (!vols || !index)
    goto done;
  sls_model_ready(M, vols, index, &n);
  sls_sweep_options_init(&so);
  so.proj = o;
  if (sls_sweep(vols, n, &so, NULL, &r) != SLS_OK)
    goto done;
  if (sls_model_output(M, r, index, &out) == SLS_OK) {
    check_msh(out);
    if (sls_msh_hexmesh(out, &h) == SLS_OK)
      for (v = 0; v < 8 * h->nhex; v++)
        if (h->hex[v] >= h->nnodes)
          abort();
  }
done:
  sls_hexmesh_destroy(h);
  sls_msh_destroy(out);
  sls_sweep_result_destroy(r);
  free(vols);
  free(index);
  sls_model_destroy(M);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  sls_msh_t *m = NULL;
  sls_fuzz_mesh(data, size, sls_hexmesh_read_msh_stream, "fuzz.msh");
  if (sls_msh_read_memory((const char *)data, size, "fuzz.msh", sls_fuzz_log, NULL, &m) == SLS_OK) {
    check_msh(m);
    sweep_model(m);
  }
  return 0;
}
