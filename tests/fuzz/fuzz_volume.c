/* libFuzzer target: the volume reader (sls_volume_read_stream: parse,
 * topology analysis, layer checks), and a write-back of what was read. */
#include "fuzz_common.h"

#include <sweepls/volume.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  sls_volume_t **vols = NULL;
  size_t count = 0, i;
  FILE *f = sls_fuzz_stream(data, size);
  if (!f)
    return 0;
  if (sls_volume_read_stream(f, "fuzz.vol", sls_fuzz_log, NULL, &vols, &count) == SLS_OK) {
    FILE *sink = fopen("/dev/null", "w");
    for (i = 0; sink && i < count; i++)
      sls_volume_write(sink, vols[i]);
    if (sink)
      fclose(sink);
    sls_volume_list_destroy(vols, count);
  }
  fclose(f);
  return 0;
}
