/* Preparing one volume of a gmsh model (model.h): its source cap, the
 * layers walked from the linking sides, its target cap matched through
 * the quads (or the $Periodic pairs), and the sls_volume_t the sweep
 * takes.  Messages name surfaces by entity tag and nodes by node tag. */
#include "model_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

#define NONE ((size_t)-1)

size_t *sls_mprep_scratch(sls_mprep_t *P)
{
  size_t n = P->m->nnodes, i;
  if (n > P->scratch_n) {
    size_t *s = realloc(P->scratch, n * sizeof *s);
    if (!s)
      return NULL;
    for (i = P->scratch_n; i < n; i++)
      s[i] = NONE;
    P->scratch = s;
    P->scratch_n = n;
  }
  return P->scratch;
}

void sls_mwork_free(sls_mwork_t *w)
{
  if (!w)
    return;
  free(w->node);
  free(w->quads);
  free(w->bpos);
  free(w->col);
  free(w->tmap);
  sls_volume_destroy(w->vol);
  memset(w, 0, sizeof *w);
}

int sls_msurf_elements(const sls_msh_t *m, int s, size_t *nquads, size_t *nother)
{
  size_t b;
  int any = 0;
  *nquads = *nother = 0;
  for (b = 0; b < m->nblocks; b++)
    if (m->blocks[b].dim == 2 && m->blocks[b].tag == s) {
      any = 1;
      if (m->blocks[b].type == SLS_MSH_QUAD)
        *nquads += m->blocks[b].count;
      else
        *nother += m->blocks[b].count;
    }
  return any;
}

/* The quads (model node indices) of a list of surfaces, with each quad's surface. */
static sls_status_t gather_quads(const sls_msh_t *m, const int *surf, size_t ns, size_t **quads, int **qsurf,
                                 size_t *nq)
{
  size_t b, i, k, n = 0, s;
  for (s = 0; s < ns; s++)
    for (b = 0; b < m->nblocks; b++)
      if (m->blocks[b].dim == 2 && m->blocks[b].tag == surf[s] && m->blocks[b].type == SLS_MSH_QUAD)
        n += m->blocks[b].count;
  *quads = malloc((n ? 4 * n : 1) * sizeof **quads);
  *qsurf = malloc((n ? n : 1) * sizeof **qsurf);
  if (!*quads || !*qsurf)
    return SLS_ERR_NO_MEMORY;
  n = 0;
  for (s = 0; s < ns; s++)
    for (b = 0; b < m->nblocks; b++) {
      const sls_msh_block_t *bl = &m->blocks[b];
      if (bl->dim != 2 || bl->tag != surf[s] || bl->type != SLS_MSH_QUAD)
        continue;
      for (i = 0; i < bl->count; i++, n++) {
        for (k = 0; k < 4; k++)
          (*quads)[4 * n + k] = bl->nodes[4 * i + k];
        (*qsurf)[n] = surf[s];
      }
    }
  *nq = n;
  return SLS_OK;
}

/* ---- half-edges --------------------------------------------------------- */

typedef struct hedge {
  size_t lo, hi, q;
  int k;   /* the quad's edge k runs from corner k to corner k+1 */
  int fwd; /* 1 when that is lo -> hi */
} hedge_t;

static int cmp_hedge(const void *pa, const void *pb)
{
  const hedge_t *a = pa, *b = pb;
  if (a->lo != b->lo)
    return a->lo < b->lo ? -1 : 1;
  if (a->hi != b->hi)
    return a->hi < b->hi ? -1 : 1;
  if (a->q != b->q)
    return a->q < b->q ? -1 : 1;
  return a->k - b->k;
}

static hedge_t *make_hedges(const size_t *quads, size_t nq)
{
  hedge_t *h = malloc((nq ? 4 * nq : 1) * sizeof *h);
  size_t q;
  int k;
  if (!h)
    return NULL;
  for (q = 0; q < nq; q++)
    for (k = 0; k < 4; k++) {
      size_t a = quads[4 * q + k], b = quads[4 * q + (k + 1) % 4];
      hedge_t *e = h + 4 * q + k;
      e->lo = a < b ? a : b;
      e->hi = a < b ? b : a;
      e->q = q;
      e->k = k;
      e->fwd = a < b;
    }
  qsort(h, 4 * nq, sizeof *h, cmp_hedge);
  return h;
}

/* First half-edge of edge (a, b) in the sorted array, or n. */
static size_t find_edge(const hedge_t *h, size_t n, size_t a, size_t b)
{
  size_t lo = 0, hi = n, x = a < b ? a : b, y = a < b ? b : a;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (h[mid].lo < x || (h[mid].lo == x && h[mid].hi < y))
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < n && h[lo].lo == x && h[lo].hi == y ? lo : n;
}

static size_t edge_count(const hedge_t *h, size_t n, size_t i)
{
  size_t j = i;
  while (j < n && h[j].lo == h[i].lo && h[j].hi == h[i].hi)
    j++;
  return j - i;
}

static int cmp_size(const void *a, const void *b)
{
  size_t x = *(const size_t *)a, y = *(const size_t *)b;
  return x < y ? -1 : x > y;
}

static size_t find_size(const size_t *a, size_t n, size_t v)
{
  const size_t *p = bsearch(&v, a, n, sizeof *a, cmp_size);
  return p ? (size_t)(p - a) : NONE;
}

/* ---- the source cap ------------------------------------------------------ */

/* Flip quads so that every inner edge is run both ways; fails on a
 * non-manifold edge, a cap that cannot be oriented or one in pieces. */
static sls_status_t orient_cap(sls_mprep_t *P, size_t v, size_t *quads, size_t F)
{
  sls_model_volume_t *V = &P->M->vols[v];
  const size_t *tag = P->m->node_tag, *nd = P->work[v].node;
  hedge_t *h = make_hedges(quads, F);
  size_t *pos = malloc((F ? 4 * F : 1) * sizeof *pos), *queue = malloc((F ? F : 1) * sizeof *queue);
  signed char *flip = malloc(F ? F : 1);
  size_t i, qh = 0, qt = 0, pieces = 0;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!h || !pos || !queue || !flip)
    goto done;
  for (i = 0; i < 4 * F; i++)
    pos[4 * h[i].q + h[i].k] = i;
  for (i = 0; i < 4 * F;) {
    size_t c = edge_count(h, 4 * F, i);
    if (c > 2) {
      st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                         "the source cap is not manifold: its edge between node tags %zu and %zu is used by %zu quads",
                         tag[nd[h[i].lo]], tag[nd[h[i].hi]], c);
      goto done;
    }
    i += c;
  }
  memset(flip, -1, F);
  for (i = 0; i < F; i++) {
    if (flip[i] >= 0)
      continue;
    pieces++;
    flip[i] = 0;
    queue[qt++] = i;
    while (qh < qt) {
      size_t q = queue[qh++];
      int k;
      for (k = 0; k < 4; k++) {
        size_t e = pos[4 * q + k], g = e, o;
        while (g > 0 && h[g - 1].lo == h[e].lo && h[g - 1].hi == h[e].hi)
          g--;
        if (edge_count(h, 4 * F, g) != 2)
          continue;
        o = h[g].q == q && h[g].k == k ? g + 1 : g;
        {
          int want = h[e].fwd ^ flip[q] ^ h[o].fwd ^ 1;
          size_t q2 = h[o].q;
          if (flip[q2] < 0) {
            flip[q2] = (signed char)want;
            queue[qt++] = q2;
          } else if (flip[q2] != want) {
            st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                               "the source cap cannot be oriented (a Moebius strip?): see its edge between node tags "
                               "%zu and %zu",
                               tag[nd[h[e].lo]], tag[nd[h[e].hi]]);
            goto done;
          }
        }
      }
    }
  }
  if (pieces > 1) {
    st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "the source cap is in %zu pieces: give each piece its own volume",
                       pieces);
    goto done;
  }
  for (i = 0; i < F; i++)
    if (flip[i]) {
      size_t t = quads[4 * i + 1];
      quads[4 * i + 1] = quads[4 * i + 3];
      quads[4 * i + 3] = t;
    }
  st = SLS_OK;
done:
  free(h);
  free(pos);
  free(queue);
  free(flip);
  return st;
}

/* Roles' surfaces' element counts: a message for the first that has none
 * or has elements of the wrong kind; 0 when all are quads. */
static sls_status_t check_quads(sls_mprep_t *P, size_t v, const int *surf, size_t ns, const char *what)
{
  sls_model_volume_t *V = &P->M->vols[v];
  size_t s, nq, no;
  for (s = 0; s < ns; s++) {
    int any = sls_msurf_elements(P->m, surf[s], &nq, &no);
    if (no)
      return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                           "%s surface %d has %zu elements that are not quads (triangles?): %s", what, surf[s], no,
                           !strcmp(what, "source") ? "the source cap must be all quads"
                                                   : "the linking sides must be structured quads");
    if (!any || !nq)
      return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "%s surface %d has no elements %s", what, surf[s],
                           SLS_MSH_SAVEALL_HINT);
  }
  return SLS_OK;
}

sls_status_t sls_mcap_source(sls_mprep_t *P, size_t v)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  size_t *q = NULL, nq = 0, i, n;
  int *qs = NULL;
  hedge_t *h = NULL;
  sls_status_t st;
  if ((st = check_quads(P, v, V->source_surf, V->nsource, "source")) != SLS_OK)
    return st;
  if ((st = gather_quads(P->m, V->source_surf, V->nsource, &q, &qs, &nq)) != SLS_OK)
    goto done;
  st = SLS_ERR_NO_MEMORY;
  W->node = malloc(4 * nq * sizeof *W->node);
  if (!W->node)
    goto done;
  memcpy(W->node, q, 4 * nq * sizeof *q);
  qsort(W->node, 4 * nq, sizeof *W->node, cmp_size);
  for (i = 0, n = 0; i < 4 * nq; i++)
    if (!n || W->node[n - 1] != W->node[i])
      W->node[n++] = W->node[i];
  W->N = n;
  for (i = 0; i < 4 * nq; i++)
    q[i] = find_size(W->node, n, q[i]);
  for (i = 0; i < nq; i++) {
    int a, b;
    for (a = 0; a < 4; a++)
      for (b = 0; b < a; b++)
        if (q[4 * i + a] == q[4 * i + b]) {
          st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "a quad of the source cap uses node tag %zu twice",
                             P->m->node_tag[W->node[q[4 * i + a]]]);
          goto done;
        }
  }
  W->quads = q;
  W->F = nq;
  q = NULL;
  if ((st = orient_cap(P, v, W->quads, W->F)) != SLS_OK)
    goto done;
  /* boundary nodes: the ends of edges used once */
  st = SLS_ERR_NO_MEMORY;
  h = make_hedges(W->quads, W->F);
  W->bpos = malloc(n * sizeof *W->bpos);
  if (!h || !W->bpos)
    goto done;
  for (i = 0; i < n; i++)
    W->bpos[i] = NONE;
  for (i = 0; i < 4 * W->F;) {
    size_t c = edge_count(h, 4 * W->F, i);
    if (c == 1)
      W->bpos[h[i].lo] = W->bpos[h[i].hi] = 0;
    i += c;
  }
  for (i = 0, W->B = 0; i < n; i++)
    if (W->bpos[i] != NONE)
      W->bpos[i] = W->B++;
  st = W->B >= 3 ? SLS_OK
                 : sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "the source cap has no boundary (a closed surface?)");
done:
  free(q);
  free(qs);
  free(h);
  return st;
}

/* ---- the linking sides --------------------------------------------------- */

typedef struct sidemesh {
  size_t *quads; /* model node indices */
  int *surf;
  size_t nq;
  hedge_t *h;
} sidemesh_t;

/* One walk up the sides from source boundary edge (a, b) (model nodes):
 * the columns of a and b, ca[0..*len] and cb[0..*len] (room for cap
 * entries), and the surface of the first quad. */
static sls_status_t walk(sls_mprep_t *P, size_t v, const sidemesh_t *S, size_t a, size_t b, size_t *ca, size_t *cb,
                         size_t cap, size_t *len, int *surf)
{
  sls_model_volume_t *V = &P->M->vols[v];
  const size_t *tag = P->m->node_tag;
  size_t prev = NONE, k = 0, n4 = 4 * S->nq;
  *surf = 0;
  ca[0] = a;
  cb[0] = b;
  for (;;) {
    size_t e = find_edge(S->h, n4, a, b), c, i, q = NONE, ia = 0, ib = 0;
    const size_t *Q;
    c = e < n4 ? edge_count(S->h, n4, e) : 0;
    for (i = e; i < e + c; i++)
      if (S->h[i].q != prev) {
        if (q != NONE)
          return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                               "the linking sides are not a structured quad mesh: their edge between node tags %zu and "
                               "%zu is used by %zu quads",
                               tag[a], tag[b], c);
        q = S->h[i].q;
      }
    if (q == NONE)
      break;
    if (k == 0)
      *surf = S->surf[q];
    if (k + 1 >= cap || k >= S->nq)
      return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                           "the walk up the linking sides from node tags %zu, %zu does not reach the target (the "
                           "sides are not structured quads)",
                           tag[ca[0]], tag[cb[0]]);
    Q = S->quads + 4 * q;
    while (Q[ia] != a)
      ia++;
    while (Q[ib] != b)
      ib++;
    if (ib == (ia + 1) % 4) {
      a = Q[(ia + 3) % 4];
      b = Q[(ib + 1) % 4];
    } else {
      a = Q[(ia + 1) % 4];
      b = Q[(ib + 3) % 4];
    }
    prev = q;
    k++;
    ca[k] = a;
    cb[k] = b;
  }
  if (k == 0)
    return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                         "the source cap's boundary edge between node tags %zu and %zu is on no quad of the linking "
                         "sides %s",
                         tag[a], tag[b], SLS_MSH_SAVEALL_HINT);
  *len = k;
  return SLS_OK;
}

/* 1 when model node n is on a target surface's closure: a node of its
 * elements (tnode: marks, or NULL when it has none), or else on an entity
 * bounding it. */
static int on_target(const sls_msh_t *m, const sls_model_volume_t *V, const size_t *tnode, size_t n)
{
  size_t s, i, j;
  if (tnode)
    return tnode[n] != NONE;
  if (!m->has_entities || m->node_dim[n] < 0)
    return 1; /* nothing to check against */
  for (s = 0; s < V->ntarget; s++) {
    const sls_msh_entity_t *e = sls_msh_entity(m, 2, V->target_surf[s]);
    if (m->node_dim[n] == 2 && m->node_ent[n] == V->target_surf[s])
      return 1;
    for (i = 0; e && i < e->nbound; i++) {
      int c = abs(e->bound[i]);
      const sls_msh_entity_t *ce = sls_msh_entity(m, 1, c);
      if (m->node_dim[n] == 1 && m->node_ent[n] == c)
        return 1;
      for (j = 0; ce && j < ce->nbound; j++)
        if (m->node_dim[n] == 0 && m->node_ent[n] == abs(ce->bound[j]))
          return 1;
    }
  }
  return 0;
}

/* Marks (in the scratch) on the nodes of the target surfaces' elements;
 * returns the scratch, or NULL when they have none (*oom on failure).
 * unmark_targets clears them. */
static size_t *mark_targets(sls_mprep_t *P, const sls_model_volume_t *V, int *oom)
{
  const sls_msh_t *m = P->m;
  size_t *t = sls_mprep_scratch(P), b, i, s;
  int any = 0;
  *oom = !t;
  for (s = 0; t && s < V->ntarget; s++)
    for (b = 0; b < m->nblocks; b++) {
      const sls_msh_block_t *bl = &m->blocks[b];
      if (bl->dim != 2 || bl->tag != V->target_surf[s] || !bl->count)
        continue;
      any = 1;
      for (i = 0; i < bl->count * bl->nper; i++)
        t[bl->nodes[i]] = 1;
    }
  return any ? t : NULL;
}

static void unmark_targets(sls_mprep_t *P, const sls_model_volume_t *V)
{
  const sls_msh_t *m = P->m;
  size_t b, i, s;
  for (s = 0; P->scratch && s < V->ntarget; s++)
    for (b = 0; b < m->nblocks; b++) {
      const sls_msh_block_t *bl = &m->blocks[b];
      if (bl->dim == 2 && bl->tag == V->target_surf[s])
        for (i = 0; i < bl->count * bl->nper; i++)
          P->scratch[bl->nodes[i]] = NONE;
    }
}

static sls_status_t side_mesh(sls_mprep_t *P, size_t v, sidemesh_t *S)
{
  sls_model_volume_t *V = &P->M->vols[v];
  const sls_msh_entity_t *e = sls_msh_entity(P->m, 3, V->tag);
  int *side = NULL;
  size_t ns = 0, i, j;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  memset(S, 0, sizeof *S);
  side = malloc((e && e->nbound ? e->nbound : 1) * sizeof *side);
  if (!side)
    return st;
  for (i = 0; e && i < e->nbound; i++) {
    int s = abs(e->bound[i]), role = 0;
    for (j = 0; j < V->nsource; j++)
      role |= V->source_surf[j] == s;
    for (j = 0; j < V->ntarget; j++)
      role |= V->target_surf[j] == s;
    for (j = 0; j < ns; j++)
      role |= side[j] == s;
    if (!role)
      side[ns++] = s;
  }
  if (!ns)
    st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                       "volume has no linking side surface (all its surfaces are "
                       "source or target)");
  else if ((st = check_quads(P, v, side, ns, "side")) == SLS_OK &&
           (st = gather_quads(P->m, side, ns, &S->quads, &S->surf, &S->nq)) == SLS_OK)
    st = (S->h = make_hedges(S->quads, S->nq)) ? SLS_OK : SLS_ERR_NO_MEMORY;
  free(side);
  return st;
}

/* The columns of every boundary node: each source boundary edge walked
 * up the sides, the two walks through a node must agree, and every walk
 * must take the same number of steps. */
sls_status_t sls_mcap_sides(sls_mprep_t *P, size_t v)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  const size_t *tag = P->m->node_tag;
  sidemesh_t S;
  hedge_t *h = NULL;
  size_t *ca = NULL, *cb = NULL, *have = NULL, *tnode = NULL, cap, i, k, len = 0, L = 0;
  int surf, surf0 = 0, oom;
  sls_status_t st = side_mesh(P, v, &S);
  if (st != SLS_OK)
    goto done;
  st = SLS_ERR_NO_MEMORY;
  cap = S.nq + 2;
  h = make_hedges(W->quads, W->F);
  ca = malloc(cap * sizeof *ca);
  cb = malloc(cap * sizeof *cb);
  have = calloc(W->B, sizeof *have);
  tnode = mark_targets(P, V, &oom);
  if (!h || !ca || !cb || !have || oom)
    goto done;
  for (i = 0; i < 4 * W->F;) {
    size_t c = edge_count(h, 4 * W->F, i), a, b, ba, bb;
    const hedge_t *e = &h[i];
    i += c;
    if (c != 1)
      continue;
    /* the edge as its quad runs it */
    a = W->quads[4 * e->q + e->k];
    b = W->quads[4 * e->q + (e->k + 1) % 4];
    if ((st = walk(P, v, &S, W->node[a], W->node[b], ca, cb, cap, &len, &surf)) != SLS_OK)
      goto done;
    if (!L) {
      L = len;
      surf0 = surf;
      W->L = L;
      W->col = malloc(W->B * (L + 1) * sizeof *W->col);
      if (!W->col) {
        st = SLS_ERR_NO_MEMORY;
        goto done;
      }
    } else if (len != L) {
      st =
          sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                        "the linking sides have different layer counts: surface %d has %zu layers, surface %d has %zu; "
                        "L must be the same on every side",
                        surf0, L, surf, len);
      goto done;
    }
    if (!on_target(P->m, V, tnode, ca[L]) || !on_target(P->m, V, tnode, cb[L])) {
      st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                         "the linking side surface %d ends at node tags %zu and %zu, which are not on the target "
                         "surface",
                         surf, tag[ca[L]], tag[cb[L]]);
      goto done;
    }
    ba = W->bpos[a];
    bb = W->bpos[b];
    for (k = 0; k <= L; k++) {
      size_t *cs[2] = {ca, cb}, bp[2] = {ba, bb};
      int t;
      for (t = 0; t < 2; t++) {
        size_t *dst = W->col + bp[t] * (L + 1);
        if (have[bp[t]] && dst[k] != cs[t][k]) {
          st = sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                             "the linking sides are not structured quads: the two columns above node tag %zu differ "
                             "at layer %zu (node tags %zu and %zu; surface %d)",
                             tag[cs[t][0]], k, tag[dst[k]], tag[cs[t][k]], surf);
          goto done;
        }
      }
    }
    for (k = 0; k <= L; k++) {
      W->col[ba * (L + 1) + k] = ca[k];
      W->col[bb * (L + 1) + k] = cb[k];
    }
    have[ba] = have[bb] = 1;
  }
  st = SLS_OK;
done:
  free(S.quads);
  free(S.surf);
  free(S.h);
  free(h);
  free(ca);
  free(cb);
  free(have);
  unmark_targets(P, V);
  return st;
}

/* ---- the target cap -------------------------------------------------------- */

/* Node of the target quad Q next to A away from B, and the one after. */
static int quad_image(const size_t *Q, size_t A, size_t B, size_t *C, size_t *D)
{
  int ia = 0;
  while (ia < 4 && Q[ia] != A)
    ia++;
  if (ia == 4)
    return 0;
  if (Q[(ia + 1) % 4] == B) {
    *C = Q[(ia + 2) % 4];
    *D = Q[(ia + 3) % 4];
  } else if (Q[(ia + 3) % 4] == B) {
    *C = Q[(ia + 2) % 4];
    *D = Q[(ia + 1) % 4];
  } else
    return 0;
  return 1;
}

/* The image of source quad q through its edge k: the unused target quad
 * on that edge's image whose other corners agree with what is mapped.
 * Returns the target quad, NONE when none agrees, or NONE - 1 when two do
 * (the edge cannot tell yet). */
static size_t image_through(const sls_mwork_t *W, const hedge_t *th, size_t n4, const size_t *tq,
                            const unsigned char *used, const size_t *inv, size_t q, int k, size_t cd[2])
{
  const size_t *S = W->quads + 4 * q;
  size_t a = S[k], b = S[(k + 1) % 4], nc = S[(k + 2) % 4], nd = S[(k + 3) % 4], e, c, j, hit = NONE, C, D;
  e = find_edge(th, n4, W->tmap[a], W->tmap[b]);
  c = e < n4 ? edge_count(th, n4, e) : 0;
  for (j = e; j < e + c; j++) {
    if (used[th[j].q] || !quad_image(tq + 4 * th[j].q, W->tmap[a], W->tmap[b], &C, &D))
      continue;
    if ((W->tmap[nc] != NONE && W->tmap[nc] != C) || (W->tmap[nd] != NONE && W->tmap[nd] != D) ||
        (inv[C] != NONE && inv[C] != nc) || (inv[D] != NONE && inv[D] != nd))
      continue;
    if (hit != NONE)
      return NONE - 1;
    hit = th[j].q;
    cd[0] = C;
    cd[1] = D;
  }
  return hit;
}

/* Quads of the same topology: from the boundary (mapped by the columns)
 * quad by quad through shared edges.  1 when every source quad and node
 * found its image and every target quad was used once. */
static int match_quads(sls_mprep_t *P, size_t v, const size_t *tq, size_t ntq, int *oom)
{
  sls_mwork_t *W = &P->work[v];
  hedge_t *th = make_hedges(tq, ntq), *sh = make_hedges(W->quads, W->F);
  size_t *queue = malloc((W->F ? 2 * W->F + 1 : 1) * sizeof *queue);
  size_t *inv = sls_mprep_scratch(P);                                                  /* target node -> cap node */
  unsigned char *used = calloc(ntq ? ntq : 1, 1), *state = calloc(W->F ? W->F : 1, 1); /* 1 queued, 2 matched */
  size_t i, qh = 0, qt = 0, nmatched = 0, n4 = 4 * ntq, s4 = 4 * W->F, cap = 2 * W->F + 1, stall = 0;
  int ok = 0;
  *oom = !th || !sh || !queue || !inv || !used || !state;
  if (*oom)
    goto done;
  for (i = 0; i < W->N; i++)
    if (W->tmap[i] != NONE)
      inv[W->tmap[i]] = i;
  for (i = 0; i < s4; i++) /* seeds: the quads on the boundary */
    if (edge_count(sh, s4, i) == 1 && (i == 0 || sh[i - 1].lo != sh[i].lo || sh[i - 1].hi != sh[i].hi) &&
        !state[sh[i].q]) {
      state[sh[i].q] = 1;
      queue[qt++ % cap] = sh[i].q;
    }
  while (qh < qt) {
    size_t q = queue[qh++ % cap], *S = W->quads + 4 * q, hit = NONE, cd[2] = {0, 0};
    int k, edge = 0, undecided = 0;
    for (k = 0; k < 4 && hit == NONE; k++) {
      if (W->tmap[S[k]] == NONE || W->tmap[S[(k + 1) % 4]] == NONE)
        continue;
      hit = image_through(W, th, n4, tq, used, inv, q, k, cd);
      edge = k;
      if (hit == NONE - 1) {
        undecided = 1;
        hit = NONE;
      }
    }
    if (hit == NONE) {
      if (!undecided || ++stall > qt - qh + 1)
        goto done;           /* no target quad fits, or no progress in a whole round */
      queue[qt++ % cap] = q; /* later, when more of its neighbours are known */
      continue;
    }
    stall = 0;
    /* the two corners after the edge, as image_through found them */
    W->tmap[S[(edge + 2) % 4]] = cd[0];
    W->tmap[S[(edge + 3) % 4]] = cd[1];
    inv[cd[0]] = S[(edge + 2) % 4];
    inv[cd[1]] = S[(edge + 3) % 4];
    used[hit] = 1;
    state[q] = 2;
    nmatched++;
    for (k = 0; k < 4; k++) { /* the neighbours across q's edges */
      size_t e = find_edge(sh, s4, S[k], S[(k + 1) % 4]), c = edge_count(sh, s4, e), j;
      for (j = e; j < e + c; j++)
        if (!state[sh[j].q]) {
          state[sh[j].q] = 1;
          queue[qt++ % cap] = sh[j].q;
        }
    }
  }
  ok = nmatched == W->F && ntq == W->F;
  for (i = 0; ok && i < W->N; i++)
    ok = W->tmap[i] != NONE;
done:
  for (i = 0; inv && i < W->N; i++) /* every entry set is a tmap value */
    if (W->tmap[i] != NONE)
      inv[W->tmap[i]] = NONE;
  free(th);
  free(sh);
  free(queue);
  free(used);
  free(state);
  return ok;
}

static int cmp_quad4(const void *pa, const void *pb)
{
  const size_t *a = pa, *b = pb;
  int k;
  for (k = 0; k < 4; k++)
    if (a[k] != b[k])
      return a[k] < b[k] ? -1 : 1;
  return 0;
}

static void sort4(size_t *q)
{
  int i, j;
  for (i = 1; i < 4; i++)
    for (j = i; j > 0 && q[j - 1] > q[j]; j--) {
      size_t t = q[j];
      q[j] = q[j - 1];
      q[j - 1] = t;
    }
}

/* $Periodic: node pairs of a target surface whose master is a source
 * surface; 1 when they map every cap node onto a node and every source
 * quad onto a target quad. */
static int match_periodic(sls_mprep_t *P, size_t v, const size_t *tq, size_t ntq, int *oom)
{
  const sls_msh_t *m = P->m;
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  size_t l, k, i, *sorted = NULL, *save = malloc(W->N * sizeof *save);
  int ok = 0, any = 0;
  *oom = !save;
  if (!save)
    return 0;
  memcpy(save, W->tmap, W->N * sizeof *save);
  for (l = 0; l < m->nperiodic; l++) {
    const sls_msh_periodic_t *pl = &m->periodic[l];
    int ist = 0, ism = 0;
    for (k = 0; k < V->ntarget; k++)
      ist |= pl->tag == V->target_surf[k];
    for (k = 0; k < V->nsource; k++)
      ism |= pl->master == V->source_surf[k];
    if (pl->dim != 2 || !ist || !ism)
      continue;
    for (k = 0; k < pl->npairs; k++) {
      size_t j = find_size(W->node, W->N, pl->pairs[2 * k + 1]);
      if (j != NONE && W->bpos[j] == NONE) {
        W->tmap[j] = pl->pairs[2 * k];
        any = 1;
      }
    }
  }
  if (!any || ntq != W->F)
    goto done;
  for (i = 0; i < W->N; i++)
    if (W->tmap[i] == NONE)
      goto done;
  sorted = malloc((ntq ? 4 * ntq : 1) * sizeof *sorted);
  if (!sorted) {
    *oom = 1;
    goto done;
  }
  memcpy(sorted, tq, 4 * ntq * sizeof *tq);
  for (i = 0; i < ntq; i++)
    sort4(sorted + 4 * i);
  qsort(sorted, ntq, 4 * sizeof *sorted, cmp_quad4);
  for (i = 0; i < W->F; i++) {
    size_t key[4];
    for (k = 0; k < 4; k++)
      key[k] = W->tmap[W->quads[4 * i + k]];
    sort4(key);
    if (!bsearch(key, sorted, ntq, 4 * sizeof *sorted, cmp_quad4))
      goto done;
  }
  ok = 1;
done:
  if (!ok)
    memcpy(W->tmap, save, W->N * sizeof *save);
  free(save);
  free(sorted);
  return ok;
}

static void reset_tmap(sls_mwork_t *W)
{
  size_t i;
  for (i = 0; i < W->N; i++)
    W->tmap[i] = W->bpos[i] == NONE ? NONE : W->col[W->bpos[i] * (W->L + 1) + W->L];
}

sls_status_t sls_mcap_target(sls_mprep_t *P, size_t v)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  size_t s, nq = 0, no = 0, ntq = 0, *tq = NULL;
  int *tsurf = NULL, oom = 0;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  W->tmap = malloc(W->N * sizeof *W->tmap);
  if (!W->tmap)
    return st;
  reset_tmap(W);
  for (s = 0; s < V->ntarget; s++) {
    size_t a, b;
    sls_msurf_elements(P->m, V->target_surf[s], &a, &b);
    nq += a;
    no += b;
  }
  W->has_shape = nq + no > 0;
  if (!no && nq == W->F) {
    if ((st = gather_quads(P->m, V->target_surf, V->ntarget, &tq, &tsurf, &ntq)) != SLS_OK)
      goto done;
    st = SLS_ERR_NO_MEMORY;
    if (match_quads(P, v, tq, ntq, &oom))
      goto matched;
    if (oom)
      goto done;
    reset_tmap(W);
    if (match_periodic(P, v, tq, ntq, &oom))
      goto matched;
    if (oom)
      goto done;
    reset_tmap(W);
  }
  W->need_make = 1;
  if (nq)
    sls_io_logf(P->opt.log, P->opt.log_user, SLS_LOG_INFO,
                "%s: volume '%s': the target's quads do not match the source cap's; making the cap on their surface",
                P->m->name, V->name);
matched:
  st = SLS_OK;
done:
  free(tq);
  free(tsurf);
  return st;
}

/* ---- the volume ------------------------------------------------------------ */

typedef struct capture {
  char msg[512];
} capture_t;

static void capture_log(void *user, sls_log_level_t level, const char *msg)
{
  capture_t *c = user;
  if (level >= SLS_LOG_ERROR && !c->msg[0])
    snprintf(c->msg, sizeof c->msg, "%s", msg);
}

sls_status_t sls_mcap_build(sls_mprep_t *P, size_t v, int final)
{
  sls_model_volume_t *V = &P->M->vols[v];
  sls_mwork_t *W = &P->work[v];
  const double *xyz = P->m->xyz;
  sls_volume_t *vol = NULL;
  capture_t cap;
  size_t j, k, b;
  sls_status_t st;
  sls_volume_destroy(W->vol);
  W->vol = NULL;
  if ((st = sls_volume_new(V->name, W->N, W->F, W->L, &vol)) != SLS_OK)
    return st;
  for (j = 0; j < W->N; j++) {
    const double *t = xyz + 3 * (final ? W->tmap[j] : W->node[j]);
    memcpy(vol->source + 3 * j, xyz + 3 * W->node[j], 3 * sizeof(double));
    memcpy(vol->target + 3 * j, t, 3 * sizeof(double));
  }
  memcpy(vol->quads, W->quads, 4 * W->F * sizeof *W->quads);
  cap.msg[0] = '\0';
  if ((st = sls_volume_analyse(vol, capture_log, &cap)) != SLS_OK) {
    sls_volume_destroy(vol);
    if (st == SLS_ERR_NO_MEMORY)
      return st;
    /* the analysis names cap node indices; the tags are in the cap's order */
    return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "the %s cap: %s", final ? "target" : "source", cap.msg);
  }
  for (b = 0; b < vol->nboundary; b++) /* both number the boundary by increasing cap node */
    if (W->bpos[vol->boundary[b]] != b) {
      sls_volume_destroy(vol);
      return sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "the cap's boundary is not what the sides walked");
    }
  W->vol = vol;
  if (!final)
    return SLS_OK;
  for (k = 1; k < W->L; k++)
    for (b = 0; b < W->B; b++)
      memcpy(vol->layers + 3 * ((k - 1) * W->B + b), xyz + 3 * W->col[b * (W->L + 1) + k], 3 * sizeof(double));
  V->cap_node = malloc(W->N * sizeof *V->cap_node);
  V->target_node = malloc(W->N * sizeof *V->target_node);
  V->column_node = malloc(((W->L - 1) * W->B + 1) * sizeof *V->column_node);
  if (!V->cap_node || !V->target_node || !V->column_node)
    return SLS_ERR_NO_MEMORY;
  memcpy(V->cap_node, W->node, W->N * sizeof *W->node);
  memcpy(V->target_node, W->tmap, W->N * sizeof *W->tmap);
  for (k = 1; k < W->L; k++)
    for (b = 0; b < W->B; b++)
      V->column_node[(k - 1) * W->B + b] = W->col[b * (W->L + 1) + k];
  V->vol = vol;
  W->vol = NULL;
  return SLS_OK;
}
