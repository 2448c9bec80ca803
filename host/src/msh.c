/* gmsh models in memory (msh.h): construction, lookups, editing. */
#include <sweepls/msh.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

static char *dupstr(const char *s)
{
  size_t n = strlen(s);
  char *d = malloc(n + 1);
  if (d)
    memcpy(d, s, n + 1);
  return d;
}

sls_status_t sls_msh_new(const char *name, sls_msh_t **out)
{
  sls_msh_t *m;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  m = calloc(1, sizeof *m);
  if (!m)
    return SLS_ERR_NO_MEMORY;
  m->name = dupstr(name ? name : "model");
  if (!m->name) {
    free(m);
    return SLS_ERR_NO_MEMORY;
  }
  m->version = 4.1;
  m->has_entities = 1;
  *out = m;
  return SLS_OK;
}

void sls_msh_destroy(sls_msh_t *m)
{
  size_t i;
  int d;
  if (!m)
    return;
  free(m->name);
  free(m->node_tag);
  free(m->xyz);
  free(m->node_dim);
  free(m->node_ent);
  for (d = 0; d < 4; d++) {
    for (i = 0; i < m->nent[d]; i++) {
      free(m->ent[d][i].phys);
      free(m->ent[d][i].bound);
    }
    free(m->ent[d]);
  }
  for (i = 0; i < m->nphys; i++)
    free(m->phys[i].name);
  free(m->phys);
  for (i = 0; i < m->nblocks; i++) {
    free(m->blocks[i].etag);
    free(m->blocks[i].nodes);
  }
  free(m->blocks);
  for (i = 0; i < m->nperiodic; i++)
    free(m->periodic[i].pairs);
  free(m->periodic);
  free(m);
}

const sls_msh_entity_t *sls_msh_entity(const sls_msh_t *m, int dim, int tag)
{
  size_t i;
  if (!m || dim < 0 || dim > 3)
    return NULL;
  for (i = 0; i < m->nent[dim]; i++)
    if (m->ent[dim][i].tag == tag)
      return &m->ent[dim][i];
  return NULL;
}

const char *sls_msh_physical_name(const sls_msh_t *m, int dim, int tag)
{
  size_t i;
  if (!m)
    return NULL;
  for (i = 0; i < m->nphys; i++)
    if (m->phys[i].dim == dim && m->phys[i].tag == tag)
      return m->phys[i].name;
  return NULL;
}

size_t sls_msh_max_node_tag(const sls_msh_t *m)
{
  size_t i, mx = 0;
  for (i = 0; m && i < m->nnodes; i++)
    if (m->node_tag[i] > mx)
      mx = m->node_tag[i];
  return mx;
}

size_t sls_msh_max_element_tag(const sls_msh_t *m)
{
  size_t b, i, mx = 0;
  for (b = 0; m && b < m->nblocks; b++)
    for (i = 0; i < m->blocks[b].count; i++)
      if (m->blocks[b].etag[i] > mx)
        mx = m->blocks[b].etag[i];
  return mx;
}

/* *arr resized to need elements of elem bytes.  The editing calls come a
 * few times per volume, so the arrays are kept at their exact length. */
static int resize(void **arr, size_t need, size_t elem)
{
  void *p;
  if (need > SIZE_MAX / elem)
    return -1;
  p = realloc(*arr, (need ? need : 1) * elem);
  if (!p)
    return -1;
  *arr = p;
  return 0;
}

sls_status_t sls_msh_grow_nodes(sls_msh_t *m, size_t n, size_t *first)
{
  size_t nn;
  if (!m || !first)
    return SLS_ERR_INVALID_ARGUMENT;
  nn = m->nnodes + n;
  if (resize((void **)&m->node_tag, nn, sizeof *m->node_tag) || resize((void **)&m->xyz, nn, 3 * sizeof(double)) ||
      resize((void **)&m->node_dim, nn, sizeof(int)) || resize((void **)&m->node_ent, nn, sizeof(int)))
    return SLS_ERR_NO_MEMORY;
  *first = m->nnodes;
  m->nnodes = nn;
  return SLS_OK;
}

sls_status_t sls_msh_add_nodes(sls_msh_t *m, size_t n, const size_t *tags, const double *xyz, int dim, int ent,
                               size_t *first)
{
  size_t i, f;
  sls_status_t st;
  if (!m || (n && (!tags || !xyz)))
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = sls_msh_grow_nodes(m, n, &f)) != SLS_OK)
    return st;
  memcpy(m->node_tag + f, tags, n * sizeof *tags);
  memcpy(m->xyz + 3 * f, xyz, 3 * n * sizeof(double));
  for (i = f; i < f + n; i++) {
    m->node_dim[i] = dim;
    m->node_ent[i] = ent;
  }
  if (first)
    *first = f;
  return SLS_OK;
}

sls_status_t sls_msh_take_block(sls_msh_t *m, int dim, int tag, int type, size_t nper, size_t count, size_t *etag,
                                size_t *nodes)
{
  sls_msh_block_t *b;
  if (!m || !nper || !etag || !nodes) {
    free(etag);
    free(nodes);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  if (resize((void **)&m->blocks, m->nblocks + 1, sizeof *m->blocks)) {
    free(etag);
    free(nodes);
    return SLS_ERR_NO_MEMORY;
  }
  b = &m->blocks[m->nblocks++];
  memset(b, 0, sizeof *b);
  b->dim = dim;
  b->tag = tag;
  b->type = type;
  b->nper = nper;
  b->count = count;
  b->etag = etag;
  b->nodes = nodes;
  return SLS_OK;
}

sls_status_t sls_msh_add_block(sls_msh_t *m, int dim, int tag, int type, size_t nper, size_t count, const size_t *etag,
                               const size_t *nodes)
{
  sls_msh_block_t *b;
  if (!m || !nper || (count && (!etag || !nodes)) || count > SIZE_MAX / 8 / nper)
    return SLS_ERR_INVALID_ARGUMENT;
  if (resize((void **)&m->blocks, m->nblocks + 1, sizeof *m->blocks))
    return SLS_ERR_NO_MEMORY;
  b = &m->blocks[m->nblocks];
  memset(b, 0, sizeof *b);
  b->dim = dim;
  b->tag = tag;
  b->type = type;
  b->nper = nper;
  b->count = count;
  b->etag = malloc((count ? count : 1) * sizeof *b->etag);
  b->nodes = malloc((count ? count * nper : 1) * sizeof *b->nodes);
  if (!b->etag || !b->nodes) {
    free(b->etag);
    free(b->nodes);
    return SLS_ERR_NO_MEMORY;
  }
  if (count) {
    memcpy(b->etag, etag, count * sizeof *etag);
    memcpy(b->nodes, nodes, count * nper * sizeof *nodes);
  }
  m->nblocks++;
  return SLS_OK;
}

void sls_msh_remove_block(sls_msh_t *m, size_t b)
{
  if (!m || b >= m->nblocks)
    return;
  free(m->blocks[b].etag);
  free(m->blocks[b].nodes);
  memmove(m->blocks + b, m->blocks + b + 1, (m->nblocks - b - 1) * sizeof *m->blocks);
  m->nblocks--;
}

static int *dup_ints(const int *a, size_t n)
{
  int *d = malloc((n ? n : 1) * sizeof *d);
  if (d && n)
    memcpy(d, a, n * sizeof *d);
  return d;
}

sls_status_t sls_msh_add_entity(sls_msh_t *m, int dim, const sls_msh_entity_t *e)
{
  sls_msh_entity_t *d;
  if (!m || !e || dim < 0 || dim > 3)
    return SLS_ERR_INVALID_ARGUMENT;
  if (resize((void **)&m->ent[dim], m->nent[dim] + 1, sizeof *m->ent[dim]))
    return SLS_ERR_NO_MEMORY;
  d = &m->ent[dim][m->nent[dim]];
  *d = *e;
  d->phys = dup_ints(e->phys, e->nphys);
  d->bound = dup_ints(e->bound, e->nbound);
  if (!d->phys || !d->bound) {
    free(d->phys);
    free(d->bound);
    return SLS_ERR_NO_MEMORY;
  }
  m->nent[dim]++;
  return SLS_OK;
}

sls_status_t sls_msh_add_physical(sls_msh_t *m, int dim, int tag, const char *name)
{
  sls_msh_physical_t *p;
  if (!m)
    return SLS_ERR_INVALID_ARGUMENT;
  if (resize((void **)&m->phys, m->nphys + 1, sizeof *m->phys))
    return SLS_ERR_NO_MEMORY;
  p = &m->phys[m->nphys];
  p->dim = dim;
  p->tag = tag;
  p->name = dupstr(name ? name : "");
  if (!p->name)
    return SLS_ERR_NO_MEMORY;
  m->nphys++;
  return SLS_OK;
}

size_t sls_msh_type_nodes(int type)
{
  /* gmsh's element types 1..31 (Gmsh reference manual, MSH file format) */
  static const unsigned char n[32] = {0, 2,  3,  4,  4, 8,  6,  5,  3,  6,  9, 10, 27, 18, 14, 1,
                                      8, 20, 15, 13, 9, 10, 12, 15, 15, 21, 4, 5,  6,  20, 35, 56};
  if (type >= 1 && type <= 31)
    return n[type];
  if (type == 92)
    return 64;
  if (type == 93)
    return 125;
  return 0;
}
