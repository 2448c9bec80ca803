/* Internal: the steps of sls_model_prepare (model.h), one file each:
 * model.c (roles, dependency order, the driver), model_cap.c (source cap,
 * side walk, target matching, the volume), model_make.c (made target
 * caps), model_out.c (the output mesh). */
#ifndef SLS_MODEL_INTERNAL_H
#define SLS_MODEL_INTERNAL_H

#include <sweepls/model.h>

/* A volume's working state while it is prepared. */
typedef struct sls_mwork {
  size_t N;          /* cap nodes */
  size_t *node;      /* [N] model node index of cap node j (increasing) */
  size_t F;          /* cap quads */
  size_t *quads;     /* [4F] local indices, consistently oriented */
  size_t B;          /* boundary nodes */
  size_t *bpos;      /* [N] position among the boundary nodes (increasing j), or (size_t)-1 */
  size_t L;          /* element layers */
  size_t *col;       /* [B (L+1)] model node of boundary node b on layer k at b (L+1) + k */
  size_t *tmap;      /* [N] model node of cap node j on the target (layer L); (size_t)-1 unknown */
  int need_make;     /* the target cap must be made */
  int has_shape;     /* the target has elements (else its boundary must be planar) */
  sls_volume_t *vol; /* built when the target is known */
} sls_mwork_t;

typedef struct sls_mprep {
  sls_model_t *M;
  sls_msh_t *m;
  sls_options_t opt;
  sls_opencl_t *cl;
  size_t next_node_tag; /* tags for new nodes and elements */
  size_t next_elem_tag;
  sls_mwork_t *work; /* [M->nvolumes] */
  size_t *scratch;   /* [scratch_n] one entry per model node, (size_t)-1 between uses */
  size_t scratch_n;
} sls_mprep_t;

/* P->scratch for every model node (grown as made caps add nodes); NULL
 * when out of memory.  A user sets entries and resets them before it returns. */
size_t *sls_mprep_scratch(sls_mprep_t *P);

/* Mark volume v failed with a message (printf-style); returns st. */
sls_status_t sls_mvol_fail(sls_model_volume_t *v, sls_status_t st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Gmsh's hint when a surface has no elements. */
#define SLS_MSH_SAVEALL_HINT                                                                                           \
  "(gmsh writes only the elements of physical groups when there are any: set Mesh.SaveAll = 1 or put the "             \
  "surface in a physical group)"

/* model_cap.c: the source cap, the layers, the target (matched or marked
 * need_make), then the volume.  Each returns SLS_OK, or fails the volume
 * (status set) and returns that status; SLS_ERR_NO_MEMORY is whole-call. */
sls_status_t sls_mcap_source(sls_mprep_t *P, size_t v);
sls_status_t sls_mcap_sides(sls_mprep_t *P, size_t v);
sls_status_t sls_mcap_target(sls_mprep_t *P, size_t v);
/* The sls_volume_t of volume v in W->vol: analysed with the target the
 * source (final 0: the loops for a made cap's projection), or with the
 * target of W->tmap and the layers filled (final 1: moved into the
 * model volume with its node maps). */
sls_status_t sls_mcap_build(sls_mprep_t *P, size_t v, int final);
void sls_mwork_free(sls_mwork_t *w);

/* model_make.c: make the target caps of the listed volumes (one
 * projection batch for all of them), put them into the model. */
sls_status_t sls_mmake_caps(sls_mprep_t *P, const size_t *vols, size_t n);

/* 1 when surface s has a block of elements in m (of any type); counts of
 * its quads and other 2-D elements. */
int sls_msurf_elements(const sls_msh_t *m, int s, size_t *nquads, size_t *nother);

#endif
