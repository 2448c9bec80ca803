/* The conforming mesh of swept models (model.h): the model's nodes and
 * elements with their tags, the inner layers' new nodes, one hex block per
 * swept volume; merging meshes; the hexes as an sls_hexmesh_t. */
#include "model_internal.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define NONE ((size_t)-1)

static sls_status_t copy_model(const sls_msh_t *src, sls_msh_t *dst, const sls_model_t *M, const sls_sweep_result_t *r,
                               const size_t *index)
{
  size_t i, b, v;
  int d;
  sls_status_t st;
  if ((st = sls_msh_add_nodes(dst, src->nnodes, src->node_tag, src->xyz, 0, 0, NULL)) != SLS_OK)
    return st;
  memcpy(dst->node_dim, src->node_dim, src->nnodes * sizeof(int));
  memcpy(dst->node_ent, src->node_ent, src->nnodes * sizeof(int));
  for (d = 0; d < 4; d++)
    for (i = 0; i < src->nent[d]; i++)
      if ((st = sls_msh_add_entity(dst, d, &src->ent[d][i])) != SLS_OK)
        return st;
  for (i = 0; i < src->nphys; i++)
    if ((st = sls_msh_add_physical(dst, src->phys[i].dim, src->phys[i].tag, src->phys[i].name)) != SLS_OK)
      return st;
  for (b = 0; b < src->nblocks; b++) {
    const sls_msh_block_t *bl = &src->blocks[b];
    int swept = 0;
    for (v = 0; M && bl->dim == 3 && v < M->nvolumes; v++)
      swept |= M->vols[v].tag == bl->tag && index[v] != NONE && r->status[index[v]] == SLS_OK;
    if (swept) /* a swept volume's own 3-D elements make way for its hexes */
      continue;
    if ((st = sls_msh_add_block(dst, bl->dim, bl->tag, bl->type, bl->nper, bl->count, bl->etag, bl->nodes)) != SLS_OK)
      return st;
    dst->blocks[dst->nblocks - 1].layer_quads = bl->layer_quads;
  }
  if (src->nperiodic) {
    dst->periodic = calloc(src->nperiodic, sizeof *dst->periodic);
    if (!dst->periodic)
      return SLS_ERR_NO_MEMORY;
    for (i = 0; i < src->nperiodic; i++) {
      sls_msh_periodic_t *p = &dst->periodic[i];
      *p = src->periodic[i];
      p->pairs = malloc((p->npairs ? 2 * p->npairs : 1) * sizeof *p->pairs);
      if (!p->pairs)
        return SLS_ERR_NO_MEMORY;
      memcpy(p->pairs, src->periodic[i].pairs, 2 * p->npairs * sizeof *p->pairs);
      dst->nperiodic = i + 1;
    }
  }
  return SLS_OK;
}

/* Volume V of the model, swept as volume w of r: its inner layers' nodes
 * and its hexes into out. */
static sls_status_t add_volume(sls_msh_t *out, const sls_model_volume_t *V, const sls_sweep_result_t *r, size_t w,
                               size_t *next_node, size_t *next_elem)
{
  const sls_volume_t *vol = V->vol;
  size_t N = vol->nnodes, L = vol->nlayers, B = vol->nboundary, Q = vol->ninner, k, i, first = out->nnodes;
  size_t n0 = r->node_off[w], h0 = r->hex_off[w], nh = r->hex_off[w + 1] - h0;
  size_t *pos = malloc(N * sizeof *pos), *tags = malloc(((L - 1) * Q + 1) * sizeof *tags);
  size_t *hex = malloc((8 * nh + 1) * sizeof *hex), *etag = malloc((nh + 1) * sizeof *etag);
  double *xyz = malloc((3 * (L - 1) * Q + 1) * sizeof *xyz);
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!pos || !tags || !hex || !etag || !xyz)
    goto done;
  for (i = 0; i < Q; i++)
    pos[vol->inner[i]] = i;
  for (k = 1; k < L; k++)
    for (i = 0; i < Q; i++) {
      tags[(k - 1) * Q + i] = (*next_node)++;
      memcpy(xyz + 3 * ((k - 1) * Q + i), r->nodes + 3 * (n0 + k * N + vol->inner[i]), 3 * sizeof(double));
    }
  if ((st = sls_msh_add_nodes(out, (L - 1) * Q, tags, xyz, 3, V->tag, NULL)) != SLS_OK)
    goto done;
  for (i = 0; i < 8 * nh; i++) {
    size_t loc = r->hexes[8 * h0 + i] - n0, kk = loc / N, j = loc % N, b = vol->boundary_index[j];
    if (kk == 0)
      hex[i] = V->cap_node[j];
    else if (kk == L)
      hex[i] = V->target_node[j];
    else if (b != SLS_NOT_BOUNDARY)
      hex[i] = V->column_node[(kk - 1) * B + b];
    else
      hex[i] = first + (kk - 1) * Q + pos[j];
  }
  for (i = 0; i < nh; i++)
    etag[i] = (*next_elem)++;
  if ((st = sls_msh_add_block(out, 3, V->tag, SLS_MSH_HEX, 8, nh, etag, hex)) == SLS_OK)
    out->blocks[out->nblocks - 1].layer_quads = vol->nquads;
done:
  free(pos);
  free(tags);
  free(hex);
  free(etag);
  free(xyz);
  return st;
}

sls_status_t sls_model_output(const sls_model_t *M, const sls_sweep_result_t *r, const size_t *index, sls_msh_t **out)
{
  sls_msh_t *o = NULL;
  size_t v, next_node, next_elem;
  sls_status_t st;
  if (!M || !out || (M->nvolumes && (!r || !index)))
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if ((st = sls_msh_new(M->msh->name, &o)) != SLS_OK)
    return st;
  if ((st = copy_model(M->msh, o, M, r, index)) != SLS_OK)
    goto fail;
  next_node = sls_msh_max_node_tag(M->msh) + 1;
  next_elem = sls_msh_max_element_tag(M->msh) + 1;
  for (v = 0; v < M->nvolumes; v++) {
    size_t w = index[v];
    if (w == NONE || w >= r->nvolumes || r->status[w] != SLS_OK || M->vols[v].status != SLS_OK)
      continue;
    if ((st = add_volume(o, &M->vols[v], r, w, &next_node, &next_elem)) != SLS_OK)
      goto fail;
  }
  *out = o;
  return SLS_OK;
fail:
  sls_msh_destroy(o);
  return st;
}

/* ---- merging ---------------------------------------------------------------- */

static int max_entity_tag(const sls_msh_t *m, int d)
{
  size_t i;
  int mx = 0;
  for (i = 0; i < m->nent[d]; i++)
    mx = m->ent[d][i].tag > mx ? m->ent[d][i].tag : mx;
  for (i = 0; i < m->nblocks; i++)
    if (m->blocks[i].dim == d && m->blocks[i].tag > mx)
      mx = m->blocks[i].tag;
  return mx;
}

static int max_phys_tag(const sls_msh_t *m, int d)
{
  size_t i, k;
  int mx = 0;
  for (i = 0; i < m->nphys; i++)
    if (m->phys[i].dim == d && m->phys[i].tag > mx)
      mx = m->phys[i].tag;
  for (i = 0; i < m->nent[d]; i++)
    for (k = 0; k < m->ent[d][i].nphys; k++)
      mx = m->ent[d][i].phys[k] > mx ? m->ent[d][i].phys[k] : mx;
  return mx;
}

static int shift_signed(int t, int by) { return t < 0 ? t - by : t + by; }

sls_status_t sls_msh_append(sls_msh_t *dst, const sls_msh_t *src, int *shifted)
{
  size_t ns, es, base = dst->nnodes, i, k, b0 = dst->nblocks;
  int eshift[4], pshift[4], d, any = dst->nnodes || dst->nblocks || dst->nent[3];
  sls_status_t st;
  ns = any ? sls_msh_max_node_tag(dst) : 0;
  es = any ? sls_msh_max_element_tag(dst) : 0;
  for (d = 0; d < 4; d++) {
    eshift[d] = any ? max_entity_tag(dst, d) : 0;
    pshift[d] = any ? max_phys_tag(dst, d) : 0;
  }
  if (shifted)
    *shifted = any;
  if ((st = sls_msh_add_nodes(dst, src->nnodes, src->node_tag, src->xyz, 0, 0, NULL)) != SLS_OK)
    return st;
  for (i = 0; i < src->nnodes; i++) {
    int dim = src->node_dim[i];
    dst->node_tag[base + i] += ns;
    dst->node_dim[base + i] = dim;
    dst->node_ent[base + i] = dim < 0 ? src->node_ent[i] : src->node_ent[i] + eshift[dim];
  }
  for (d = 0; d < 4; d++)
    for (i = 0; i < src->nent[d]; i++) {
      sls_msh_entity_t *e;
      if ((st = sls_msh_add_entity(dst, d, &src->ent[d][i])) != SLS_OK)
        return st;
      e = &dst->ent[d][dst->nent[d] - 1];
      e->tag += eshift[d];
      for (k = 0; k < e->nphys; k++)
        e->phys[k] += pshift[d];
      for (k = 0; d > 0 && k < e->nbound; k++)
        e->bound[k] = shift_signed(e->bound[k], eshift[d - 1]);
    }
  for (i = 0; i < src->nphys; i++)
    if ((st = sls_msh_add_physical(dst, src->phys[i].dim, src->phys[i].tag + pshift[src->phys[i].dim],
                                   src->phys[i].name)) != SLS_OK)
      return st;
  for (i = 0; i < src->nblocks; i++) {
    const sls_msh_block_t *bl = &src->blocks[i];
    sls_msh_block_t *nb;
    if ((st = sls_msh_add_block(dst, bl->dim, bl->tag + eshift[bl->dim], bl->type, bl->nper, bl->count, bl->etag,
                                bl->nodes)) != SLS_OK)
      return st;
    nb = &dst->blocks[b0 + i];
    nb->layer_quads = bl->layer_quads;
    for (k = 0; k < nb->count; k++)
      nb->etag[k] += es;
    for (k = 0; k < nb->count * nb->nper; k++)
      nb->nodes[k] += base;
  }
  if (src->nperiodic) {
    sls_msh_periodic_t *np = realloc(dst->periodic, (dst->nperiodic + src->nperiodic) * sizeof *np);
    if (!np)
      return SLS_ERR_NO_MEMORY;
    dst->periodic = np;
    for (i = 0; i < src->nperiodic; i++) {
      sls_msh_periodic_t *p = &dst->periodic[dst->nperiodic];
      *p = src->periodic[i];
      p->tag += eshift[p->dim];
      p->master += eshift[p->dim];
      p->pairs = malloc((p->npairs ? 2 * p->npairs : 1) * sizeof *p->pairs);
      if (!p->pairs)
        return SLS_ERR_NO_MEMORY;
      for (k = 0; k < 2 * p->npairs; k++)
        p->pairs[k] = src->periodic[i].pairs[k] + base;
      dst->nperiodic++;
    }
  }
  return SLS_OK;
}

sls_status_t sls_msh_add_swept_volume(sls_msh_t *dst, const sls_volume_t *vol, const sls_sweep_result_t *r, size_t v)
{
  size_t n0, nn, h0, nh, i, next_node, next_elem, first;
  size_t *tags = NULL, *hex = NULL, *etag = NULL;
  sls_msh_entity_t e;
  int phys, k;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!dst || !vol || !r || v >= r->nvolumes)
    return SLS_ERR_INVALID_ARGUMENT;
  n0 = r->node_off[v];
  nn = r->node_off[v + 1] - n0;
  h0 = r->hex_off[v];
  nh = r->hex_off[v + 1] - h0;
  next_node = sls_msh_max_node_tag(dst) + 1;
  next_elem = sls_msh_max_element_tag(dst) + 1;
  memset(&e, 0, sizeof e);
  e.tag = max_entity_tag(dst, 3) + 1;
  phys = max_phys_tag(dst, 3) + 1;
  e.nphys = 1;
  e.phys = &phys;
  for (i = 0; i < nn; i++)
    for (k = 0; k < 3; k++) {
      double x = r->nodes[3 * (n0 + i) + k];
      if (!i || x < e.box[k])
        e.box[k] = x;
      if (!i || x > e.box[3 + k])
        e.box[3 + k] = x;
    }
  tags = malloc((nn + 1) * sizeof *tags);
  hex = malloc((8 * nh + 1) * sizeof *hex);
  etag = malloc((nh + 1) * sizeof *etag);
  if (!tags || !hex || !etag)
    goto done;
  if ((st = sls_msh_add_entity(dst, 3, &e)) != SLS_OK || (st = sls_msh_add_physical(dst, 3, phys, vol->name)) != SLS_OK)
    goto done;
  for (i = 0; i < nn; i++)
    tags[i] = next_node + i;
  if ((st = sls_msh_add_nodes(dst, nn, tags, r->nodes + 3 * n0, 3, e.tag, &first)) != SLS_OK)
    goto done;
  for (i = 0; i < 8 * nh; i++)
    hex[i] = r->hexes[8 * h0 + i] - n0 + first;
  for (i = 0; i < nh; i++)
    etag[i] = next_elem + i;
  if ((st = sls_msh_add_block(dst, 3, e.tag, SLS_MSH_HEX, 8, nh, etag, hex)) == SLS_OK)
    dst->blocks[dst->nblocks - 1].layer_quads = vol->nquads;
done:
  free(tags);
  free(hex);
  free(etag);
  return st;
}

/* ---- the hexes for the quality and the VTK writers ------------------------- */

sls_status_t sls_msh_hexmesh(const sls_msh_t *m, sls_hexmesh_t **out)
{
  sls_hexmesh_t *h = NULL;
  size_t *idx = NULL, i, b, nn = 0, nh = 0, k;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!m || !out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  idx = malloc((m->nnodes ? m->nnodes : 1) * sizeof *idx);
  if (!idx)
    return st;
  for (i = 0; i < m->nnodes; i++)
    idx[i] = NONE;
  for (b = 0; b < m->nblocks; b++) {
    const sls_msh_block_t *bl = &m->blocks[b];
    for (i = 0; i < bl->count * bl->nper; i++)
      idx[bl->nodes[i]] = 0;
    if (bl->type == SLS_MSH_HEX)
      nh += bl->count;
  }
  for (i = 0; i < m->nnodes; i++)
    if (idx[i] != NONE)
      idx[i] = nn++;
  if ((st = sls_hexmesh_new(nn, nh, 1, &h)) != SLS_OK)
    goto done;
  h->cell_volume = malloc((nh ? nh : 1) * sizeof *h->cell_volume);
  h->cell_layer = malloc((nh ? nh : 1) * sizeof *h->cell_layer);
  if (!h->cell_volume || !h->cell_layer) {
    st = SLS_ERR_NO_MEMORY;
    goto done;
  }
  for (i = 0; i < m->nnodes; i++)
    if (idx[i] != NONE)
      memcpy(h->nodes + 3 * idx[i], m->xyz + 3 * i, 3 * sizeof(double));
  for (b = 0, nh = 0; b < m->nblocks; b++) {
    const sls_msh_block_t *bl = &m->blocks[b];
    if (bl->type != SLS_MSH_HEX)
      continue;
    for (i = 0; i < bl->count; i++, nh++) {
      for (k = 0; k < 8; k++)
        h->hex[8 * nh + k] = idx[bl->nodes[8 * i + k]];
      h->cell_volume[nh] = bl->tag;
      h->cell_layer[nh] = bl->layer_quads ? (int)(i / bl->layer_quads) : -1;
    }
  }
  *out = h;
  h = NULL;
  st = SLS_OK;
done:
  sls_hexmesh_destroy(h);
  free(idx);
  return st;
}
