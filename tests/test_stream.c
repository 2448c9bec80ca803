/* The pieces of bounded-memory sweeps (issue 10), in the library:
 *   - exact sums: known sums that plain double addition gets wrong, ties,
 *     subnormals, overflow, specials; any order and any split give the
 *     same bits;
 *   - a quality summary in parts equals the summary of the whole;
 *   - the volume index and the one-at-a-time reader: entries where the
 *     volumes start, a read from any entry equals the sequential read,
 *     what follows a volume, the errors;
 *   - the mesh stream: a mesh given in parts, written as .vtk / .vtu /
 *     .msh, equals sls_hexmesh_write of the whole, byte for byte; .msh
 *     pieces and the .pvtu index; parts that do not add up are refused. */
#define _POSIX_C_SOURCE 200809L
#include "sls_test.h"

#include <sweepls/gen.h>
#include <sweepls/mesh_stream.h>
#include <sweepls/quality.h>
#include <sweepls/sweep.h>
#include <sweepls/volume.h>

#include <float.h>
#include <stdint.h>
#include <unistd.h>

static char logbuf[4096];

static void cap_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  if (level >= SLS_LOG_WARNING)
    snprintf(logbuf, sizeof logbuf, "%s", msg);
}

static double xsum_of(const double *x, size_t n)
{
  sls_xsum_t s;
  size_t i;
  sls_xsum_init(&s);
  for (i = 0; i < n; i++)
    sls_xsum_add(&s, x[i]);
  return sls_xsum_value(&s);
}

static uint64_t rng_state = 88172645463325252ull;
static double urand(void)
{
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 7;
  rng_state ^= rng_state << 17;
  return (double)(rng_state >> 11) / 9007199254740992.0;
}

static void test_xsum(void)
{
  /* table: values, the exact sum rounded to nearest even */
  static const struct {
    double x[4];
    size_t n;
    double sum;
  } rows[] = {
      {{1e16, 1.0, -1e16, 0}, 3, 1.0},                    /* doubles give 0 */
      {{1.0, 0x1p-53, 0, 0}, 2, 1.0},                     /* a tie: to even */
      {{1.0, 0x1p-53, 0x1p-105, 0}, 3, 1.0 + 0x1p-52},    /* just above the tie */
      {{1.0 + 0x1p-52, 0x1p-53, 0, 0}, 2, 1.0 + 0x1p-51}, /* a tie from odd: up */
      {{0x1p-1074, 0x1p-1074, 0x1p-1074, 0}, 3, 3 * 0x1p-1074},
      {{-1.5, 0.25, 0, 0}, 2, -1.25},
      {{DBL_MAX, DBL_MAX, 0, 0}, 2, INFINITY},
      {{DBL_MAX, DBL_MAX, -DBL_MAX, 0}, 3, DBL_MAX},    /* the partial sum overflowed, the sum does not */
      {{0.1, 0.2, -0.3, 0}, 3, 2.7755575615628914e-17}, /* the exact residue of the three doubles */
      {{1e300, -1e300, 1e-300, 0}, 3, 1e-300},
  };
  size_t k;
  for (k = 0; k < sizeof rows / sizeof rows[0]; k++) {
    double s = xsum_of(rows[k].x, rows[k].n);
    CHECK(s == rows[k].sum || (isinf(s) && isinf(rows[k].sum) && (s > 0) == (rows[k].sum > 0)),
          "row %zu: %.17g, expected %.17g", k, s, rows[k].sum);
  }
  {
    double nan_inf[2] = {INFINITY, -INFINITY}, one_inf[2] = {1, -INFINITY}, nan1[2] = {NAN, 1};
    CHECK(isnan(xsum_of(nan_inf, 2)), "inf - inf");
    CHECK(xsum_of(one_inf, 2) == -INFINITY, "1 - inf");
    CHECK(isnan(xsum_of(nan1, 2)), "NaN");
    CHECK(xsum_of(NULL, 0) == 0.0, "empty");
  }
  /* 100 000 values of mixed magnitudes: every order and every split into
   * parts merged gives the same bits; plain summation does not */
  {
    enum { N = 100000 };
    static double x[N];
    double fwd = 0, rev = 0, ref, s;
    sls_xsum_t parts[7], all;
    size_t i;
    for (i = 0; i < N; i++)
      x[i] = (urand() - 0.3) * pow(10.0, (double)(int)(urand() * 30) - 15);
    for (i = 0; i < N; i++) {
      fwd += x[i];
      rev += x[N - 1 - i];
    }
    ref = xsum_of(x, N);
    {
      sls_xsum_t r;
      sls_xsum_init(&r);
      for (i = 0; i < N; i++)
        sls_xsum_add(&r, x[N - 1 - i]);
      CHECK(sls_xsum_value(&r) == ref, "reversed: %.17g vs %.17g", sls_xsum_value(&r), ref);
    }
    for (i = 0; i < 7; i++)
      sls_xsum_init(&parts[i]);
    for (i = 0; i < N; i++)
      sls_xsum_add(&parts[(i * 2654435761u) % 7], x[i]);
    sls_xsum_init(&all);
    for (i = 0; i < 7; i++)
      sls_xsum_merge(&all, &parts[6 - i]);
    s = sls_xsum_value(&all);
    CHECK(s == ref, "7 parts merged: %.17g vs %.17g", s, ref);
    /* normalised digits summed as integers (what an MPI_SUM does) */
    {
      sls_xsum_t sum;
      int d;
      sls_xsum_init(&sum);
      for (i = 0; i < 7; i++) {
        sls_xsum_normalize(&parts[i]);
        for (d = 0; d < SLS_XSUM_DIGITS; d++)
          sum.digit[d] += parts[i].digit[d];
      }
      CHECK(sls_xsum_value(&sum) == ref, "integer sum of digits");
    }
    printf("xsum: 100000 values: exact %.17g, forward %.17g, reversed %.17g\n", ref, fwd, rev);
    CHECK(fabs(ref - fwd) <= 1e-12 * fabs(ref) + 1e-12, "the exact sum is far from the plain one");
  }
}

static void test_summary_parts(void)
{
  enum { N = 5000 };
  static double f[N], s[N];
  sls_quality_summary_t whole, parts;
  sls_quality_acc_t a[3], m;
  size_t i, cut1 = 1234, cut2 = 4000;
  int k;
  for (i = 0; i < N; i++) {
    f[i] = i % 97 == 0 ? 0.0 : 0.3 + 0.7 * urand();
    s[i] = f[i] * (0.5 + 0.5 * urand());
  }
  CHECK(sls_quality_summarize(f, s, N, &whole) == SLS_OK, "summarize");
  for (k = 0; k < 3; k++)
    sls_quality_acc_init(&a[k]);
  /* parts out of order: [cut2, N), [0, cut1), [cut1, cut2) */
  sls_quality_acc_add(&a[0], f + cut2, s + cut2, N - cut2);
  sls_quality_acc_add(&a[1], f, s, cut1);
  sls_quality_acc_add(&a[2], f + cut1, s + cut1, cut2 - cut1);
  sls_quality_acc_init(&m);
  for (k = 0; k < 3; k++)
    sls_quality_acc_merge(&m, &a[k]);
  {
    double mean = sls_quality_acc_mean(&m);
    sls_quality_acc_t d[2];
    sls_quality_acc_init(&d[0]);
    sls_quality_acc_init(&d[1]);
    sls_quality_acc_add_dev(&d[0], f + 2000, N - 2000, mean);
    sls_quality_acc_add_dev(&d[1], f, 2000, mean);
    sls_xsum_merge(&m.f_dev2, &d[0].f_dev2);
    sls_xsum_merge(&m.f_dev2, &d[1].f_dev2);
  }
  sls_quality_acc_finish(&m, &parts);
  CHECK(memcmp(&whole, &parts, sizeof whole) == 0, "parts: mean %.17g/%.17g std %.17g/%.17g", whole.f_mean,
        parts.f_mean, whole.f_std, parts.f_std);
  CHECK(whole.elements == N && whole.inverted == (N + 96) / 97, "counts %zu %zu", whole.elements, whole.inverted);
  /* the mean of 0.1 ten times: exactly rounded (a plain sum gives 0.09999999999999999) */
  {
    double t[10];
    for (i = 0; i < 10; i++)
      t[i] = 0.1;
    CHECK(sls_quality_summarize(t, NULL, 10, &whole) == SLS_OK && whole.f_mean == 0.1, "mean %.17g", whole.f_mean);
  }
}

/* ---- index and reader ------------------------------------------------------- */

static void write_text(const char *path, const char *text)
{
  FILE *f = fopen(path, "wb");
  if (!f || fputs(text, f) < 0 || fclose(f) != 0)
    CHECK(0, "cannot write %s", path);
}

static int same_volume(const sls_volume_t *a, const sls_volume_t *b)
{
  size_t L1 = a->nlayers > 1 ? a->nlayers - 1 : 0;
  return !strcmp(a->name, b->name) && a->nnodes == b->nnodes && a->nquads == b->nquads && a->nlayers == b->nlayers &&
      !memcmp(a->source, b->source, 3 * a->nnodes * sizeof(double)) &&
      !memcmp(a->target, b->target, 3 * a->nnodes * sizeof(double)) &&
      !memcmp(a->quads, b->quads, 4 * a->nquads * sizeof(size_t)) &&
      (!L1 || !memcmp(a->layers, b->layers, 3 * L1 * a->nboundary * sizeof(double)));
}

static void test_index_reader(const char *dir)
{
  char path[1024], path2[1024];
  sls_volume_t **vols = NULL, **more = NULL;
  size_t n = 0, nm = 0, ne = 0, k;
  sls_volume_index_entry_t *e = NULL;
  sls_gen_params_t gp;
  sls_volume_reader_t *r = NULL;
  FILE *f;
  sls_gen_params_init(&gp);
  gp.count = 5;
  gp.res = 4;
  gp.layers = 3;
  CHECK(sls_gen("bulk", &gp, NULL, NULL, &vols, &n) == SLS_OK && n == 5, "gen");
  /* a file with comments, blank lines, CRLF ends and a volume without a name */
  snprintf(path, sizeof path, "%s/five.vol", dir);
  f = fopen(path, "wb");
  fputs("# five volumes\r\n\r\n", f);
  for (k = 0; k < n; k++) {
    if (k == 2)
      fputs("   # between volumes\n\n", f);
    sls_volume_write(f, vols[k]);
  }
  fclose(f);
  CHECK(sls_volume_read_file(path, NULL, NULL, &more, &nm) == SLS_OK && nm == 5, "read_file");
  CHECK(sls_volume_index_file(path, NULL, NULL, &e, &ne) == SLS_OK && ne == 5, "index: %zu entries", ne);
  for (k = 0; k < ne && k < nm; k++) {
    sls_volume_t *v = NULL;
    CHECK(e[k].index == k && e[k].nnodes == more[k]->nnodes && e[k].nquads == more[k]->nquads &&
              e[k].nlayers == more[k]->nlayers,
          "entry %zu: index %zu N %zu F %zu L %zu", k, e[k].index, e[k].nnodes, e[k].nquads, e[k].nlayers);
    /* from each entry, in a fresh reader: the same volume, then what follows */
    CHECK(sls_volume_reader_open(path, NULL, NULL, &r) == SLS_OK, "open");
    CHECK(sls_volume_reader_seek(r, &e[k]) == SLS_OK, "seek");
    CHECK(sls_volume_reader_next(r, &v) == SLS_OK && v && same_volume(v, more[k]), "volume %zu from its entry", k);
    CHECK(sls_volume_reader_at_volume(r) == (k + 1 < ne ? 1 : 0), "after volume %zu", k);
    sls_volume_destroy(v);
    sls_volume_reader_close(r);
  }
  CHECK(ne >= 3 && e[0].line == 3 && e[2].offset > e[1].offset, "entry 0 at line %zu", ne ? e[0].line : 0);
  /* the sequential reader: the five, then the end */
  CHECK(sls_volume_reader_open(path, NULL, NULL, &r) == SLS_OK, "open");
  for (k = 0; k < 6; k++) {
    sls_volume_t *v = NULL;
    CHECK(sls_volume_reader_next(r, &v) == SLS_OK, "next %zu", k);
    CHECK(k < 5 ? v && same_volume(v, more[k]) : !v, "sequential volume %zu", k);
    sls_volume_destroy(v);
  }
  sls_volume_reader_close(r);
  free(e);
  e = NULL;
  /* garbage after a volume: at_volume says so and next names the line */
  snprintf(path2, sizeof path2, "%s/junk.vol", dir);
  f = fopen(path2, "wb");
  sls_volume_write(f, vols[0]);
  fputs("junk here\n", f);
  sls_volume_write(f, vols[1]);
  fclose(f);
  CHECK(sls_volume_index_file(path2, NULL, NULL, &e, &ne) == SLS_OK && ne == 2, "junk index %zu", ne);
  CHECK(sls_volume_reader_open(path2, cap_log, NULL, &r) == SLS_OK, "open junk");
  {
    sls_volume_t *v = NULL;
    CHECK(sls_volume_reader_next(r, &v) == SLS_OK && v, "first volume");
    sls_volume_destroy(v);
    v = NULL;
    CHECK(sls_volume_reader_at_volume(r) == -1, "junk follows");
    logbuf[0] = '\0';
    CHECK(sls_volume_reader_next(r, &v) == SLS_ERR_PARSE && !v, "junk is an error");
    CHECK(strstr(logbuf, "junk.vol:") && strstr(logbuf, "expected 'sweepls-volume 1 [NAME]'"), "message: %s", logbuf);
  }
  sls_volume_reader_close(r);
  free(e);
  e = NULL;
  /* a file of comments only, and a file that starts with numbers */
  write_text(path2, "# nothing\n\n");
  logbuf[0] = '\0';
  CHECK(sls_volume_index_file(path2, cap_log, NULL, &e, &ne) == SLS_ERR_PARSE &&
            strstr(logbuf, "no volume in the file"),
        "empty: %s", logbuf);
  CHECK(sls_volume_reader_open(path2, cap_log, NULL, &r) == SLS_OK, "open empty");
  {
    sls_volume_t *v = NULL;
    CHECK(sls_volume_reader_next(r, &v) == SLS_ERR_PARSE, "empty file: the reader says so too");
  }
  sls_volume_reader_close(r);
  write_text(path2, "1 2 3\nsweepls-volume 1 a\n");
  CHECK(sls_volume_index_file(path2, NULL, NULL, &e, &ne) == SLS_OK && ne == 2 && e[0].line == 1 && e[1].line == 2,
        "leading numbers: %zu entries", ne);
  free(e);
  logbuf[0] = '\0';
  CHECK(sls_volume_index_file("/nonexistent/x.vol", cap_log, NULL, &e, &ne) == SLS_ERR_IO, "missing file");
  sls_volume_list_destroy(vols, n);
  sls_volume_list_destroy(more, nm);
  remove(path);
  remove(path2);
}

/* ---- the mesh stream ------------------------------------------------------- */

static char *slurp(const char *path, size_t *len)
{
  FILE *f = fopen(path, "rb");
  char *b = NULL;
  long n;
  *len = 0;
  if (!f)
    return NULL;
  fseek(f, 0, SEEK_END);
  n = ftell(f);
  fseek(f, 0, SEEK_SET);
  b = malloc((size_t)n + 1);
  if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
    free(b);
    b = NULL;
  }
  fclose(f);
  if (b) {
    b[n] = '\0';
    *len = (size_t)n;
  }
  return b;
}

static int same_file(const char *a, const char *b)
{
  size_t la, lb;
  char *x = slurp(a, &la), *y = slurp(b, &lb);
  int same = x && y && la == lb && !memcmp(x, y, la);
  free(x);
  free(y);
  return same;
}

/* The part of r made of volumes [v0, v1): numbered from 0. */
static sls_hexmesh_t *part_of(const sls_sweep_result_t *r, const sls_hexmesh_t *whole, size_t v0, size_t v1)
{
  size_t n0 = r->node_off[v0], n1 = r->node_off[v1], h0 = r->hex_off[v0], h1 = r->hex_off[v1], i;
  sls_hexmesh_t *m = NULL;
  if (sls_hexmesh_new(n1 - n0, h1 - h0, 1, &m) != SLS_OK)
    return NULL;
  memcpy(m->nodes, r->nodes + 3 * n0, 3 * (n1 - n0) * sizeof(double));
  for (i = 0; i < 8 * (h1 - h0); i++)
    m->hex[i] = r->hexes[8 * h0 + i] - n0;
  memcpy(m->f_shape, whole->f_shape + h0, (h1 - h0) * sizeof(double));
  memcpy(m->shape, whole->shape + h0, (h1 - h0) * sizeof(double));
  return m;
}

static void test_stream(const char *dir)
{
  sls_volume_t **vols = NULL;
  size_t n = 0, v, N[16], F[16], L[16];
  sls_gen_params_t gp;
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t whole;
  sls_hexstream_t *s = NULL;
  static const size_t cuts[] = {0, 1, 2, 5, 6, 9}; /* parts of 1, 1, 3, 1, 3 volumes */
  const char *ext[3] = {".vtk", ".vtu", ".msh"};
  char a[1024], b[1024];
  size_t c;
  int k;
  sls_gen_params_init(&gp);
  gp.count = 9;
  gp.res = 5;
  gp.layers = 4;
  CHECK(sls_gen("bulk", &gp, NULL, NULL, &vols, &n) == SLS_OK && n == 9, "gen");
  CHECK(sls_sweep(vols, n, NULL, NULL, &r) == SLS_OK, "sweep");
  memset(&whole, 0, sizeof whole);
  whole.nnodes = r->nnodes;
  whole.nodes = r->nodes;
  whole.nhex = r->nhexes;
  whole.hex = r->hexes;
  whole.f_shape = malloc(r->nhexes * sizeof(double));
  whole.shape = malloc(r->nhexes * sizeof(double));
  CHECK(sls_hex_quality_reference(whole.nodes, whole.nnodes, whole.hex, whole.nhex, whole.f_shape, whole.shape) ==
            SLS_OK,
        "quality");
  CHECK(sls_hexstream_new(dir, SLS_HEXSTREAM_SHAPE, cap_log, NULL, &s) == SLS_OK, "stream");
  for (c = 0; c + 1 < sizeof cuts / sizeof cuts[0]; c++) {
    sls_hexmesh_t *p = part_of(r, &whole, cuts[c], cuts[c + 1]);
    for (v = cuts[c]; v < cuts[c + 1]; v++) {
      N[v - cuts[c]] = vols[v]->nnodes;
      F[v - cuts[c]] = vols[v]->nquads;
      L[v - cuts[c]] = vols[v]->nlayers;
    }
    CHECK(p && sls_hexstream_add(s, p, cuts[c + 1] - cuts[c], N, F, L) == SLS_OK, "part %zu", c);
    if (c == 0) { /* counts that do not add up, a wrong layer count */
      N[0]++;
      CHECK(sls_hexstream_add(s, p, 1, N, F, L) == SLS_ERR_INVALID_ARGUMENT, "bad N");
      N[0]--;
      L[0]++;
      CHECK(sls_hexstream_add(s, p, 1, N, F, L) == SLS_ERR_INVALID_ARGUMENT, "bad L");
    }
    sls_hexmesh_destroy(p);
  }
  CHECK(sls_hexstream_nnodes(s) == whole.nnodes && sls_hexstream_nhex(s) == whole.nhex, "totals");
  for (k = 0; k < 3; k++) {
    snprintf(a, sizeof a, "%s/whole%s", dir, ext[k]);
    snprintf(b, sizeof b, "%s/stream%s", dir, ext[k]);
    {
      sls_hexmesh_t w = whole;
      if (k == 2)
        w.f_shape = w.shape = NULL; /* the stream's .msh is the mesh alone, as the CLI writes it */
      CHECK(sls_hexmesh_write(a, &w, NULL, NULL) == SLS_OK, "write %s", a);
    }
    CHECK(sls_hexstream_write(s, b, 1, NULL, NULL, NULL) == SLS_OK, "stream write %s", b);
    CHECK(same_file(a, b), "%s: the stream's bytes differ from the whole mesh's", ext[k]);
    remove(a);
    remove(b);
  }
  /* pass 2 of the summary from the spill equals the whole's */
  {
    sls_quality_acc_t acc;
    sls_quality_summary_t q1, q2;
    sls_quality_acc_init(&acc);
    sls_quality_acc_add(&acc, whole.f_shape, whole.shape, whole.nhex);
    CHECK(sls_hexstream_quality_dev(s, &acc, sls_quality_acc_mean(&acc)) == SLS_OK, "quality_dev");
    sls_quality_acc_finish(&acc, &q2);
    sls_quality_summarize(whole.f_shape, whole.shape, whole.nhex, &q1);
    CHECK(memcmp(&q1, &q2, sizeof q1) == 0, "summary from the spill");
  }
  /* a .msh piece: partition 2 of 3, tags from 100 and 200, the given box */
  {
    sls_msh_part_t part;
    char *text;
    size_t len;
    memset(&part, 0, sizeof part);
    part.part = 2;
    part.nparts = 3;
    part.node_tag0 = 100;
    part.elem_tag0 = 200;
    for (k = 0; k < 3; k++) {
      part.box[k] = -10;
      part.box[3 + k] = 10;
    }
    snprintf(b, sizeof b, "%s/piece.msh", dir);
    CHECK(sls_hexstream_write(s, b, 0, &part, NULL, NULL) == SLS_OK, "piece");
    text = slurp(b, &len);
    CHECK(text && strstr(text, "$Entities\n0 0 0 1\n1 -10 -10 -10 10 10 10 0 0\n$EndEntities\n"), "model entity box");
    CHECK(text && strstr(text, "$PartitionedEntities\n3\n0\n0 0 0 1\n3 3 1 1 2 "), "partition entity");
    snprintf(a, sizeof a, "$Nodes\n1 %zu 101 %zu\n3 3 0 %zu\n101\n", whole.nnodes, 100 + whole.nnodes, whole.nnodes);
    CHECK(text && strstr(text, a), "node block: %s", a);
    snprintf(a, sizeof a, "$Elements\n1 %zu 201 %zu\n3 3 5 %zu\n201 %zu ", whole.nhex, 200 + whole.nhex, whole.nhex,
             whole.hex[0] + 101);
    CHECK(text && strstr(text, a), "element block: %s", a);
    free(text);
    part.part = 4;
    CHECK(sls_hexstream_write(s, b, 0, &part, NULL, NULL) == SLS_ERR_INVALID_ARGUMENT, "partition 4 of 3");
    remove(b);
  }
  /* the .pvtu index */
  {
    const char *pieces[2] = {"m_0.vtu", "m_1.vtu"}, *bad[1] = {"a\"b.vtu"};
    char *text;
    size_t len;
    snprintf(b, sizeof b, "%s/m.pvtu", dir);
    CHECK(sls_pvtu_write(b, pieces, 2, SLS_PVTU_QUALITY, NULL, NULL) == SLS_OK, "pvtu");
    text = slurp(b, &len);
    CHECK(text && strstr(text, "<PUnstructuredGrid GhostLevel=\"0\">") &&
              strstr(text, "<PDataArray type=\"Float64\" Name=\"shape\"/>") &&
              strstr(text, "    <Piece Source=\"m_0.vtu\"/>\n    <Piece Source=\"m_1.vtu\"/>\n"),
          "pvtu text: %s", text ? text : "");
    free(text);
    CHECK(sls_pvtu_write(b, bad, 1, 0, NULL, NULL) == SLS_ERR_INVALID_ARGUMENT, "a quote in a piece name");
    remove(b);
  }
  sls_hexstream_destroy(s);
  s = NULL;
  /* only the summary's second pass: no mesh kept, none written */
  {
    sls_hexmesh_t *p = part_of(r, &whole, 0, n);
    sls_quality_acc_t acc;
    sls_quality_summary_t q1, q2;
    for (v = 0; v < n; v++) {
      N[v] = vols[v]->nnodes;
      F[v] = vols[v]->nquads;
      L[v] = vols[v]->nlayers;
    }
    CHECK(sls_hexstream_new(dir, SLS_HEXSTREAM_NO_MESH, cap_log, NULL, &s) == SLS_OK, "no-mesh stream");
    CHECK(p && sls_hexstream_add(s, p, n, N, F, L) == SLS_OK, "no-mesh add");
    sls_quality_acc_init(&acc);
    sls_quality_acc_add(&acc, whole.f_shape, whole.shape, whole.nhex);
    CHECK(sls_hexstream_quality_dev(s, &acc, sls_quality_acc_mean(&acc)) == SLS_OK, "no-mesh quality_dev");
    sls_quality_acc_finish(&acc, &q2);
    sls_quality_summarize(whole.f_shape, whole.shape, whole.nhex, &q1);
    CHECK(memcmp(&q1, &q2, sizeof q1) == 0, "no-mesh summary");
    snprintf(b, sizeof b, "%s/nomesh.vtu", dir);
    CHECK(sls_hexstream_write(s, b, 1, NULL, NULL, NULL) == SLS_ERR_INVALID_ARGUMENT, "no-mesh write refused");
    sls_hexmesh_destroy(p);
    sls_hexstream_destroy(s);
    s = NULL;
  }
  CHECK(sls_hexstream_new("/nonexistent/dir", 0, cap_log, NULL, &s) == SLS_ERR_IO && !s, "no spill folder");
  free(whole.f_shape);
  free(whole.shape);
  sls_sweep_result_destroy(r);
  sls_volume_list_destroy(vols, n);
}

int main(int argc, char **argv)
{
  const char *dir = argc > 1 ? argv[1] : ".";
  test_xsum();
  test_summary_parts();
  test_index_reader(dir);
  test_stream(dir);
  if (sls_test_failures) {
    fprintf(stderr, "%d check(s) failed\n", sls_test_failures);
    return 1;
  }
  printf("stream library checks passed\n");
  return 0;
}
