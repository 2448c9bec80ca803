/* libFuzzer target: the volume reader (sls_volume_read_stream: parse,
 * topology analysis, layer checks), and a write-back of what was read;
 * the index (sls_volume_index_stream) and a read of one volume from every
 * entry it finds, as an MPI rank reads its share. */
#include "fuzz_common.h"

#include <sweepls/volume.h>

#include <stdlib.h>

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
  if ((f = sls_fuzz_stream(data, size)) != NULL) {
    sls_volume_index_entry_t *e = NULL;
    size_t ne = 0, k;
    if (sls_volume_index_stream(f, "fuzz.vol", sls_fuzz_log, NULL, &e, &ne) == SLS_OK) {
      sls_volume_reader_t *r = NULL;
      if (sls_volume_reader_open_stream(f, "fuzz.vol", sls_fuzz_log, NULL, &r) == SLS_OK) {
        for (k = 0; k < ne && k < 64; k++) {
          sls_volume_t *v = NULL;
          if (sls_volume_reader_seek(r, &e[k]) == SLS_OK && sls_volume_reader_next(r, &v) == SLS_OK && v)
            (void)sls_volume_reader_at_volume(r);
          sls_volume_destroy(v);
        }
        sls_volume_reader_close(r);
      }
      free(e);
    }
    fclose(f);
  }
  return 0;
}
