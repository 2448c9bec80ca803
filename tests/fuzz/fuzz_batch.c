/* libFuzzer target: the text batch reader (sls_batch_read_memory), with and
 * without the `user` requirement, and a write-back of what was read. */
#include "fuzz_common.h"

#include <sweepls/batch_io.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  sls_batch_t *b = NULL;
  char err[512];
  unsigned flags = (size > 0 && (data[0] & 1u)) ? SLS_BATCH_READ_REQUIRE_USER : 0u;
  sls_status_t st = sls_batch_read_memory((const char *)data, size, "fuzz.batch", flags, &b, err, sizeof err);
  if (st == SLS_OK) {
    FILE *sink = fopen("/dev/null", "w");
    if (sink) {
      sls_batch_write_file(sink, b, 1);
      fclose(sink);
    }
    sls_batch_destroy(b);
  } else {
    sls_fuzz_log_bytes += strlen(err);
  }
  return 0;
}
