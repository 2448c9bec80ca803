/* Internal: the hex mesh writers (mesh_write.c) take their data from a
 * source, so that a mesh in memory and a mesh streamed to a spill file
 * (mesh_stream.c) are written by the same code, byte for byte.  A source
 * writes whole sections through the writer's buffer; it reports a failure
 * (a spill that cannot be read back) by setting w->err. */
#ifndef SLS_MESH_WRITE_INTERNAL_H
#define SLS_MESH_WRITE_INTERNAL_H

#include <sweepls/mesh_io.h>
#include <sweepls/mesh_stream.h>

#include "sls_wbuf.h"

enum { SLS_SRC_FSHAPE = 0, SLS_SRC_SHAPE = 1 }; /* reals */
enum { SLS_SRC_VOLUME = 0, SLS_SRC_LAYER = 1 }; /* ints */

typedef struct sls_mesh_src sls_mesh_src_t;
struct sls_mesh_src {
  size_t nnodes, nhex;
  int has_real[2]; /* f_shape, shape */
  int has_int[2];  /* cell_volume, cell_layer */
  double box[6];   /* of the nodes (zero without nodes): the .msh entity box */
  const void *ctx;
  /* every node's line "x y z" */
  void (*xyz)(const sls_mesh_src_t *s, sls_wbuf_t *w);
  /* every hex's line in the layout fmt (fmt->hex unused) */
  void (*hexes)(const sls_mesh_src_t *s, sls_wbuf_t *w, const sls_hexline_t *fmt);
  /* every hex's value of real `which`, tagged tag0 + i + 1 when tagged */
  void (*reals)(const sls_mesh_src_t *s, sls_wbuf_t *w, int which, int tagged, size_t tag0);
  /* every hex's value of int `which` */
  void (*ints)(const sls_mesh_src_t *s, sls_wbuf_t *w, int which);
};

/* The writers of one format: to path (under a temporary name, renamed
 * when complete), or, when f is not NULL, to the open stream f (path then
 * only names it in messages).  part (msh only) NULL for a whole mesh, else
 * the piece of a partitioned mesh it describes. */
sls_status_t sls_src_write_vtk(const char *path, FILE *f, const sls_mesh_src_t *s, sls_log_fn log, void *user);
sls_status_t sls_src_write_vtu(const char *path, FILE *f, const sls_mesh_src_t *s, sls_log_fn log, void *user);
sls_status_t sls_src_write_msh(const char *path, FILE *f, const sls_mesh_src_t *s, const sls_msh_part_t *part,
                               sls_log_fn log, void *user);

#endif
