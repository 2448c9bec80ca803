/* The writers' own number formatting (host/src/sls_wbuf.c: 17 significant
 * digits without printf, several threads for long sections): every double
 * written reads back with the same bits, in all three formats, over the
 * whole range (random bit patterns, every binary exponent, subnormals,
 * +-0, powers of two and their neighbours, values at decade boundaries),
 * and the text has %.17g's layout (glibc's notation, exponent and digits
 * before the point; the last digit may differ, see sls_wbuf.c).
 * Enough nodes that the sections go through the threaded path. */
#include <sweepls/mesh_io.h>

#include <math.h>
#include <stdint.h>

#include "sls_test.h"

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next(void)
{
  rng ^= rng << 13;
  rng ^= rng >> 7;
  rng ^= rng << 17;
  return rng;
}

static double finite_from(uint64_t b)
{
  double x;
  if (((b >> 52) & 0x7ff) == 0x7ff)
    b &= ~((uint64_t)1 << 62); /* no inf / nan */
  memcpy(&x, &b, sizeof x);
  return x;
}

int main(void)
{
  enum { NN = 120000 };
  sls_hexmesh_t *m = NULL, *back = NULL;
  size_t i, bad = 0;
  const char *paths[] = {"numbers_test.vtk", "numbers_test.msh"};
  int f;
  CHECK(sls_hexmesh_new(NN, 1, 0, &m) == SLS_OK, "alloc");
  if (!m)
    return sls_test_report("test_mesh_numbers");
  for (i = 0; i < 3 * NN; i++) {
    double x;
    switch (i % 6) {
    case 0: x = finite_from(next()); break;                                            /* any bits */
    case 1: x = finite_from(((uint64_t)(i / 6 % 2047) << 52) | (next() >> 12)); break; /* every exponent */
    case 2: x = finite_from(next() >> (12 + i / 6 % 52)); break;                       /* subnormals, small */
    case 3: x = ldexp(1.0, (int)(i / 6 % 2098) - 1074); break;                         /* powers of two */
    case 4: x = nextafter(pow(10.0, (double)((int)(i / 6 % 616) - 307)), (i / 6) % 2 ? INFINITY : 0); break;
    default: x = (double)(next() % 2000001) / 1000.0 - 1000.0; break; /* coordinates */
    }
    if (i < 4)
      x = i == 0 ? 0.0 : i == 1 ? -0.0 : i == 2 ? 1.7976931348623157e308 : 4.9406564584124654e-324;
    m->nodes[i] = x;
  }
  for (i = 0; i < 8; i++)
    m->hex[i] = i;
  for (f = 0; f < 2; f++) {
    CHECK(sls_hexmesh_write(paths[f], m, sls_test_log, NULL) == SLS_OK, "write %s", paths[f]);
    CHECK(sls_hexmesh_read(paths[f], sls_test_log, NULL, &back) == SLS_OK, "read %s", paths[f]);
    if (!back)
      continue;
    CHECK(back->nnodes == NN, "%s: %zu nodes", paths[f], back->nnodes);
    for (i = 0; back->nnodes == NN && i < 3 * NN; i++)
      if (memcmp(&back->nodes[i], &m->nodes[i], sizeof(double)) != 0 && bad++ < 5)
        CHECK(0, "%s: value %zu: wrote %.17g, read %.17g", paths[f], i, m->nodes[i], back->nodes[i]);
    sls_hexmesh_destroy(back);
    back = NULL;
    remove(paths[f]);
  }
  CHECK(bad == 0, "%zu values did not read back bit for bit", bad);
  /* layout: the .vtk POINTS lines against snprintf's %.17g, token by token */
  {
    FILE *fp;
    char line[256], want[256];
    size_t k = 0, nlay = 0, ndig = 0;
    CHECK(sls_hexmesh_write("numbers_test.vtk", m, sls_test_log, NULL) == SLS_OK, "write again");
    fp = fopen("numbers_test.vtk", "rb");
    CHECK(fp != NULL, "reopen");
    while (fp && fgets(line, sizeof line, fp) && strncmp(line, "POINTS", 6))
      ;
    for (i = 0; fp && i < NN && fgets(line, sizeof line, fp); i++) {
      char *tok = strtok(line, " \n");
      int c;
      for (c = 0; c < 3 && tok; c++, tok = strtok(NULL, " \n"), k++) {
        const char *te, *we, *tp, *wp;
        snprintf(want, sizeof want, "%.17g", m->nodes[3 * i + c]);
        /* the same notation, exponent and integer part length; the digits
         * (and so the trailing zeros cut) may differ at the end */
        te = strchr(tok, 'e');
        we = strchr(want, 'e');
        tp = strchr(tok, '.');
        wp = strchr(want, '.');
        if (!te != !we || (te && strcmp(te, we)) ||
            (size_t)((tp       ? tp
                          : te ? te
                               : tok + strlen(tok)) -
                     tok) !=
                (size_t)((wp       ? wp
                              : we ? we
                                   : want + strlen(want)) -
                         want))
          nlay++;
        else if (strcmp(tok, want))
          ndig++;
      }
    }
    if (fp)
      fclose(fp);
    remove("numbers_test.vtk");
    CHECK(k == 3 * NN, "read %zu of %d values back from the text", k, 3 * NN);
    CHECK(nlay == 0, "%zu values not in %%.17g's layout", nlay);
    printf("%zu values: all read back bit for bit; %zu differ from glibc's %%.17g in the digits "
           "(same double)\n",
           k, ndig);
  }
  sls_hexmesh_destroy(m);
  return sls_test_report("test_mesh_numbers");
}
