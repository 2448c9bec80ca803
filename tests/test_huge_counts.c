/* Headers that promise ~10 GB or more of data with only a few lines behind
 * them: every reader (batch, volume, .vtk, .msh) must refuse them as a
 * parse error naming the line, never by trying to allocate what the header
 * says first.  Run with the address space capped at 1 GiB (when not under a
 * sanitizer, whose shadow memory needs more), where such an allocation
 * would fail and give no_memory instead of parse. */
#define _POSIX_C_SOURCE 200809L
#include <sweepls/batch_io.h>
#include <sweepls/mesh_io.h>
#include <sweepls/volume.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "sls_test.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLS_NO_RLIMIT 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SLS_NO_RLIMIT 1
#endif

static char last_msg[1024];
static void keep_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  if (level >= SLS_LOG_ERROR)
    snprintf(last_msg, sizeof last_msg, "%s", msg);
}

typedef enum { K_BATCH, K_VOLUME, K_VTK, K_MSH } kind_t;

/* Reads text as KIND and checks for SLS_ERR_PARSE with "name:LINE:" at the
 * start of the message. */
static void expect_parse(kind_t kind, const char *name, const char *text, int line)
{
  char err[1024] = "", want[256];
  sls_status_t st = SLS_ERR_INVALID_ARGUMENT;
  FILE *f = NULL;
  last_msg[0] = '\0';
  if (kind == K_BATCH) {
    sls_batch_t *b = NULL;
    st = sls_batch_read_memory(text, strlen(text), name, 0, &b, err, sizeof err);
    if (b)
      sls_batch_destroy(b);
  } else {
    f = fmemopen((void *)text, strlen(text), "r");
    CHECK(f != NULL, "fmemopen");
    if (!f)
      return;
    if (kind == K_VOLUME) {
      sls_volume_t **v = NULL;
      size_t n = 0;
      st = sls_volume_read_stream(f, name, keep_log, NULL, &v, &n);
      if (st == SLS_OK)
        sls_volume_list_destroy(v, n);
    } else {
      sls_hexmesh_t *m = NULL;
      st = kind == K_VTK ? sls_hexmesh_read_vtk_stream(f, name, keep_log, NULL, &m)
                         : sls_hexmesh_read_msh_stream(f, name, keep_log, NULL, &m);
      if (m)
        sls_hexmesh_destroy(m);
    }
    fclose(f);
    snprintf(err, sizeof err, "%s", last_msg);
  }
  CHECK(st == SLS_ERR_PARSE, "%s: status %s, expected parse_error (message '%s')", name, sls_status_string(st), err);
  snprintf(want, sizeof want, "%s:%d:", name, line);
  CHECK(strncmp(err, want, strlen(want)) == 0, "%s: message '%s' does not start with '%s'", name, err, want);
}

#define CUBE8 "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
#define SQ9 "0 0 0\n1 0 0\n2 0 0\n0 1 0\n1 1 0\n2 1 0\n0 2 0\n1 2 0\n2 2 0\n"
#define Q4 "0 1 4 3\n1 2 5 4\n3 4 7 6\n4 5 8 7\n"

int main(void)
{
#if !defined(SLS_NO_RLIMIT)
  struct rlimit rl;
  rl.rlim_cur = rl.rlim_max = (rlim_t)1 << 30;
  if (setrlimit(RLIMIT_AS, &rl) != 0)
    fprintf(stderr, "note: setrlimit failed; running without the memory cap\n");
#else
  fprintf(stderr, "note: sanitizer build: no address-space cap\n");
#endif
  /* batch: 999999999 pairs = 48 GB, 999999999 inner points = 24 GB */
  expect_parse(K_BATCH, "pairs.batch",
               "sweepls-batch 1\nproblem p\nloop 999999999\n0 0 0 0 0 1\n1 0 0 1 0 1\n0 1 0 0 1 1\nend\n", 7);
  expect_parse(K_BATCH, "inner.batch",
               "sweepls-batch 1\nproblem p\nloop 3\n0 0 0 0 0 1\n1 0 0 1 0 1\n0 1 0 0 1 1\ninner 999999999\n"
               "0 0 0\nend\n",
               9);
  /* volume: 4e8 nodes = 9.6 GB (+ target 9.6 GB), 4e8 quads = 12.8 GB,
   * 1e9 layers of 8 boundary nodes = 192 GB */
  expect_parse(K_VOLUME, "nodes.vol", "sweepls-volume 1\nnodes 400000000\n" SQ9 "quads 4\n" Q4, 12);
  expect_parse(K_VOLUME, "quads.vol", "sweepls-volume 1\nnodes 9\n" SQ9 "quads 400000000\n" Q4 "target\n", 17);
  expect_parse(K_VOLUME, "layers.vol",
               "sweepls-volume 1\nnodes 9\n" SQ9 "quads 4\n" Q4 "target\n" SQ9 "layers 1000000000\nlayer\n"
               "0 0 1\n1 0 1\n2 0 1\n0 1 1\n2 1 1\n0 2 1\n1 2 1\n2 2 1\nend\n",
               37);
  /* .vtk: 5e8 points = 12 GB; 5e8 cells of 9 = 36 GB */
  expect_parse(K_VTK, "points.vtk",
               "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 500000000 double\n" CUBE8, 13);
  expect_parse(K_VTK, "cells.vtk",
               "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n" CUBE8
               "CELLS 500000000 4500000000\n8 0 1 2 3 4 5 6 7\n",
               15);
  expect_parse(K_VTK, "types.vtk",
               "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n" CUBE8
               "CELLS 1 9\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 500000000\n12\n",
               16);
  /* .msh 2.2: 7e8 nodes = 17 GB; 4.1: a block of 5e8 nodes, 5e8 elements */
  expect_parse(K_MSH, "nodes22.msh",
               "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n700000000\n1 0 0 0\n2 1 0 0\n$EndNodes\n", 8);
  expect_parse(K_MSH, "nodes41.msh",
               "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 500000000 1 500000000\n3 1 0 500000000\n1\n2\n"
               "$EndNodes\n",
               9);
  expect_parse(K_MSH, "elems41.msh",
               "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 8 1 8\n3 1 0 8\n1\n2\n3\n4\n5\n6\n7\n8\n" CUBE8
               "$EndNodes\n$Elements\n1 500000000 1 500000000\n3 1 5 500000000\n1 1 2 3 4 5 6 7 8\n$EndElements\n",
               28);
  if (sls_test_failures) {
    fprintf(stderr, "test_huge_counts: %d check(s) failed\n", sls_test_failures);
    return 1;
  }
  printf("test_huge_counts: all checks passed\n");
  return 0;
}
