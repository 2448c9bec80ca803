/* gmsh .msh reader (msh.h): MSH 4.1 ASCII and binary, MSH 2.2 ASCII.
 *
 * The file is read into memory whole and parsed in place: a model's
 * boundary mesh is small next to the hex mesh made from it, and a whole
 * buffer lets every count be checked against the bytes that are left
 * before anything is allocated for it (each ASCII item takes at least two
 * bytes, each binary item its fixed size). */
#include <sweepls/msh.h>

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

typedef struct mp {
  const char *buf; /* NUL-terminated copy of the file */
  size_t len, pos;
  size_t line; /* line of pos (ASCII files) */
  int binary;  /* a binary file: its data sections are binary */
  int swap;    /* the file's byte order is not ours */
  int v2;      /* MSH 2.2 */
  const char *name;
  sls_log_fn log;
  void *user;
  sls_msh_t *m;
} mp_t;

static void perr(mp_t *p, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void perr(mp_t *p, const char *fmt, ...)
{
  char msg[640];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (p->binary)
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s: byte %zu: %s", p->name, p->pos, msg);
  else
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s:%zu: %s", p->name, p->line, msg);
}

/* ---- ASCII tokens ---------------------------------------------------- */

static void skip_ws(mp_t *p)
{
  while (p->pos < p->len) {
    char c = p->buf[p->pos];
    if (c == '\n')
      p->line++;
    else if (c != ' ' && c != '\t' && c != '\r')
      return;
    p->pos++;
  }
}

/* The next token (start in *s, length returned; 0 at the end). */
static size_t token(mp_t *p, const char **s)
{
  size_t b;
  skip_ws(p);
  b = p->pos;
  while (p->pos < p->len) {
    char c = p->buf[p->pos];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n')
      break;
    p->pos++;
  }
  *s = p->buf + b;
  return p->pos - b;
}

static void bad_token(mp_t *p, const char *what, const char *s, size_t n)
{
  if (!n)
    perr(p, "end of file where %s was expected", what);
  else
    perr(p, "expected %s, got '%.*s'", what, (int)(n > 40 ? 40 : n), s);
}

static sls_status_t a_u64(mp_t *p, const char *what, unsigned long long *out)
{
  const char *s;
  size_t n = token(p, &s), i;
  unsigned long long v = 0;
  if (!n || n > 20)
    goto bad;
  for (i = 0; i < n; i++) {
    unsigned d = (unsigned)(s[i] - '0');
    if (d > 9 || v > (ULLONG_MAX - d) / 10)
      goto bad;
    v = 10 * v + d;
  }
  *out = v;
  return SLS_OK;
bad:
  bad_token(p, what, s, n);
  return SLS_ERR_PARSE;
}

static sls_status_t a_size(mp_t *p, const char *what, size_t *out)
{
  unsigned long long v;
  sls_status_t st = a_u64(p, what, &v);
  if (st == SLS_OK && v > SIZE_MAX) {
    perr(p, "%s %llu is too large", what, v);
    return SLS_ERR_PARSE;
  }
  *out = (size_t)v;
  return st;
}

static sls_status_t a_int(mp_t *p, const char *what, int *out)
{
  const char *s;
  size_t n = token(p, &s), i = 0;
  long long v = 0;
  int neg = 0;
  if (n && (s[0] == '-' || s[0] == '+')) {
    neg = s[0] == '-';
    i = 1;
  }
  if (i == n || n > 12)
    goto bad;
  for (; i < n; i++) {
    unsigned d = (unsigned)(s[i] - '0');
    if (d > 9)
      goto bad;
    v = 10 * v + d;
  }
  if (neg)
    v = -v;
  if (v < INT32_MIN || v > INT32_MAX)
    goto bad;
  *out = (int)v;
  return SLS_OK;
bad:
  bad_token(p, what, s, n);
  return SLS_ERR_PARSE;
}

/* Clinger's fast path: a decimal whose digits make an integer of at most
 * 2^53 and whose power of ten is within 10^+-22 is that integer times or
 * over an exact power of ten: one correctly rounded operation, the same
 * double strtod gives.  0 when the token is not of that kind (strtod
 * reads it). */
static int fast_double(const char *s, size_t n, double *out)
{
  static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  uint64_t mant = 0;
  size_t i = 0;
  int neg = 0, e = 0, digits = 0, esign = 1, ex = 0, any = 0;
  if (i < n && (s[i] == '-' || s[i] == '+'))
    neg = s[i++] == '-';
  for (; i < n && s[i] >= '0' && s[i] <= '9'; i++, any = 1)
    if (mant || s[i] != '0') {
      if (++digits > 19)
        return 0;
      mant = 10 * mant + (uint64_t)(s[i] - '0');
    }
  if (i < n && s[i] == '.')
    for (i++; i < n && s[i] >= '0' && s[i] <= '9'; i++, any = 1) {
      e--;
      if (mant || s[i] != '0') {
        if (++digits > 19)
          return 0;
        mant = 10 * mant + (uint64_t)(s[i] - '0');
      }
    }
  if (!any)
    return 0;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    int d = 0;
    if (++i < n && (s[i] == '-' || s[i] == '+'))
      esign = s[i++] == '-' ? -1 : 1;
    for (; i < n && s[i] >= '0' && s[i] <= '9' && ex < 10000; i++, d = 1)
      ex = 10 * ex + (s[i] - '0');
    if (!d)
      return 0;
    e += esign * ex;
  }
  if (i != n || mant > ((uint64_t)1 << 53) || e < -22 || e > 22)
    return 0;
  *out = e >= 0 ? (double)mant * p10[e] : (double)mant / p10[-e];
  if (neg)
    *out = -*out;
  return 1;
}

static sls_status_t a_double(mp_t *p, const char *what, double *out)
{
  const char *s;
  size_t n = token(p, &s);
  char *end;
  double v;
  if (!n)
    goto bad;
  if (fast_double(s, n, out))
    return SLS_OK;
  errno = 0;
  v = strtod(s, &end); /* the buffer is NUL-terminated; the token ends at blank */
  if (end != s + n || !isfinite(v))
    goto bad;
  *out = v;
  return SLS_OK;
bad:
  bad_token(p, what, s, n);
  return SLS_ERR_PARSE;
}

/* The rest of the current line (parametric coordinates, extra tags). */
static void skip_line(mp_t *p)
{
  while (p->pos < p->len && p->buf[p->pos] != '\n')
    p->pos++;
}

static int tok_is(const char *s, size_t n, const char *k) { return n == strlen(k) && !memcmp(s, k, n); }

static sls_status_t expect(mp_t *p, const char *what)
{
  const char *s;
  size_t n;
  if (p->binary) /* after binary data: a newline, then the keyword */
    while (p->pos < p->len && (p->buf[p->pos] == '\n' || p->buf[p->pos] == '\r'))
      p->pos++;
  n = token(p, &s);
  if (!tok_is(s, n, what)) {
    bad_token(p, what, s, n);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

/* ---- binary values --------------------------------------------------- */

static void swap_bytes(unsigned char *b, size_t n)
{
  size_t i;
  for (i = 0; i < n / 2; i++) {
    unsigned char t = b[i];
    b[i] = b[n - 1 - i];
    b[n - 1 - i] = t;
  }
}

static sls_status_t b_raw(mp_t *p, const char *what, void *out, size_t n)
{
  if (p->pos > p->len || p->len - p->pos < n) {
    perr(p, "end of file inside %s", what);
    return SLS_ERR_PARSE;
  }
  memcpy(out, p->buf + p->pos, n);
  if (p->swap)
    swap_bytes(out, n);
  p->pos += n;
  return SLS_OK;
}

/* Values of the data sections, ASCII or binary alike. */
static sls_status_t rd_size(mp_t *p, const char *what, size_t *out)
{
  uint64_t v;
  sls_status_t st;
  if (!p->binary)
    return a_size(p, what, out);
  if ((st = b_raw(p, what, &v, 8)) != SLS_OK)
    return st;
  if (v > SIZE_MAX) {
    perr(p, "%s too large", what);
    return SLS_ERR_PARSE;
  }
  *out = (size_t)v;
  return SLS_OK;
}

static sls_status_t rd_int(mp_t *p, const char *what, int *out)
{
  int32_t v;
  sls_status_t st;
  if (!p->binary)
    return a_int(p, what, out);
  if ((st = b_raw(p, what, &v, 4)) != SLS_OK)
    return st;
  *out = v;
  return SLS_OK;
}

static sls_status_t rd_double(mp_t *p, const char *what, double *out)
{
  sls_status_t st;
  if (!p->binary)
    return a_double(p, what, out);
  if ((st = b_raw(p, what, out, 8)) != SLS_OK)
    return st;
  if (!isfinite(*out)) {
    perr(p, "%s is not finite", what);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

/* A count of items of at least item bytes each must fit in what is left
 * of the file: nothing is allocated on a header's word alone. */
static sls_status_t check_count(mp_t *p, const char *what, size_t count, size_t item)
{
  size_t left = p->pos < p->len ? p->len - p->pos : 0;
  if (!p->binary && item > 2)
    item = 2; /* an ASCII item: at least one digit and a blank */
  if (count > left / (item ? item : 1)) {
    perr(p, "%s %zu cannot fit in the %zu bytes left in the file (truncated?)", what, count, left);
    return SLS_ERR_PARSE;
  }
  return SLS_OK;
}

/* ---- sections -------------------------------------------------------- */

static sls_status_t read_format(mp_t *p)
{
  double version;
  size_t ftype, dsize;
  sls_status_t st;
  if ((st = expect(p, "$MeshFormat")) != SLS_OK)
    return st;
  if ((st = a_double(p, "the format version", &version)) != SLS_OK ||
      (st = a_size(p, "the file type (0 ASCII, 1 binary)", &ftype)) != SLS_OK ||
      (st = a_size(p, "the data size", &dsize)) != SLS_OK)
    return st;
  if (!(version >= 4.1 && version < 5.0) && !(version >= 2.0 && version < 3.0)) {
    perr(p, "gmsh format %g is not read (4.1 ASCII or binary, and 2.2 ASCII are)", version);
    return SLS_ERR_UNSUPPORTED;
  }
  p->v2 = version < 3.0;
  if (ftype > 1 || (ftype == 1 && p->v2)) {
    perr(p,
         ftype == 1 ? "binary MSH 2.2 is not read (MSH 4.1 binary and 2.2 ASCII are)" : "file type %zu is not 0 or 1",
         ftype);
    return ftype == 1 ? SLS_ERR_UNSUPPORTED : SLS_ERR_PARSE;
  }
  if (ftype == 1 && dsize != 8) {
    perr(p, "data size %zu is not read (gmsh writes 8)", dsize);
    return SLS_ERR_UNSUPPORTED;
  }
  p->m->version = version;
  skip_line(p);
  if (ftype == 1) {
    int32_t one;
    if (p->pos < p->len)
      p->pos++; /* the newline */
    p->binary = 1;
    p->m->binary = 1;
    if ((st = b_raw(p, "the byte-order word", &one, 4)) != SLS_OK)
      return st;
    if (one != 1) {
      swap_bytes((unsigned char *)&one, 4);
      if (one != 1) {
        perr(p, "the byte-order word is not 1 in either byte order");
        return SLS_ERR_PARSE;
      }
      p->swap = 1;
    }
  }
  return expect(p, "$EndMeshFormat");
}

static sls_status_t read_physical_names(mp_t *p)
{
  size_t n, i;
  sls_status_t st;
  int binary = p->binary;
  p->binary = 0; /* always ASCII */
  if ((st = a_size(p, "the number of physical names", &n)) != SLS_OK ||
      (st = check_count(p, "physical name count", n, 6)) != SLS_OK)
    goto done;
  for (i = 0; i < n; i++) {
    int dim, tag;
    size_t b;
    char name[257];
    if ((st = a_int(p, "a physical group's dimension", &dim)) != SLS_OK ||
        (st = a_int(p, "a physical tag", &tag)) != SLS_OK)
      goto done;
    skip_ws(p);
    if (p->pos >= p->len || p->buf[p->pos] != '"') {
      perr(p, "expected a quoted physical name");
      st = SLS_ERR_PARSE;
      goto done;
    }
    b = ++p->pos;
    while (p->pos < p->len && p->buf[p->pos] != '"' && p->buf[p->pos] != '\n')
      p->pos++;
    if (p->pos >= p->len || p->buf[p->pos] != '"' || p->pos - b > 256) {
      perr(p, p->pos - b > 256 ? "a physical name longer than 256 bytes" : "a physical name without its closing quote");
      st = SLS_ERR_PARSE;
      goto done;
    }
    if (dim < 0 || dim > 3) {
      perr(p, "physical group dimension %d is not 0..3", dim);
      st = SLS_ERR_PARSE;
      goto done;
    }
    memcpy(name, p->buf + b, p->pos - b);
    name[p->pos - b] = '\0';
    p->pos++;
    if ((st = sls_msh_add_physical(p->m, dim, tag, name)) != SLS_OK)
      goto done;
  }
  st = expect(p, "$EndPhysicalNames");
done:
  p->binary = binary;
  return st;
}

/* A list of ints preceded by its count (physical tags, bounding entities). */
static sls_status_t read_int_list(mp_t *p, const char *what, size_t *n, int **out)
{
  size_t i;
  sls_status_t st;
  if ((st = rd_size(p, what, n)) != SLS_OK || (st = check_count(p, what, *n, 4)) != SLS_OK)
    return st;
  *out = malloc((*n ? *n : 1) * sizeof **out);
  if (!*out)
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < *n; i++)
    if ((st = rd_int(p, what, &(*out)[i])) != SLS_OK)
      return st;
  return SLS_OK;
}

static sls_status_t read_entity(mp_t *p, int dim, sls_msh_entity_t *e)
{
  sls_status_t st;
  int k;
  if ((st = rd_int(p, "an entity tag", &e->tag)) != SLS_OK)
    return st;
  for (k = 0; k < (dim ? 6 : 3); k++)
    if ((st = rd_double(p, "an entity's bounding box", &e->box[k])) != SLS_OK)
      return st;
  if (!dim)
    memcpy(e->box + 3, e->box, 3 * sizeof(double));
  if ((st = read_int_list(p, "the number of physical tags", &e->nphys, &e->phys)) != SLS_OK)
    return st;
  if (dim && (st = read_int_list(p, "the number of bounding entities", &e->nbound, &e->bound)) != SLS_OK)
    return st;
  return SLS_OK;
}

static sls_status_t read_entities(mp_t *p)
{
  size_t n[4], i, j;
  sls_status_t st;
  int d;
  for (d = 0; d < 4; d++)
    if ((st = rd_size(p, "an entity count", &n[d])) != SLS_OK)
      return st;
  for (d = 0; d < 4; d++) {
    if ((st = check_count(p, "entity count", n[d], 12)) != SLS_OK)
      return st;
    for (i = 0; i < n[d]; i++) {
      sls_msh_entity_t e;
      memset(&e, 0, sizeof e);
      st = read_entity(p, d, &e);
      for (j = 0; st == SLS_OK && j < p->m->nent[d]; j++)
        if (p->m->ent[d][j].tag == e.tag) {
          perr(p, "entity (%d, %d) appears twice", d, e.tag);
          st = SLS_ERR_PARSE;
        }
      if (st == SLS_OK)
        st = sls_msh_add_entity(p->m, d, &e);
      free(e.phys);
      free(e.bound);
      if (st != SLS_OK)
        return st;
    }
  }
  p->m->has_entities = 1;
  return expect(p, "$EndEntities");
}

/* Nodes of n more, tags and coordinates to come: room in the arrays. */
static sls_status_t grow_nodes(sls_msh_t *m, size_t n, size_t *cap)
{
  size_t need = m->nnodes + n;
  size_t c1 = *cap, c2 = *cap, c3 = *cap, c4 = *cap;
  if (sls_grow((void **)&m->node_tag, &c1, need, sizeof *m->node_tag) ||
      sls_grow((void **)&m->xyz, &c2, need, 3 * sizeof(double)) ||
      sls_grow((void **)&m->node_dim, &c3, need, sizeof(int)) ||
      sls_grow((void **)&m->node_ent, &c4, need, sizeof(int)))
    return SLS_ERR_NO_MEMORY;
  *cap = c1;
  return SLS_OK;
}

static sls_status_t read_nodes4(mp_t *p, size_t *cap)
{
  size_t nblocks, total, lo, hi, b, i;
  sls_status_t st;
  sls_msh_t *m = p->m;
  if ((st = rd_size(p, "the number of node blocks", &nblocks)) != SLS_OK ||
      (st = rd_size(p, "the number of nodes", &total)) != SLS_OK ||
      (st = rd_size(p, "the smallest node tag", &lo)) != SLS_OK ||
      (st = rd_size(p, "the largest node tag", &hi)) != SLS_OK ||
      (st = check_count(p, "node block count", nblocks, 20)) != SLS_OK)
    return st;
  for (b = 0; b < nblocks; b++) {
    int dim, tag, param;
    size_t n, first, extra;
    if ((st = rd_int(p, "a node block's entity dimension", &dim)) != SLS_OK ||
        (st = rd_int(p, "a node block's entity tag", &tag)) != SLS_OK ||
        (st = rd_int(p, "the parametric flag", &param)) != SLS_OK ||
        (st = rd_size(p, "a node block's node count", &n)) != SLS_OK)
      return st;
    if (dim < 0 || dim > 3 || param < 0 || param > 1) {
      perr(p, "node block (%d, %d): dimension %d or parametric flag %d out of range", dim, tag, dim, param);
      return SLS_ERR_PARSE;
    }
    extra = param ? (size_t)dim : 0;
    if ((st = check_count(p, "node count", n, 8 + 24 + 8 * extra)) != SLS_OK || (st = grow_nodes(m, n, cap)) != SLS_OK)
      return st;
    first = m->nnodes;
    for (i = 0; i < n; i++) {
      if ((st = rd_size(p, "a node tag", &m->node_tag[first + i])) != SLS_OK)
        return st;
      m->node_dim[first + i] = dim;
      m->node_ent[first + i] = tag;
    }
    for (i = 0; i < n; i++) {
      double *x = m->xyz + 3 * (first + i), u;
      size_t k;
      for (k = 0; k < 3; k++)
        if ((st = rd_double(p, "a node coordinate", &x[k])) != SLS_OK)
          return st;
      for (k = 0; k < extra; k++)
        if ((st = rd_double(p, "a parametric coordinate", &u)) != SLS_OK)
          return st;
      m->nnodes++;
    }
  }
  return expect(p, "$EndNodes");
}

static sls_status_t read_nodes2(mp_t *p, size_t *cap)
{
  size_t n, i, k;
  sls_status_t st;
  sls_msh_t *m = p->m;
  if ((st = a_size(p, "the number of nodes", &n)) != SLS_OK || (st = check_count(p, "node count", n, 8)) != SLS_OK ||
      (st = grow_nodes(m, n, cap)) != SLS_OK)
    return st;
  for (i = 0; i < n; i++) {
    size_t j = m->nnodes;
    if ((st = a_size(p, "a node tag", &m->node_tag[j])) != SLS_OK)
      return st;
    for (k = 0; k < 3; k++)
      if ((st = a_double(p, "a node coordinate", &m->xyz[3 * j + k])) != SLS_OK)
        return st;
    m->node_dim[j] = -1;
    m->node_ent[j] = 0;
    m->nnodes++;
  }
  return expect(p, "$EndNodes");
}

/* A new block; its nodes hold node tags until resolve_tags. */
static sls_status_t new_block(mp_t *p, int dim, int tag, int type, size_t count, sls_msh_block_t **out)
{
  size_t nper = sls_msh_type_nodes(type);
  sls_msh_block_t *b;
  sls_status_t st;
  if (!nper) {
    perr(p, "element type %d is not known", type);
    return SLS_ERR_PARSE;
  }
  if ((st = check_count(p, "element count", count, 8 * (1 + nper))) != SLS_OK)
    return st;
  if ((st = sls_msh_add_block(p->m, dim, tag, type, nper, 0, NULL, NULL)) != SLS_OK)
    return st;
  b = &p->m->blocks[p->m->nblocks - 1];
  b->where = p->binary ? p->pos : p->line;
  if (count) {
    free(b->etag);
    free(b->nodes);
    b->etag = malloc(count * sizeof *b->etag);
    b->nodes = malloc(count * nper * sizeof *b->nodes);
    if (!b->etag || !b->nodes)
      return SLS_ERR_NO_MEMORY;
  }
  *out = b;
  return SLS_OK;
}

static sls_status_t read_elements4(mp_t *p)
{
  size_t nblocks, total, lo, hi, bi, i, k, count;
  sls_status_t st;
  if ((st = rd_size(p, "the number of element blocks", &nblocks)) != SLS_OK ||
      (st = rd_size(p, "the number of elements", &total)) != SLS_OK ||
      (st = rd_size(p, "the smallest element tag", &lo)) != SLS_OK ||
      (st = rd_size(p, "the largest element tag", &hi)) != SLS_OK ||
      (st = check_count(p, "element block count", nblocks, 20)) != SLS_OK)
    return st;
  for (bi = 0; bi < nblocks; bi++) {
    int dim, tag, type;
    sls_msh_block_t *b;
    if ((st = rd_int(p, "an element block's entity dimension", &dim)) != SLS_OK ||
        (st = rd_int(p, "an element block's entity tag", &tag)) != SLS_OK ||
        (st = rd_int(p, "an element type", &type)) != SLS_OK ||
        (st = rd_size(p, "an element block's element count", &count)) != SLS_OK)
      return st;
    if (dim < 0 || dim > 3) {
      perr(p, "element block dimension %d is not 0..3", dim);
      return SLS_ERR_PARSE;
    }
    if ((st = new_block(p, dim, tag, type, count, &b)) != SLS_OK)
      return st;
    for (i = 0; i < count; i++) {
      if ((st = rd_size(p, "an element tag", &b->etag[i])) != SLS_OK)
        return st;
      for (k = 0; k < b->nper; k++)
        if ((st = rd_size(p, "an element's node tag", &b->nodes[i * b->nper + k])) != SLS_OK)
          return st;
      b->count++;
    }
  }
  return expect(p, "$EndElements");
}

static int type_dim(int type)
{
  switch (type) {
  case 15: return 0;
  case 1:
  case 8:
  case 26:
  case 27:
  case 28: return 1;
  case 2:
  case 3:
  case 9:
  case 10:
  case 16:
  case 20:
  case 21:
  case 22:
  case 23:
  case 24:
  case 25: return 2;
  default: return 3;
  }
}

/* Adds physical tag phys to the (made) entity (dim, tag). */
static sls_status_t note_entity(sls_msh_t *m, int dim, int tag, int phys)
{
  sls_msh_entity_t *e = NULL, ne;
  size_t i;
  for (i = 0; i < m->nent[dim]; i++)
    if (m->ent[dim][i].tag == tag)
      e = &m->ent[dim][i];
  if (!e) {
    sls_status_t st;
    memset(&ne, 0, sizeof ne);
    ne.tag = tag;
    if ((st = sls_msh_add_entity(m, dim, &ne)) != SLS_OK)
      return st;
    e = &m->ent[dim][m->nent[dim] - 1];
  }
  if (phys == 0)
    return SLS_OK;
  for (i = 0; i < e->nphys; i++)
    if (e->phys[i] == phys)
      return SLS_OK;
  {
    int *np = realloc(e->phys, (e->nphys + 1) * sizeof *np);
    if (!np)
      return SLS_ERR_NO_MEMORY;
    e->phys = np;
    e->phys[e->nphys++] = phys;
  }
  return SLS_OK;
}

/* MSH 2.2: "tag type ntags phys elementary ... nodes" per line; runs of
 * elements with the same type and elementary tag make one block. */
static sls_status_t read_elements2(mp_t *p)
{
  size_t n, i, k, nt, cap_e = 0, cap_n = 0;
  sls_status_t st;
  sls_msh_block_t *b = NULL;
  if ((st = a_size(p, "the number of elements", &n)) != SLS_OK ||
      (st = check_count(p, "element count", n, 10)) != SLS_OK)
    return st;
  for (i = 0; i < n; i++) {
    size_t etag;
    int type, phys = 0, elem = 0, t;
    if ((st = a_size(p, "an element tag", &etag)) != SLS_OK || (st = a_int(p, "an element type", &type)) != SLS_OK ||
        (st = a_size(p, "the element's tag count", &nt)) != SLS_OK)
      return st;
    if (!sls_msh_type_nodes(type)) {
      perr(p, "element type %d is not known", type);
      return SLS_ERR_PARSE;
    }
    if ((st = check_count(p, "tag count", nt, 2)) != SLS_OK)
      return st;
    for (k = 0; k < nt; k++) {
      if ((st = a_int(p, "an element's tag", &t)) != SLS_OK)
        return st;
      if (k == 0)
        phys = t;
      else if (k == 1)
        elem = t;
    }
    if (!b || b->type != type || b->tag != elem) {
      int dim = type_dim(type);
      if ((st = sls_msh_add_block(p->m, dim, elem, type, sls_msh_type_nodes(type), 0, NULL, NULL)) != SLS_OK)
        return st;
      b = &p->m->blocks[p->m->nblocks - 1];
      b->where = p->line;
      cap_e = cap_n = 1; /* add_block allocated one of each */
    }
    if ((st = note_entity(p->m, b->dim, elem, phys)) != SLS_OK)
      return st;
    if (sls_grow((void **)&b->etag, &cap_e, b->count + 1, sizeof *b->etag) ||
        sls_grow((void **)&b->nodes, &cap_n, (b->count + 1) * b->nper, sizeof *b->nodes))
      return SLS_ERR_NO_MEMORY;
    b->etag[b->count] = etag;
    for (k = 0; k < b->nper; k++)
      if ((st = a_size(p, "an element's node tag", &b->nodes[b->count * b->nper + k])) != SLS_OK)
        return st;
    b->count++;
  }
  return expect(p, "$EndElements");
}

static sls_status_t read_periodic(mp_t *p)
{
  size_t n, i, k;
  sls_status_t st;
  if ((st = rd_size(p, "the number of periodic links", &n)) != SLS_OK ||
      (st = check_count(p, "periodic link count", n, 12)) != SLS_OK)
    return st;
  p->m->periodic = calloc(n ? n : 1, sizeof *p->m->periodic);
  if (!p->m->periodic)
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < n; i++) {
    sls_msh_periodic_t *l = &p->m->periodic[i];
    size_t naff, np;
    double a;
    if ((st = rd_int(p, "a periodic entity's dimension", &l->dim)) != SLS_OK ||
        (st = rd_int(p, "a periodic entity tag", &l->tag)) != SLS_OK ||
        (st = rd_int(p, "a master entity tag", &l->master)) != SLS_OK)
      return st;
    p->m->nperiodic = i + 1;
    if (p->v2) { /* an optional "Affine" line */
      skip_ws(p);
      if (p->len - p->pos >= 6 && !memcmp(p->buf + p->pos, "Affine", 6))
        skip_line(p);
    } else {
      if ((st = rd_size(p, "the number of affine values", &naff)) != SLS_OK ||
          (st = check_count(p, "affine value count", naff, 8)) != SLS_OK)
        return st;
      for (k = 0; k < naff; k++)
        if ((st = rd_double(p, "an affine value", &a)) != SLS_OK)
          return st;
    }
    if ((st = rd_size(p, "the number of periodic node pairs", &np)) != SLS_OK ||
        (st = check_count(p, "periodic node pair count", np, 16)) != SLS_OK)
      return st;
    l->pairs = malloc((np ? 2 * np : 1) * sizeof *l->pairs);
    if (!l->pairs)
      return SLS_ERR_NO_MEMORY;
    for (k = 0; k < 2 * np; k++)
      if ((st = rd_size(p, "a periodic node tag", &l->pairs[k])) != SLS_OK)
        return st;
    l->npairs = np;
  }
  return expect(p, "$EndPeriodic");
}

/* Any other section: up to its $End keyword at the start of a line. */
static sls_status_t skip_section(mp_t *p, const char *s, size_t n)
{
  char end[72];
  size_t elen, start = p->line, i;
  if (n > 60) {
    perr(p, "a section name longer than 60 bytes");
    return SLS_ERR_PARSE;
  }
  snprintf(end, sizeof end, "$End%.*s", (int)(n - 1), s + 1);
  elen = strlen(end);
  for (i = p->pos; i + elen <= p->len; i++) {
    if (p->buf[i] == '\n')
      p->line++;
    if ((i == 0 || p->buf[i - 1] == '\n') && !memcmp(p->buf + i, end, elen)) {
      p->pos = i + elen;
      return SLS_OK;
    }
  }
  p->pos = p->len;
  perr(p, "end of file: section $%s (line %zu) has no %s", end + 4, start, end);
  return SLS_ERR_PARSE;
}

/* ---- after the sections ---------------------------------------------- */

typedef struct tagidx {
  size_t tag, idx;
} tagidx_t;

static int cmp_tagidx(const void *a, const void *b)
{
  size_t x = ((const tagidx_t *)a)->tag, y = ((const tagidx_t *)b)->tag;
  return x < y ? -1 : x > y;
}

static size_t find_tag(const tagidx_t *t, size_t n, size_t tag)
{
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (t[mid].tag < tag)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < n && t[lo].tag == tag ? t[lo].idx : (size_t)-1;
}

static void where_msg(const mp_t *p, size_t where, char *buf, size_t cap)
{
  if (p->binary)
    snprintf(buf, cap, "%s: byte %zu", p->name, where);
  else
    snprintf(buf, cap, "%s:%zu", p->name, where);
}

/* Node tag -> index: a direct table when the tags are dense (gmsh numbers
 * nodes 1..N), else a sorted (tag, index) list searched by bisection. */
typedef struct taglook {
  size_t *direct, ndirect; /* direct[tag] or (size_t)-1 */
  tagidx_t *sorted;
  size_t n;
} taglook_t;

static size_t look(const taglook_t *L, size_t tag)
{
  if (L->direct)
    return tag < L->ndirect ? L->direct[tag] : (size_t)-1;
  return find_tag(L->sorted, L->n, tag);
}

/* The table; a tag twice is an error (*dup gets it). */
static sls_status_t build_look(const sls_msh_t *m, taglook_t *L, size_t *dup)
{
  size_t i, mx = 0;
  memset(L, 0, sizeof *L);
  L->n = m->nnodes;
  for (i = 0; i < m->nnodes; i++)
    mx = m->node_tag[i] > mx ? m->node_tag[i] : mx;
  if (mx < 4 * m->nnodes + 1024) {
    L->ndirect = mx + 1;
    if (!(L->direct = malloc(L->ndirect * sizeof *L->direct)))
      return SLS_ERR_NO_MEMORY;
    for (i = 0; i < L->ndirect; i++)
      L->direct[i] = (size_t)-1;
    for (i = 0; i < m->nnodes; i++) {
      if (L->direct[m->node_tag[i]] != (size_t)-1) {
        *dup = m->node_tag[i];
        return SLS_ERR_PARSE;
      }
      L->direct[m->node_tag[i]] = i;
    }
    return SLS_OK;
  }
  if (!(L->sorted = malloc((m->nnodes ? m->nnodes : 1) * sizeof *L->sorted)))
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < m->nnodes; i++) {
    L->sorted[i].tag = m->node_tag[i];
    L->sorted[i].idx = i;
  }
  qsort(L->sorted, m->nnodes, sizeof *L->sorted, cmp_tagidx);
  for (i = 1; i < m->nnodes; i++)
    if (L->sorted[i].tag == L->sorted[i - 1].tag) {
      *dup = L->sorted[i].tag;
      return SLS_ERR_PARSE;
    }
  return SLS_OK;
}

/* Element and periodic node tags -> node indices. */
static sls_status_t resolve_tags(mp_t *p)
{
  sls_msh_t *m = p->m;
  taglook_t L;
  size_t i, b, dup = 0;
  char w[320];
  sls_status_t st = build_look(m, &L, &dup);
  if (st == SLS_ERR_PARSE)
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s: node tag %zu appears twice", p->name, dup);
  for (b = 0; st == SLS_OK && b < m->nblocks; b++) {
    sls_msh_block_t *bl = &m->blocks[b];
    for (i = 0; i < bl->count * bl->nper; i++) {
      size_t idx = look(&L, bl->nodes[i]);
      if (idx == (size_t)-1) {
        where_msg(p, bl->where, w, sizeof w);
        sls_io_logf(p->log, p->user, SLS_LOG_ERROR,
                    "%s: element %zu of the block of entity (%d, %d) uses node tag %zu, which no node has", w,
                    bl->etag[i / bl->nper], bl->dim, bl->tag, bl->nodes[i]);
        st = SLS_ERR_PARSE;
        break;
      }
      bl->nodes[i] = idx;
    }
  }
  for (b = 0; st == SLS_OK && b < m->nperiodic; b++) {
    sls_msh_periodic_t *l = &m->periodic[b];
    size_t k, j = 0;
    for (k = 0; k < l->npairs; k++) { /* pairs naming nodes the file lacks are dropped */
      size_t a = look(&L, l->pairs[2 * k]), c = look(&L, l->pairs[2 * k + 1]);
      if (a == (size_t)-1 || c == (size_t)-1)
        continue;
      l->pairs[2 * j] = a;
      l->pairs[2 * j + 1] = c;
      j++;
    }
    l->npairs = j;
  }
  free(L.direct);
  free(L.sorted);
  return st;
}

/* MSH 2.2: each node on the lowest-dimensional entity using it; entity
 * bounding boxes from their elements' nodes. */
static void classify_v2(sls_msh_t *m)
{
  size_t b, i;
  int d;
  for (b = 0; b < m->nblocks; b++) {
    const sls_msh_block_t *bl = &m->blocks[b];
    for (i = 0; i < bl->count * bl->nper; i++) {
      size_t n = bl->nodes[i];
      if (m->node_dim[n] < 0 || bl->dim < m->node_dim[n]) {
        m->node_dim[n] = bl->dim;
        m->node_ent[n] = bl->tag;
      }
    }
  }
  for (d = 0; d < 4; d++)
    for (i = 0; i < m->nent[d]; i++) {
      sls_msh_entity_t *e = &m->ent[d][i];
      int k, any = 0;
      for (b = 0; b < m->nblocks; b++) {
        const sls_msh_block_t *bl = &m->blocks[b];
        size_t j;
        if (bl->dim != d || bl->tag != e->tag)
          continue;
        for (j = 0; j < bl->count * bl->nper; j++) {
          const double *x = m->xyz + 3 * bl->nodes[j];
          for (k = 0; k < 3; k++) {
            if (!any || x[k] < e->box[k])
              e->box[k] = x[k];
            if (!any || x[k] > e->box[3 + k])
              e->box[3 + k] = x[k];
          }
          any = 1;
        }
      }
    }
}

static sls_status_t parse(mp_t *p)
{
  sls_status_t st;
  size_t cap_nodes = 0;
  int have_nodes = 0, have_elements = 0;
  p->line = 1;
  if ((st = read_format(p)) != SLS_OK)
    return st;
  for (;;) {
    const char *s;
    size_t n;
    if (p->binary)
      while (p->pos < p->len && (p->buf[p->pos] == '\n' || p->buf[p->pos] == '\r'))
        p->pos++;
    n = token(p, &s);
    if (!n)
      break;
    if (tok_is(s, n, "$PhysicalNames"))
      st = read_physical_names(p);
    else if (tok_is(s, n, "$Entities") && !p->v2) {
      skip_line(p);
      if (p->binary && p->pos < p->len)
        p->pos++; /* binary data starts after the keyword's newline */
      st = read_entities(p);
    } else if (tok_is(s, n, "$Nodes") && !have_nodes) {
      if (!p->v2 && !p->m->has_entities)
        sls_io_logf(p->log, p->user, SLS_LOG_WARNING, "%s: no $Entities before $Nodes", p->name);
      skip_line(p);
      if (p->binary && p->pos < p->len)
        p->pos++; /* binary data starts after the keyword's newline */
      st = p->v2 ? read_nodes2(p, &cap_nodes) : read_nodes4(p, &cap_nodes);
      have_nodes = 1;
    } else if (tok_is(s, n, "$Elements") && !have_elements) {
      skip_line(p);
      if (p->binary && p->pos < p->len)
        p->pos++; /* binary data starts after the keyword's newline */
      st = p->v2 ? read_elements2(p) : read_elements4(p);
      have_elements = 1;
    } else if (tok_is(s, n, "$Periodic") && !p->m->periodic) {
      skip_line(p);
      if (p->binary && p->pos < p->len)
        p->pos++; /* binary data starts after the keyword's newline */
      st = read_periodic(p);
    } else if (s[0] == '$' && !(n > 4 && !memcmp(s, "$End", 4)))
      st = skip_section(p, s, n);
    else {
      p->pos -= n;
      perr(p, "unexpected '%.*s' between sections", (int)(n > 40 ? 40 : n), s);
      st = SLS_ERR_PARSE;
    }
    if (st != SLS_OK)
      return st;
  }
  if (!have_nodes || !have_elements) {
    perr(p, "end of file: no %s section", have_nodes ? "$Elements" : "$Nodes");
    return SLS_ERR_PARSE;
  }
  if ((st = resolve_tags(p)) != SLS_OK)
    return st;
  if (p->v2) {
    p->m->has_entities = 0;
    classify_v2(p->m);
  }
  return SLS_OK;
}

/* Parse len bytes at buf, which has a NUL at buf[len]. */
static sls_status_t parse_buffer(const char *buf, size_t len, const char *name, sls_log_fn log, void *log_user,
                                 sls_msh_t **out)
{
  mp_t p;
  sls_status_t st;
  memset(&p, 0, sizeof p);
  p.name = name ? name : "<input>";
  p.log = log;
  p.user = log_user;
  p.buf = buf;
  p.len = len;
  if ((st = sls_msh_new(p.name, &p.m)) != SLS_OK)
    return st;
  p.m->has_entities = 0;
  if ((st = parse(&p)) != SLS_OK) {
    sls_msh_destroy(p.m);
    return st;
  }
  *out = p.m;
  return SLS_OK;
}

sls_status_t sls_msh_read_memory(const char *data, size_t len, const char *name, sls_log_fn log, void *log_user,
                                 sls_msh_t **out)
{
  sls_status_t st;
  char *copy;
  if (!out || (len && !data))
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!(copy = malloc(len + 1))) /* the parser wants a NUL after the last byte */
    return SLS_ERR_NO_MEMORY;
  if (len)
    memcpy(copy, data, len);
  copy[len] = '\0';
  st = parse_buffer(copy, len, name, log, log_user, out);
  free(copy);
  return st;
}

sls_status_t sls_msh_read_stream(FILE *f, const char *name, sls_log_fn log, void *log_user, sls_msh_t **out)
{
  char *buf = NULL;
  size_t len = 0, cap = 0, got;
  sls_status_t st;
  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  do { /* read whole into one buffer, parsed in place (no copy) */
    if (sls_grow((void **)&buf, &cap, len + 65536 + 1, 1)) {
      free(buf);
      return SLS_ERR_NO_MEMORY;
    }
    got = fread(buf + len, 1, cap - len - 1, f);
    len += got;
  } while (got > 0);
  if (ferror(f)) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: read error", name ? name : "<input>");
    free(buf);
    return SLS_ERR_IO;
  }
  buf[len] = '\0';
  st = parse_buffer(buf, len, name, log, log_user, out);
  free(buf);
  return st;
}

sls_status_t sls_msh_read_file(const char *path, sls_log_fn log, void *log_user, sls_msh_t **out)
{
  FILE *f;
  sls_status_t st;
  if (!path || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  f = fopen(path, "rb");
  if (!f) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  st = sls_msh_read_stream(f, path, log, log_user, out);
  fclose(f);
  return st;
}

int sls_msh_file_is_msh(const char *path)
{
  char buf[16] = "";
  FILE *f;
  size_t n;
  if (!path || !strcmp(path, "-"))
    return 0;
  f = fopen(path, "rb");
  if (!f)
    return 0;
  n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return !strncmp(buf, "$MeshFormat", 11) && (buf[11] == '\n' || buf[11] == '\r');
}
