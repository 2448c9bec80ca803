/* Hex meshes written in bounded memory, and meshes written in pieces.
 *
 * An sls_hexstream_t takes a mesh part by part (the swept volumes of one
 * group after another, each part numbered from 0 as sls_sweep numbers it)
 * and keeps it in compact binary spill files: coordinates (24 bytes a
 * node), qualities (8 or 16 bytes a hex) and, per volume, the hexes of its
 * first layer (the others are those plus k N).  The spill files are made in
 * a folder the caller names (next to the output) and unlinked at once, so
 * they vanish with the process whatever happens.  Once every part is in,
 * sls_hexstream_write writes the mesh as .vtk, .vtu or .msh through the
 * same code as sls_hexmesh_write: the same bytes as the whole mesh written
 * from memory.  The text formats put every coordinate before every hex and
 * their headers need the totals (and .msh the bounding box), which only the
 * last part settles: hence the spill, written as the parts come, at about a
 * fifth of the text's size.
 *
 * Pieces of a mesh split across processes (each holding a run of whole
 * volumes, in order):
 *   .vtu  each piece numbered from 0 on its own; sls_pvtu_write writes the
 *         .pvtu index (ParaView's PUnstructuredGrid) naming them in order,
 *         so the pieces one after another are the whole mesh.
 *   .msh  gmsh's partitioned layout (what gmsh writes with
 *         Mesh.PartitionSplitMeshFiles): volume entity 1 with the whole
 *         mesh's box in $Entities, the piece's partition entity (tag 1 + p,
 *         parent volume 1, partition p) in $PartitionedEntities, and node
 *         and element tags continuing those of the pieces before, so that
 *         gmsh's merge of the pieces is the whole mesh, tag for tag.
 */
#ifndef SWEEPLS_MESH_STREAM_H
#define SWEEPLS_MESH_STREAM_H

#include <sweepls/mesh_io.h>
#include <sweepls/quality.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A piece of a partitioned .msh. */
typedef struct sls_msh_part {
  int part;         /* this piece's partition, 1-based */
  int nparts;       /* how many pieces */
  size_t node_tag0; /* the piece's node tags are node_tag0 + 1, ... */
  size_t elem_tag0; /* its element tags elem_tag0 + 1, ... */
  double box[6];    /* the whole mesh's bounding box (min x y z, max x y z) */
} sls_msh_part_t;

typedef struct sls_hexstream sls_hexstream_t;

enum {
  SLS_HEXSTREAM_SHAPE = 1u << 0,  /* keep shape as well as f_shape (the VTK formats write both) */
  SLS_HEXSTREAM_NO_MESH = 1u << 1 /* keep only f_shape (and the counts and box): nothing to write,
                                   * the summary's second pass only */
};

/* A new, empty stream.
 *   spill_dir [in]  the folder of the spill files (NULL: $TMPDIR, else /tmp)
 *   flags     [in]  SLS_HEXSTREAM_*
 *   out       [out] the stream (sls_hexstream_destroy)
 * Returns SLS_OK, SLS_ERR_IO (no spill file could be made; logged) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_hexstream_new(const char *spill_dir, unsigned flags, sls_log_fn log, void *log_user,
                               sls_hexstream_t **out);
/* [in] s: freed with its spill files; NULL does nothing. */
void sls_hexstream_destroy(sls_hexstream_t *s);

/* Append a part.
 *   s       [in,out] the stream
 *   m       [in]     nvol layered volumes one after another (nodes, hexes
 *                    numbered from 0, f_shape and, with SLS_HEXSTREAM_SHAPE,
 *                    shape); not kept
 *   N, F, L [in]     nvol counts each: volume v has L[v] + 1 layers of N[v]
 *                    nodes and L[v] layers of F[v] hexes; hex (k, q) is hex
 *                    (0, q) plus k N[v] (sls_sweep's numbering)
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (counts that do not add up to
 * m's, a hex outside its volume, a missing quality array) or SLS_ERR_IO. */
sls_status_t sls_hexstream_add(sls_hexstream_t *s, const sls_hexmesh_t *m, size_t nvol, const size_t *N,
                               const size_t *F, const size_t *L);

/* [in] s.  Return the nodes and hexes taken so far. */
size_t sls_hexstream_nnodes(const sls_hexstream_t *s);
size_t sls_hexstream_nhex(const sls_hexstream_t *s);
/* [in] s; [out] box: the nodes' bounding box, min x y z then max x y z
 * (zeros when there is none). */
void sls_hexstream_box(const sls_hexstream_t *s, double box[6]);

/* Pass 2 of a quality summary over the stream's hexes (see quality.h).
 *   s    [in,out] the stream (its quality spill is read back)
 *   a    [in,out] the accumulator of pass 1, given sum (f - mean)^2
 *   mean [in]     sls_quality_acc_mean of the whole mesh
 * Returns SLS_OK or SLS_ERR_IO. */
sls_status_t sls_hexstream_quality_dev(sls_hexstream_t *s, sls_quality_acc_t *a, double mean);

/* Write the mesh by path's extension: .vtk, .vtu (f_shape and, when kept,
 * shape as cell data when with_quality) or .msh (the mesh alone; part NULL
 * for a whole mesh, else the piece it describes).  Written under a
 * temporary name and renamed when complete, as sls_hexmesh_write does.
 *   s            [in,out] the stream, every part in (its spill is read back)
 *   path         [in]     the file (left as it was on failure)
 *   with_quality [in]     non-zero: the VTK formats carry the qualities
 *   part         [in]     NULL, or the piece of a partitioned .msh
 * Returns SLS_OK, SLS_ERR_IO, SLS_ERR_UNSUPPORTED (another extension),
 * each logged. */
sls_status_t sls_hexstream_write(sls_hexstream_t *s, const char *path, int with_quality, const sls_msh_part_t *part,
                                 sls_log_fn log, void *log_user);

/* The same to an open stream f (not closed; the caller checks it), in the
 * format of name's extension; name is used in messages.  For a writer that
 * publishes the file itself (an MPI rank linking its piece in place once
 * every rank has written).
 *   f    [in] the open stream, written from where it is
 *   name [in] its format by extension, and its name in messages */
sls_status_t sls_hexstream_write_stream(sls_hexstream_t *s, FILE *f, const char *name, int with_quality,
                                        const sls_msh_part_t *part, sls_log_fn log, void *log_user);

/* The same piece layout from a mesh in memory.
 *   path [in] the piece's file;  m [in] the piece's mesh;  part [in] where
 *             it sits in the whole
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT, SLS_ERR_IO or SLS_ERR_NO_MEMORY. */
sls_status_t sls_hexmesh_write_msh_part(const char *path, const sls_hexmesh_t *m, const sls_msh_part_t *part,
                                        sls_log_fn log, void *log_user);

/* The cell arrays the pieces of a .pvtu carry. */
enum {
  SLS_PVTU_QUALITY = 1u << 0, /* f_shape and shape (Float64) */
  SLS_PVTU_VOLUME = 1u << 1,  /* volume (Int32) */
  SLS_PVTU_LAYER = 1u << 2    /* sweep_layer (Int32) */
};

/* The .pvtu index of npieces .vtu pieces, written under a temporary name
 * and renamed.
 *   path              [in] the index file
 *   pieces, npieces   [in] the pieces' paths relative to the index's folder,
 *                          in order
 *   cell_data         [in] the cell arrays they carry (SLS_PVTU_*)
 *   log, log_user     [in] messages (log may be NULL)
 * Returns SLS_OK, SLS_ERR_IO or SLS_ERR_INVALID_ARGUMENT (a piece name with
 * a quote, '<', '>' or '&'). */
sls_status_t sls_pvtu_write(const char *path, const char *const *pieces, size_t npieces, unsigned cell_data,
                            sls_log_fn log, void *log_user);

#ifdef __cplusplus
}
#endif
#endif
