/* libFuzzer target: the .vtk hex mesh reader (sls_hexmesh_read_vtk_stream).
 * A mesh read must index only nodes it has. */
#include "fuzz_common.h"

#include <stdlib.h>

#include <sweepls/mesh_io.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  sls_hexmesh_t *m = NULL;
  size_t i;
  FILE *f = sls_fuzz_stream(data, size);
  if (!f)
    return 0;
  if (sls_hexmesh_read_vtk_stream(f, "fuzz.vtk", sls_fuzz_log, NULL, &m) == SLS_OK) {
    for (i = 0; i < 8 * m->nhex; i++)
      if (m->hex[i] >= m->nnodes)
        abort();
    sls_hexmesh_destroy(m);
  }
  fclose(f);
  return 0;
}
