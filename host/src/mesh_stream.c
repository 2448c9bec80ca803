/* Hex meshes in bounded memory (mesh_stream.h): parts appended to binary
 * spill files, written back through the writers' sources
 * (mesh_write_internal.h) in chunks. */
#define _POSIX_C_SOURCE 200809L /* mkstemp, fseeko, fdopen */
#include <sweepls/mesh_stream.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mesh_write_internal.h"
#include "sls_io.h"

#define CHUNK_NODES ((size_t)131072) /* 3 MB of coordinates per read */
#define CHUNK_REALS ((size_t)262144)
#define CHUNK_HEXES ((size_t)262144) /* hex lines per formatting round */
#define SPILL_BUF ((size_t)1 << 20)

typedef struct spill {
  FILE *f;
  int reading; /* read back since the last write */
} spill_t;

enum { SP_XYZ, SP_FSHAPE, SP_SHAPE, SP_VOLS, SP_COUNT };

struct sls_hexstream {
  spill_t sp[SP_COUNT];
  unsigned flags;
  size_t nnodes, nhex, nvol;
  double box[6];
  sls_log_fn log;
  void *user;
  int failed; /* a spill write failed: the stream is unusable */
};

static sls_status_t spill_open(spill_t *sp, const char *dir, sls_log_fn log, void *user)
{
  size_t n = strlen(dir);
  char *t = malloc(n + 32);
  int fd;
  memset(sp, 0, sizeof *sp);
  if (!t)
    return SLS_ERR_NO_MEMORY;
  snprintf(t, n + 32, "%s/.sweepls-spill-XXXXXX", dir);
  fd = mkstemp(t);
  if (fd < 0) {
    sls_io_logf(log, user, SLS_LOG_ERROR, "%s: cannot make a spill file there", dir);
    free(t);
    return SLS_ERR_IO;
  }
  unlink(t); /* gone with the process, whatever happens */
  free(t);
  sp->f = fdopen(fd, "w+b");
  if (!sp->f) {
    close(fd);
    return SLS_ERR_IO;
  }
  setvbuf(sp->f, NULL, _IOFBF, SPILL_BUF);
  return SLS_OK;
}

static int spill_write(spill_t *sp, const void *p, size_t size, size_t n)
{
  if (!sp->f) /* not kept (SLS_HEXSTREAM_NO_MESH) */
    return 0;
  if (sp->reading) {
    if (fseeko(sp->f, 0, SEEK_END) != 0)
      return -1;
    sp->reading = 0;
  }
  return n && fwrite(p, size, n, sp->f) != n ? -1 : 0;
}

static int spill_rewind(spill_t *sp)
{
  if (fflush(sp->f) != 0 || fseeko(sp->f, 0, SEEK_SET) != 0)
    return -1;
  sp->reading = 1;
  return 0;
}

static int spill_read(spill_t *sp, void *p, size_t size, size_t n)
{
  return n && fread(p, size, n, sp->f) != n ? -1 : 0;
}

sls_status_t sls_hexstream_new(const char *spill_dir, unsigned flags, sls_log_fn log, void *log_user,
                               sls_hexstream_t **out)
{
  sls_hexstream_t *s;
  sls_status_t st = SLS_OK;
  int k;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!spill_dir) {
    spill_dir = getenv("TMPDIR");
    if (!spill_dir || !*spill_dir)
      spill_dir = "/tmp";
  }
  s = calloc(1, sizeof *s);
  if (!s)
    return SLS_ERR_NO_MEMORY;
  s->flags = flags;
  s->log = log;
  s->user = log_user;
  for (k = 0; k < SP_COUNT && st == SLS_OK; k++)
    if (k == SP_FSHAPE || (k == SP_SHAPE && (flags & SLS_HEXSTREAM_SHAPE) && !(flags & SLS_HEXSTREAM_NO_MESH)) ||
        ((k == SP_XYZ || k == SP_VOLS) && !(flags & SLS_HEXSTREAM_NO_MESH)))
      st = spill_open(&s->sp[k], spill_dir, log, log_user);
  if (st != SLS_OK) {
    sls_hexstream_destroy(s);
    return st;
  }
  *out = s;
  return SLS_OK;
}

void sls_hexstream_destroy(sls_hexstream_t *s)
{
  int k;
  if (!s)
    return;
  for (k = 0; k < SP_COUNT; k++)
    if (s->sp[k].f)
      fclose(s->sp[k].f);
  free(s);
}

size_t sls_hexstream_nnodes(const sls_hexstream_t *s) { return s ? s->nnodes : 0; }
size_t sls_hexstream_nhex(const sls_hexstream_t *s) { return s ? s->nhex : 0; }

void sls_hexstream_box(const sls_hexstream_t *s, double box[6]) { memcpy(box, s->box, sizeof s->box); }

/* The part's volumes: counts that add up, hexes inside their volume, and
 * the last layer the first one shifted (the layered numbering). */
static sls_status_t check_part(const sls_hexmesh_t *m, size_t nvol, const size_t *N, const size_t *F, const size_t *L)
{
  size_t v, n0 = 0, h0 = 0, q, c;
  for (v = 0; v < nvol; v++) {
    size_t nn = (L[v] + 1) * N[v], last = h0 + (L[v] - 1) * F[v];
    if (L[v] < 1 || n0 + nn > m->nnodes || h0 + L[v] * F[v] > m->nhex)
      return SLS_ERR_INVALID_ARGUMENT;
    for (q = 0; q < F[v]; q++)
      for (c = 0; c < 8; c++) {
        size_t a = m->hex[8 * (h0 + q) + c], b = m->hex[8 * (last + q) + c];
        if (a < n0 || a >= n0 + nn || b != a + (L[v] - 1) * N[v])
          return SLS_ERR_INVALID_ARGUMENT;
      }
    n0 += nn;
    h0 += L[v] * F[v];
  }
  return n0 == m->nnodes && h0 == m->nhex ? SLS_OK : SLS_ERR_INVALID_ARGUMENT;
}

sls_status_t sls_hexstream_add(sls_hexstream_t *s, const sls_hexmesh_t *m, size_t nvol, const size_t *N,
                               const size_t *F, const size_t *L)
{
  size_t v, i, n0 = 0, h0 = 0, *rec = NULL, cap = 0;
  int err = 0;
  sls_status_t st;
  if (!s || !m || (nvol && (!N || !F || !L)) || (m->nnodes && !m->nodes) || (m->nhex && (!m->hex || !m->f_shape)) ||
      ((s->flags & SLS_HEXSTREAM_SHAPE) && m->nhex && !m->shape) || s->failed)
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = check_part(m, nvol, N, F, L)) != SLS_OK)
    return st;
  for (i = 0; i < 3 * m->nnodes; i++) {
    int first = s->nnodes == 0 && i < 3;
    if (first || m->nodes[i] < s->box[i % 3])
      s->box[i % 3] = m->nodes[i];
    if (first || m->nodes[i] > s->box[3 + i % 3])
      s->box[3 + i % 3] = m->nodes[i];
  }
  err |= spill_write(&s->sp[SP_XYZ], m->nodes, 3 * sizeof(double), m->nnodes);
  err |= spill_write(&s->sp[SP_FSHAPE], m->f_shape, sizeof(double), m->nhex);
  if (s->flags & SLS_HEXSTREAM_SHAPE)
    err |= spill_write(&s->sp[SP_SHAPE], m->shape, sizeof(double), m->nhex);
  for (v = 0; v < nvol && !err && s->sp[SP_VOLS].f; v++) {
    if (sls_grow((void **)&rec, &cap, 3 + 8 * F[v], sizeof *rec)) {
      free(rec);
      s->failed = 1;
      return SLS_ERR_NO_MEMORY;
    }
    rec[0] = N[v];
    rec[1] = F[v];
    rec[2] = L[v];
    for (i = 0; i < 8 * F[v]; i++)
      rec[3 + i] = m->hex[8 * h0 + i] - n0;
    err |= spill_write(&s->sp[SP_VOLS], rec, sizeof *rec, 3 + 8 * F[v]);
    n0 += (L[v] + 1) * N[v];
    h0 += L[v] * F[v];
  }
  free(rec);
  if (err) {
    sls_io_logf(s->log, s->user, SLS_LOG_ERROR, "the spill file cannot be written (disk full?)");
    s->failed = 1;
    return SLS_ERR_IO;
  }
  s->nnodes += m->nnodes;
  s->nhex += m->nhex;
  s->nvol += nvol;
  return SLS_OK;
}

/* ---- reading back: the writers' source --------------------------------- */

static void read_failed(const sls_hexstream_t *s, sls_wbuf_t *w)
{
  if (!w->err)
    sls_io_logf(s->log, s->user, SLS_LOG_ERROR, "the spill file cannot be read back");
  w->err = 1;
}

static void st_xyz(const sls_mesh_src_t *src, sls_wbuf_t *w)
{
  sls_hexstream_t *s = (sls_hexstream_t *)src->ctx;
  double *buf = malloc(3 * CHUNK_NODES * sizeof *buf);
  size_t done = 0;
  if (!buf || spill_rewind(&s->sp[SP_XYZ])) {
    free(buf);
    read_failed(s, w);
    return;
  }
  while (done < s->nnodes) {
    size_t n = s->nnodes - done < CHUNK_NODES ? s->nnodes - done : CHUNK_NODES;
    if (spill_read(&s->sp[SP_XYZ], buf, 3 * sizeof *buf, n)) {
      read_failed(s, w);
      break;
    }
    sls_wb_lines(w, n, SLS_WB_LINE_XYZ, sls_line_xyz, buf);
    done += n;
  }
  free(buf);
}

static void st_reals(const sls_mesh_src_t *src, sls_wbuf_t *w, int which, int tagged, size_t tag0)
{
  sls_hexstream_t *s = (sls_hexstream_t *)src->ctx;
  spill_t *sp = &s->sp[which == SLS_SRC_FSHAPE ? SP_FSHAPE : SP_SHAPE];
  double *buf = malloc(CHUNK_REALS * sizeof *buf);
  size_t done = 0;
  if (!buf || !sp->f || spill_rewind(sp)) {
    free(buf);
    read_failed(s, w);
    return;
  }
  while (done < s->nhex) {
    size_t n = s->nhex - done < CHUNK_REALS ? s->nhex - done : CHUNK_REALS;
    sls_reals_t r;
    if (spill_read(sp, buf, sizeof *buf, n)) {
      read_failed(s, w);
      break;
    }
    r.a = buf;
    r.tag0 = tag0 + done;
    if (tagged)
      sls_wb_lines(w, n, SLS_WB_LINE_ONE, sls_line_tagged_real, &r);
    else
      sls_wb_lines(w, n, SLS_WB_LINE_ONE, sls_line_real, buf);
    done += n;
  }
  free(buf);
}

/* A run of volumes read back for one round of hex lines. */
typedef struct hexchunk {
  size_t nv, cap;
  size_t *first;   /* [nv + 1] first hex of each volume, from the chunk's start */
  size_t *base;    /* [nv] the volume's first node in the file's numbering */
  size_t *N, *F;   /* [nv] */
  size_t *conn_at; /* [nv] where its first-layer hexes are in conn */
  size_t *conn;    /* the records' hexes */
  size_t nconn, conn_cap;
  const sls_hexline_t *fmt;
  size_t hex0; /* the chunk's first hex in the file */
} hexchunk_t;

static size_t chunk_line(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const hexchunk_t *c = ctx;
  size_t lo = 0, hi = c->nv, v, j, k, q, h[8], n;
  int a;
  (void)t;
  while (hi - lo > 1) { /* the last volume whose first hex is <= i */
    size_t mid = lo + (hi - lo) / 2;
    if (c->first[mid] <= i)
      lo = mid;
    else
      hi = mid;
  }
  v = lo;
  j = i - c->first[v];
  k = j / c->F[v];
  q = j - k * c->F[v];
  n = c->base[v] + k * c->N[v];
  for (a = 0; a < 8; a++)
    h[a] = c->conn[c->conn_at[v] + 8 * q + a] + n;
  return sls_put_hex(o, c->fmt, c->hex0 + i, h);
}

static int chunk_room(hexchunk_t *c)
{
  size_t nc = c->cap ? 2 * c->cap : 64, **arr[5], k;
  if (c->nv + 1 < c->cap)
    return 0;
  arr[0] = &c->first;
  arr[1] = &c->base;
  arr[2] = &c->N;
  arr[3] = &c->F;
  arr[4] = &c->conn_at;
  for (k = 0; k < 5; k++) {
    size_t *p = realloc(*arr[k], nc * sizeof *p);
    if (!p)
      return -1;
    *arr[k] = p;
  }
  c->cap = nc;
  return 0;
}

static void st_hexes(const sls_mesh_src_t *src, sls_wbuf_t *w, const sls_hexline_t *fmt)
{
  sls_hexstream_t *s = (sls_hexstream_t *)src->ctx;
  spill_t *sp = &s->sp[SP_VOLS];
  hexchunk_t c;
  size_t v = 0, node = 0;
  memset(&c, 0, sizeof c);
  c.fmt = fmt;
  if (spill_rewind(sp)) {
    read_failed(s, w);
    return;
  }
  while (v < s->nvol && !w->err) {
    size_t hexes = 0;
    c.nv = 0;
    c.nconn = 0;
    while (v < s->nvol && (c.nv == 0 || (hexes < CHUNK_HEXES && c.nconn < 8 * CHUNK_HEXES))) {
      size_t hd[3];
      if (chunk_room(&c) || spill_read(sp, hd, sizeof *hd, 3) ||
          sls_grow((void **)&c.conn, &c.conn_cap, c.nconn + 8 * hd[1], sizeof *c.conn) ||
          spill_read(sp, c.conn + c.nconn, sizeof *c.conn, 8 * hd[1])) {
        read_failed(s, w);
        break;
      }
      c.first[c.nv] = hexes;
      c.base[c.nv] = node;
      c.N[c.nv] = hd[0];
      c.F[c.nv] = hd[1];
      c.conn_at[c.nv] = c.nconn;
      c.nconn += 8 * hd[1];
      hexes += hd[1] * hd[2];
      node += (hd[2] + 1) * hd[0];
      c.nv += hd[1] > 0; /* a volume without quads has no hex line */
      v++;
    }
    if (w->err)
      break;
    c.first[c.nv] = hexes;
    sls_wb_lines(w, hexes, SLS_WB_LINE_HEX, chunk_line, &c);
    c.hex0 += hexes;
  }
  free(c.first);
  free(c.base);
  free(c.N);
  free(c.F);
  free(c.conn_at);
  free(c.conn);
}

static void st_source(sls_hexstream_t *s, int with_quality, sls_mesh_src_t *src)
{
  memset(src, 0, sizeof *src);
  src->nnodes = s->nnodes;
  src->nhex = s->nhex;
  src->has_real[SLS_SRC_FSHAPE] = with_quality;
  src->has_real[SLS_SRC_SHAPE] = with_quality && (s->flags & SLS_HEXSTREAM_SHAPE);
  memcpy(src->box, s->box, sizeof s->box);
  src->ctx = s;
  src->xyz = st_xyz;
  src->hexes = st_hexes;
  src->reals = st_reals;
}

static sls_status_t stream_write(sls_hexstream_t *s, const char *path, FILE *f, const char *format, int with_quality,
                                 const sls_msh_part_t *part, sls_log_fn log, void *log_user)
{
  sls_mesh_src_t src;
  char ext[16];
  if (!s || !path || s->failed || (s->flags & SLS_HEXSTREAM_NO_MESH))
    return SLS_ERR_INVALID_ARGUMENT;
  sls_path_ext(format, ext, sizeof ext);
  st_source(s, with_quality, &src);
  if (!strcmp(ext, ".vtk"))
    return sls_src_write_vtk(path, f, &src, log, log_user);
  if (!strcmp(ext, ".vtu"))
    return sls_src_write_vtu(path, f, &src, log, log_user);
  if (!strcmp(ext, ".msh")) {
    src.has_real[0] = src.has_real[1] = 0; /* .msh: the mesh alone */
    return sls_src_write_msh(path, f, &src, part, log, log_user);
  }
  sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: unknown mesh format '%s' (use .vtk, .vtu or .msh)", path, ext);
  return SLS_ERR_UNSUPPORTED;
}

sls_status_t sls_hexstream_write(sls_hexstream_t *s, const char *path, int with_quality, const sls_msh_part_t *part,
                                 sls_log_fn log, void *log_user)
{
  return stream_write(s, path, NULL, path, with_quality, part, log, log_user);
}

sls_status_t sls_hexstream_write_stream(sls_hexstream_t *s, FILE *f, const char *name, int with_quality,
                                        const sls_msh_part_t *part, sls_log_fn log, void *log_user)
{
  if (!f)
    return SLS_ERR_INVALID_ARGUMENT;
  return stream_write(s, name, f, name, with_quality, part, log, log_user);
}

sls_status_t sls_hexstream_quality_dev(sls_hexstream_t *s, sls_quality_acc_t *a, double mean)
{
  spill_t *sp;
  double *buf;
  size_t done = 0;
  if (!s || !a || s->failed)
    return SLS_ERR_INVALID_ARGUMENT;
  sp = &s->sp[SP_FSHAPE];
  buf = malloc(CHUNK_REALS * sizeof *buf);
  if (!buf)
    return SLS_ERR_NO_MEMORY;
  if (spill_rewind(sp)) {
    free(buf);
    return SLS_ERR_IO;
  }
  while (done < s->nhex) {
    size_t n = s->nhex - done < CHUNK_REALS ? s->nhex - done : CHUNK_REALS;
    if (spill_read(sp, buf, sizeof *buf, n)) {
      sls_io_logf(s->log, s->user, SLS_LOG_ERROR, "the spill file cannot be read back");
      free(buf);
      return SLS_ERR_IO;
    }
    sls_quality_acc_add_dev(a, buf, n, mean);
    done += n;
  }
  free(buf);
  return SLS_OK;
}
