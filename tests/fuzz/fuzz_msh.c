/* libFuzzer target: the .msh hex mesh reader (sls_hexmesh_read_msh_stream).
 * A mesh read must index only nodes it has. */
#define _POSIX_C_SOURCE 200809L /* fmemopen, before any system header */
#include <sweepls/mesh_io.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  return sls_fuzz_mesh(data, size, sls_hexmesh_read_msh_stream, "fuzz.msh");
}
