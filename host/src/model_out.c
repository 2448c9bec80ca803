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
 * and its hexes into out.  Hex h of layer k has its first four nodes on
 * layer k and the others on layer k + 1 (sls_sweep's numbering). */
static sls_status_t add_volume(sls_msh_t *out, const sls_model_volume_t *V, const sls_sweep_result_t *r, size_t w,
                               size_t *next_node, size_t *next_elem)
{
  const sls_volume_t *vol = V->vol;
  size_t N = vol->nnodes, L = vol->nlayers, B = vol->nboundary, Q = vol->ninner, F = vol->nquads, k, i, first;
  size_t n0 = r->node_off[w], h0 = r->hex_off[w], nh = r->hex_off[w + 1] - h0, *pos = NULL, *hex = NULL, *etag = NULL;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  pos = malloc(N * sizeof *pos);
  hex = malloc((8 * nh + 1) * sizeof *hex);
  etag = malloc((nh + 1) * sizeof *etag);
  if (!pos || !hex || !etag || (st = sls_msh_grow_nodes(out, (L - 1) * Q, &first)) != SLS_OK)
    goto fail;
  for (i = 0; i < Q; i++)
    pos[vol->inner[i]] = i;
  for (k = 1; k < L; k++)
    for (i = 0; i < Q; i++) {
      size_t o = first + (k - 1) * Q + i;
      out->node_tag[o] = (*next_node)++;
      memcpy(out->xyz + 3 * o, r->nodes + 3 * (n0 + k * N + vol->inner[i]), 3 * sizeof(double));
      out->node_dim[o] = 3;
      out->node_ent[o] = V->tag;
    }
  for (i = 0; i < nh; i++) {
    size_t layer = i / F, c;
    for (c = 0; c < 8; c++) {
      size_t kk = layer + c / 4, j = r->hexes[8 * (h0 + i) + c] - n0 - kk * N, b = vol->boundary_index[j];
      if (kk == 0)
        hex[8 * i + c] = V->cap_node[j];
      else if (kk == L)
        hex[8 * i + c] = V->target_node[j];
      else if (b != SLS_NOT_BOUNDARY)
        hex[8 * i + c] = V->column_node[(kk - 1) * B + b];
      else
        hex[8 * i + c] = first + (kk - 1) * Q + pos[j];
    }
    etag[i] = (*next_elem)++;
  }
  free(pos);
  if ((st = sls_msh_take_block(out, 3, V->tag, SLS_MSH_HEX, 8, nh, etag, hex)) == SLS_OK)
    out->blocks[out->nblocks - 1].layer_quads = F;
  return st;
fail:
  free(pos);
  free(hex);
  free(etag);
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

/* One volume of r as a new volume entity of dst (see sls_msh_add_swept_volumes). */
static sls_status_t add_plain_volume(sls_msh_t *dst, const sls_volume_t *vol, const sls_sweep_result_t *r, size_t v,
                                     int etag_, int phys, size_t *next_node, size_t *next_elem)
{
  size_t n0 = r->node_off[v], nn = r->node_off[v + 1] - n0, h0 = r->hex_off[v], nh = r->hex_off[v + 1] - h0, i, first;
  size_t *hex = NULL, *etag = NULL;
  sls_msh_entity_t e;
  int k;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  memset(&e, 0, sizeof e);
  e.tag = etag_;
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
  hex = malloc((8 * nh + 1) * sizeof *hex);
  etag = malloc((nh + 1) * sizeof *etag);
  if (!hex || !etag || (st = sls_msh_add_entity(dst, 3, &e)) != SLS_OK ||
      (st = sls_msh_add_physical(dst, 3, phys, vol->name)) != SLS_OK ||
      (st = sls_msh_grow_nodes(dst, nn, &first)) != SLS_OK)
    goto fail;
  memcpy(dst->xyz + 3 * first, r->nodes + 3 * n0, 3 * nn * sizeof(double));
  for (i = 0; i < nn; i++) {
    dst->node_tag[first + i] = (*next_node)++;
    dst->node_dim[first + i] = 3;
    dst->node_ent[first + i] = e.tag;
  }
  for (i = 0; i < 8 * nh; i++)
    hex[i] = r->hexes[8 * h0 + i] - n0 + first;
  for (i = 0; i < nh; i++)
    etag[i] = (*next_elem)++;
  if ((st = sls_msh_take_block(dst, 3, e.tag, SLS_MSH_HEX, 8, nh, etag, hex)) == SLS_OK)
    dst->blocks[dst->nblocks - 1].layer_quads = vol->nquads;
  return st;
fail:
  free(hex);
  free(etag);
  return st;
}

sls_status_t sls_msh_add_swept_volumes(sls_msh_t *dst, sls_volume_t *const *vols, const sls_sweep_result_t *r,
                                       const size_t *which, size_t n)
{
  size_t next_node, next_elem, i;
  int ent, phys;
  sls_status_t st = SLS_OK;
  if (!dst || (n && (!vols || !r || !which)))
    return SLS_ERR_INVALID_ARGUMENT;
  next_node = sls_msh_max_node_tag(dst) + 1;
  next_elem = sls_msh_max_element_tag(dst) + 1;
  ent = max_entity_tag(dst, 3);
  phys = max_phys_tag(dst, 3);
  for (i = 0; i < n && st == SLS_OK; i++) {
    if (which[i] >= r->nvolumes || !vols[which[i]])
      return SLS_ERR_INVALID_ARGUMENT;
    if (r->status[which[i]] == SLS_OK)
      st = add_plain_volume(dst, vols[which[i]], r, which[i], ++ent, ++phys, &next_node, &next_elem);
  }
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
