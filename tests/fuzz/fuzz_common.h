/* Shared bits of the libFuzzer targets: a log callback that reads every
 * message (so that message formatting is exercised too) and a read-only
 * stream over the fuzzer's bytes. */
#ifndef SLS_FUZZ_COMMON_H
#define SLS_FUZZ_COMMON_H

#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* fmemopen */
#endif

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

/* The body of the mesh-reader targets: read, and a mesh read must index
 * only nodes it has and hold its cell data for every hex. */
#ifdef SWEEPLS_MESH_IO_H
#include <stdlib.h>
typedef sls_status_t (*sls_fuzz_mesh_reader_t)(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                               sls_hexmesh_t **out);

static inline int sls_fuzz_mesh(const uint8_t *data, size_t size, sls_fuzz_mesh_reader_t rd, const char *name)
{
  sls_hexmesh_t *m = NULL;
  size_t i;
  FILE *f = sls_fuzz_stream(data, size);
  if (!f)
    return 0;
  if (rd(f, name, sls_fuzz_log, NULL, &m) == SLS_OK) {
    volatile long sum = 0; /* the cell data, [nhex] each: every value read (ASan checks the bounds) */
    for (i = 0; i < 8 * m->nhex; i++)
      if (m->hex[i] >= m->nnodes)
        abort();
    for (i = 0; i < m->nhex; i++)
      sum += (m->cell_layer ? m->cell_layer[i] : 0) + (m->cell_volume ? m->cell_volume[i] : 0);
    (void)sum;
    sls_hexmesh_destroy(m);
  }
  fclose(f);
  return 0;
}
#endif

#endif
