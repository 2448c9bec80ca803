/* gmsh model writer (msh.h): MSH 4.1 ASCII through the writers' buffer
 * and number formatter (sls_wbuf.h).  Nodes are written in one block per
 * entity, in the order of the model's node arrays inside each block;
 * only the nodes some element uses. */
#include <sweepls/msh.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"
#include "sls_wbuf.h"

/* An entity some node or element is on, and the nodes on it. */
typedef struct wgroup {
  int dim, tag;
  size_t first, count; /* into the grouped node order */
} wgroup_t;

typedef struct wplan {
  size_t *order; /* used nodes, grouped by entity */
  size_t nused;
  wgroup_t *groups; /* sorted by (dim, tag) */
  size_t ngroups;
  unsigned char *used;
  size_t min_tag, max_tag;
} wplan_t;

static int cmp_group(const void *a, const void *b)
{
  const wgroup_t *x = a, *y = b;
  if (x->dim != y->dim)
    return x->dim < y->dim ? -1 : 1;
  return x->tag < y->tag ? -1 : x->tag > y->tag;
}

static size_t group_of(const wplan_t *w, int dim, int tag)
{
  size_t lo = 0, hi = w->ngroups;
  wgroup_t key;
  key.dim = dim;
  key.tag = tag;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (cmp_group(&w->groups[mid], &key) < 0)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

/* Groups: every entity of the model, every (dim, tag) a used node or an
 * element block is on; then a counting sort of the used nodes by group. */
static sls_status_t plan(const sls_msh_t *m, wplan_t *w)
{
  size_t i, b, n = 0, cap = 0, *fill = NULL;
  int d;
  memset(w, 0, sizeof *w);
  w->used = calloc(m->nnodes ? m->nnodes : 1, 1);
  if (!w->used)
    return SLS_ERR_NO_MEMORY;
  for (b = 0; b < m->nblocks; b++)
    for (i = 0; i < m->blocks[b].count * m->blocks[b].nper; i++)
      w->used[m->blocks[b].nodes[i]] = 1;
  for (d = 0; d < 4; d++)
    for (i = 0; i < m->nent[d]; i++) {
      if (sls_grow((void **)&w->groups, &cap, n + 1, sizeof *w->groups))
        return SLS_ERR_NO_MEMORY;
      w->groups[n].dim = d;
      w->groups[n++].tag = m->ent[d][i].tag;
    }
  for (i = 0; i < m->nnodes; i++) /* entities the nodes name but $Entities lacks */
    if (w->used[i] && (i == 0 || m->node_dim[i] != m->node_dim[i - 1] || m->node_ent[i] != m->node_ent[i - 1])) {
      if (sls_grow((void **)&w->groups, &cap, n + 1, sizeof *w->groups))
        return SLS_ERR_NO_MEMORY;
      w->groups[n].dim = m->node_dim[i] < 0 ? 3 : m->node_dim[i];
      w->groups[n++].tag = m->node_dim[i] < 0 ? 0 : m->node_ent[i];
    }
  for (b = 0; b < m->nblocks; b++) { /* and those the element blocks name */
    if (sls_grow((void **)&w->groups, &cap, n + 1, sizeof *w->groups))
      return SLS_ERR_NO_MEMORY;
    w->groups[n].dim = m->blocks[b].dim;
    w->groups[n++].tag = m->blocks[b].tag;
  }
  qsort(w->groups, n, sizeof *w->groups, cmp_group);
  for (i = 0, b = 0; i < n; i++) /* unique */
    if (!b || cmp_group(&w->groups[b - 1], &w->groups[i]))
      w->groups[b++] = w->groups[i];
  w->ngroups = b;
  for (i = 0; i < w->ngroups; i++)
    w->groups[i].count = 0;
  for (i = 0; i < m->nnodes; i++)
    if (w->used[i]) {
      size_t g = group_of(w, m->node_dim[i] < 0 ? 3 : m->node_dim[i], m->node_dim[i] < 0 ? 0 : m->node_ent[i]);
      w->groups[g].count++;
      if (!w->nused || m->node_tag[i] < w->min_tag)
        w->min_tag = m->node_tag[i];
      if (!w->nused || m->node_tag[i] > w->max_tag)
        w->max_tag = m->node_tag[i];
      w->nused++;
    }
  w->order = malloc((w->nused ? w->nused : 1) * sizeof *w->order);
  fill = malloc((w->ngroups ? w->ngroups : 1) * sizeof *fill);
  if (!w->order || !fill) {
    free(fill);
    return SLS_ERR_NO_MEMORY;
  }
  for (i = 0, n = 0; i < w->ngroups; i++) {
    w->groups[i].first = n;
    fill[i] = n;
    n += w->groups[i].count;
  }
  for (i = 0; i < m->nnodes; i++)
    if (w->used[i]) {
      size_t g = group_of(w, m->node_dim[i] < 0 ? 3 : m->node_dim[i], m->node_dim[i] < 0 ? 0 : m->node_ent[i]);
      w->order[fill[g]++] = i;
    }
  free(fill);
  return SLS_OK;
}

static void plan_free(wplan_t *w)
{
  free(w->order);
  free(w->groups);
  free(w->used);
}

/* ---- lines ------------------------------------------------------------ */

typedef struct nodelines {
  const sls_msh_t *m;
  const size_t *order;
} nodelines_t;

static size_t line_node_tag(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const nodelines_t *c = ctx;
  size_t k = sls_fmt_u64(o, (uint64_t)c->m->node_tag[c->order[i]]);
  (void)t;
  o[k] = '\n';
  return k + 1;
}

static size_t line_node_xyz(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const nodelines_t *c = ctx;
  return sls_line_xyz(c->m->xyz + 3 * c->order[i], 0, o, t);
}

typedef struct elemlines {
  const sls_msh_block_t *b;
  const size_t *node_tag;
} elemlines_t;

static size_t line_element(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t)
{
  const elemlines_t *c = ctx;
  const size_t *nd = c->b->nodes + i * c->b->nper;
  char *s = o;
  size_t k;
  (void)t;
  s += sls_fmt_u64(s, (uint64_t)c->b->etag[i]);
  for (k = 0; k < c->b->nper; k++) {
    *s++ = ' ';
    s += sls_fmt_u64(s, (uint64_t)c->node_tag[nd[k]]);
  }
  *s++ = '\n';
  return (size_t)(s - o);
}

/* ---- sections --------------------------------------------------------- */

static void put_u64(sls_wbuf_t *w, uint64_t v, char after)
{
  char *o = sls_wb_room(w);
  size_t k = sls_fmt_u64(o, v);
  o[k] = after;
  w->n += k + 1;
}

static void put_int(sls_wbuf_t *w, int v, char after)
{
  if (v < 0) {
    char *o = sls_wb_room(w);
    *o = '-';
    w->n++;
    put_u64(w, (uint64_t)(-(long long)v), after);
  } else
    put_u64(w, (uint64_t)v, after);
}

static void put_ints(sls_wbuf_t *w, const int *a, size_t n)
{
  size_t i;
  put_u64(w, n, ' ');
  for (i = 0; i < n; i++)
    put_int(w, a[i], ' ');
}

static void write_physical_names(sls_wbuf_t *w, const sls_msh_t *m)
{
  size_t i;
  if (!m->nphys)
    return;
  sls_wb_printf(w, "$PhysicalNames\n%zu\n", m->nphys);
  for (i = 0; i < m->nphys; i++)
    sls_wb_printf(w, "%d %d \"%.256s\"\n", m->phys[i].dim, m->phys[i].tag, m->phys[i].name);
  sls_wb_puts(w, "$EndPhysicalNames\n");
}

/* Bounding box of the used nodes of group g (for an entity $Entities lacks). */
static void group_box(const sls_msh_t *m, const wplan_t *p, size_t g, double box[6])
{
  size_t i;
  int k;
  for (k = 0; k < 6; k++)
    box[k] = 0;
  for (i = 0; i < p->groups[g].count; i++) {
    const double *x = m->xyz + 3 * p->order[p->groups[g].first + i];
    for (k = 0; k < 3; k++) {
      if (!i || x[k] < box[k])
        box[k] = x[k];
      if (!i || x[k] > box[3 + k])
        box[3 + k] = x[k];
    }
  }
}

static void write_entities(sls_wbuf_t *w, const sls_msh_t *m, const wplan_t *p)
{
  size_t count[4] = {0, 0, 0, 0}, g;
  int d;
  for (g = 0; g < p->ngroups; g++)
    count[p->groups[g].dim]++;
  sls_wb_printf(w, "$Entities\n%zu %zu %zu %zu\n", count[0], count[1], count[2], count[3]);
  for (g = 0; g < p->ngroups; g++) {
    const sls_msh_entity_t *e;
    double box[6];
    d = p->groups[g].dim;
    e = sls_msh_entity(m, d, p->groups[g].tag);
    if (e)
      memcpy(box, e->box, sizeof box);
    else
      group_box(m, p, g, box);
    put_int(w, p->groups[g].tag, ' ');
    sls_wb_doubles(w, box, d ? 6 : 3, " ");
    w->buf[w->n - 1] = ' '; /* the line goes on */
    put_ints(w, e ? e->phys : NULL, e ? e->nphys : 0);
    if (d)
      put_ints(w, e ? e->bound : NULL, e ? e->nbound : 0);
    w->buf[w->n - 1] = '\n';
  }
  sls_wb_puts(w, "$EndEntities\n");
}

static void write_nodes(sls_wbuf_t *w, const sls_msh_t *m, const wplan_t *p)
{
  size_t g, nb = 0;
  for (g = 0; g < p->ngroups; g++)
    nb += p->groups[g].count > 0;
  sls_wb_printf(w, "$Nodes\n%zu %zu %zu %zu\n", nb, p->nused, p->min_tag, p->max_tag);
  for (g = 0; g < p->ngroups; g++) {
    nodelines_t c;
    if (!p->groups[g].count)
      continue;
    sls_wb_printf(w, "%d %d 0 %zu\n", p->groups[g].dim, p->groups[g].tag, p->groups[g].count);
    c.m = m;
    c.order = p->order + p->groups[g].first;
    sls_wb_lines(w, p->groups[g].count, SLS_WB_LINE_ONE, line_node_tag, &c);
    sls_wb_lines(w, p->groups[g].count, SLS_WB_LINE_XYZ, line_node_xyz, &c);
  }
  sls_wb_puts(w, "$EndNodes\n");
}

static void write_elements(sls_wbuf_t *w, const sls_msh_t *m)
{
  size_t b, total = 0, lo = 0, hi = 0, i, k, first = 1;
  for (b = 0; b < m->nblocks; b++)
    for (i = 0; i < m->blocks[b].count; i++) {
      size_t t = m->blocks[b].etag[i];
      lo = first || t < lo ? t : lo;
      hi = first || t > hi ? t : hi;
      first = 0;
      total++;
    }
  sls_wb_printf(w, "$Elements\n%zu %zu %zu %zu\n", m->nblocks, total, lo, hi);
  for (b = 0; b < m->nblocks; b++) {
    const sls_msh_block_t *bl = &m->blocks[b];
    size_t maxlen = 21 * (bl->nper + 1) + 1;
    sls_wb_printf(w, "%d %d %d %zu\n", bl->dim, bl->tag, bl->type, bl->count);
    if (maxlen <= SLS_WB_LINE) {
      elemlines_t c;
      c.b = bl;
      c.node_tag = m->node_tag;
      sls_wb_lines(w, bl->count, maxlen, line_element, &c);
      continue;
    }
    for (i = 0; i < bl->count; i++) { /* high-order elements: number by number */
      put_u64(w, bl->etag[i], ' ');
      for (k = 0; k < bl->nper; k++)
        put_u64(w, m->node_tag[bl->nodes[i * bl->nper + k]], k + 1 < bl->nper ? ' ' : '\n');
    }
  }
  sls_wb_puts(w, "$EndElements\n");
}

static void write_periodic(sls_wbuf_t *w, const sls_msh_t *m, const wplan_t *p)
{
  size_t l, k;
  if (!m->nperiodic)
    return;
  sls_wb_printf(w, "$Periodic\n%zu\n", m->nperiodic);
  for (l = 0; l < m->nperiodic; l++) {
    const sls_msh_periodic_t *pl = &m->periodic[l];
    size_t n = 0;
    for (k = 0; k < pl->npairs; k++)
      n += p->used[pl->pairs[2 * k]] && p->used[pl->pairs[2 * k + 1]];
    sls_wb_printf(w, "%d %d %d\n0\n%zu\n", pl->dim, pl->tag, pl->master, n);
    for (k = 0; k < pl->npairs; k++)
      if (p->used[pl->pairs[2 * k]] && p->used[pl->pairs[2 * k + 1]]) {
        put_u64(w, m->node_tag[pl->pairs[2 * k]], ' ');
        put_u64(w, m->node_tag[pl->pairs[2 * k + 1]], '\n');
      }
  }
  sls_wb_puts(w, "$EndPeriodic\n");
}

static sls_status_t check(const sls_msh_t *m, const char *path, sls_log_fn log, void *user)
{
  size_t b, i;
  if (!m || !path || (m->nnodes && (!m->node_tag || !m->xyz || !m->node_dim || !m->node_ent)))
    return SLS_ERR_INVALID_ARGUMENT;
  for (b = 0; b < m->nblocks; b++)
    for (i = 0; i < m->blocks[b].count * m->blocks[b].nper; i++)
      if (m->blocks[b].nodes[i] >= m->nnodes) {
        sls_io_logf(log, user, SLS_LOG_ERROR, "%s: an element of entity (%d, %d) uses node %zu of %zu; nothing written",
                    path, m->blocks[b].dim, m->blocks[b].tag, m->blocks[b].nodes[i], m->nnodes);
        return SLS_ERR_INVALID_ARGUMENT;
      }
  return SLS_OK;
}

sls_status_t sls_msh_write_file(const char *path, const sls_msh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_wbuf_t w;
  wplan_t p;
  sls_status_t st = check(m, path, log, log_user);
  if (st != SLS_OK)
    return st;
  if ((st = plan(m, &p)) != SLS_OK)
    goto done;
  if ((st = sls_writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    goto done;
  sls_wb_puts(&w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
  write_physical_names(&w, m);
  write_entities(&w, m, &p);
  write_nodes(&w, m, &p);
  write_elements(&w, m);
  write_periodic(&w, m, &p);
  st = sls_wb_finish(&w, &a, SLS_OK, log, log_user);
done:
  plan_free(&p);
  return st;
}
