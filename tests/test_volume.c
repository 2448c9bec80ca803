/* Volume format reader/writer and boundary extraction (issue 3 item 1). */
#include <sweepls/volume.h>

#include <stdarg.h>

#include "sls_test.h"

/* ---- a text builder that remembers where it put things ------------- */
typedef struct {
  char text[16384];
  size_t len;
  size_t line; /* lines written so far */
} tb_t;

static size_t tb_line(tb_t *t, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  t->len += (size_t)vsnprintf(t->text + t->len, sizeof t->text - t->len, fmt, ap);
  va_end(ap);
  t->len += (size_t)snprintf(t->text + t->len, sizeof t->text - t->len, "\n");
  return ++t->line;
}

/* the 3 x 3 grid cap: nodes j*3+i at (i, j, 0); 4 quads, counter-clockwise */
static double gnodes[16][3];
static size_t gquads[8][4] = {{0, 1, 4, 3}, {1, 2, 5, 4}, {3, 4, 7, 6}, {4, 5, 8, 7}};

typedef struct {
  size_t nn, nq, L;
  size_t nn_header, nq_header; /* what the headers claim */
  int node_lines_delta;        /* lines written = nn + delta */
  const char *node_override;   /* replace node line override_idx */
  size_t override_idx;
  const char *target_override;
  size_t target_idx;
  int target_collinear;
  size_t nb; /* boundary nodes: lines per layer block */
  size_t layer_blocks;
  int short_block; /* last layer block one line short */
  /* lines recorded */
  size_t header, node_line[16], quads_header, quad_line[8], target_header, target_line[16], layers_header, end_line,
      extra_line;
} vspec_t;

static void spec_default(vspec_t *s)
{
  memset(s, 0, sizeof *s);
  s->nn = s->nn_header = 9;
  s->nq = s->nq_header = 4;
  s->L = 3;
  s->nb = 8;
  s->layer_blocks = 2;
  s->override_idx = s->target_idx = (size_t)-1;
}

static void emit(tb_t *t, vspec_t *s, const char *name)
{
  size_t i, k, nlines;
  s->header = tb_line(t, "sweepls-volume 1 %s   # a comment", name);
  tb_line(t, "");
  tb_line(t, "nodes %zu", s->nn_header);
  s->header = s->header;
  nlines = (size_t)((long)s->nn + s->node_lines_delta);
  for (i = 0; i < nlines; i++) {
    size_t j = i < s->nn ? i : s->nn - 1;
    if (i == s->override_idx)
      s->node_line[i] = tb_line(t, "%s", s->node_override);
    else if (i < s->nn)
      s->node_line[i] = tb_line(t, "%.17g %.17g %.17g", gnodes[j][0], gnodes[j][1], gnodes[j][2]);
    else
      s->extra_line = tb_line(t, "%.17g %.17g %.17g", gnodes[j][0], gnodes[j][1], 5.0);
  }
  s->quads_header = tb_line(t, "quads %zu", s->nq_header);
  for (i = 0; i < s->nq; i++)
    s->quad_line[i] = tb_line(t, "%zu %zu %zu %zu", gquads[i][0], gquads[i][1], gquads[i][2], gquads[i][3]);
  s->target_header = tb_line(t, "target");
  for (i = 0; i < s->nn; i++) {
    if (i == s->target_idx)
      s->target_line[i] = tb_line(t, "%s", s->target_override);
    else
      s->target_line[i] =
          tb_line(t, "%.17g %.17g %.17g", gnodes[i][0], s->target_collinear ? 0.0 : gnodes[i][1], gnodes[i][2] + 3.0);
  }
  s->layers_header = tb_line(t, "layers %zu", s->L);
  for (k = 0; k < s->layer_blocks; k++) {
    size_t n = s->nb - (s->short_block && k + 1 == s->layer_blocks);
    tb_line(t, "layer");
    /* boundary nodes in increasing index order: all but node 4 */
    for (i = 0; i < n; i++) {
      size_t node = i < 4 ? i : i + 1;
      tb_line(t, "%g %g %g", gnodes[node][0] * (1.0 + 0.1 * (double)(k + 1)), gnodes[node][1],
              (double)(k + 1) + 0.01 * (double)node);
    }
  }
  s->end_line = tb_line(t, "end");
}

static const char *tmpname = "test_volume_tmp.vol";
static char logbuf[8192];

static void cap_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  (void)level;
  snprintf(logbuf + strlen(logbuf), sizeof logbuf - strlen(logbuf), "%s\n", msg);
}

static sls_status_t parse_text(const char *text, sls_volume_t ***vols, size_t *n)
{
  FILE *f = fopen(tmpname, "wb");
  if (!f)
    return SLS_ERR_IO;
  fputs(text, f);
  fclose(f);
  logbuf[0] = 0;
  return sls_volume_read_file(tmpname, cap_log, NULL, vols, n);
}

/* Expect a parse error whose message points at line and mentions word. */
static void expect_error(const char *what, tb_t *t, size_t line, const char *word)
{
  sls_volume_t **v = NULL;
  size_t n = 0;
  char where[128];
  sls_status_t st = parse_text(t->text, &v, &n);
  snprintf(where, sizeof where, "%s:%zu: ", tmpname, line);
  printf("%-32s -> %s", what, logbuf);
  CHECK(st == SLS_ERR_PARSE, "%s: status %s", what, sls_status_string(st));
  CHECK(strstr(logbuf, where) != NULL, "%s: expected a message at line %zu, got: %s", what, line, logbuf);
  CHECK(strstr(logbuf, word) != NULL, "%s: expected '%s' in: %s", what, word, logbuf);
  CHECK(v == NULL && n == 0, "%s: no volumes on error", what);
  if (st == SLS_OK)
    sls_volume_list_destroy(v, n);
}

static int volumes_equal(const sls_volume_t *a, const sls_volume_t *b)
{
  return a->nnodes == b->nnodes && a->nquads == b->nquads && a->nlayers == b->nlayers && a->nboundary == b->nboundary &&
      !strcmp(a->name, b->name) && !memcmp(a->source, b->source, 3 * a->nnodes * sizeof(double)) &&
      !memcmp(a->target, b->target, 3 * a->nnodes * sizeof(double)) &&
      !memcmp(a->quads, b->quads, 4 * a->nquads * sizeof(size_t)) &&
      (a->nlayers < 2 || !memcmp(a->layers, b->layers, 3 * a->nboundary * (a->nlayers - 1) * sizeof(double)));
}

int main(void)
{
  tb_t t;
  vspec_t s;
  sls_volume_t **v = NULL;
  size_t n = 0, i;
  sls_status_t st;

  for (i = 0; i < 9; i++) {
    gnodes[i][0] = (double)(i % 3);
    gnodes[i][1] = (double)(i / 3);
    gnodes[i][2] = 0.1 * (double)(i == 4);
  }

  /* ---- a valid file with two volumes, comments and blank lines ---- */
  memset(&t, 0, sizeof t);
  spec_default(&s);
  emit(&t, &s, "gridA");
  tb_line(&t, "# second volume: one quad, one layer");
  tb_line(&t, "sweepls-volume 1");
  tb_line(&t, "nodes 4");
  tb_line(&t, "0 0 0");
  tb_line(&t, "1 0 0");
  tb_line(&t, "  1 1 0   # trailing comment");
  tb_line(&t, "0 1 0");
  tb_line(&t, "quads 1");
  tb_line(&t, "0 1 2 3");
  tb_line(&t, "target");
  tb_line(&t, "0 0 1\n1 0 1\n1 1 1\n0 1 1");
  tb_line(&t, "layers 1");
  tb_line(&t, "end");
  st = parse_text(t.text, &v, &n);
  CHECK(st == SLS_OK && n == 2, "two volumes: %s, %zu; log: %s", sls_status_string(st), n, logbuf);
  if (st == SLS_OK && n == 2) {
    const sls_volume_t *a = v[0], *b = v[1];
    static const size_t bnd[8] = {0, 1, 2, 3, 5, 6, 7, 8};
    static const size_t loop[8] = {0, 1, 2, 5, 8, 7, 6, 3};
    CHECK(!strcmp(a->name, "gridA") && a->nnodes == 9 && a->nquads == 4 && a->nlayers == 3, "A sizes");
    CHECK(a->nboundary == 8 && !memcmp(a->boundary, bnd, sizeof bnd), "A boundary");
    CHECK(a->nloops == 1 && a->loop_ptr[1] == 8 && !memcmp(a->loop_nodes, loop, sizeof loop), "A loop order");
    CHECK(a->ninner == 1 && a->inner[0] == 4 && a->boundary_index[4] == SLS_NOT_BOUNDARY && a->boundary_index[5] == 4,
          "A inner");
    CHECK(a->layers && a->layers[3 * (8 + 4) + 2] == 2.0 + 0.01 * 5, "A layer 2, boundary node 5: %g",
          a->layers ? a->layers[3 * (8 + 4) + 2] : -1.0);
    CHECK(sls_volume_boundary_position(a, 0, 4) == a->source + 15 &&
              sls_volume_boundary_position(a, 3, 4) == a->target + 15 &&
              sls_volume_boundary_position(a, 1, 4) == a->layers + 12 && !sls_volume_boundary_position(a, 4, 0),
          "boundary positions");
    CHECK(strstr(b->name, tmpname) && b->nnodes == 4 && b->nlayers == 1 && b->nboundary == 4 && b->ninner == 0 &&
              b->nloops == 1,
          "B");
    CHECK(b->source[3 * 2 + 0] == 1.0 && b->target[3 * 3 + 2] == 1.0, "B coordinates");
    /* writer round trip, exact (%.17g) */
    {
      sls_volume_t **w = NULL;
      size_t nw = 0;
      CHECK(sls_volume_write_file("test_volume_rt.vol", v, n, cap_log, NULL) == SLS_OK, "write: %s", logbuf);
      CHECK(sls_volume_read_file("test_volume_rt.vol", cap_log, NULL, &w, &nw) == SLS_OK && nw == 2, "re-read: %s",
            logbuf);
      if (nw == 2) {
        CHECK(volumes_equal(v[0], w[0]), "round trip A");
        /* B had no name: it gets the one the reader made up, written back as is */
        CHECK(volumes_equal(v[1], w[1]) ||
                  (v[1]->nnodes == w[1]->nnodes && !memcmp(v[1]->source, w[1]->source, 12 * sizeof(double))),
              "round trip B");
      }
      sls_volume_list_destroy(w, nw);
      remove("test_volume_rt.vol");
    }
  }
  sls_volume_list_destroy(v, n);
  v = NULL;

  /* ---- each error class, with its line ---- */
  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.node_lines_delta = -1;
  emit(&t, &s, "short_nodes");
  expect_error("nodes block one line short", &t, s.quads_header, "nodes block");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.node_lines_delta = 1;
  emit(&t, &s, "long_nodes");
  expect_error("nodes block one line long", &t, s.extra_line, "more lines than its header");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.override_idx = 6;
  s.node_override = "1 x 0";
  emit(&t, &s, "bad_number");
  expect_error("not a number", &t, s.node_line[6], "not a number");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  gquads[2][3] = 9;
  emit(&t, &s, "range");
  gquads[2][3] = 6;
  expect_error("quad index out of range", &t, s.quad_line[2], "out of range");

  /* three quads on edge (1, 4): two extra nodes and a quad (4, 1, 9, 10) */
  memset(&t, 0, sizeof t);
  spec_default(&s);
  gnodes[9][0] = 1, gnodes[9][1] = 0, gnodes[9][2] = -1;
  gnodes[10][0] = 1, gnodes[10][1] = 1, gnodes[10][2] = -1;
  gquads[4][0] = 4, gquads[4][1] = 1, gquads[4][2] = 9, gquads[4][3] = 10;
  s.nn = s.nn_header = 11;
  s.nq = s.nq_header = 5;
  emit(&t, &s, "nonmanifold");
  expect_error("non-manifold edge", &t, s.quad_line[4], "non-manifold edge (1, 4)");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  {
    size_t rev[4] = {7, 8, 5, 4};
    memcpy(gquads[3], rev, sizeof rev);
    emit(&t, &s, "flipped");
    gquads[3][0] = 4, gquads[3][1] = 5, gquads[3][2] = 8, gquads[3][3] = 7;
  }
  expect_error("inconsistent orientation", &t, s.quad_line[3], "inconsistent orientation");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  gnodes[9][0] = 7, gnodes[9][1] = 7, gnodes[9][2] = 7;
  s.nn = s.nn_header = 10;
  emit(&t, &s, "unused");
  expect_error("unused node", &t, s.node_line[9], "node 9 is used by no quad");

  /* two quads touching at node 2 only: the boundary is not a simple loop */
  memset(&t, 0, sizeof t);
  spec_default(&s);
  {
    double pn[7][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 1, 0}, {2, 2, 0}, {1, 2, 0}};
    size_t pq[2][4] = {{0, 1, 2, 3}, {2, 4, 5, 6}};
    double keepn[9][3];
    size_t keepq[4][4];
    memcpy(keepn, gnodes, sizeof keepn);
    memcpy(keepq, gquads, sizeof keepq);
    memcpy(gnodes, pn, sizeof pn);
    memcpy(gquads, pq, sizeof pq);
    s.nn = s.nn_header = 7;
    s.nq = s.nq_header = 2;
    emit(&t, &s, "pinched");
    memcpy(gnodes, keepn, sizeof keepn);
    memcpy(gquads, keepq, sizeof keepq);
  }
  expect_error("pinched boundary", &t, s.node_line[2], "boundary node 2");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.L = 0;
  s.layer_blocks = 0;
  emit(&t, &s, "nolayers");
  expect_error("layers 0", &t, s.layers_header, "layers must be >= 1");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.target_idx = 5;
  s.target_override = "nan 0 3";
  emit(&t, &s, "nan_target");
  expect_error("NaN target", &t, s.target_line[5], "not finite");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.target_collinear = 1;
  emit(&t, &s, "flat_target");
  expect_error("target without area", &t, s.target_line[0], "target cap");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.short_block = 1;
  emit(&t, &s, "short_layer");
  expect_error("layer block one line short", &t, s.end_line, "layer block");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.layer_blocks = 1;
  emit(&t, &s, "missing_layer");
  expect_error("a layer block missing", &t, s.end_line, "needs 2 layer blocks, found 1");

  memset(&t, 0, sizeof t);
  spec_default(&s);
  s.layer_blocks = 3;
  emit(&t, &s, "extra_layer");
  expect_error("one layer block too many", &t, s.end_line - 9, "one more");

  /* an error in the second volume points into the second volume */
  memset(&t, 0, sizeof t);
  spec_default(&s);
  emit(&t, &s, "good");
  spec_default(&s);
  s.target_idx = 2;
  s.target_override = "1 2";
  emit(&t, &s, "bad");
  expect_error("error in the second volume", &t, s.target_line[2], "expected 3 numbers");

  /* empty file, wrong magic */
  memset(&t, 0, sizeof t);
  tb_line(&t, "# nothing");
  expect_error("empty file", &t, 1, "no volume");
  memset(&t, 0, sizeof t);
  tb_line(&t, "sweepls-volume 2");
  expect_error("wrong version", &t, 1, "sweepls-volume 1");

  /* a header claiming 10^10 nodes with 2 lines: an error about the block,
   * not an allocation of 240 GB */
  memset(&t, 0, sizeof t);
  tb_line(&t, "sweepls-volume 1");
  tb_line(&t, "nodes 10000000000");
  tb_line(&t, "0 0 0");
  tb_line(&t, "1 0 0");
  expect_error("huge header", &t, 4, "end of file");

  /* holes in memory: a 3x3 block with the middle cell cut out; the hole
   * runs clockwise, reported after the outer loop */
  {
    sls_volume_t *h = NULL;
    size_t q = 0, ii, jj, k;
    CHECK(sls_volume_new("ring", 16, 8, 2, &h) == SLS_OK, "new");
    for (jj = 0; jj < 4; jj++)
      for (ii = 0; ii < 4; ii++) {
        h->source[3 * (jj * 4 + ii)] = (double)ii;
        h->source[3 * (jj * 4 + ii) + 1] = (double)jj;
        h->target[3 * (jj * 4 + ii)] = (double)ii;
        h->target[3 * (jj * 4 + ii) + 1] = (double)jj;
        h->target[3 * (jj * 4 + ii) + 2] = 2.0;
      }
    for (jj = 0; jj < 3; jj++)
      for (ii = 0; ii < 3; ii++)
        if (!(ii == 1 && jj == 1)) {
          size_t a = jj * 4 + ii;
          h->quads[4 * q] = a, h->quads[4 * q + 1] = a + 1, h->quads[4 * q + 2] = a + 5, h->quads[4 * q + 3] = a + 4;
          q++;
        }
    logbuf[0] = 0;
    CHECK(sls_volume_analyse(h, cap_log, NULL) == SLS_OK, "ring: %s", logbuf);
    CHECK(h->nloops == 2 && h->loop_ptr[1] == 12 && h->loop_ptr[2] == 16 && h->ninner == 0, "ring loops");
    if (h->nloops == 2) {
      /* shoelace in xy: outer > 0, hole < 0 */
      for (k = 0; k < 2; k++) {
        double area = 0;
        size_t b0 = h->loop_ptr[k], b1 = h->loop_ptr[k + 1];
        for (ii = b0; ii < b1; ii++) {
          const double *p = h->source + 3 * h->loop_nodes[ii];
          const double *r = h->source + 3 * h->loop_nodes[ii + 1 < b1 ? ii + 1 : b0];
          area += p[0] * r[1] - p[1] * r[0];
        }
        CHECK(k == 0 ? area == 18.0 : area == -2.0, "loop %zu: twice the signed area %g", k, area);
      }
    }
    /* the same ring with nodes 0 and 5 (a corner of the hole) swapped: the
     * walk meets the hole first, the outer loop must still come first */
    {
      sls_volume_t *g = NULL;
      size_t a;
      double tmp[3];
      CHECK(sls_volume_new("ring2", 16, 8, 2, &g) == SLS_OK, "new");
      memcpy(g->source, h->source, 48 * sizeof(double));
      memcpy(g->target, h->target, 48 * sizeof(double));
      memcpy(tmp, g->source, sizeof tmp), memcpy(g->source, g->source + 15, sizeof tmp),
          memcpy(g->source + 15, tmp, sizeof tmp);
      memcpy(tmp, g->target, sizeof tmp), memcpy(g->target, g->target + 15, sizeof tmp),
          memcpy(g->target + 15, tmp, sizeof tmp);
      for (a = 0; a < 32; a++)
        g->quads[a] = h->quads[a] == 0 ? 5 : h->quads[a] == 5 ? 0 : h->quads[a];
      logbuf[0] = 0;
      CHECK(sls_volume_analyse(g, cap_log, NULL) == SLS_OK, "ring2: %s", logbuf);
      CHECK(g->nloops == 2 && g->loop_ptr[1] == 12 && g->loop_ptr[2] == 16, "ring2: outer loop first (%zu %zu)",
            g->loop_ptr[1], g->nloops);
      for (a = 12; a < 16 && g->nloops == 2; a++) {
        const double *pp = g->source + 3 * g->loop_nodes[a];
        CHECK(pp[0] >= 1 && pp[0] <= 2 && pp[1] >= 1 && pp[1] <= 2, "ring2: hole node %zu at %g %g", g->loop_nodes[a],
              pp[0], pp[1]);
      }
      /* the target with its hole blown up past the outer loop does not fit */
      g->target[3 * 0] = -10, g->target[3 * 0 + 1] = -10; /* node 0 is now the hole's corner */
      logbuf[0] = 0;
      CHECK(sls_volume_analyse(g, cap_log, NULL) == SLS_ERR_INVALID_ARGUMENT &&
                strstr(logbuf, "target cap does not fit"),
            "ring2 bad target: %s", logbuf);
      printf("%-32s -> %s", "target hole outgrows the outer", logbuf);
      sls_volume_destroy(g);
    }
    CHECK(h->layers != NULL && sls_volume_check_layers(h, NULL, NULL) == SLS_OK, "layers allocated");
    h->layers[7] = NAN;
    logbuf[0] = 0;
    CHECK(sls_volume_check_layers(h, cap_log, NULL) == SLS_ERR_INVALID_ARGUMENT && strstr(logbuf, "layer 1"),
          "NaN layer: %s", logbuf);
    sls_volume_destroy(h);
  }
  remove(tmpname);
  return sls_test_report("test_volume");
}
