/* Shared bits of the libFuzzer targets: a log callback that reads every
 * message (so that message formatting is exercised too) and a read-only
 * stream over the fuzzer's bytes. */
#ifndef SLS_FUZZ_COMMON_H
#define SLS_FUZZ_COMMON_H

#define _POSIX_C_SOURCE 200809L /* fmemopen */

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <sweepls/sweepls.h>

static size_t sls_fuzz_log_bytes;

static inline void sls_fuzz_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  (void)level;
  sls_fuzz_log_bytes += strlen(msg);
}

/* A read-only stream over the fuzzer's bytes; NULL for an empty input
 * (fmemopen may refuse size 0), which the targets then skip. */
static inline FILE *sls_fuzz_stream(const uint8_t *data, size_t size)
{
  if (size == 0)
    return NULL;
  return fmemopen((void *)data, size, "r");
}

#endif
