/* Sweep volumes: construction, topology (boundary loops), reader, writer. */
#define _POSIX_C_SOURCE 200809L /* fseeko, ftello */
#include <sweepls/volume.h>

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

/* Where messages point: a file with the line of every node / quad / target
 * node when the volume was read, else the volume's name. */
typedef struct msgctx {
  const char *file;
  const char *name;
  const size_t *node_line;
  const size_t *quad_line;
  const size_t *target_line;
  size_t header_line; /* line of "sweepls-volume" */
  sls_log_fn log;
  void *user;
} msgctx_t;

static void where(const msgctx_t *c, const size_t *lines, size_t idx, char *buf, size_t cap)
{
  if (c->file && lines)
    snprintf(buf, cap, "%s:%zu", c->file, lines[idx]);
  else if (c->file)
    snprintf(buf, cap, "%s:%zu", c->file, c->header_line);
  else
    snprintf(buf, cap, "%s", c->name ? c->name : "volume");
}

static char *dupstr(const char *s)
{
  size_t n = strlen(s);
  char *d = malloc(n + 1);
  if (d)
    memcpy(d, s, n + 1);
  return d;
}

static void free_topology(sls_volume_t *v)
{
  free(v->boundary);
  free(v->boundary_index);
  free(v->loop_ptr);
  free(v->loop_nodes);
  free(v->inner);
  v->boundary = v->boundary_index = v->loop_ptr = v->loop_nodes = v->inner = NULL;
  v->nboundary = v->nloops = v->ninner = 0;
}

sls_status_t sls_volume_new(const char *name, size_t nnodes, size_t nquads, size_t nlayers, sls_volume_t **out)
{
  sls_volume_t *v;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (nnodes > SIZE_MAX / 24 || nquads > SIZE_MAX / 32)
    return SLS_ERR_NO_MEMORY;
  v = calloc(1, sizeof *v);
  if (!v)
    return SLS_ERR_NO_MEMORY;
  v->name = dupstr(name ? name : "volume");
  v->nnodes = nnodes;
  v->nquads = nquads;
  v->nlayers = nlayers;
  v->source = calloc(3 * (nnodes ? nnodes : 1), sizeof(double));
  v->target = calloc(3 * (nnodes ? nnodes : 1), sizeof(double));
  v->quads = calloc(4 * (nquads ? nquads : 1), sizeof(size_t));
  if (!v->name || !v->source || !v->target || !v->quads) {
    sls_volume_destroy(v);
    return SLS_ERR_NO_MEMORY;
  }
  *out = v;
  return SLS_OK;
}

void sls_volume_destroy(sls_volume_t *v)
{
  if (!v)
    return;
  free_topology(v);
  free(v->name);
  free(v->source);
  free(v->target);
  free(v->quads);
  free(v->layers);
  free(v);
}

void sls_volume_list_destroy(sls_volume_t **vols, size_t count)
{
  size_t i;
  if (!vols)
    return;
  for (i = 0; i < count; i++)
    sls_volume_destroy(vols[i]);
  free(vols);
}

const double *sls_volume_boundary_position(const sls_volume_t *v, size_t k, size_t b)
{
  if (!v || b >= v->nboundary || k > v->nlayers)
    return NULL;
  if (k == 0)
    return v->source + 3 * v->boundary[b];
  if (k == v->nlayers)
    return v->target + 3 * v->boundary[b];
  if (!v->layers)
    return NULL;
  return v->layers + 3 * ((k - 1) * v->nboundary + b);
}

/* ---- topology ------------------------------------------------------ */

typedef struct half_edge {
  size_t lo, hi; /* node indices, lo < hi */
  size_t quad;
  int fwd; /* 1 when the quad runs lo -> hi */
} half_edge_t;

static int cmp_half_edge(const void *pa, const void *pb)
{
  const half_edge_t *a = pa, *b = pb;
  if (a->lo != b->lo)
    return a->lo < b->lo ? -1 : 1;
  if (a->hi != b->hi)
    return a->hi < b->hi ? -1 : 1;
  if (a->quad != b->quad)
    return a->quad < b->quad ? -1 : 1;
  return 0;
}

static void cross_acc(const double *a, const double *b, double *acc)
{
  acc[0] += a[1] * b[2] - a[2] * b[1];
  acc[1] += a[2] * b[0] - a[0] * b[2];
  acc[2] += a[0] * b[1] - a[1] * b[0];
}

/* Vector area of the quads on coordinates xyz, and a length scale
 * (bounding-box diagonal). */
static void cap_area(const sls_volume_t *v, const double *xyz, double n[3], double *scale)
{
  size_t q, i;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  n[0] = n[1] = n[2] = 0.0;
  for (q = 0; q < v->nquads; q++) {
    const size_t *c = v->quads + 4 * q;
    double d1[3], d2[3];
    for (i = 0; i < 3; i++) {
      d1[i] = xyz[3 * c[2] + i] - xyz[3 * c[0] + i];
      d2[i] = xyz[3 * c[3] + i] - xyz[3 * c[1] + i];
    }
    cross_acc(d1, d2, n); /* twice the quad's vector area */
  }
  for (i = 0; i < v->nnodes * 3; i++) {
    if (xyz[i] < lo[i % 3])
      lo[i % 3] = xyz[i];
    if (xyz[i] > hi[i % 3])
      hi[i % 3] = xyz[i];
  }
  *scale =
      sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* Signed pseudo-area of each loop along the unit vector nh, centred at
 * the first node of the outer loop (the value does not depend on it). */
static void loop_areas(const sls_volume_t *v, const double *xyz, const double nh[3], double *s)
{
  size_t l, i;
  const double *c0 = xyz + 3 * v->loop_nodes[0];
  for (l = 0; l < v->nloops; l++) {
    double a[3] = {0, 0, 0};
    size_t b = v->loop_ptr[l], e = v->loop_ptr[l + 1];
    for (i = b; i < e; i++) {
      size_t j = i + 1 < e ? i + 1 : b;
      double p[3], q[3];
      int k;
      for (k = 0; k < 3; k++) {
        p[k] = xyz[3 * v->loop_nodes[i] + k] - c0[k];
        q[k] = xyz[3 * v->loop_nodes[j] + k] - c0[k];
      }
      cross_acc(p, q, a);
    }
    s[l] = a[0] * nh[0] + a[1] * nh[1] + a[2] * nh[2];
  }
}

/* Classify loops: returns the index of the outer loop, or -1 (and *bad the
 * offending loop) when a hole runs like the outer loop or the outer loop
 * runs against the quads. */
static long classify(size_t nloops, const double *s, size_t *bad)
{
  size_t l, outer = 0;
  for (l = 1; l < nloops; l++)
    if (fabs(s[l]) > fabs(s[outer]))
      outer = l;
  if (!(s[outer] > 0.0)) {
    *bad = outer;
    return -1;
  }
  for (l = 0; l < nloops; l++)
    if (l != outer && !(s[l] < 0.0)) {
      *bad = l;
      return -1;
    }
  return (long)outer;
}

/* Step 1: enough layers, nodes and quads; finite coordinates. */
static sls_status_t check_basics(const sls_volume_t *v, const msgctx_t *c)
{
  char w[512];
  size_t i;
  if (v->nlayers < 1 || v->nnodes < 3 || v->nquads < 1) {
    where(c, NULL, 0, w, sizeof w);
    sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: %s", w,
                v->nlayers < 1 ? "layers must be >= 1" : "a cap needs at least one quad");
    return SLS_ERR_INVALID_ARGUMENT;
  }
  for (i = 0; i < 3 * v->nnodes; i++)
    if (!isfinite(v->source[i]) || !isfinite(v->target[i])) {
      int src = !isfinite(v->source[i]);
      where(c, src ? c->node_line : c->target_line, i / 3, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: %s node %zu has a non-finite coordinate", w,
                  src ? "source" : "target", i / 3);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  return SLS_OK;
}

/* Step 2a: the quads' half-edges, sorted (he [4F]); every index in range,
 * no node twice in a quad, every node used (used [N] marks). */
static sls_status_t quad_edges(const sls_volume_t *v, const msgctx_t *c, half_edge_t *he, size_t *used)
{
  char w[512];
  size_t q, i, j;
  for (q = 0; q < v->nquads; q++) {
    const size_t *qq = v->quads + 4 * q;
    for (i = 0; i < 4; i++) {
      if (qq[i] >= v->nnodes) {
        where(c, c->quad_line, q, w, sizeof w);
        sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: quad %zu uses node %zu, but there are %zu nodes", w, q, qq[i],
                    v->nnodes);
        return SLS_ERR_INVALID_ARGUMENT;
      }
      for (j = 0; j < i; j++)
        if (qq[j] == qq[i]) {
          where(c, c->quad_line, q, w, sizeof w);
          sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: quad %zu uses node %zu twice", w, q, qq[i]);
          return SLS_ERR_INVALID_ARGUMENT;
        }
      used[qq[i]] = 1;
    }
    for (i = 0; i < 4; i++) {
      size_t a = qq[i], b = qq[(i + 1) % 4];
      half_edge_t *e = he + 4 * q + i;
      e->lo = a < b ? a : b;
      e->hi = a < b ? b : a;
      e->quad = q;
      e->fwd = a < b;
    }
  }
  for (i = 0; i < v->nnodes; i++)
    if (!used[i]) {
      where(c, c->node_line, i, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: node %zu is used by no quad", w, i);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  qsort(he, 4 * v->nquads, sizeof *he, cmp_half_edge);
  return SLS_OK;
}

/* Step 2b: inner edges (two quads, opposite ways) and boundary edges (one
 * quad) as next[a] = b in the quad's direction; a node may start and end
 * at most one boundary edge, and the boundary must close. */
static sls_status_t boundary_edges(const sls_volume_t *v, const msgctx_t *c, const half_edge_t *he, size_t *next,
                                   size_t *indeg, size_t *nb)
{
  char w[512];
  size_t i, j, n4 = 4 * v->nquads;
  for (i = 0; i < v->nnodes; i++)
    next[i] = SIZE_MAX;
  for (i = 0; i < n4; i = j) {
    size_t cnt, a, b;
    for (j = i + 1; j < n4 && he[j].lo == he[i].lo && he[j].hi == he[i].hi; j++)
      ;
    cnt = j - i;
    if (cnt > 2) {
      where(c, c->quad_line, he[i + 2].quad, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                  "%s: non-manifold edge (%zu, %zu): used by %zu quads (%zu, %zu, %zu%s)", w, he[i].lo, he[i].hi, cnt,
                  he[i].quad, he[i + 1].quad, he[i + 2].quad, cnt > 3 ? ", ..." : "");
      return SLS_ERR_INVALID_ARGUMENT;
    }
    if (cnt == 2) {
      if (he[i].fwd == he[i + 1].fwd) {
        where(c, c->quad_line, he[i + 1].quad, w, sizeof w);
        sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                    "%s: inconsistent orientation: quads %zu and %zu both run edge (%zu, %zu) the same way", w,
                    he[i].quad, he[i + 1].quad, he[i].lo, he[i].hi);
        return SLS_ERR_INVALID_ARGUMENT;
      }
      continue;
    }
    a = he[i].fwd ? he[i].lo : he[i].hi;
    b = he[i].fwd ? he[i].hi : he[i].lo;
    if (next[a] != SIZE_MAX) {
      where(c, c->node_line, a, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                  "%s: boundary node %zu starts two boundary edges (to %zu and %zu): "
                  "the cap is pinched there (non-manifold node)",
                  w, a, next[a], b);
      return SLS_ERR_INVALID_ARGUMENT;
    }
    next[a] = b;
    indeg[b]++;
  }
  *nb = 0;
  for (i = 0; i < v->nnodes; i++) {
    int out = next[i] != SIZE_MAX;
    if ((size_t)out != indeg[i]) {
      where(c, c->node_line, i, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                  "%s: the boundary does not close at node %zu (%zu boundary edges end there, %d start)", w, i,
                  indeg[i], out);
      return SLS_ERR_INVALID_ARGUMENT;
    }
    *nb += (size_t)out;
  }
  if (*nb < 3) {
    where(c, NULL, 0, w, sizeof w);
    sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: the cap has no boundary (a closed surface?)", w);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  return SLS_OK;
}

/* Step 3: boundary[], boundary_index[], inner[], then the loops walked,
 * each from its smallest node (loop_ptr, loop_nodes). */
static sls_status_t walk_loops(sls_volume_t *v, const msgctx_t *c, const size_t *next, size_t nb, size_t *seen)
{
  char w[512];
  size_t i, j, pos, nl = 0;
  v->nboundary = nb;
  v->ninner = v->nnodes - nb;
  v->boundary = malloc(nb * sizeof *v->boundary);
  v->boundary_index = malloc(v->nnodes * sizeof *v->boundary_index);
  v->inner = malloc((v->ninner ? v->ninner : 1) * sizeof *v->inner);
  v->loop_nodes = malloc(nb * sizeof *v->loop_nodes);
  v->loop_ptr = malloc((nb + 1) * sizeof *v->loop_ptr); /* at most nb / 3 loops */
  if (!v->boundary || !v->boundary_index || !v->inner || !v->loop_nodes || !v->loop_ptr)
    return SLS_ERR_NO_MEMORY;
  for (i = 0, j = 0, pos = 0; i < v->nnodes; i++) {
    if (next[i] != SIZE_MAX) {
      v->boundary_index[i] = pos;
      v->boundary[pos++] = i;
    } else {
      v->boundary_index[i] = SLS_NOT_BOUNDARY;
      v->inner[j++] = i;
    }
  }
  memset(seen, 0, v->nnodes * sizeof *seen);
  for (i = 0, pos = 0; i < nb; i++) {
    size_t start = v->boundary[i], cur = start, len = 0;
    if (seen[start])
      continue;
    v->loop_ptr[nl++] = pos;
    do { /* in = out = 1 at every boundary node: the walk comes back to start */
      seen[cur] = 1;
      v->loop_nodes[pos++] = cur;
      len++;
      cur = next[cur];
    } while (cur != start && !seen[cur]);
    if (cur != start || len < 3) {
      where(c, c->node_line, start, w, sizeof w);
      sls_io_logf(c->log, c->user, SLS_LOG_ERROR, "%s: boundary loop through node %zu %s", w, start,
                  cur != start ? "does not close" : "has fewer than 3 nodes");
      return SLS_ERR_INVALID_ARGUMENT;
    }
  }
  v->loop_ptr[nl] = pos;
  v->nloops = nl;
  return SLS_OK;
}

/* Loop l first, the others after it in their order. */
static sls_status_t outer_first(sls_volume_t *v, size_t outer)
{
  size_t nb = v->nboundary, nl = v->nloops, l, k = 0, acc = 0;
  size_t *nodes = malloc(nb * sizeof *nodes), *ptr = malloc((nl + 1) * sizeof *ptr);
  if (!nodes || !ptr) {
    free(nodes);
    free(ptr);
    return SLS_ERR_NO_MEMORY;
  }
  for (l = 0; l < nl; l++) {
    size_t src = l == 0 ? outer : (l <= outer ? l - 1 : l), len;
    len = v->loop_ptr[src + 1] - v->loop_ptr[src];
    memcpy(nodes + k, v->loop_nodes + v->loop_ptr[src], len * sizeof *nodes);
    ptr[l] = acc;
    acc += len;
    k += len;
  }
  ptr[nl] = acc;
  free(v->loop_nodes);
  free(v->loop_ptr);
  v->loop_nodes = nodes;
  v->loop_ptr = ptr;
  return SLS_OK;
}

/* Step 4 (and the target check): each loop's pseudo-area along the cap's
 * unit vector area classifies it; returns the outer loop's index in
 * *outer, or fails naming the loop (is_target: messages for the target). */
static sls_status_t classify_loops(const sls_volume_t *v, const msgctx_t *c, const double *xyz, int is_target,
                                   size_t *outer)
{
  char w[512];
  double n[3], scale, nn, *s = calloc(v->nloops ? v->nloops : 1, sizeof *s);
  size_t bad = 0, i;
  long o;
  if (!s)
    return SLS_ERR_NO_MEMORY;
  cap_area(v, xyz, n, &scale);
  nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(nn > 1e-12 * scale * scale)) {
    where(c, is_target ? c->target_line : NULL, 0, w, sizeof w);
    sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                is_target ? "%s: the target cap has zero vector area: it does not fit its boundary"
                          : "%s: the source cap has zero vector area: outer loop and holes cannot be told apart",
                w);
    free(s);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  for (i = 0; i < 3; i++)
    n[i] /= nn;
  loop_areas(v, xyz, n, s);
  o = classify(v->nloops, s, &bad);
  if (is_target && o != 0) {
    size_t node = v->loop_nodes[v->loop_ptr[o < 0 ? bad : (size_t)o]];
    where(c, c->target_line, node, w, sizeof w);
    sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                "%s: the target cap does not fit its boundary: its loop through node %zu is %s", w, node,
                o < 0 ? "oriented unlike the source's" : "the outer one, on the source a hole");
  } else if (o < 0) {
    size_t node = v->loop_nodes[v->loop_ptr[bad]];
    where(c, c->node_line, node, w, sizeof w);
    sls_io_logf(c->log, c->user, SLS_LOG_ERROR,
                "%s: boundary loop through node %zu runs %s: the quads' orientation does not give one "
                "outer loop with holes running the other way",
                w, node, s[bad] > 0 ? "the same way as the outer loop" : "against the quads");
  }
  free(s);
  if (o < 0 || (is_target && o != 0))
    return SLS_ERR_INVALID_ARGUMENT;
  *outer = (size_t)o;
  return SLS_OK;
}

/* The boundary, loops and inner nodes from the quads; the outer loop
 * first; the target classifies the loops the same way; layers allocated. */
static sls_status_t analyse(sls_volume_t *v, const msgctx_t *c)
{
  sls_status_t st;
  half_edge_t *he = NULL;
  size_t *next = NULL, *indeg = NULL, *used = NULL, nb = 0, outer = 0;

  free_topology(v);
  if ((st = check_basics(v, c)) != SLS_OK)
    return st;
  st = SLS_ERR_NO_MEMORY;
  he = malloc(4 * v->nquads * sizeof *he);
  next = malloc(v->nnodes * sizeof *next);
  indeg = calloc(v->nnodes, sizeof *indeg);
  used = calloc(v->nnodes, sizeof *used);
  if (!he || !next || !indeg || !used)
    goto fail;
  if ((st = quad_edges(v, c, he, used)) != SLS_OK || (st = boundary_edges(v, c, he, next, indeg, &nb)) != SLS_OK ||
      (st = walk_loops(v, c, next, nb, used)) != SLS_OK ||
      (st = classify_loops(v, c, v->source, 0, &outer)) != SLS_OK ||
      (outer != 0 && (st = outer_first(v, outer)) != SLS_OK) ||
      (st = classify_loops(v, c, v->target, 1, &outer)) != SLS_OK)
    goto fail;
  if (v->nlayers > 1 && !v->layers) {
    st = SLS_ERR_NO_MEMORY;
    if (v->nlayers - 1 > SIZE_MAX / 24 / nb || !(v->layers = calloc(3 * nb * (v->nlayers - 1), sizeof(double))))
      goto fail;
  }
  st = SLS_OK;
  goto done;
fail:
  free_topology(v);
done:
  free(he);
  free(next);
  free(indeg);
  free(used);
  return st;
}

sls_status_t sls_volume_analyse(sls_volume_t *v, sls_log_fn log, void *log_user)
{
  msgctx_t c;
  if (!v)
    return SLS_ERR_INVALID_ARGUMENT;
  memset(&c, 0, sizeof c);
  c.name = v->name;
  c.log = log;
  c.user = log_user;
  return analyse(v, &c);
}

sls_status_t sls_volume_check_layers(const sls_volume_t *v, sls_log_fn log, void *log_user)
{
  size_t i, n;
  if (!v || (v->nlayers > 1 && !v->layers))
    return SLS_ERR_INVALID_ARGUMENT;
  n = v->nlayers > 1 ? 3 * v->nboundary * (v->nlayers - 1) : 0;
  for (i = 0; i < n; i++)
    if (!isfinite(v->layers[i])) {
      size_t b = (i / 3) % v->nboundary, k = (i / 3) / v->nboundary + 1;
      sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: boundary node %zu on layer %zu has a non-finite coordinate",
                  v->name, v->boundary[b], k);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  return SLS_OK;
}

/* ---- writer -------------------------------------------------------- */

static int name_is_word(const char *s)
{
  if (!s || !*s)
    return 0;
  for (; *s; s++)
    if (isspace((unsigned char)*s) || *s == '#')
      return 0;
  return 1;
}

sls_status_t sls_volume_write(FILE *f, const sls_volume_t *v)
{
  size_t i, k;
  if (!f || !v || !v->boundary || (v->nlayers > 1 && !v->layers))
    return SLS_ERR_INVALID_ARGUMENT;
  fprintf(f, "sweepls-volume 1");
  if (name_is_word(v->name))
    fprintf(f, " %s", v->name);
  fprintf(f, "\nnodes %zu\n", v->nnodes);
  for (i = 0; i < v->nnodes; i++)
    fprintf(f, "%.17g %.17g %.17g\n", v->source[3 * i], v->source[3 * i + 1], v->source[3 * i + 2]);
  fprintf(f, "quads %zu\n", v->nquads);
  for (i = 0; i < v->nquads; i++)
    fprintf(f, "%zu %zu %zu %zu\n", v->quads[4 * i], v->quads[4 * i + 1], v->quads[4 * i + 2], v->quads[4 * i + 3]);
  fprintf(f, "target\n");
  for (i = 0; i < v->nnodes; i++)
    fprintf(f, "%.17g %.17g %.17g\n", v->target[3 * i], v->target[3 * i + 1], v->target[3 * i + 2]);
  fprintf(f, "layers %zu\n", v->nlayers);
  for (k = 1; k < v->nlayers; k++) {
    const double *p = v->layers + 3 * (k - 1) * v->nboundary;
    fprintf(f, "layer\n");
    for (i = 0; i < v->nboundary; i++)
      fprintf(f, "%.17g %.17g %.17g\n", p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  }
  fprintf(f, "end\n");
  return ferror(f) ? SLS_ERR_IO : SLS_OK;
}

sls_status_t sls_volume_write_file(const char *path, sls_volume_t *const *vols, size_t count, sls_log_fn log,
                                   void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st;
  size_t i;
  if (!vols && count)
    return SLS_ERR_INVALID_ARGUMENT;
  st = sls_atomic_open(&a, path, log, log_user);
  if (st != SLS_OK)
    return st;
  for (i = 0; i < count && st == SLS_OK; i++)
    st = sls_volume_write(a.f, vols[i]);
  if (st == SLS_ERR_INVALID_ARGUMENT)
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: volume %zu is not analysed", path, i);
  {
    sls_status_t st2 = sls_atomic_close(&a, st == SLS_OK, log, log_user);
    return st != SLS_OK ? st : st2;
  }
}

/* ---- reader -------------------------------------------------------- */

typedef struct parser {
  sls_reader_t r;
  const char *file;
  sls_log_fn log;
  void *user;
  char *line; /* current content line (NULL at end) */
  int have;   /* line holds an unconsumed line */
} parser_t;

static int next_line(parser_t *p)
{
  if (p->have)
    return 1;
  if (!sls_reader_content_line(&p->r, 1, &p->line)) {
    p->line = NULL;
    return 0;
  }
  p->have = 1;
  return 1;
}

/* Split line into at most max tokens in place; returns the count (max+1
 * when there are more). */
static int split(char *s, char **tok, int max)
{
  int n = 0;
  while (*s) {
    while (*s && isspace((unsigned char)*s))
      s++;
    if (!*s)
      break;
    if (n == max)
      return max + 1;
    tok[n++] = s;
    while (*s && !isspace((unsigned char)*s))
      s++;
    if (*s)
      *s++ = '\0';
  }
  return n;
}

static int is_keyword_line(const char *s)
{
  return isalpha((unsigned char)s[0]) && strncmp(s, "nan", 3) && strncmp(s, "inf", 3) && strncmp(s, "NaN", 3) &&
      strncmp(s, "Inf", 3);
}

#define PERR(...)                                                                                                      \
  do {                                                                                                                 \
    char m_[768];                                                                                                      \
    snprintf(m_, sizeof m_, __VA_ARGS__);                                                                              \
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s:%zu: %s", p->file, p->r.line, m_);                                 \
  } while (0)

/* Reads a block of count lines of 3 numbers into *xyz (grown), with line
 * numbers into *lines (grown) when lines != NULL. */
static sls_status_t read_points(parser_t *p, const char *what, size_t header_line, size_t count, double **xyz,
                                size_t *cap, size_t **lines, size_t *lcap)
{
  size_t i;
  for (i = 0; i < count; i++) {
    char *tok[4];
    int n, k;
    if (!next_line(p) || is_keyword_line(p->line)) {
      if (p->line)
        PERR("the %s block (line %zu) has %zu lines, expected %zu", what, header_line, i, count);
      else
        sls_io_logf(p->log, p->user, SLS_LOG_ERROR,
                    "%s:%zu: end of file: the %s block (line %zu) has %zu lines, its header says %zu", p->file,
                    p->r.line, what, header_line, i, count);
      return p->r.oom ? SLS_ERR_NO_MEMORY : SLS_ERR_PARSE;
    }
    p->have = 0;
    if (sls_grow((void **)xyz, cap, 3 * (i + 1), sizeof(double)))
      return SLS_ERR_NO_MEMORY;
    if (lines && sls_grow((void **)lines, lcap, i + 1, sizeof(size_t)))
      return SLS_ERR_NO_MEMORY;
    n = split(p->line, tok, 3);
    if (n != 3) {
      PERR("%s line %zu: expected 3 numbers (x y z), got %s%d", what, i, n > 3 ? "more than " : "", n > 3 ? 3 : n);
      return SLS_ERR_PARSE;
    }
    for (k = 0; k < 3; k++) {
      double d;
      if (!sls_parse_double(tok[k], &d)) {
        PERR("%s line %zu: '%s' is not a number", what, i, tok[k]);
        return SLS_ERR_PARSE;
      }
      if (!isfinite(d)) {
        PERR("%s line %zu: coordinate '%s' is not finite", what, i, tok[k]);
        return SLS_ERR_PARSE;
      }
      (*xyz)[3 * i + k] = d;
    }
    if (lines)
      (*lines)[i] = p->r.line;
  }
  return SLS_OK;
}

/* "KEY" or "KEY COUNT" header; returns 1 when matched. */
static sls_status_t expect_header(parser_t *p, const char *key, int with_count, size_t *count, size_t *line)
{
  char *tok[3];
  int n;
  if (!next_line(p)) {
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s:%zu: end of file where '%s' was expected", p->file, p->r.line, key);
    return p->r.oom ? SLS_ERR_NO_MEMORY : SLS_ERR_PARSE;
  }
  if (!is_keyword_line(p->line)) {
    PERR("expected '%s', got a line of numbers: the block before has more lines than its header says", key);
    return SLS_ERR_PARSE;
  }
  p->have = 0;
  n = split(p->line, tok, 2);
  if (n < 1 || strcmp(tok[0], key) != 0) {
    PERR("expected '%s', got '%s'", key, n >= 1 ? tok[0] : "");
    return SLS_ERR_PARSE;
  }
  if (with_count) {
    if (n != 2 || !sls_parse_size(tok[1], count)) {
      PERR("expected '%s COUNT' with a non-negative integer count", key);
      return SLS_ERR_PARSE;
    }
  } else if (n != 1) {
    PERR("'%s' takes no argument", key);
    return SLS_ERR_PARSE;
  }
  *line = p->r.line;
  return SLS_OK;
}

/* The quads block: nquads lines of 4 node indices below nnodes; quads
 * [4 nquads] and the line of each (quad_line) grow with what is read. */
static sls_status_t read_quads(parser_t *p, size_t qline, size_t nquads, size_t nnodes, size_t **quads,
                               size_t **quad_line)
{
  size_t cap_q = 0, cap_ql = 0, i, k;
  char *tok[4];
  int n;
  for (i = 0; i < nquads; i++) {
    if (!next_line(p) || is_keyword_line(p->line)) {
      if (p->line)
        PERR("the quads block (line %zu) has %zu lines, its header says %zu", qline, i, nquads);
      else
        sls_io_logf(p->log, p->user, SLS_LOG_ERROR,
                    "%s:%zu: end of file: the quads block (line %zu) has %zu lines, its header says %zu", p->file,
                    p->r.line, qline, i, nquads);
      return SLS_ERR_PARSE;
    }
    p->have = 0;
    if (sls_grow((void **)quads, &cap_q, 4 * (i + 1), sizeof(size_t)) ||
        sls_grow((void **)quad_line, &cap_ql, i + 1, sizeof(size_t)))
      return SLS_ERR_NO_MEMORY;
    n = split(p->line, tok, 4);
    if (n != 4) {
      PERR("quad %zu: expected 4 node indices, got %s%d", i, n > 4 ? "more than " : "", n > 4 ? 4 : n);
      return SLS_ERR_PARSE;
    }
    for (k = 0; k < 4; k++) {
      size_t idx;
      if (!sls_parse_size(tok[k], &idx)) {
        PERR("quad %zu: '%s' is not a node index (0-based, non-negative integer)", i, tok[k]);
        return SLS_ERR_PARSE;
      }
      if (idx >= nnodes) {
        PERR("quad %zu: node index %zu out of range (there are %zu nodes)", i, idx, nnodes);
        return SLS_ERR_PARSE;
      }
      (*quads)[4 * i + k] = idx;
    }
    (*quad_line)[i] = p->r.line;
  }
  return SLS_OK;
}

static int line_is(const char *line, const char *kw)
{
  size_t n = strlen(kw);
  return line && strncmp(line, kw, n) == 0 && (line[n] == 0 || isspace((unsigned char)line[n]));
}

/* The L - 1 layer blocks of B lines each (B from the analysed cap), then
 * "end"; v->layers filled. */
static sls_status_t read_layers(parser_t *p, sls_volume_t *v, size_t lline)
{
  size_t nlayers = v->nlayers, k, cap_l = 0, eline;
  double *lay = NULL;
  sls_status_t st = SLS_OK;
  for (k = 1; k < nlayers && st == SLS_OK; k++) {
    size_t l_line, cap_b = 0;
    double *blk = NULL; /* a scratch block grown from what is read, then appended */
    if (next_line(p) && line_is(p->line, "end")) {
      PERR("'layers %zu' (line %zu) needs %zu layer blocks, found %zu", nlayers, lline, nlayers - 1, k - 1);
      st = SLS_ERR_PARSE;
      break;
    }
    if ((st = expect_header(p, "layer", 0, NULL, &l_line)) != SLS_OK)
      break;
    st = read_points(p, "layer", l_line, v->nboundary, &blk, &cap_b, NULL, NULL);
    if (st == SLS_OK && sls_grow((void **)&lay, &cap_l, 3 * v->nboundary * k, sizeof(double)))
      st = SLS_ERR_NO_MEMORY;
    if (st == SLS_OK)
      memcpy(lay + 3 * v->nboundary * (k - 1), blk, 3 * v->nboundary * sizeof(double));
    free(blk);
  }
  if (st == SLS_OK && next_line(p) && line_is(p->line, "layer")) {
    PERR("'layers %zu' (line %zu) allows %zu layer blocks, this is one more", nlayers, lline, nlayers - 1);
    st = SLS_ERR_PARSE;
  }
  if (st == SLS_OK)
    st = expect_header(p, "end", 0, NULL, &eline);
  if (st == SLS_OK && nlayers > 1 && !lay)
    st = SLS_ERR_NO_MEMORY;
  if (st != SLS_OK) {
    free(lay);
    return st;
  }
  v->layers = lay;
  return SLS_OK;
}

static sls_status_t read_one(parser_t *p, size_t index, sls_volume_t **out)
{
  sls_status_t st = SLS_OK;
  double *src = NULL, *tgt = NULL;
  size_t *quads = NULL, *node_line = NULL, *quad_line = NULL, *target_line = NULL;
  size_t cap_s = 0, cap_t = 0, cap_nl = 0, cap_tl = 0;
  size_t nnodes = 0, nquads = 0, nlayers = 0, hline, nline, qline, tline, lline;
  sls_volume_t *v = NULL;
  char *tok[4];
  char name[256];
  int n;
  msgctx_t c;

  *out = NULL;
  hline = p->r.line;
  p->have = 0;
  n = split(p->line, tok, 3);
  if (n < 2 || strcmp(tok[0], "sweepls-volume") != 0 || strcmp(tok[1], "1") != 0 || n > 3) {
    PERR("expected 'sweepls-volume 1 [NAME]'");
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  if (n == 3)
    snprintf(name, sizeof name, "%s", tok[2]);
  else
    snprintf(name, sizeof name, "%s#%zu", p->file, index + 1);
  if ((st = expect_header(p, "nodes", 1, &nnodes, &nline)) != SLS_OK ||
      (st = read_points(p, "nodes", nline, nnodes, &src, &cap_s, &node_line, &cap_nl)) != SLS_OK ||
      (st = expect_header(p, "quads", 1, &nquads, &qline)) != SLS_OK ||
      (st = read_quads(p, qline, nquads, nnodes, &quads, &quad_line)) != SLS_OK ||
      (st = expect_header(p, "target", 0, NULL, &tline)) != SLS_OK ||
      (st = read_points(p, "target", tline, nnodes, &tgt, &cap_t, &target_line, &cap_tl)) != SLS_OK ||
      (st = expect_header(p, "layers", 1, &nlayers, &lline)) != SLS_OK)
    goto cleanup;
  if (nlayers < 1) {
    sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s:%zu: layers must be >= 1", p->file, lline);
    st = SLS_ERR_PARSE;
    goto cleanup;
  }
  /* the volume and its topology before the layer blocks: B sizes them */
  if ((st = sls_volume_new(name, 0, 0, nlayers, &v)) != SLS_OK)
    goto cleanup;
  free(v->source);
  free(v->target);
  free(v->quads);
  v->nnodes = nnodes;
  v->nquads = nquads;
  v->source = src ? src : malloc(3 * sizeof(double)); /* non-NULL also when empty */
  v->target = tgt ? tgt : malloc(3 * sizeof(double));
  v->quads = quads ? quads : malloc(4 * sizeof(size_t));
  src = tgt = NULL;
  quads = NULL;
  if (!v->source || !v->target || !v->quads) {
    st = SLS_ERR_NO_MEMORY;
    goto cleanup;
  }
  memset(&c, 0, sizeof c);
  c.file = p->file;
  c.name = v->name;
  c.node_line = node_line;
  c.quad_line = quad_line;
  c.target_line = target_line;
  c.header_line = hline;
  c.log = p->log;
  c.user = p->user;
  v->nlayers = 1; /* analyse allocates no layers: they come from what is read */
  st = analyse(v, &c);
  v->nlayers = nlayers;
  if (st != SLS_OK) {
    if (st == SLS_ERR_INVALID_ARGUMENT)
      st = SLS_ERR_PARSE;
    goto cleanup;
  }
  if ((st = read_layers(p, v, lline)) != SLS_OK)
    goto cleanup;
  *out = v;
  v = NULL;
cleanup:
  sls_volume_destroy(v);
  free(src);
  free(tgt);
  free(quads);
  free(node_line);
  free(quad_line);
  free(target_line);
  return st;
}

/* ---- one volume at a time, and the index ---------------------------- */

struct sls_volume_reader {
  parser_t p;
  FILE *f;
  int own; /* f opened here (closed with the reader) */
  char *path;
  size_t index; /* the next volume's place in the file */
  int seeked;   /* started at an index entry: the file's start was not seen */
};

static sls_status_t reader_new(FILE *f, int own, const char *name, sls_log_fn log, void *log_user,
                               sls_volume_reader_t **out)
{
  sls_volume_reader_t *r = calloc(1, sizeof *r);
  if (!r || !(r->path = malloc(strlen(name) + 1))) {
    free(r);
    if (own)
      fclose(f);
    return SLS_ERR_NO_MEMORY;
  }
  strcpy(r->path, name);
  r->f = f;
  r->own = own;
  sls_reader_init(&r->p.r, r->f, r->path);
  r->p.file = r->p.r.name;
  r->p.log = log;
  r->p.user = log_user;
  *out = r;
  return SLS_OK;
}

sls_status_t sls_volume_reader_open(const char *path, sls_log_fn log, void *log_user, sls_volume_reader_t **out)
{
  FILE *f;
  if (!path || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (!(f = fopen(path, "rb"))) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  return reader_new(f, 1, path, log, log_user, out);
}

sls_status_t sls_volume_reader_open_stream(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                           sls_volume_reader_t **out)
{
  if (!f || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  return reader_new(f, 0, name ? name : "<stream>", log, log_user, out);
}

void sls_volume_reader_close(sls_volume_reader_t *r)
{
  if (!r)
    return;
  sls_reader_free(&r->p.r);
  if (r->f && r->own)
    fclose(r->f);
  free(r->path);
  free(r);
}

sls_status_t sls_volume_reader_seek(sls_volume_reader_t *r, const sls_volume_index_entry_t *at)
{
  if (!r || !at)
    return SLS_ERR_INVALID_ARGUMENT;
  if (fseeko(r->f, (off_t)at->offset, SEEK_SET) != 0) {
    sls_io_logf(r->p.log, r->p.user, SLS_LOG_ERROR, "%s: cannot seek to byte %llu", r->path,
                (unsigned long long)at->offset);
    return SLS_ERR_IO;
  }
  r->p.r.eof = 0;
  r->p.r.line = at->line ? at->line - 1 : 0;
  r->p.have = 0;
  r->p.line = NULL;
  r->index = at->index;
  r->seeked = 1;
  return SLS_OK;
}

sls_status_t sls_volume_reader_next(sls_volume_reader_t *r, sls_volume_t **out)
{
  parser_t *p;
  sls_status_t st;
  if (!r || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  p = &r->p;
  if (!next_line(p)) {
    if (p->r.oom)
      return SLS_ERR_NO_MEMORY;
    if (ferror(r->f)) {
      sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s: read error", p->file);
      return SLS_ERR_IO;
    }
    if (r->index == 0 && !r->seeked) {
      sls_io_logf(p->log, p->user, SLS_LOG_ERROR, "%s:%zu: no volume in the file", p->file, p->r.line);
      return SLS_ERR_PARSE;
    }
    return SLS_OK; /* the end */
  }
  st = read_one(p, r->index, out);
  if (st == SLS_OK && p->r.oom) {
    sls_volume_destroy(*out);
    *out = NULL;
    st = SLS_ERR_NO_MEMORY;
  }
  if (st == SLS_OK)
    r->index++;
  return st;
}

int sls_volume_reader_at_volume(sls_volume_reader_t *r)
{
  char *tok[2];
  char head[32];
  if (!r || !next_line(&r->p))
    return 0;
  snprintf(head, sizeof head, "%s", r->p.line);
  return split(head, tok, 1) >= 1 && !strcmp(tok[0], "sweepls-volume") ? 1 : -1;
}

uint64_t sls_volume_reader_offset(const sls_volume_reader_t *r)
{
  off_t o = r ? ftello(r->f) : -1;
  return o < 0 ? 0 : (uint64_t)o;
}

/* The index: the file read in blocks, only the first bytes of every line
 * looked at (a data line starts with a digit, a sign or a dot and is
 * skipped with memchr). */
#define IDX_BLOCK ((size_t)1 << 20)
#define IDX_HEAD 96

typedef struct idx_state {
  sls_volume_index_entry_t *e;
  size_t n, cap;
  size_t line;    /* lines seen */
  uint64_t start; /* offset of the current line */
  char head[IDX_HEAD + 1];
  size_t headlen;
  int any; /* a content line was seen */
} idx_state_t;

/* One whole line (its first IDX_HEAD bytes in s->head) starting at s->start. */
static int idx_line(idx_state_t *s)
{
  char *tok[3], *h = s->head, *c;
  int n;
  size_t count;
  sls_volume_index_entry_t *cur;
  s->head[s->headlen] = '\0';
  if ((c = strchr(h, '#')) != NULL)
    *c = '\0';
  n = split(h, tok, 2);
  if (n == 0)
    return 0;
  if (!s->any || !strcmp(tok[0], "sweepls-volume")) { /* a volume starts (or, first, whatever it is) */
    if (sls_grow((void **)&s->e, &s->cap, s->n + 1, sizeof *s->e))
      return -1;
    cur = &s->e[s->n];
    memset(cur, 0, sizeof *cur);
    cur->offset = s->start;
    cur->line = s->line;
    cur->index = s->n++;
    s->any = 1;
    return 0;
  }
  cur = &s->e[s->n - 1];
  if (n < 2 || !sls_parse_size(tok[1], &count))
    return 0;
  if (!strcmp(tok[0], "nodes") && !cur->nnodes)
    cur->nnodes = count;
  else if (!strcmp(tok[0], "quads") && !cur->nquads)
    cur->nquads = count;
  else if (!strcmp(tok[0], "layers") && !cur->nlayers)
    cur->nlayers = count;
  return 0;
}

sls_status_t sls_volume_index_file(const char *path, sls_log_fn log, void *log_user, sls_volume_index_entry_t **entries,
                                   size_t *count)
{
  FILE *f;
  sls_status_t st;
  if (!path || !entries || !count)
    return SLS_ERR_INVALID_ARGUMENT;
  if (!(f = fopen(path, "rb"))) {
    *entries = NULL;
    *count = 0;
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  st = sls_volume_index_stream(f, path, log, log_user, entries, count);
  fclose(f);
  return st;
}

sls_status_t sls_volume_index_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                     sls_volume_index_entry_t **entries, size_t *count)
{
  idx_state_t s;
  char *buf = NULL;
  size_t got;
  uint64_t base = 0;
  int inside = 0, skipping = 0; /* in a line: its head is being kept / it is a data line */
  sls_status_t st = SLS_OK;
  if (!f || !entries || !count)
    return SLS_ERR_INVALID_ARGUMENT;
  *entries = NULL;
  *count = 0;
  if (!path)
    path = "<stream>";
  memset(&s, 0, sizeof s);
  if (!(buf = malloc(IDX_BLOCK)))
    return SLS_ERR_NO_MEMORY;
  while (st == SLS_OK && (got = fread(buf, 1, IDX_BLOCK, f)) > 0) {
    const char *p = buf, *end = buf + got;
    while (p < end) {
      const char *nl;
      if (!inside) { /* a line starts at p */
        const char *q = p;
        s.start = base + (uint64_t)(p - buf);
        s.line++;
        s.headlen = 0;
        inside = 1;
        while (q < end && (*q == ' ' || *q == '\t'))
          q++;
        skipping = s.any && q < end && (isdigit((unsigned char)*q) || *q == '-' || *q == '+' || *q == '.');
      }
      nl = memchr(p, '\n', (size_t)(end - p));
      if (!skipping) {
        size_t take = (size_t)((nl ? nl : end) - p);
        if (take > IDX_HEAD - s.headlen)
          take = IDX_HEAD - s.headlen;
        memcpy(s.head + s.headlen, p, take);
        s.headlen += take;
      }
      if (!nl) {
        p = end;
        break;
      }
      p = nl + 1;
      inside = 0;
      if (!skipping && idx_line(&s)) {
        st = SLS_ERR_NO_MEMORY;
        break;
      }
    }
    base += got;
  }
  if (st == SLS_OK && inside && !skipping && idx_line(&s))
    st = SLS_ERR_NO_MEMORY;
  if (st == SLS_OK && ferror(f)) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: read error", path);
    st = SLS_ERR_IO;
  }
  if (st == SLS_OK && s.n == 0) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s:%zu: no volume in the file", path, s.line);
    st = SLS_ERR_PARSE;
  }
  free(buf);
  if (st != SLS_OK) {
    free(s.e);
    return st;
  }
  *entries = s.e;
  *count = s.n;
  return SLS_OK;
}

sls_status_t sls_volume_read_stream(FILE *f, const char *name, sls_log_fn log, void *log_user, sls_volume_t ***vols,
                                    size_t *count)
{
  parser_t p;
  sls_status_t st = SLS_OK;
  sls_volume_t **list = NULL;
  size_t n = 0, cap = 0;
  if (!f || !vols || !count)
    return SLS_ERR_INVALID_ARGUMENT;
  *vols = NULL;
  *count = 0;
  memset(&p, 0, sizeof p);
  sls_reader_init(&p.r, f, name);
  p.file = p.r.name;
  p.log = log;
  p.user = log_user;
  while (next_line(&p)) {
    sls_volume_t *v = NULL;
    if (sls_grow((void **)&list, &cap, n + 1, sizeof *list)) {
      st = SLS_ERR_NO_MEMORY;
      break;
    }
    st = read_one(&p, n, &v);
    if (st != SLS_OK)
      break;
    list[n++] = v;
  }
  if (st == SLS_OK && p.r.oom)
    st = SLS_ERR_NO_MEMORY;
  if (st == SLS_OK && ferror(f)) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: read error", p.file);
    st = SLS_ERR_IO;
  }
  if (st == SLS_OK && n == 0) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s:%zu: no volume in the file", p.file, p.r.line);
    st = SLS_ERR_PARSE;
  }
  sls_reader_free(&p.r);
  if (st != SLS_OK) {
    sls_volume_list_destroy(list, n);
    return st;
  }
  *vols = list;
  *count = n;
  return SLS_OK;
}

sls_status_t sls_volume_read_file(const char *path, sls_log_fn log, void *log_user, sls_volume_t ***vols, size_t *count)
{
  FILE *f;
  sls_status_t st;
  if (!path)
    return SLS_ERR_INVALID_ARGUMENT;
  f = fopen(path, "rb");
  if (!f) {
    sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: cannot open", path);
    return SLS_ERR_IO;
  }
  st = sls_volume_read_stream(f, path, log, log_user, vols, count);
  fclose(f);
  return st;
}
