/* Hex mesh readers: .vtk (legacy ASCII) and .msh (gmsh 4.1 and 2.2). */
#include <sweepls/mesh_io.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

/* ---- readers ------------------------------------------------------- */

typedef struct mreader {
  sls_reader_t r;
  sls_log_fn log;
  void *user;
  /* growing result */
  double *nodes;
  size_t nn, cap_n;
  size_t *hex;
  size_t nh, cap_h;
  size_t *hex_line; /* line of each hex (msh: to report unknown node tags) */
  size_t cap_hl;
  size_t skipped; /* cells that are not hexes */
  int *layer;     /* [nh] .vtk cell data sweep_layer, or NULL */
  int *volume;    /* [nh] .vtk cell data volume, or NULL */
} mreader_t;

#define NOT_HEX ((size_t)-1)

/* A reader over f with nothing read yet; path names it in messages. */
static void mreader_init(mreader_t *m, FILE *f, const char *path, sls_log_fn log, void *log_user)
{
  memset(m, 0, sizeof *m);
  sls_reader_init(&m->r, f, path ? path : "<input>");
  m->log = log;
  m->user = log_user;
}

#define RERR(R, ...)                                                                                                   \
  do {                                                                                                                 \
    char m_[768];                                                                                                      \
    snprintf(m_, sizeof m_, __VA_ARGS__);                                                                              \
    sls_io_logf((R)->log, (R)->user, SLS_LOG_ERROR, "%s:%zu: %s", (R)->r.name, (R)->r.line, m_);                       \
  } while (0)

static sls_status_t tok_size(mreader_t *m, const char *what, size_t *out)
{
  char *t = sls_reader_token(&m->r);
  if (!t) {
    RERR(m, "end of file where %s was expected", what);
    return SLS_ERR_PARSE;
  }
  if (!sls_parse_size(t, out)) {
    RERR(m, "'%s' is not a valid %s", t, what);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

static sls_status_t tok_double(mreader_t *m, const char *what, double *out)
{
  char *t = sls_reader_token(&m->r);
  if (!t) {
    RERR(m, "end of file where %s was expected", what);
    return SLS_ERR_PARSE;
  }
  if (!sls_parse_double(t, out) || !isfinite(*out)) {
    RERR(m, "'%s' is not a valid %s", t, what);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

static sls_status_t add_node(mreader_t *m, const double p[3])
{
  if (sls_grow((void **)&m->nodes, &m->cap_n, 3 * (m->nn + 1), sizeof(double)))
    return SLS_ERR_NO_MEMORY;
  memcpy(m->nodes + 3 * m->nn, p, 3 * sizeof(double));
  m->nn++;
  return SLS_OK;
}

static sls_status_t add_hex(mreader_t *m, const size_t h[8])
{
  if (sls_grow((void **)&m->hex, &m->cap_h, 8 * (m->nh + 1), sizeof(size_t)) ||
      sls_grow((void **)&m->hex_line, &m->cap_hl, m->nh + 1, sizeof(size_t)))
    return SLS_ERR_NO_MEMORY;
  memcpy(m->hex + 8 * m->nh, h, 8 * sizeof(size_t));
  m->hex_line[m->nh] = m->r.line;
  m->nh++;
  return SLS_OK;
}

static sls_status_t finish(mreader_t *m, sls_hexmesh_t **out)
{
  sls_hexmesh_t *h = calloc(1, sizeof *h);
  if (!h)
    return SLS_ERR_NO_MEMORY;
  h->nnodes = m->nn;
  h->nhex = m->nh;
  h->nodes = m->nodes ? m->nodes : calloc(3, sizeof(double));
  h->hex = m->hex ? m->hex : calloc(8, sizeof(size_t));
  h->cell_layer = m->layer;
  h->cell_volume = m->volume;
  m->nodes = NULL;
  m->hex = NULL;
  m->layer = m->volume = NULL;
  if (!h->nodes || !h->hex) {
    sls_hexmesh_destroy(h);
    return SLS_ERR_NO_MEMORY;
  }
  if (m->skipped)
    sls_io_logf(m->log, m->user, SLS_LOG_INFO, "%s: skipped %zu cells that are not hexahedra", m->r.name, m->skipped);
  *out = h;
  return SLS_OK;
}

static void mreader_free(mreader_t *m)
{
  sls_reader_free(&m->r);
  free(m->nodes);
  free(m->hex);
  free(m->hex_line);
  free(m->layer);
  free(m->volume);
}

static int tok_is(const char *t, const char *k) { return t && !strcmp(t, k); }

/* Skip a legacy VTK FIELD block: "FIELD name n", then n arrays
 * "name ncomp ntuples type" with ncomp*ntuples values. */
static sls_status_t vtk_skip_field(mreader_t *m)
{
  size_t n, i, nc, nt, k;
  sls_status_t st;
  if (!sls_reader_token(&m->r))
    return SLS_ERR_PARSE;
  if ((st = tok_size(m, "FIELD array count", &n)) != SLS_OK)
    return st;
  for (i = 0; i < n; i++) {
    if (!sls_reader_token(&m->r)) {
      RERR(m, "end of file inside FIELD");
      return SLS_ERR_PARSE;
    }
    if ((st = tok_size(m, "component count", &nc)) != SLS_OK || (st = tok_size(m, "tuple count", &nt)) != SLS_OK)
      return st;
    if (!sls_reader_token(&m->r)) {
      RERR(m, "end of file inside FIELD");
      return SLS_ERR_PARSE;
    }
    for (k = 0; k < nc * nt; k++)
      if (!sls_reader_token(&m->r)) {
        RERR(m, "end of file inside FIELD");
        return SLS_ERR_PARSE;
      }
  }
  return SLS_OK;
}

/* The cells of a legacy VTK file as read: offsets into the connectivity;
 * once typed, the hex each cell became (or NOT_HEX). */
typedef struct vtk_cells {
  size_t *off, *conn, noff, cap_off, nconn, cap_conn, ncells;
  size_t *cell_hex;
} vtk_cells_t;

static sls_status_t vtk_header(mreader_t *m)
{
  char *t;
  if (!sls_reader_line(&m->r) || strncmp(m->r.buf, "# vtk DataFile Version", 22) != 0) {
    RERR(m, "not a legacy VTK file (no '# vtk DataFile Version' header)");
    return SLS_ERR_PARSE;
  }
  if (!sls_reader_line(&m->r)) { /* title */
    RERR(m, "end of file after the header");
    return SLS_ERR_PARSE;
  }
  sls_reader_skip_line(&m->r);
  t = sls_reader_token(&m->r);
  if (!tok_is(t, "ASCII")) {
    RERR(m, "only ASCII legacy VTK is read (found '%s')", t ? t : "end of file");
    return t ? SLS_ERR_UNSUPPORTED : SLS_ERR_PARSE;
  }
  t = sls_reader_token(&m->r);
  if (!tok_is(t, "DATASET") || !tok_is(sls_reader_token(&m->r), "UNSTRUCTURED_GRID")) {
    RERR(m, "expected 'DATASET UNSTRUCTURED_GRID'");
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

static sls_status_t vtk_points(mreader_t *m)
{
  size_t n, i, k;
  sls_status_t st;
  if ((st = tok_size(m, "point count", &n)) != SLS_OK)
    return st;
  sls_reader_token(&m->r); /* data type: read as double whatever it is */
  for (i = 0; i < n; i++) {
    double p[3];
    for (k = 0; k < 3; k++)
      if ((st = tok_double(m, "point coordinate", &p[k])) != SLS_OK)
        return st;
    if ((st = add_node(m, p)) != SLS_OK)
      return st;
  }
  return SLS_OK;
}

/* VTK 5.x: a offsets, then CONNECTIVITY with b entries. */
static sls_status_t vtk_cells_offsets(mreader_t *m, vtk_cells_t *c, size_t a, size_t b)
{
  size_t i;
  sls_status_t st;
  char *t;
  sls_reader_token(&m->r); /* type */
  for (i = 0; i < a; i++) {
    if (sls_grow((void **)&c->off, &c->cap_off, i + 1, sizeof *c->off))
      return SLS_ERR_NO_MEMORY;
    if ((st = tok_size(m, "offset", &c->off[i])) != SLS_OK)
      return st;
    if (i > 0 && c->off[i] < c->off[i - 1]) {
      RERR(m, "offsets decrease");
      return SLS_ERR_PARSE;
    }
  }
  c->noff = a;
  t = sls_reader_token(&m->r);
  if (!tok_is(t, "CONNECTIVITY")) {
    RERR(m, "expected CONNECTIVITY after the offsets, got '%s'", t ? t : "end of file");
    return SLS_ERR_PARSE;
  }
  sls_reader_token(&m->r);
  for (i = 0; i < b; i++) {
    if (sls_grow((void **)&c->conn, &c->cap_conn, i + 1, sizeof *c->conn))
      return SLS_ERR_NO_MEMORY;
    if ((st = tok_size(m, "point index", &c->conn[i])) != SLS_OK)
      return st;
  }
  c->nconn = b;
  if (c->noff == 0 || c->off[0] != 0 || c->off[c->noff - 1] != c->nconn) {
    RERR(m, "offsets do not match the connectivity (%zu entries)", c->nconn);
    return SLS_ERR_PARSE;
  }
  c->ncells = c->noff - 1;
  return SLS_OK;
}

/* Classic CELLS: a cells "k i1 .. ik", the first token (t) already read. */
static sls_status_t vtk_cells_classic(mreader_t *m, vtk_cells_t *c, size_t a, char *t)
{
  size_t i, k;
  sls_status_t st;
  for (i = 0; i < a; i++) {
    size_t kk;
    if (i > 0)
      t = sls_reader_token(&m->r);
    if (!t || !sls_parse_size(t, &kk)) {
      RERR(m, "cell %zu: expected a point count, got '%s'", i, t ? t : "end of file");
      return SLS_ERR_PARSE;
    }
    if (sls_grow((void **)&c->off, &c->cap_off, i + 2, sizeof *c->off))
      return SLS_ERR_NO_MEMORY;
    c->off[i] = c->nconn;
    for (k = 0; k < kk; k++) { /* grown per index read, never from the count */
      if (sls_grow((void **)&c->conn, &c->cap_conn, c->nconn + 1, sizeof *c->conn))
        return SLS_ERR_NO_MEMORY;
      if ((st = tok_size(m, "point index", &c->conn[c->nconn++])) != SLS_OK)
        return st;
    }
  }
  if (sls_grow((void **)&c->off, &c->cap_off, a + 1, sizeof *c->off))
    return SLS_ERR_NO_MEMORY;
  c->off[a] = c->nconn;
  c->noff = a + 1;
  c->ncells = a;
  return SLS_OK;
}

/* CELLS in either layout; *pending: a keyword read ahead after an empty
 * classic block. */
static sls_status_t vtk_cells(mreader_t *m, vtk_cells_t *c, char **pending)
{
  size_t a, b;
  sls_status_t st;
  char *t;
  if ((st = tok_size(m, "cell count", &a)) != SLS_OK || (st = tok_size(m, "cell size", &b)) != SLS_OK)
    return st;
  t = sls_reader_token(&m->r);
  if (tok_is(t, "OFFSETS"))
    return vtk_cells_offsets(m, c, a, b);
  if (a == 0)
    *pending = t;
  return vtk_cells_classic(m, c, a, t);
}

/* CELL_TYPES: the hexahedra (12) and voxels (11, reordered) become hexes. */
static sls_status_t vtk_types(mreader_t *m, vtk_cells_t *c)
{
  size_t n, i, k;
  sls_status_t st;
  if ((st = tok_size(m, "cell count", &n)) != SLS_OK)
    return st;
  if (n != c->ncells) {
    RERR(m, "CELL_TYPES has %zu cells, CELLS %zu", n, c->ncells);
    return SLS_ERR_PARSE;
  }
  free(c->cell_hex);
  if (!(c->cell_hex = malloc((n ? n : 1) * sizeof *c->cell_hex))) /* n: cells read, not a header's count */
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < n; i++) {
    size_t type, h[8], len = c->off[i + 1] - c->off[i];
    c->cell_hex[i] = NOT_HEX;
    if ((st = tok_size(m, "cell type", &type)) != SLS_OK)
      return st;
    if ((type != 12 && type != 11) || len != 8) {
      m->skipped++;
      continue;
    }
    c->cell_hex[i] = m->nh;
    for (k = 0; k < 8; k++) {
      h[k] = c->conn[c->off[i] + k];
      if (h[k] >= m->nn) {
        RERR(m, "cell %zu uses point %zu, but there are %zu points", i, h[k], m->nn);
        return SLS_ERR_PARSE;
      }
    }
    if (type == 11) { /* voxel: swap to hexahedron order */
      size_t s;
      s = h[2], h[2] = h[3], h[3] = s;
      s = h[6], h[6] = h[7], h[7] = s;
    }
    if ((st = add_hex(m, h)) != SLS_OK)
      return st;
  }
  return SLS_OK;
}

/* METADATA runs to the next blank line. */
static void vtk_skip_metadata(mreader_t *m)
{
  sls_reader_skip_line(&m->r);
  while (sls_reader_line(&m->r)) {
    char *s = m->r.buf;
    while (*s == ' ' || *s == '\t')
      s++;
    if (!*s)
      break;
  }
  sls_reader_skip_line(&m->r);
}

/* The next token, required: what names it in the message. */
static char *tok_need(mreader_t *m, const char *what)
{
  char *t = sls_reader_token(&m->r);
  if (!t)
    RERR(m, "end of file where %s was expected", what);
  return t;
}

/* n tuples of nc values of an attribute array.  dst not NULL (a cell array
 * of one component the mesh keeps): the values go to the hexes (cell_hex:
 * the hex of each cell, or NOT_HEX) as ints; an array with a value that is
 * not an int is left out (logged).  Otherwise the values are skipped. */
static sls_status_t vtk_values(mreader_t *m, const char *name, size_t n, size_t nc, const size_t *cell_hex, int **dst)
{
  size_t i, k;
  int *vals = NULL, ints = 1;
  if (nc == 0) /* no values (and no loop over a header's tuple count) */
    return SLS_OK;
  if (dst && nc == 1 && !(vals = malloc((m->nh ? m->nh : 1) * sizeof *vals)))
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < n; i++)
    for (k = 0; k < nc; k++) {
      char *t = sls_reader_token(&m->r);
      double v;
      if (!t) {
        RERR(m, "end of file in the values of '%s' (%zu of %zu tuples read)", name, i, n);
        free(vals);
        return SLS_ERR_PARSE;
      }
      if (!vals)
        continue;
      if (!sls_parse_double(t, &v) || v != floor(v) || v < -2147483648.0 || v > 2147483647.0)
        ints = 0;
      else if (cell_hex[i] != NOT_HEX)
        vals[cell_hex[i]] = (int)v;
    }
  if (vals && !ints) {
    sls_io_logf(m->log, m->user, SLS_LOG_INFO, "%s: cell data '%s' has values that are not integers: not read",
                m->r.name, name);
    free(vals);
    vals = NULL;
  }
  if (vals) {
    free(*dst);
    *dst = vals;
  }
  return SLS_OK;
}

/* Where a cell array of this name goes (NULL: not kept). */
static int **kept_array(mreader_t *m, const char *name)
{
  return !strcmp(name, "sweep_layer") ? &m->layer : !strcmp(name, "volume") ? &m->volume : NULL;
}

/* A FIELD block in POINT_DATA / CELL_DATA (cells: 1 in CELL_DATA): "FIELD
 * name k", then k arrays "name ncomp ntuples type" and their values. */
static sls_status_t vtk_field(mreader_t *m, int cells, size_t n, const size_t *cell_hex)
{
  char name[128];
  size_t k, a, nc, nt;
  sls_status_t st;
  char *t;
  if (!tok_need(m, "the FIELD's name"))
    return SLS_ERR_PARSE;
  if ((st = tok_size(m, "FIELD array count", &k)) != SLS_OK)
    return st;
  for (a = 0; a < k; a++) {
    if (!(t = tok_need(m, "an array name")))
      return SLS_ERR_PARSE;
    snprintf(name, sizeof name, "%s", t);
    if ((st = tok_size(m, "component count", &nc)) != SLS_OK || (st = tok_size(m, "tuple count", &nt)) != SLS_OK)
      return st;
    if (!tok_need(m, "the array's data type"))
      return SLS_ERR_PARSE;
    if ((st = vtk_values(m, name, nt, nc, cell_hex, cells && nt == n ? kept_array(m, name) : NULL)) != SLS_OK)
      return st;
  }
  return SLS_OK;
}

/* "SCALARS name type [ncomp]" and "LOOKUP_TABLE table", then the values. */
static sls_status_t vtk_scalars(mreader_t *m, int cells, size_t n, const size_t *cell_hex)
{
  char name[128];
  size_t nc = 1;
  char *t;
  if (!(t = tok_need(m, "the SCALARS' name")))
    return SLS_ERR_PARSE;
  snprintf(name, sizeof name, "%s", t);
  if (!tok_need(m, "the SCALARS' data type") || !(t = tok_need(m, "LOOKUP_TABLE")))
    return SLS_ERR_PARSE;
  if (!tok_is(t, "LOOKUP_TABLE")) {
    if (!sls_parse_size(t, &nc) || nc < 1 || nc > 4) {
      RERR(m, "SCALARS %s: '%s' is not a component count (1 to 4)", name, t);
      return SLS_ERR_PARSE;
    }
    if (!(t = tok_need(m, "LOOKUP_TABLE")))
      return SLS_ERR_PARSE;
  }
  if (!tok_is(t, "LOOKUP_TABLE")) {
    RERR(m, "SCALARS %s: expected LOOKUP_TABLE, got '%s'", name, t);
    return SLS_ERR_PARSE;
  }
  if (!tok_need(m, "the lookup table's name"))
    return SLS_ERR_PARSE;
  return vtk_values(m, name, n, nc, cell_hex, cells ? kept_array(m, name) : NULL);
}

/* The other attributes: name, then what sets the values per tuple. */
static sls_status_t vtk_other(mreader_t *m, const char *kw, size_t n)
{
  size_t per = 0, count = n;
  sls_status_t st;
  if (!tok_need(m, "the attribute's name"))
    return SLS_ERR_PARSE;
  if (tok_is(kw, "VECTORS") || tok_is(kw, "NORMALS"))
    per = 3;
  else if (tok_is(kw, "TENSORS"))
    per = 9;
  else if (tok_is(kw, "TENSORS6"))
    per = 6;
  else if (tok_is(kw, "GLOBAL_IDS") || tok_is(kw, "PEDIGREE_IDS"))
    per = 1;
  if (per) {
    if (!tok_need(m, "the attribute's data type"))
      return SLS_ERR_PARSE;
  } else if (tok_is(kw, "TEXTURE_COORDINATES")) {
    if ((st = tok_size(m, "texture dimension", &per)) != SLS_OK)
      return st;
    if (!tok_need(m, "the attribute's data type"))
      return SLS_ERR_PARSE;
  } else if (tok_is(kw, "COLOR_SCALARS")) {
    if ((st = tok_size(m, "colour component count", &per)) != SLS_OK)
      return st;
  } else { /* LOOKUP_TABLE name size: size RGBA entries */
    if ((st = tok_size(m, "lookup table size", &count)) != SLS_OK)
      return st;
    per = 4;
  }
  return vtk_values(m, kw, count, per, NULL, NULL);
}

/* The attributes after the grid: POINT_DATA and CELL_DATA sections.  Cell
 * arrays sweep_layer and volume (SCALARS or FIELD arrays of one component)
 * are kept; the rest is skipped.  Something that is not an attribute ends
 * the reading (nothing after it is needed). */
static sls_status_t vtk_attributes(mreader_t *m, size_t ncells, const size_t *cell_hex)
{
  size_t n = 0;
  int cells = -1; /* before any section; then 0 POINT_DATA, 1 CELL_DATA */
  sls_status_t st = SLS_OK;
  char *t;
  while (st == SLS_OK && (t = sls_reader_token(&m->r)) != NULL) {
    if (tok_is(t, "POINT_DATA") || tok_is(t, "CELL_DATA")) {
      size_t want;
      cells = tok_is(t, "CELL_DATA");
      want = cells ? ncells : m->nn;
      if ((st = tok_size(m, cells ? "cell count" : "point count", &n)) != SLS_OK)
        break;
      if (n != want) {
        RERR(m, "%s %zu, but the grid has %zu %s", cells ? "CELL_DATA" : "POINT_DATA", n, want,
             cells ? "cells" : "points");
        st = SLS_ERR_PARSE;
      }
    } else if (tok_is(t, "METADATA"))
      vtk_skip_metadata(m);
    else if (cells < 0)
      break;
    else if (tok_is(t, "SCALARS"))
      st = vtk_scalars(m, cells, n, cell_hex);
    else if (tok_is(t, "FIELD"))
      st = vtk_field(m, cells, n, cell_hex);
    else if (tok_is(t, "VECTORS") || tok_is(t, "NORMALS") || tok_is(t, "TENSORS") || tok_is(t, "TENSORS6") ||
             tok_is(t, "GLOBAL_IDS") || tok_is(t, "PEDIGREE_IDS") || tok_is(t, "TEXTURE_COORDINATES") ||
             tok_is(t, "COLOR_SCALARS") || tok_is(t, "LOOKUP_TABLE")) {
      char kw[32];
      snprintf(kw, sizeof kw, "%s", t);
      st = vtk_other(m, kw, n);
    } else
      break;
  }
  if (st == SLS_OK && m->r.oom)
    st = SLS_ERR_NO_MEMORY;
  return st;
}

sls_status_t sls_hexmesh_read_vtk_stream(FILE *f, const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  sls_status_t st;
  mreader_t m;
  vtk_cells_t c;
  int have_points = 0, have_cells = 0, have_types = 0;
  char *t, *pending = NULL; /* a keyword read ahead (after an empty CELLS block) */

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  mreader_init(&m, f, path, log, log_user);
  memset(&c, 0, sizeof c);
  if ((st = vtk_header(&m)) != SLS_OK)
    goto cleanup;
  while (!(have_points && have_cells && have_types) && (t = pending ? pending : sls_reader_token(&m.r)) != NULL) {
    pending = NULL;
    st = SLS_OK;
    if (tok_is(t, "POINTS")) {
      st = vtk_points(&m);
      have_points = 1;
    } else if (tok_is(t, "CELLS")) {
      st = vtk_cells(&m, &c, &pending);
      have_cells = 1;
    } else if (tok_is(t, "CELL_TYPES") && (!have_cells || !have_points)) {
      RERR(&m, "CELL_TYPES before POINTS and CELLS");
      st = SLS_ERR_PARSE;
    } else if (tok_is(t, "CELL_TYPES")) {
      st = vtk_types(&m, &c);
      have_types = 1;
    } else if (tok_is(t, "FIELD"))
      st = vtk_skip_field(&m);
    else if (tok_is(t, "METADATA"))
      vtk_skip_metadata(&m);
    else if (tok_is(t, "POINT_DATA") || tok_is(t, "CELL_DATA")) {
      if (have_cells && have_points)
        break; /* the grid is incomplete: said below */
      RERR(&m, "%s before POINTS and CELLS", t);
      st = SLS_ERR_PARSE;
    } else {
      RERR(&m, "unexpected '%s' in an unstructured grid", t);
      st = SLS_ERR_PARSE;
    }
    if (st != SLS_OK)
      goto cleanup;
  }
  st = SLS_ERR_NO_MEMORY;
  if (m.r.oom)
    goto cleanup;
  st = SLS_ERR_PARSE;
  if (!have_points || !have_cells || !have_types) {
    RERR(&m, "end of file: missing %s", !have_points ? "POINTS" : !have_cells ? "CELLS" : "CELL_TYPES");
    goto cleanup;
  }
  if ((st = vtk_attributes(&m, c.ncells, c.cell_hex)) != SLS_OK)
    goto cleanup;
  st = finish(&m, out);
cleanup:
  free(c.off);
  free(c.conn);
  free(c.cell_hex);
  mreader_free(&m);
  return st;
}

typedef sls_status_t (*stream_reader_fn)(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out);

/* Opens path and hands it to a stream reader (the readers' one file front end). */
static sls_status_t read_path(const char *path, stream_reader_fn rd, sls_log_fn log, void *log_user,
                              sls_hexmesh_t **out)
{
  sls_status_t st;
  FILE *f;
  if (!path || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  f = fopen(path, "rb");
  if (!f) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  st = rd(f, path, log, log_user, out);
  fclose(f);
  return st;
}

sls_status_t sls_hexmesh_read_vtk(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  return read_path(path, sls_hexmesh_read_vtk_stream, log, log_user, out);
}

typedef struct tagidx {
  long long tag;
  size_t idx;
} tagidx_t;

static int cmp_tag(const void *a, const void *b)
{
  long long x = ((const tagidx_t *)a)->tag, y = ((const tagidx_t *)b)->tag;
  return x < y ? -1 : x > y;
}

/* Skip a $Section up to its $EndSection. */
static sls_status_t msh_skip_section(mreader_t *m, const char *name)
{
  char end[128];
  char *t;
  size_t start = m->r.line;
  snprintf(end, sizeof end, "$End%s", name + 1);
  while ((t = sls_reader_token(&m->r)) != NULL)
    if (!strcmp(t, end))
      return SLS_OK;
  /* name points into the reader's line buffer, which later lines reuse:
   * the message names the section through end[] instead. */
  RERR(m, "end of file: section $%s (line %zu) has no %s", end + 4, start, end);
  return SLS_ERR_PARSE;
}

static sls_status_t msh_expect(mreader_t *m, const char *what)
{
  char *t = sls_reader_token(&m->r);
  if (!tok_is(t, what)) {
    RERR(m, "expected %s, got '%s'", what, t ? t : "end of file");
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

/* The node tags and the hexes' node tags read so far (resolved at the end). */
typedef struct msh_tags {
  tagidx_t *tags;
  size_t ntags, cap_tags;
  long long *etags; /* 8 per hex */
  size_t net, cap_et;
} msh_tags_t;

static sls_status_t msh_format(mreader_t *m, int *v4)
{
  sls_status_t st;
  double version = 0;
  size_t ft;
  if ((st = msh_expect(m, "$MeshFormat")) != SLS_OK)
    return st;
  if ((st = tok_double(m, "format version", &version)) != SLS_OK || (st = tok_size(m, "file type", &ft)) != SLS_OK)
    return st;
  if (ft != 0) {
    RERR(m, "binary .msh files are not read");
    return SLS_ERR_UNSUPPORTED;
  }
  if (!(version >= 2.0 && version < 3.0) && !(version >= 4.1 && version < 5.0)) {
    RERR(m, "gmsh format %g is not read (4.1 and 2.2 are)", version);
    return SLS_ERR_UNSUPPORTED;
  }
  *v4 = version >= 4.0;
  sls_reader_skip_line(&m->r);
  return msh_expect(m, "$EndMeshFormat");
}

static sls_status_t msh_tag(mreader_t *m, msh_tags_t *t, size_t idx)
{
  long long tg;
  char *s = sls_reader_token(&m->r);
  if (!s || !sls_parse_long(s, &tg)) {
    RERR(m, "expected a node tag, got '%s'", s ? s : "end of file");
    return SLS_ERR_PARSE;
  }
  if (sls_grow((void **)&t->tags, &t->cap_tags, t->ntags + 1, sizeof *t->tags))
    return SLS_ERR_NO_MEMORY;
  t->tags[t->ntags].tag = tg;
  t->tags[t->ntags++].idx = idx;
  return SLS_OK;
}

static sls_status_t msh_point(mreader_t *m)
{
  double p[3];
  size_t k;
  sls_status_t st;
  for (k = 0; k < 3; k++)
    if ((st = tok_double(m, "node coordinate", &p[k])) != SLS_OK)
      return st;
  return add_node(m, p);
}

/* $Nodes: 4.1 blocks (n tags, then n coordinate lines, parametric
 * coordinates skipped) or 2.2 lines "tag x y z". */
static sls_status_t msh_nodes(mreader_t *m, int v4, msh_tags_t *t)
{
  size_t nblocks = 1, nb, n, i, dummy;
  sls_status_t st;
  if (v4) {
    if ((st = tok_size(m, "entity block count", &nblocks)) != SLS_OK ||
        (st = tok_size(m, "node count", &dummy)) != SLS_OK)
      return st;
    sls_reader_skip_line(&m->r); /* min and max tags */
  }
  for (nb = 0; nb < nblocks; nb++) {
    if (!v4) {
      if ((st = tok_size(m, "node count", &n)) != SLS_OK)
        return st;
      for (i = 0; i < n; i++)
        if ((st = msh_tag(m, t, m->nn)) != SLS_OK || (st = msh_point(m)) != SLS_OK)
          return st;
      continue;
    }
    {
      size_t dim, etag, param, base = m->nn;
      if ((st = tok_size(m, "entity dimension", &dim)) != SLS_OK || (st = tok_size(m, "entity tag", &etag)) != SLS_OK ||
          (st = tok_size(m, "parametric flag", &param)) != SLS_OK || (st = tok_size(m, "node count", &n)) != SLS_OK)
        return st;
      for (i = 0; i < n; i++)
        if ((st = msh_tag(m, t, base + i)) != SLS_OK)
          return st;
      for (i = 0; i < n; i++) {
        if ((st = msh_point(m)) != SLS_OK)
          return st;
        sls_reader_skip_line(&m->r); /* parametric coordinates, if any */
      }
    }
  }
  return msh_expect(m, "$EndNodes");
}

/* One element: its tag (and in 2.2 its type and tags) and, for a hex, its
 * 8 node tags; other types are skipped. */
static sls_status_t msh_element(mreader_t *m, int v4, size_t *type, msh_tags_t *t)
{
  size_t h[8] = {0}, etag, k, nt;
  sls_status_t st;
  char *s;
  if ((st = tok_size(m, "element tag", &etag)) != SLS_OK)
    return st;
  if (!v4) {
    if ((st = tok_size(m, "element type", type)) != SLS_OK || (st = tok_size(m, "tag count", &nt)) != SLS_OK)
      return st;
    for (k = 0; *type == 5 && k < nt; k++)
      if (!sls_reader_token(&m->r)) {
        RERR(m, "end of file in an element");
        return SLS_ERR_PARSE;
      }
  }
  if (*type != 5) {
    m->skipped++;
    sls_reader_skip_line(&m->r);
    return SLS_OK;
  }
  if (sls_grow((void **)&t->etags, &t->cap_et, t->net + 8, sizeof *t->etags))
    return SLS_ERR_NO_MEMORY;
  for (k = 0; k < 8; k++) {
    s = sls_reader_token(&m->r);
    if (!s || !sls_parse_long(s, &t->etags[t->net + k])) {
      RERR(m, "element %zu: expected a node tag, got '%s'", etag, s ? s : "end of file");
      return SLS_ERR_PARSE;
    }
  }
  t->net += 8;
  if ((st = add_hex(m, h)) != SLS_OK)
    return st;
  sls_reader_skip_line(&m->r);
  return SLS_OK;
}

static sls_status_t msh_elements(mreader_t *m, int v4, msh_tags_t *t)
{
  size_t nblocks = 1, nb, n, type = 0, i, dummy;
  sls_status_t st;
  if (v4) {
    if ((st = tok_size(m, "entity block count", &nblocks)) != SLS_OK ||
        (st = tok_size(m, "element count", &dummy)) != SLS_OK)
      return st;
    sls_reader_skip_line(&m->r);
  }
  for (nb = 0; nb < nblocks; nb++) {
    if (v4) {
      size_t dim, etag;
      if ((st = tok_size(m, "entity dimension", &dim)) != SLS_OK || (st = tok_size(m, "entity tag", &etag)) != SLS_OK ||
          (st = tok_size(m, "element type", &type)) != SLS_OK || (st = tok_size(m, "element count", &n)) != SLS_OK)
        return st;
    } else if ((st = tok_size(m, "element count", &n)) != SLS_OK)
      return st;
    for (i = 0; i < n; i++)
      if ((st = msh_element(m, v4, &type, t)) != SLS_OK)
        return st;
  }
  return msh_expect(m, "$EndElements");
}

/* Node tags -> indices: unique tags, every hex's tags known. */
static sls_status_t msh_resolve(mreader_t *m, msh_tags_t *t, const char *path)
{
  size_t i, j, k;
  if (t->ntags)
    qsort(t->tags, t->ntags, sizeof *t->tags, cmp_tag);
  for (i = 1; i < t->ntags; i++)
    if (t->tags[i].tag == t->tags[i - 1].tag) {
      sls_io_logf(m->log, m->user, SLS_LOG_ERROR, "%s: node tag %lld appears twice", path, t->tags[i].tag);
      return SLS_ERR_PARSE;
    }
  for (j = 0; j < m->nh; j++)
    for (k = 0; k < 8; k++) {
      tagidx_t key, *hit;
      key.tag = t->etags[8 * j + k];
      key.idx = 0;
      hit = t->ntags ? bsearch(&key, t->tags, t->ntags, sizeof *t->tags, cmp_tag) : NULL;
      if (!hit) {
        sls_io_logf(m->log, m->user, SLS_LOG_ERROR, "%s:%zu: element uses node tag %lld, which no node has", path,
                    m->hex_line[j], key.tag);
        return SLS_ERR_PARSE;
      }
      m->hex[8 * j + k] = hit->idx;
    }
  return SLS_OK;
}

sls_status_t sls_hexmesh_read_msh_stream(FILE *f, const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  sls_status_t st;
  mreader_t m;
  msh_tags_t t;
  int v4 = 0, have_nodes = 0, have_elems = 0;
  char *s;

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  mreader_init(&m, f, path, log, log_user);
  memset(&t, 0, sizeof t);
  if ((st = msh_format(&m, &v4)) != SLS_OK)
    goto cleanup;
  while ((s = sls_reader_token(&m.r)) != NULL) {
    if (tok_is(s, "$Nodes")) {
      st = msh_nodes(&m, v4, &t);
      have_nodes = 1;
    } else if (tok_is(s, "$Elements")) {
      st = msh_elements(&m, v4, &t);
      have_elems = 1;
    } else if (s[0] == '$')
      st = msh_skip_section(&m, s);
    else {
      RERR(&m, "unexpected '%s' between sections", s);
      st = SLS_ERR_PARSE;
    }
    if (st != SLS_OK)
      goto cleanup;
  }
  st = SLS_ERR_NO_MEMORY;
  if (m.r.oom)
    goto cleanup;
  if (!have_nodes || !have_elems) {
    RERR(&m, "end of file: no %s section", have_nodes ? "$Elements" : "$Nodes");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  if ((st = msh_resolve(&m, &t, m.r.name)) == SLS_OK)
    st = finish(&m, out);
cleanup:
  free(t.tags);
  free(t.etags);
  mreader_free(&m);
  return st;
}

sls_status_t sls_hexmesh_read_msh(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  return read_path(path, sls_hexmesh_read_msh_stream, log, log_user, out);
}

sls_status_t sls_hexmesh_read(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out)
{
  char ext[16];
  if (!path)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_path_ext(path, ext, sizeof ext);
  if (!strcmp(ext, ".vtk"))
    return sls_hexmesh_read_vtk(path, log, log_user, out);
  if (!strcmp(ext, ".msh"))
    return sls_hexmesh_read_msh(path, log, log_user, out);
  sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: unknown mesh format '%s' (read: .vtk, .msh)", path, ext);
  return SLS_ERR_UNSUPPORTED;
}
