/* Sweeping gmsh models: the volumes of a boundary mesh (msh.h), their
 * layers walked from the linking sides, their target caps matched or
 * made, and one conforming mesh out.
 *
 * Roles come from physical surface names.  A volume (3-D entity) is swept
 * from its bounding surfaces in the group "source" or "source:NAME" (NAME
 * the volume's physical name) to those in "target" or "target:NAME"; its
 * other bounding surfaces are its linking sides.  A MSH 2.2 file (or a
 * 4.1 file without volumes) is one volume bounded by all its surfaces.
 *
 * sls_model_prepare, per volume, in the order the caps need:
 *   - the source cap: the quads of the source surfaces (several entities
 *     together are one cap; their orientation is made consistent);
 *   - the layers: from each source boundary edge, the linking sides'
 *     quads are walked edge to opposite edge up to the target; every walk
 *     must take the same number L of steps and the nodes' columns must
 *     agree (structured sides);
 *   - the target cap: quads of the same topology as the source, matched
 *     node to node from the boundary through the quads (or through the
 *     file's $Periodic node pairs), never by distance; otherwise made: the
 *     source cap mapped onto the target boundary by the projection
 *     (functional H, the options' tau and precision) with boundary
 *     correction (inverse squared distance), each node then put on the
 *     closest point of the target's elements (or on the plane of a planar
 *     boundary that has none), and checked not to fold over along the
 *     surface normal.  A made cap replaces the target's elements, and a
 *     volume whose source is another's made target waits for it.
 * A volume that cannot be prepared has a status and a message naming the
 * surfaces or node tags; the others go on.
 *
 * sls_model_output builds the mesh after sls_sweep: every input node
 * kept with its tag and coordinates, a node on a face two volumes share
 * once, new nodes (made caps' inner nodes, inner layers' nodes) with tags
 * above the input's largest, the hexes in one block per swept volume on
 * its entity (so they carry its physical groups), and the input's
 * elements (the surface quads with their entities and groups) but the 3-D
 * elements of the swept volumes and the elements a made cap replaced.
 */
#ifndef SWEEPLS_MODEL_H
#define SWEEPLS_MODEL_H

#include <sweepls/mesh_io.h>
#include <sweepls/msh.h>
#include <sweepls/opencl.h>
#include <sweepls/sweep.h>
#include <sweepls/volume.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sls_model_volume {
  int tag;             /* the 3-D entity */
  char *name;          /* its physical volume's name, else "volume<tag>" */
  sls_status_t status; /* SLS_OK: vol is ready to sweep */
  char *message;       /* why not, when status != SLS_OK ("" when ok) */
  sls_volume_t *vol;   /* the cap, its target and the layers (NULL when failed) */
  size_t *cap_node;    /* [N] model node index of cap node j on layer 0 */
  size_t *target_node; /* [N] the same on layer L */
  size_t *column_node; /* [(L-1) B] boundary node b (vol->boundary[b]) on layer k at (k-1) B + b */
  int target_made;     /* 1 when the target cap was made */
  int *source_surf;    /* [nsource] its source surfaces' tags */
  size_t nsource;
  int *target_surf; /* [ntarget] */
  size_t ntarget;
} sls_model_volume_t;

typedef struct sls_model {
  sls_msh_t *msh; /* the model, grown by the made caps */
  size_t nvolumes;
  sls_model_volume_t *vols; /* in the order of the model's 3-D entities */
  size_t nmade;             /* target caps made */
  size_t nbatches;          /* projection batches those took (one per level of the dependency order) */
} sls_model_t;

/* Prepare every volume of a model for the sweep.
 *   msh [in,out] the model, grown by the made caps; taken over by the
 *                result (destroyed with it, also on error)
 *   opt [in]     tau, precision and log for the made caps' projection
 *                (NULL: defaults)
 *   cl  [in,out] the OpenCL backend for that projection, or NULL for the
 *                reference
 *   out [out]    the prepared model (sls_model_destroy); NULL on error
 * Returns SLS_OK (per-volume failures are in out->vols[v].status), or a
 * whole-call error: SLS_ERR_INVALID_ARGUMENT (msh or out is NULL, no
 * volume, no surfaces), SLS_ERR_NO_MEMORY, or the projector's error. */
sls_status_t sls_model_prepare(sls_msh_t *msh, const sls_options_t *opt, sls_opencl_t *cl, sls_model_t **out);
/* Free a prepared model, its volumes and its msh.
 *   m [in] the model; NULL does nothing */
void sls_model_destroy(sls_model_t *m);

/* The conforming mesh of a model after the sweep.
 *   m     [in]  the prepared model
 *   r     [in]  the sweep result holding its volumes (may be NULL when m
 *               has no volumes)
 *   index [in]  [m->nvolumes]: where volume v is in r, or (size_t)-1 when
 *               it was not swept; a volume whose r->status is not SLS_OK
 *               is left out
 *   out   [out] the mesh (sls_msh_destroy); NULL on error
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (a needed pointer is NULL) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_model_output(const sls_model_t *m, const sls_sweep_result_t *r, const size_t *index, sls_msh_t **out);

/* Append src to dst, shifting src's node, element, entity and physical
 * tags above dst's largest ones when dst has any (*shifted = 1 then).
 *   dst     [in,out] the model appended to
 *   src     [in]     the model appended (copied)
 *   shifted [out]    1 when src's tags were shifted, else 0 (may be NULL)
 * Returns SLS_OK or SLS_ERR_NO_MEMORY; after SLS_ERR_NO_MEMORY dst may
 * hold part of src. */
sls_status_t sls_msh_append(sls_msh_t *dst, const sls_msh_t *src, int *shifted);

/* Add volumes not from a model to a mesh, each a new volume entity with a
 * physical volume group named as the volume, its nodes (new tags) on that
 * entity and its hexes in one block.
 *   dst   [in,out] the mesh added to
 *   vols  [in]     the volumes r was swept from (vols[v] is r's volume v)
 *   r     [in]     the sweep result
 *   which [in]     [n] the volumes to add (those whose r->status is not
 *                  SLS_OK are skipped)
 *   n     [in]     their number
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (a NULL pointer where n > 0, an
 * index >= r->nvolumes, or vols[which[i]] NULL) or SLS_ERR_NO_MEMORY; on
 * an error dst keeps the volumes added before it. */
sls_status_t sls_msh_add_swept_volumes(sls_msh_t *dst, sls_volume_t *const *vols, const sls_sweep_result_t *r,
                                       const size_t *which, size_t n);

/* The volumes of a prepared model that are ready to sweep, for sls_sweep.
 *   m     [in]  the prepared model (may be NULL: none is ready)
 *   vols  [out] [m->nvolumes]: the first *n are filled (still owned by m)
 *   index [out] [m->nvolumes]: volume v's place in vols, or (size_t)-1
 *   n     [out] how many are ready */
void sls_model_ready(const sls_model_t *m, sls_volume_t **vols, size_t *index, size_t *n);

/* The hexahedra of a mesh as an sls_hexmesh_t for the quality and the VTK
 * writers: the nodes some element uses, in the mesh's node order, every
 * type-5 element in block order, cell_volume the entity tag of each,
 * cell_layer its element layer (from the blocks' layer_quads; -1 for hexes
 * that were not swept), and f_shape and shape allocated (zero).
 *   m   [in]  the mesh
 *   out [out] the hexahedra (sls_hexmesh_destroy); NULL on error
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (m or out is NULL) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_msh_hexmesh(const sls_msh_t *m, sls_hexmesh_t **out);

#ifdef __cplusplus
}
#endif
#endif
