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
  size_t skipped;   /* cells that are not hexes */
  int *layer;       /* [nh] .vtk cell data sweep_layer, or NULL */
  int *volume;      /* [nh] .vtk cell data volume, or NULL */
} mreader_t;

#define NOT_HEX ((size_t)-1)

#define RERR(R, ...)                                                                                \
  do {                                                                                              \
    char m_[768];                                                                                   \
    snprintf(m_, sizeof m_, __VA_ARGS__);                                                           \
    sls_io_logf((R)->log, (R)->user, SLS_LOG_ERROR, "%s:%zu: %s", (R)->r.name, (R)->r.line, m_);    \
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
    sls_io_logf(m->log, m->user, SLS_LOG_INFO, "%s: skipped %zu cells that are not hexahedra", m->r.name,
                m->skipped);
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

/* METADATA (VTK 9) runs to the next blank line. */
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
static sls_status_t vtk_values(mreader_t *m, const char *name, size_t n, size_t nc, const size_t *cell_hex,
                               int **dst)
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

sls_status_t sls_hexmesh_read_vtk_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out)
{
  sls_status_t st = SLS_OK;
  mreader_t m;
  size_t *off = NULL, *conn = NULL, noff = 0, cap_off = 0, nconn = 0, cap_conn = 0, ncells = 0, i, k;
  size_t *cell_hex = NULL; /* [ncells] the hex each cell became, or NOT_HEX */
  int have_points = 0, have_cells = 0, have_types = 0;
  char *t, *pending = NULL; /* a keyword read ahead (after an empty CELLS block) */

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  memset(&m, 0, sizeof m);
  if (!path)
    path = "<input>";
  sls_reader_init(&m.r, f, path);
  m.log = log;
  m.user = log_user;
  if (!sls_reader_line(&m.r) || strncmp(m.r.buf, "# vtk DataFile Version", 22) != 0) {
    RERR(&m, "not a legacy VTK file (no '# vtk DataFile Version' header)");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  if (!sls_reader_line(&m.r)) { /* title */
    RERR(&m, "end of file after the header");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  sls_reader_skip_line(&m.r);
  t = sls_reader_token(&m.r);
  if (!tok_is(t, "ASCII")) {
    RERR(&m, "only ASCII legacy VTK is read (found '%s')", t ? t : "end of file");
    st = t ? SLS_ERR_UNSUPPORTED : SLS_ERR_PARSE;
    goto cleanup;
  }
  t = sls_reader_token(&m.r);
  if (!tok_is(t, "DATASET") || !tok_is(sls_reader_token(&m.r), "UNSTRUCTURED_GRID")) {
    RERR(&m, "expected 'DATASET UNSTRUCTURED_GRID'");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  while (!(have_points && have_cells && have_types) &&
         (t = pending ? pending : sls_reader_token(&m.r)) != NULL) {
    pending = NULL;
    if (tok_is(t, "POINTS")) {
      size_t n;
      if ((st = tok_size(&m, "point count", &n)) != SLS_OK)
        goto cleanup;
      sls_reader_token(&m.r); /* data type: read as double whatever it is */
      for (i = 0; i < n; i++) {
        double p[3];
        for (k = 0; k < 3; k++)
          if ((st = tok_double(&m, "point coordinate", &p[k])) != SLS_OK)
            goto cleanup;
        if ((st = add_node(&m, p)) != SLS_OK)
          goto cleanup;
      }
      have_points = 1;
    } else if (tok_is(t, "CELLS")) {
      size_t a, b;
      if ((st = tok_size(&m, "cell count", &a)) != SLS_OK || (st = tok_size(&m, "cell size", &b)) != SLS_OK)
        goto cleanup;
      t = sls_reader_token(&m.r);
      if (tok_is(t, "OFFSETS")) { /* VTK 5.x: a offsets, then b connectivity entries */
        sls_reader_token(&m.r);    /* type */
        for (i = 0; i < a; i++) {
          if (sls_grow((void **)&off, &cap_off, i + 1, sizeof *off)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          if ((st = tok_size(&m, "offset", &off[i])) != SLS_OK)
            goto cleanup;
          if (i > 0 && off[i] < off[i - 1]) {
            RERR(&m, "offsets decrease");
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
        }
        noff = a;
        t = sls_reader_token(&m.r);
        if (!tok_is(t, "CONNECTIVITY")) {
          RERR(&m, "expected CONNECTIVITY after the offsets, got '%s'", t ? t : "end of file");
          st = SLS_ERR_PARSE;
          goto cleanup;
        }
        sls_reader_token(&m.r);
        for (i = 0; i < b; i++) {
          if (sls_grow((void **)&conn, &cap_conn, i + 1, sizeof *conn)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          if ((st = tok_size(&m, "point index", &conn[i])) != SLS_OK)
            goto cleanup;
        }
        nconn = b;
        if (noff == 0 || off[0] != 0 || off[noff - 1] != nconn) {
          RERR(&m, "offsets do not match the connectivity (%zu entries)", nconn);
          st = SLS_ERR_PARSE;
          goto cleanup;
        }
        ncells = noff - 1;
      } else { /* classic: a cells, "k i1 .. ik" each, the first token already read */
        if (a == 0)
          pending = t;
        for (i = 0; i < a; i++) {
          size_t kk;
          if (i > 0)
            t = sls_reader_token(&m.r);
          if (!t || !sls_parse_size(t, &kk)) {
            RERR(&m, "cell %zu: expected a point count, got '%s'", i, t ? t : "end of file");
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
          if (sls_grow((void **)&off, &cap_off, i + 2, sizeof *off)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          off[i] = nconn;
          for (k = 0; k < kk; k++) { /* grown per index read, never from the count */
            if (sls_grow((void **)&conn, &cap_conn, nconn + 1, sizeof *conn)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            if ((st = tok_size(&m, "point index", &conn[nconn++])) != SLS_OK)
              goto cleanup;
          }
        }
        if (sls_grow((void **)&off, &cap_off, a + 1, sizeof *off)) {
          st = SLS_ERR_NO_MEMORY;
          goto cleanup;
        }
        off[a] = nconn;
        noff = a + 1;
        ncells = a;
      }
      have_cells = 1;
    } else if (tok_is(t, "CELL_TYPES")) {
      size_t n;
      if (!have_cells || !have_points) {
        RERR(&m, "CELL_TYPES before POINTS and CELLS");
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      if ((st = tok_size(&m, "cell count", &n)) != SLS_OK)
        goto cleanup;
      if (n != ncells) {
        RERR(&m, "CELL_TYPES has %zu cells, CELLS %zu", n, ncells);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      free(cell_hex);
      if (!(cell_hex = malloc((n ? n : 1) * sizeof *cell_hex))) { /* n: cells read, not a header's count */
        st = SLS_ERR_NO_MEMORY;
        goto cleanup;
      }
      for (i = 0; i < n; i++) {
        size_t type, h[8], len = off[i + 1] - off[i];
        cell_hex[i] = NOT_HEX;
        if ((st = tok_size(&m, "cell type", &type)) != SLS_OK)
          goto cleanup;
        if ((type != 12 && type != 11) || len != 8) {
          m.skipped++;
          continue;
        }
        cell_hex[i] = m.nh;
        for (k = 0; k < 8; k++) {
          h[k] = conn[off[i] + k];
          if (h[k] >= m.nn) {
            RERR(&m, "cell %zu uses point %zu, but there are %zu points", i, h[k], m.nn);
            st = SLS_ERR_PARSE;
            goto cleanup;
          }
        }
        if (type == 11) { /* voxel: swap to hexahedron order */
          size_t s;
          s = h[2], h[2] = h[3], h[3] = s;
          s = h[6], h[6] = h[7], h[7] = s;
        }
        if ((st = add_hex(&m, h)) != SLS_OK)
          goto cleanup;
      }
      have_types = 1;
    } else if (tok_is(t, "FIELD")) {
      if ((st = vtk_skip_field(&m)) != SLS_OK)
        goto cleanup;
    } else if (tok_is(t, "METADATA")) {
      vtk_skip_metadata(&m);
    } else if (tok_is(t, "POINT_DATA") || tok_is(t, "CELL_DATA")) {
      if (!have_cells || !have_points) {
        RERR(&m, "%s before POINTS and CELLS", t);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      break; /* the grid is incomplete: said below */
    } else {
      RERR(&m, "unexpected '%s' in an unstructured grid", t);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  }
  if (have_points && have_cells && have_types && (st = vtk_attributes(&m, ncells, cell_hex)) != SLS_OK)
    goto cleanup;
  if (m.r.oom) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if (!have_points || !have_cells || !have_types) {
    RERR(&m, "end of file: missing %s", !have_points ? "POINTS" : !have_cells ? "CELLS" : "CELL_TYPES");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  st = finish(&m, out);
cleanup:
  free(off);
  free(conn);
  free(cell_hex);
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

sls_status_t sls_hexmesh_read_msh_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out)
{
  sls_status_t st = SLS_OK;
  mreader_t m;
  tagidx_t *tags = NULL;
  size_t ntags = 0, cap_tags = 0, i, k, j;
  long long *etags = NULL; /* node tags of hexes, resolved at the end */
  size_t cap_et = 0, net = 0;
  int v4 = 0, have_nodes = 0, have_elems = 0;
  double version = 0;
  char *t;

  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  memset(&m, 0, sizeof m);
  if (!path)
    path = "<input>";
  sls_reader_init(&m.r, f, path);
  m.log = log;
  m.user = log_user;
  if ((st = msh_expect(&m, "$MeshFormat")) != SLS_OK)
    goto cleanup;
  {
    size_t ft;
    if ((st = tok_double(&m, "format version", &version)) != SLS_OK || (st = tok_size(&m, "file type", &ft)) != SLS_OK)
      goto cleanup;
    if (ft != 0) {
      RERR(&m, "binary .msh files are not read");
      st = SLS_ERR_UNSUPPORTED;
      goto cleanup;
    }
    if (!(version >= 2.0 && version < 3.0) && !(version >= 4.1 && version < 5.0)) {
      RERR(&m, "gmsh format %g is not read (4.1 and 2.2 are)", version);
      st = SLS_ERR_UNSUPPORTED;
      goto cleanup;
    }
    v4 = version >= 4.0;
    sls_reader_skip_line(&m.r);
    if ((st = msh_expect(&m, "$EndMeshFormat")) != SLS_OK)
      goto cleanup;
  }
  while ((t = sls_reader_token(&m.r)) != NULL) {
    if (tok_is(t, "$Nodes")) {
      size_t nblocks = 1, nb, n;
      if (v4) {
        size_t dummy;
        if ((st = tok_size(&m, "entity block count", &nblocks)) != SLS_OK ||
            (st = tok_size(&m, "node count", &dummy)) != SLS_OK)
          goto cleanup;
        sls_reader_skip_line(&m.r); /* min and max tags */
      }
      for (nb = 0; nb < nblocks; nb++) {
        size_t param = 0, start;
        if (v4) {
          size_t dim, etag;
          if ((st = tok_size(&m, "entity dimension", &dim)) != SLS_OK ||
              (st = tok_size(&m, "entity tag", &etag)) != SLS_OK ||
              (st = tok_size(&m, "parametric flag", &param)) != SLS_OK ||
              (st = tok_size(&m, "node count", &n)) != SLS_OK)
            goto cleanup;
          start = ntags;
          for (i = 0; i < n; i++) {
            long long tg;
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &tg)) {
              RERR(&m, "expected a node tag, got '%s'", t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
            if (sls_grow((void **)&tags, &cap_tags, ntags + 1, sizeof *tags)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            tags[ntags].tag = tg;
            tags[ntags].idx = m.nn + (ntags - start);
            ntags++;
          }
          for (i = 0; i < n; i++) {
            double p[3];
            for (k = 0; k < 3; k++)
              if ((st = tok_double(&m, "node coordinate", &p[k])) != SLS_OK)
                goto cleanup;
            sls_reader_skip_line(&m.r); /* parametric coordinates, if any */
            if ((st = add_node(&m, p)) != SLS_OK)
              goto cleanup;
          }
        } else {
          if ((st = tok_size(&m, "node count", &n)) != SLS_OK)
            goto cleanup;
          for (i = 0; i < n; i++) {
            long long tg;
            double p[3];
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &tg)) {
              RERR(&m, "expected a node tag, got '%s'", t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
            for (k = 0; k < 3; k++)
              if ((st = tok_double(&m, "node coordinate", &p[k])) != SLS_OK)
                goto cleanup;
            if (sls_grow((void **)&tags, &cap_tags, ntags + 1, sizeof *tags)) {
              st = SLS_ERR_NO_MEMORY;
              goto cleanup;
            }
            tags[ntags].tag = tg;
            tags[ntags].idx = m.nn;
            ntags++;
            if ((st = add_node(&m, p)) != SLS_OK)
              goto cleanup;
          }
        }
      }
      if ((st = msh_expect(&m, "$EndNodes")) != SLS_OK)
        goto cleanup;
      have_nodes = 1;
    } else if (tok_is(t, "$Elements")) {
      size_t nblocks = 1, nb, n, type = 0;
      if (v4) {
        size_t dummy;
        if ((st = tok_size(&m, "entity block count", &nblocks)) != SLS_OK ||
            (st = tok_size(&m, "element count", &dummy)) != SLS_OK)
          goto cleanup;
        sls_reader_skip_line(&m.r);
      }
      for (nb = 0; nb < nblocks; nb++) {
        if (v4) {
          size_t dim, etag;
          if ((st = tok_size(&m, "entity dimension", &dim)) != SLS_OK ||
              (st = tok_size(&m, "entity tag", &etag)) != SLS_OK ||
              (st = tok_size(&m, "element type", &type)) != SLS_OK ||
              (st = tok_size(&m, "element count", &n)) != SLS_OK)
            goto cleanup;
        } else if ((st = tok_size(&m, "element count", &n)) != SLS_OK)
          goto cleanup;
        for (i = 0; i < n; i++) {
          size_t h[8] = {0}, etag;
          if ((st = tok_size(&m, "element tag", &etag)) != SLS_OK)
            goto cleanup;
          if (!v4) {
            size_t nt;
            if ((st = tok_size(&m, "element type", &type)) != SLS_OK || (st = tok_size(&m, "tag count", &nt)) != SLS_OK)
              goto cleanup;
            if (type == 5)
              for (k = 0; k < nt; k++)
                if (!sls_reader_token(&m.r)) {
                  RERR(&m, "end of file in an element");
                  st = SLS_ERR_PARSE;
                  goto cleanup;
                }
          }
          if (type != 5) {
            m.skipped++;
            sls_reader_skip_line(&m.r);
            continue;
          }
          if (sls_grow((void **)&etags, &cap_et, net + 8, sizeof *etags)) {
            st = SLS_ERR_NO_MEMORY;
            goto cleanup;
          }
          for (k = 0; k < 8; k++) {
            t = sls_reader_token(&m.r);
            if (!t || !sls_parse_long(t, &etags[net + k])) {
              RERR(&m, "element %zu: expected a node tag, got '%s'", etag, t ? t : "end of file");
              st = SLS_ERR_PARSE;
              goto cleanup;
            }
          }
          net += 8;
          if ((st = add_hex(&m, h)) != SLS_OK)
            goto cleanup;
          sls_reader_skip_line(&m.r);
        }
      }
      if ((st = msh_expect(&m, "$EndElements")) != SLS_OK)
        goto cleanup;
      have_elems = 1;
    } else if (t[0] == '$') {
      if ((st = msh_skip_section(&m, t)) != SLS_OK)
        goto cleanup;
    } else {
      RERR(&m, "unexpected '%s' between sections", t);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  }
  if (m.r.oom) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  if (!have_nodes || !have_elems) {
    RERR(&m, "end of file: no %s section", have_nodes ? "$Elements" : "$Nodes");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  /* node tags -> indices */
  if (ntags)
    qsort(tags, ntags, sizeof *tags, cmp_tag);
  for (i = 1; i < ntags; i++)
    if (tags[i].tag == tags[i - 1].tag) {
      sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: node tag %lld appears twice", path, tags[i].tag);
      st = SLS_ERR_PARSE;
      goto cleanup;
    }
  for (j = 0; j < m.nh; j++)
    for (k = 0; k < 8; k++) {
      tagidx_t key, *hit;
      key.tag = etags[8 * j + k];
      key.idx = 0;
      hit = ntags ? bsearch(&key, tags, ntags, sizeof *tags, cmp_tag) : NULL;
      if (!hit) {
        sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s:%zu: element uses node tag %lld, which no node has", path,
                    m.hex_line[j], key.tag);
        st = SLS_ERR_PARSE;
        goto cleanup;
      }
      m.hex[8 * j + k] = hit->idx;
    }
  st = finish(&m, out);
cleanup:
  free(tags);
  free(etags);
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
