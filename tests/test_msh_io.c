/* The gmsh model reader and writer (msh.h): numbers read as strtod reads
 * them (the reader's fast path for short decimals included), a model read,
 * written and read again unchanged, ASCII and binary giving the same
 * model, and the writer leaving out nodes no element uses.
 * usage: test_msh_io DATA_DIR (tests/data, with models/box.msh and box_bin.msh) */
#define _POSIX_C_SOURCE 200809L
#include <sweepls/msh.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sls_test.h"

/* A one-node, one-point-element MSH 4.1 file with the node at x y z given
 * as text. */
static sls_msh_t *one_node(const char *x, const char *y, const char *z)
{
  char buf[1024];
  sls_msh_t *m = NULL;
  int n = snprintf(buf, sizeof buf,
                   "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n1 0 0 0\n1 0 0 0 0\n$EndEntities\n"
                   "$Nodes\n1 1 1 1\n0 1 0 1\n1\n%s %s %s\n$EndNodes\n"
                   "$Elements\n1 1 1 1\n0 1 15 1\n1 1\n$EndElements\n",
                   x, y, z);
  if (sls_msh_read_memory(buf, (size_t)n, "one.msh", sls_test_log, NULL, &m) != SLS_OK)
    return NULL;
  return m;
}

/* Every way a coordinate may be written reads to strtod's double, bit for bit. */
static void test_numbers(void)
{
  static const char *fixed[] = {"0",
                                "-0",
                                "1",
                                "-1",
                                "0.1",
                                "1.",
                                ".5",
                                "-.5",
                                "1e22",
                                "1e-22",
                                "1e23",
                                "1e-23",
                                "9007199254740992",
                                "9007199254740993",
                                "123456789012345678",
                                "0.30000000000000004",
                                "1.7976931348623157e308",
                                "4.9406564584124654e-324",
                                "2.2250738585072014e-308",
                                "1E5",
                                "1e+05",
                                "-2.5e-3",
                                "0x1p-4",
                                "00012.50",
                                "3.14159265358979323846"};
  size_t i;
  unsigned long long seed = 1;
  char tx[64], ty[64], tz[64];
  for (i = 0; i < sizeof fixed / sizeof *fixed; i++) {
    sls_msh_t *m = one_node(fixed[i], fixed[i], fixed[i]);
    double want = strtod(fixed[i], NULL);
    CHECK(m && !memcmp(&m->xyz[0], &want, sizeof want), "'%s' read as %.17g, strtod gives %.17g", fixed[i],
          m ? m->xyz[0] : 0.0, want);
    sls_msh_destroy(m);
  }
  for (i = 0; i < 20000; i++) { /* random doubles in gmsh's %.16g and in %.17g, %.6g, %.3e */
    double v[3], got[3];
    int k;
    sls_msh_t *m;
    for (k = 0; k < 3; k++) {
      seed = seed * 6364136223846793005ull + 1442695040888963407ull;
      v[k] = ldexp((double)(seed >> 11), -53) * pow(10.0, (double)((int)(seed % 41) - 20)) * (seed & 4 ? -1 : 1);
    }
    snprintf(tx, sizeof tx, i % 4 == 0 ? "%.16g" : i % 4 == 1 ? "%.17g" : i % 4 == 2 ? "%.6g" : "%.3e", v[0]);
    snprintf(ty, sizeof ty, "%.16g", v[1]);
    snprintf(tz, sizeof tz, "%.15g", v[2]);
    m = one_node(tx, ty, tz);
    got[0] = strtod(tx, NULL);
    got[1] = strtod(ty, NULL);
    got[2] = strtod(tz, NULL);
    CHECK(m && !memcmp(m->xyz, got, sizeof got), "'%s %s %s' not read as strtod reads it", tx, ty, tz);
    sls_msh_destroy(m);
    if (sls_test_failures > 10)
      break;
  }
}

static int same_model(const sls_msh_t *a, const sls_msh_t *b)
{
  size_t i, k;
  int d;
  if (a->nnodes != b->nnodes || a->nblocks != b->nblocks || a->nphys != b->nphys)
    return 0;
  for (i = 0; i < a->nnodes; i++)
    if (a->node_tag[i] != b->node_tag[i] || memcmp(a->xyz + 3 * i, b->xyz + 3 * i, 3 * sizeof(double)) ||
        a->node_dim[i] != b->node_dim[i] || a->node_ent[i] != b->node_ent[i])
      return 0;
  for (i = 0; i < a->nblocks; i++) {
    const sls_msh_block_t *x = &a->blocks[i], *y = &b->blocks[i];
    if (x->dim != y->dim || x->tag != y->tag || x->type != y->type || x->count != y->count)
      return 0;
    for (k = 0; k < x->count * x->nper; k++)
      if (x->nodes[k] != y->nodes[k])
        return 0;
  }
  for (d = 0; d < 4; d++) {
    if (a->nent[d] != b->nent[d])
      return 0;
    for (i = 0; i < a->nent[d]; i++)
      if (a->ent[d][i].tag != b->ent[d][i].tag || a->ent[d][i].nbound != b->ent[d][i].nbound ||
          a->ent[d][i].nphys != b->ent[d][i].nphys)
        return 0;
  }
  for (i = 0; i < a->nphys; i++)
    if (strcmp(a->phys[i].name, b->phys[i].name) || a->phys[i].tag != b->phys[i].tag)
      return 0;
  return 1;
}

static void test_round_trip(const char *data)
{
  char ascii[1024], bin[1024], out[256];
  sls_msh_t *a = NULL, *b = NULL, *c = NULL;
  snprintf(ascii, sizeof ascii, "%s/models/box.msh", data);
  snprintf(bin, sizeof bin, "%s/models/box_bin.msh", data);
  snprintf(out, sizeof out, "/tmp/sls_test_msh_io_%ld.msh", (long)getpid());
  CHECK(sls_msh_read_file(ascii, sls_test_log, NULL, &a) == SLS_OK, "read %s", ascii);
  CHECK(sls_msh_read_file(bin, sls_test_log, NULL, &b) == SLS_OK, "read %s", bin);
  if (a && b) {
    CHECK(a->nnodes == 56 && a->nent[3] == 1 && a->nent[2] == 6 && a->nphys == 3 && a->nperiodic == 9,
          "box.msh: %zu nodes, %zu volumes, %zu surfaces, %zu names, %zu periodic links", a->nnodes, a->nent[3],
          a->nent[2], a->nphys, a->nperiodic);
    /* gmsh writes ASCII with 16 digits, binary exactly: the same model to 1e-15 */
    CHECK(a->nnodes == b->nnodes && a->nblocks == b->nblocks, "ASCII and binary differ in size");
    if (a->nnodes == b->nnodes) {
      size_t i;
      double d = 0;
      for (i = 0; i < 3 * a->nnodes; i++)
        d = fmax(d, fabs(a->xyz[i] - b->xyz[i]));
      CHECK(d <= 1e-15, "ASCII and binary coordinates differ by %g", d);
    }
    CHECK(sls_msh_write_file(out, b, sls_test_log, NULL) == SLS_OK, "write %s", out);
    CHECK(sls_msh_read_file(out, sls_test_log, NULL, &c) == SLS_OK, "read back %s", out);
    CHECK(c && same_model(b, c), "the binary model written and read back differs");
  }
  remove(out);
  sls_msh_destroy(a);
  sls_msh_destroy(b);
  sls_msh_destroy(c);
}

/* A node no element uses is left out of the file. */
static void test_unused_nodes(void)
{
  sls_msh_t *m = NULL, *r = NULL;
  size_t tags[2] = {7, 9}, first, et = 1, nd = 0;
  double xyz[6] = {0, 0, 0, 1, 2, 3};
  char out[256];
  snprintf(out, sizeof out, "/tmp/sls_test_msh_unused_%ld.msh", (long)getpid());
  CHECK(sls_msh_new("u", &m) == SLS_OK, "new");
  if (!m)
    return;
  CHECK(sls_msh_add_nodes(m, 2, tags, xyz, 0, 1, &first) == SLS_OK && first == 0, "nodes");
  CHECK(sls_msh_add_block(m, 0, 1, SLS_MSH_POINT, 1, 1, &et, &nd) == SLS_OK, "block");
  CHECK(sls_msh_write_file(out, m, sls_test_log, NULL) == SLS_OK, "write");
  CHECK(sls_msh_read_file(out, sls_test_log, NULL, &r) == SLS_OK, "read");
  CHECK(r && r->nnodes == 1 && r->node_tag[0] == 7, "unused node 9 written (%zu nodes)", r ? r->nnodes : 0);
  remove(out);
  sls_msh_destroy(m);
  sls_msh_destroy(r);
}

int main(int argc, char **argv)
{
  if (argc < 2) {
    fprintf(stderr, "usage: test_msh_io DATA_DIR\n");
    return 2;
  }
  test_numbers();
  test_round_trip(argv[1]);
  test_unused_nodes();
  return sls_test_report("test_msh_io");
}
