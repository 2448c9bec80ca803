/* In-memory hexahedral meshes and their files.
 *
 * Writers (format from the extension, every one written under a temporary
 * name in the same folder and renamed on success, doubles with 17
 * significant digits in %.17g's layout, by the library's own formatter:
 * they read back bit for bit; the last digit may differ from printf's):
 *   .vtk  legacy ASCII, version 4.2, classic CELLS / CELL_TYPES (12), so
 *         that gmsh reads it too; cell data f_shape, shape, volume and
 *         sweep_layer when present.
 *   .vtu  VTK XML UnstructuredGrid, ASCII, with the same cell data.
 *   .msh  gmsh 4.1 ASCII: one volume entity, type-5 hexes, node and element
 *         tags 1..n; f_shape and shape as $ElementData when present.
 * Readers (hex cells only; other cells are skipped and counted in the log):
 *   .vtk  legacy ASCII UNSTRUCTURED_GRID: both the classic CELLS layout and
 *         the 5.x OFFSETS / CONNECTIVITY layout; other sections are skipped.
 *         Cell data "sweep_layer" and "volume" (SCALARS, or FIELD arrays
 *         of one component, as meshio writes them) are read into
 *         cell_layer and cell_volume when every value is an int (an array
 *         with another value is left out, logged as info); the other
 *         attributes of POINT_DATA and CELL_DATA are skipped, and the
 *         reading ends at anything that is not an attribute.  A count that
 *         does not match the grid's, or values cut short, is an error.
 *   .msh  gmsh 4.1 and 2.2 ASCII; elements of type 5 (no cell data).
 * Memory grows with the data actually read, never from a header's counts.
 * Errors name the file and line.  The node order is VTK_HEXAHEDRON's,
 * which is gmsh's type 5 too.
 */
#ifndef SWEEPLS_MESH_IO_H
#define SWEEPLS_MESH_IO_H

#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sls_hexmesh {
  size_t nnodes;
  double *nodes; /* [3 * nnodes] */
  size_t nhex;
  size_t *hex;      /* [8 * nhex], 0-based */
  double *f_shape;  /* [nhex] or NULL */
  double *shape;    /* [nhex] or NULL */
  int *cell_volume; /* [nhex] or NULL: the volume (entity tag) of each hex,
                     * written by the VTK writers as cell data "volume" */
  int *cell_layer;  /* [nhex] or NULL: the element layer of each hex (0 at the
                     * source cap, -1 unknown), cell data "sweep_layer" */
} sls_hexmesh_t;

/* Arrays for nnodes nodes and nhex hexes (zeroed); with_quality also
 * allocates f_shape and shape.
 *   nnodes, nhex [in]  the sizes (0 is allowed)
 *   with_quality [in]  non-zero: f_shape and shape too (else NULL);
 *                      cell_volume and cell_layer are always NULL
 *   out          [out] the mesh (sls_hexmesh_destroy); NULL on failure
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (out is NULL) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_hexmesh_new(size_t nnodes, size_t nhex, int with_quality, sls_hexmesh_t **out);
/* Free a mesh and every array it points to (they must come from malloc).
 *   m [in] the mesh; NULL does nothing */
void sls_hexmesh_destroy(sls_hexmesh_t *m);

/* The writers:
 *   path          [in] the file to write (an existing one is replaced
 *                      only when the new one is complete)
 *   m             [in] the mesh; its cell data arrays that are not NULL
 *                      are written as said above
 *   log, log_user [in] messages (log may be NULL)
 * Return SLS_OK; SLS_ERR_INVALID_ARGUMENT when path or m is NULL, path
 * is "", or a hex uses a node >= nnodes (that one logged); nothing is
 * written then;
 * SLS_ERR_IO when the file cannot be created, written or renamed (logged;
 * the temporary file is removed and path is left as it was);
 * SLS_ERR_NO_MEMORY. */

/* By extension (.vtk, .vtu, .msh); SLS_ERR_UNSUPPORTED (logged) for
 * another one. */
sls_status_t sls_hexmesh_write(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user);
sls_status_t sls_hexmesh_write_vtk(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user);
sls_status_t sls_hexmesh_write_vtu(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user);
sls_status_t sls_hexmesh_write_msh(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user);

/* The readers:
 *   path          [in]  the file to read; also the name in messages
 *   log, log_user [in]  messages (log may be NULL)
 *   out           [out] the mesh (sls_hexmesh_destroy); NULL on failure
 * Return SLS_OK; SLS_ERR_IO when the file cannot be opened (logged);
 * SLS_ERR_PARSE (logged with the file and line); SLS_ERR_UNSUPPORTED
 * (logged) for a binary legacy .vtk, a binary .msh or another gmsh
 * version; SLS_ERR_NO_MEMORY; SLS_ERR_INVALID_ARGUMENT when path or out
 * is NULL. */

/* By extension (.vtk, .msh).  The mesh read has no f_shape and shape
 * (NULL); a .vtk's cell_layer and cell_volume as said above (else NULL).
 * SLS_ERR_UNSUPPORTED (logged) for another extension; *out is then left
 * as it was. */
sls_status_t sls_hexmesh_read(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out);
sls_status_t sls_hexmesh_read_vtk(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out);
sls_status_t sls_hexmesh_read_msh(const char *path, sls_log_fn log, void *log_user, sls_hexmesh_t **out);
/* The same from an open stream (not closed); name is used in messages
 * (NULL gives "<input>").  Used by the fuzz targets over fmemopen().
 *   f [in] the stream, read from where it is
 * SLS_ERR_INVALID_ARGUMENT when f or out is NULL. */
sls_status_t sls_hexmesh_read_vtk_stream(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out);
sls_status_t sls_hexmesh_read_msh_stream(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                         sls_hexmesh_t **out);

#ifdef __cplusplus
}
#endif
#endif
