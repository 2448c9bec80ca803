/* Sweeping gmsh models (model.h): the volumes and their roles, the order
 * their caps need, and the driver of sls_model_prepare.  The steps of one
 * volume are in model_cap.c and model_make.c; the output in model_out.c. */
#include "model_internal.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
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

sls_status_t sls_mvol_fail(sls_model_volume_t *v, sls_status_t st, const char *fmt, ...)
{
  char msg[768];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (v->status == SLS_OK) { /* the first reason stays */
    char *d = dupstr(msg);
    if (d) {
      free(v->message);
      v->message = d;
    }
    v->status = st == SLS_OK ? SLS_ERR_INVALID_ARGUMENT : st;
  }
  return v->status;
}

void sls_model_destroy(sls_model_t *M)
{
  size_t v;
  if (!M)
    return;
  for (v = 0; v < M->nvolumes; v++) {
    sls_model_volume_t *V = &M->vols[v];
    free(V->name);
    free(V->message);
    sls_volume_destroy(V->vol);
    free(V->cap_node);
    free(V->target_node);
    free(V->column_node);
    free(V->source_surf);
    free(V->target_surf);
  }
  free(M->vols);
  sls_msh_destroy(M->msh);
  free(M);
}

void sls_model_ready(const sls_model_t *m, sls_volume_t **vols, size_t *index, size_t *n)
{
  size_t v;
  *n = 0;
  for (v = 0; m && v < m->nvolumes; v++) {
    index[v] = m->vols[v].status == SLS_OK ? *n : (size_t)-1;
    if (m->vols[v].status == SLS_OK)
      vols[(*n)++] = m->vols[v].vol;
  }
}

/* ---- volumes and roles ------------------------------------------------ */

/* 1 when entity e (of dimension dim) is in a physical group named want. */
static int in_group(const sls_msh_t *m, const sls_msh_entity_t *e, int dim, const char *want)
{
  size_t i;
  for (i = 0; i < e->nphys; i++) {
    const char *n = sls_msh_physical_name(m, dim, e->phys[i]);
    if (n && !strcmp(n, want))
      return 1;
  }
  return 0;
}

/* 1 source, 2 target, 3 both, for the volume named vname. */
static int role_of(const sls_msh_t *m, const sls_msh_entity_t *s, const char *vname)
{
  char buf[300];
  int r = 0;
  snprintf(buf, sizeof buf, "source:%s", vname);
  if (in_group(m, s, 2, "source") || in_group(m, s, 2, buf))
    r |= 1;
  snprintf(buf, sizeof buf, "target:%s", vname);
  if (in_group(m, s, 2, "target") || in_group(m, s, 2, buf))
    r |= 2;
  return r;
}

/* A model without volumes (MSH 2.2, or 4.1 with surfaces only): one volume
 * bounded by all surfaces, named by the model's one physical volume name
 * when it has one. */
static sls_status_t synthesize_volume(sls_msh_t *m)
{
  sls_msh_entity_t e;
  size_t i, nnamed = 0;
  int phys = 0, k;
  sls_status_t st;
  memset(&e, 0, sizeof e);
  e.tag = 1;
  for (i = 0; i < m->nphys; i++)
    if (m->phys[i].dim == 3) {
      nnamed++;
      phys = m->phys[i].tag;
    }
  e.nphys = nnamed == 1;
  e.phys = &phys;
  e.nbound = m->nent[2];
  e.bound = malloc((e.nbound ? e.nbound : 1) * sizeof *e.bound);
  if (!e.bound)
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < m->nent[2]; i++)
    e.bound[i] = m->ent[2][i].tag;
  for (i = 0; i < m->nnodes; i++)
    for (k = 0; k < 3; k++) {
      if (!i || m->xyz[3 * i + k] < e.box[k])
        e.box[k] = m->xyz[3 * i + k];
      if (!i || m->xyz[3 * i + k] > e.box[3 + k])
        e.box[3 + k] = m->xyz[3 * i + k];
    }
  st = sls_msh_add_entity(m, 3, &e);
  free(e.bound);
  return st;
}

static sls_status_t add_surf(int **arr, size_t *n, int s)
{
  int *na = realloc(*arr, (*n + 1) * sizeof *na);
  if (!na)
    return SLS_ERR_NO_MEMORY;
  *arr = na;
  na[(*n)++] = s;
  return SLS_OK;
}

static sls_status_t volume_roles(sls_model_t *M, size_t v)
{
  sls_msh_t *m = M->msh;
  sls_model_volume_t *V = &M->vols[v];
  const sls_msh_entity_t *e = &m->ent[3][v];
  const char *pname = NULL;
  char buf[64];
  size_t i, j;
  sls_status_t st;
  for (i = 0; i < e->nphys && !pname; i++)
    pname = sls_msh_physical_name(m, 3, e->phys[i]);
  snprintf(buf, sizeof buf, "volume%d", e->tag);
  V->tag = e->tag;
  V->name = dupstr(pname && *pname ? pname : buf);
  V->message = dupstr("");
  if (!V->name || !V->message)
    return SLS_ERR_NO_MEMORY;
  for (i = 0; i < e->nbound; i++) {
    int s = abs(e->bound[i]), dup = 0;
    const sls_msh_entity_t *se = sls_msh_entity(m, 2, s);
    int r = se ? role_of(m, se, V->name) : 0;
    for (j = 0; j < V->nsource; j++)
      dup |= V->source_surf[j] == s;
    for (j = 0; j < V->ntarget; j++)
      dup |= V->target_surf[j] == s;
    if (dup)
      continue;
    if (r == 3) {
      sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                    "surface %d is in both a source and a target group of volume '%s' (name the role of a shared "
                    "face per volume: source:NAME, target:NAME)",
                    s, V->name);
      continue;
    }
    if ((r == 1 && (st = add_surf(&V->source_surf, &V->nsource, s)) != SLS_OK) ||
        (r == 2 && (st = add_surf(&V->target_surf, &V->ntarget, s)) != SLS_OK))
      return st;
  }
  if (!V->nsource || !V->ntarget) {
    const char *r = V->nsource ? "target" : "source";
    sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT,
                  "volume has no %s surface: put its %s face in the physical surface group \"%s\" or \"%s:%s\"%s", r, r,
                  r, r, V->name,
                  m->has_entities ? ""
                                  : " (a MSH 2.2 file keeps physical tags only when written without Mesh.SaveAll: "
                                    "put every surface in a physical group instead)");
  }
  return SLS_OK;
}

/* ---- the order the caps need --------------------------------------------- */

typedef struct surfvol {
  int surf;
  size_t vol;
} surfvol_t;

static int cmp_surfvol(const void *pa, const void *pb)
{
  const surfvol_t *a = pa, *b = pb;
  if (a->surf != b->surf)
    return a->surf < b->surf ? -1 : 1;
  return a->vol < b->vol ? -1 : a->vol > b->vol;
}

/* The (u, v, kind) triples where u must be prepared before v: v's source is u's
 * target (u may make it), or both end on the same face and u comes first
 * (the first makes it, the second matches it).  From a sorted list of
 * (target surface, volume), so the cost grows with the faces, not with
 * the square of the volumes. */
static sls_status_t dependencies(const sls_model_t *M, size_t **edges, size_t *nedges)
{
  size_t n = 0, cap = 0, v, i, t, ne = 0, cape = 0;
  surfvol_t *tv = NULL;
  for (v = 0; v < M->nvolumes; v++)
    for (i = 0; i < M->vols[v].ntarget; i++) {
      if (sls_grow((void **)&tv, &cap, n + 1, sizeof *tv))
        goto oom;
      tv[n].surf = M->vols[v].target_surf[i];
      tv[n++].vol = v;
    }
  if (n)
    qsort(tv, n, sizeof *tv, cmp_surfvol);
  *edges = NULL;
  for (v = 0; v < M->nvolumes; v++) {
    const sls_model_volume_t *V = &M->vols[v];
    int pass;
    for (pass = 0; pass < 2; pass++) {
      const int *surf = pass ? V->target_surf : V->source_surf;
      size_t ns = pass ? V->ntarget : V->nsource;
      for (i = 0; i < ns; i++) {
        size_t lo = 0, hi = n;
        while (lo < hi) { /* first pair of this surface */
          size_t mid = lo + (hi - lo) / 2;
          if (tv[mid].surf < surf[i])
            lo = mid + 1;
          else
            hi = mid;
        }
        for (t = lo; t < n && tv[t].surf == surf[i]; t++) {
          size_t u = tv[t].vol;
          if (u == v || (pass && u > v))
            continue;
          if (sls_grow((void **)edges, &cape, 3 * ne + 3, sizeof **edges))
            goto oom;
          (*edges)[3 * ne] = u;
          (*edges)[3 * ne + 1] = v;
          (*edges)[3 * ne + 2] = (size_t)pass; /* 0: v's source is u's target */
          ne++;
        }
      }
    }
  }
  free(tv);
  *nedges = ne;
  return SLS_OK;
oom:
  free(tv);
  free(*edges);
  *edges = NULL;
  return SLS_ERR_NO_MEMORY;
}

/* level[v]: 0 for a volume that waits for none, else one more than the
 * highest it waits for (Kahn's order).  Volumes on a cycle fail.  *top:
 * the highest level.  src[src_ptr[v] ..]: the volumes whose target is v's
 * source (a failure there is v's too). */
static sls_status_t levels(sls_model_t *M, size_t *level, size_t *top, size_t **src_ptr, size_t **src)
{
  size_t n = M->nvolumes, *edges = NULL, ne = 0, *indeg = NULL, *queue = NULL, *first = NULL, *adj = NULL;
  size_t v, e, qh = 0, qt = 0;
  sls_status_t st = dependencies(M, &edges, &ne);
  if (st != SLS_OK)
    return st;
  st = SLS_ERR_NO_MEMORY;
  indeg = calloc(n + 1, sizeof *indeg);
  first = calloc(n + 1, sizeof *first);
  queue = malloc((n + 1) * sizeof *queue);
  adj = malloc((ne + 1) * sizeof *adj);
  if (!indeg || !first || !queue || !adj)
    goto done;
  *src_ptr = calloc(n + 2, sizeof **src_ptr);
  *src = malloc((ne + 1) * sizeof **src);
  if (!*src_ptr || !*src)
    goto done;
  for (e = 0; e < ne; e++) { /* adjacency u -> v by counting sort on u */
    first[edges[3 * e] + 1]++;
    indeg[edges[3 * e + 1]]++;
    if (!edges[3 * e + 2])
      (*src_ptr)[edges[3 * e + 1] + 1]++;
  }
  for (v = 0; v < n; v++) {
    first[v + 1] += first[v];
    (*src_ptr)[v + 1] += (*src_ptr)[v];
  }
  for (e = 0; e < ne; e++) {
    adj[first[edges[3 * e]]++] = edges[3 * e + 1];
    if (!edges[3 * e + 2])
      (*src)[(*src_ptr)[edges[3 * e + 1]]++] = edges[3 * e];
  }
  for (v = n; v > 0; v--)
    (*src_ptr)[v] = (*src_ptr)[v - 1];
  (*src_ptr)[0] = 0;
  for (v = n; v > 0; v--)
    first[v] = first[v - 1];
  first[0] = 0;
  *top = 0;
  for (v = 0; v < n; v++) {
    level[v] = 0;
    if (!indeg[v])
      queue[qt++] = v;
  }
  while (qh < qt) {
    size_t u = queue[qh++];
    *top = level[u] > *top ? level[u] : *top;
    for (e = first[u]; e < first[u + 1]; e++) {
      size_t w = adj[e];
      if (level[w] < level[u] + 1)
        level[w] = level[u] + 1;
      if (--indeg[w] == 0)
        queue[qt++] = w;
    }
  }
  for (v = 0; v < n; v++)
    if (indeg[v]) {
      level[v] = 0;
      sls_mvol_fail(&M->vols[v], SLS_ERR_INVALID_ARGUMENT,
                    "its caps wait for each other in a cycle of volumes (source and target faces)");
    }
  st = SLS_OK;
done:
  free(edges);
  free(indeg);
  free(first);
  free(queue);
  free(adj);
  return st;
}

/* A volume whose source is the target of a volume that failed fails too. */
static void inherit_failure(sls_model_t *M, size_t v, const size_t *src_ptr, const size_t *src)
{
  size_t i;
  sls_model_volume_t *V = &M->vols[v];
  for (i = src_ptr[v]; i < src_ptr[v + 1] && V->status == SLS_OK; i++)
    if (M->vols[src[i]].status != SLS_OK)
      sls_mvol_fail(V, SLS_ERR_INVALID_ARGUMENT, "its source cap is the target of volume '%s', which failed",
                    M->vols[src[i]].name);
}

/* ---- the driver ------------------------------------------------------------ */

static sls_status_t prepare_level(sls_mprep_t *P, const size_t *level, size_t lvl, const size_t *src_ptr,
                                  const size_t *src, size_t *make)
{
  sls_model_t *M = P->M;
  size_t v, nmake = 0;
  sls_status_t st;
  for (v = 0; v < M->nvolumes; v++) {
    if (level[v] != lvl)
      continue;
    inherit_failure(M, v, src_ptr, src);
    if (M->vols[v].status != SLS_OK)
      continue;
    st = sls_mcap_source(P, v);
    if (st == SLS_OK)
      st = sls_mcap_sides(P, v);
    if (st == SLS_OK)
      st = sls_mcap_target(P, v);
    if (st == SLS_ERR_NO_MEMORY)
      return st;
    if (st == SLS_OK && P->work[v].need_make)
      make[nmake++] = v;
  }
  if (nmake && (st = sls_mmake_caps(P, make, nmake)) != SLS_OK)
    return st;
  for (v = 0; v < M->nvolumes; v++)
    if (level[v] == lvl && M->vols[v].status == SLS_OK && (st = sls_mcap_build(P, v, 1)) == SLS_ERR_NO_MEMORY)
      return st;
  return SLS_OK;
}

sls_status_t sls_model_prepare(sls_msh_t *msh, const sls_options_t *opt, sls_opencl_t *cl, sls_model_t **out)
{
  sls_mprep_t P;
  sls_model_t *M = NULL;
  size_t *level = NULL, *make = NULL, *src_ptr = NULL, *src = NULL, top, lvl, v;
  sls_status_t st = SLS_ERR_NO_MEMORY;
  memset(&P, 0, sizeof P);
  if (!out || !msh) {
    sls_msh_destroy(msh);
    return SLS_ERR_INVALID_ARGUMENT;
  }
  *out = NULL;
  M = calloc(1, sizeof *M);
  if (!M) {
    sls_msh_destroy(msh);
    return st;
  }
  M->msh = msh;
  if (opt)
    P.opt = *opt;
  else
    sls_options_init(&P.opt);
  if (!msh->nent[2]) {
    sls_io_logf(P.opt.log, P.opt.log_user, SLS_LOG_ERROR, "%s: the model has no surfaces to sweep between", msh->name);
    st = SLS_ERR_INVALID_ARGUMENT;
    goto done;
  }
  if (!msh->nent[3] && (st = synthesize_volume(msh)) != SLS_OK)
    goto done;
  M->vols = calloc(msh->nent[3], sizeof *M->vols);
  if (!M->vols)
    goto done;
  M->nvolumes = msh->nent[3];
  P.work = calloc(M->nvolumes, sizeof *P.work);
  level = malloc(M->nvolumes * sizeof *level);
  make = malloc(M->nvolumes * sizeof *make);
  if (!P.work || !level || !make)
    goto done;
  for (v = 0; v < M->nvolumes; v++)
    if ((st = volume_roles(M, v)) != SLS_OK)
      goto done;
  P.M = M;
  P.m = msh;
  P.cl = cl;
  P.next_node_tag = sls_msh_max_node_tag(msh) + 1;
  P.next_elem_tag = sls_msh_max_element_tag(msh) + 1;
  if ((st = levels(M, level, &top, &src_ptr, &src)) != SLS_OK)
    goto done;
  for (lvl = 0; lvl <= top; lvl++)
    if ((st = prepare_level(&P, level, lvl, src_ptr, src, make)) != SLS_OK)
      goto done;
  st = SLS_OK;
done:
  if (P.work)
    for (v = 0; v < M->nvolumes; v++)
      sls_mwork_free(&P.work[v]);
  free(P.work);
  free(P.scratch);
  free(src_ptr);
  free(src);
  free(level);
  free(make);
  if (st != SLS_OK)
    sls_model_destroy(M);
  else
    *out = M;
  return st;
}
