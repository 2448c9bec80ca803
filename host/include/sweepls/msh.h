/* gmsh models in memory: what a .msh file holds (its entities with their
 * topology and physical groups, nodes with their tags and entities,
 * element blocks, periodic links), its reader and its writer.
 *
 * Reader (sls_msh_read_file / _stream): MSH 4.1 ASCII and binary (data
 * size 8, either byte order), MSH 2.2 ASCII.  Sections read: $MeshFormat,
 * $PhysicalNames, $Entities, $Nodes, $Elements, $Periodic; any other
 * section is skipped.  A 2.2 file has no $Entities: its entities are made
 * from the elements' elementary tags (with no bounding entities; a single
 * volume is assumed by the sweep, see model.h) and each node is put on the
 * lowest-dimensional entity whose elements use it.  Counts in headers are
 * checked against the bytes left in the file before anything is
 * allocated for them.  Errors are logged as "FILE:LINE: ..." (ASCII) or
 * "FILE: byte N: ..." (binary) and returned as SLS_ERR_PARSE, or
 * SLS_ERR_UNSUPPORTED for another format version or data size.
 *
 * Writer (sls_msh_write_file): MSH 4.1 ASCII, nodes and coordinates in
 * 17 significant digits (read back bit for bit), under a temporary name
 * renamed when complete.  Only the nodes some element uses are written.
 */
#ifndef SWEEPLS_MSH_H
#define SWEEPLS_MSH_H

#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

/* gmsh element types the sweep uses (the reader knows the node counts of
 * types 1..31, 92 and 93). */
#define SLS_MSH_LINE 1
#define SLS_MSH_TRIANGLE 2
#define SLS_MSH_QUAD 3
#define SLS_MSH_HEX 5
#define SLS_MSH_POINT 15

typedef struct sls_msh_entity {
  int tag;
  double box[6]; /* min x y z, max x y z (a point: its x y z twice) */
  size_t nphys;
  int *phys; /* [nphys] physical tags */
  size_t nbound;
  int *bound; /* [nbound] signed tags of the bounding entities (dimension - 1) */
} sls_msh_entity_t;

typedef struct sls_msh_physical {
  int dim;
  int tag;
  char *name; /* never NULL ("" when the file gives none) */
} sls_msh_physical_t;

typedef struct sls_msh_block {
  int dim, tag; /* the entity the elements are on */
  int type;     /* gmsh element type */
  size_t nper;  /* nodes per element */
  size_t count;
  size_t *etag;       /* [count] element tags */
  size_t *nodes;      /* [count * nper] node indices (0-based, into the node arrays) */
  size_t where;       /* line (ASCII) or byte offset (binary) of the block, for messages */
  size_t layer_quads; /* a swept volume's hexes: hex i is on element layer i / layer_quads; 0 otherwise */
} sls_msh_block_t;

typedef struct sls_msh_periodic {
  int dim, tag, master;
  size_t npairs;
  size_t *pairs; /* [2 npairs] node indices: node, its master's node */
} sls_msh_periodic_t;

typedef struct sls_msh {
  char *name;     /* the file's name, for messages */
  double version; /* 4.1 or 2.2 */
  int binary;
  int has_entities; /* 0 for 2.2: entities made from the elements */
  size_t nnodes;
  size_t *node_tag; /* [nnodes] */
  double *xyz;      /* [3 nnodes] */
  int *node_dim;    /* [nnodes] entity of each node: dimension (-1: none) */
  int *node_ent;    /* [nnodes] and tag */
  size_t nent[4];
  sls_msh_entity_t *ent[4]; /* entities by dimension, in file order */
  size_t nphys;
  sls_msh_physical_t *phys;
  size_t nblocks;
  sls_msh_block_t *blocks;
  size_t nperiodic;
  sls_msh_periodic_t *periodic;
} sls_msh_t;

/* An empty model (version 4.1, with entities).
 *   name [in]  copied; NULL gives "model"
 *   out  [out] the model (sls_msh_destroy); NULL on failure
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (out is NULL) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_msh_new(const char *name, sls_msh_t **out);
/* Free a model and everything it holds.
 *   m [in] the model; NULL does nothing */
void sls_msh_destroy(sls_msh_t *m);

/* Read a .msh file.
 *   path          [in]  the file; also the name in messages
 *   log, log_user [in]  messages (log may be NULL)
 *   out           [out] the model (destroy with sls_msh_destroy); NULL on
 *                       error
 * Returns SLS_OK, SLS_ERR_IO (cannot open, or a read error), SLS_ERR_PARSE
 * or SLS_ERR_UNSUPPORTED (logged with the file and line or byte),
 * SLS_ERR_NO_MEMORY, or SLS_ERR_INVALID_ARGUMENT (path or out is NULL). */
sls_status_t sls_msh_read_file(const char *path, sls_log_fn log, void *log_user, sls_msh_t **out);
/* The same from an open stream.
 *   f    [in] the stream, read to its end; not closed
 *   name [in] used in messages (NULL gives "<input>")
 * The other parameters and the returns are those of sls_msh_read_file. */
sls_status_t sls_msh_read_stream(FILE *f, const char *name, sls_log_fn log, void *log_user, sls_msh_t **out);
/* The same from memory.
 *   data [in] [len] the file's bytes (may be NULL when len is 0)
 *   len  [in] their number
 * The other parameters and the returns are those of sls_msh_read_stream
 * (SLS_ERR_INVALID_ARGUMENT when out is NULL, or data is NULL with
 * len > 0). */
sls_status_t sls_msh_read_memory(const char *data, size_t len, const char *name, sls_log_fn log, void *log_user,
                                 sls_msh_t **out);

/* Whether a file is a gmsh file.
 *   path [in] the file (may be NULL; "-" is never one)
 * Returns 1 when the file's first line is "$MeshFormat", else 0 (also
 * when it cannot be opened). */
int sls_msh_file_is_msh(const char *path);

/* Lookups.  m [in] the model (may be NULL: nothing is found).
 * sls_msh_entity returns the entity (dim, tag), or NULL; the pointer is
 * valid until an entity of that dimension is added.
 * sls_msh_physical_name returns the name of physical group (dim, tag)
 * (owned by m), or NULL. */
const sls_msh_entity_t *sls_msh_entity(const sls_msh_t *m, int dim, int tag);
const char *sls_msh_physical_name(const sls_msh_t *m, int dim, int tag);
/* Returns the largest node tag, resp. element tag (0 for none).
 *   m [in] the model (may be NULL) */
size_t sls_msh_max_node_tag(const sls_msh_t *m);
size_t sls_msh_max_element_tag(const sls_msh_t *m);

/* The editing calls below return SLS_OK, SLS_ERR_INVALID_ARGUMENT (m or a
 * needed array is NULL, or a size out of range) or SLS_ERR_NO_MEMORY; on
 * failure the model holds what it held before.  They check no tags and no
 * node indices. */

/* Append n nodes, all on one entity.
 *   m         [in,out] the model
 *   n         [in]     the number of nodes
 *   tags, xyz [in]     [n] tags and [3 n] coordinates, copied (may be NULL
 *                      when n is 0)
 *   dim, ent  [in]     the entity of every new node (dim -1: none)
 *   first     [out]    the index of the first new node (may be NULL) */
sls_status_t sls_msh_add_nodes(sls_msh_t *m, size_t n, const size_t *tags, const double *xyz, int dim, int ent,
                               size_t *first);
/* Room for n more nodes: the arrays grow once, m->nnodes grows by n and
 * *first is the index of the first new node; the caller fills node_tag,
 * xyz, node_dim and node_ent from there.
 *   m     [in,out] the model
 *   n     [in]     the number of nodes
 *   first [out]    the index of the first new node */
sls_status_t sls_msh_grow_nodes(sls_msh_t *m, size_t n, size_t *first);
/* Append an element block that takes over etag [count] and nodes [count
 * nper] (malloc'ed; freed with the model, and on failure).
 *   m           [in,out] the model
 *   dim, tag    [in]     the entity the elements are on
 *   type, nper  [in]     gmsh element type and its nodes per element
 *                        (nper 0 is an invalid argument)
 *   count       [in]     the number of elements
 *   etag, nodes [in]     taken over: the caller must not use or free
 *                        them afterwards, whatever the return */
sls_status_t sls_msh_take_block(sls_msh_t *m, int dim, int tag, int type, size_t nper, size_t count, size_t *etag,
                                size_t *nodes);
/* Append an element block (arrays copied; where = 0).
 *   m             [in,out] the model
 *   dim .. count  [in]     as for sls_msh_take_block
 *   etag, nodes   [in]     [count] and [count nper], copied (may be NULL
 *                          when count is 0) */
sls_status_t sls_msh_add_block(sls_msh_t *m, int dim, int tag, int type, size_t nper, size_t count, const size_t *etag,
                               const size_t *nodes);
/* Remove block b (the later ones move down by one).
 *   m [in,out] the model (may be NULL)
 *   b [in]     the block's index; one out of range does nothing */
void sls_msh_remove_block(sls_msh_t *m, size_t b);
/* Append an entity.
 *   m   [in,out] the model
 *   dim [in]     its dimension, 0..3
 *   e   [in]     the entity; phys and bound are copied */
sls_status_t sls_msh_add_entity(sls_msh_t *m, int dim, const sls_msh_entity_t *e);
/* Append a physical name.
 *   m        [in,out] the model
 *   dim, tag [in]     the physical group
 *   name     [in]     copied (NULL gives "") */
sls_status_t sls_msh_add_physical(sls_msh_t *m, int dim, int tag, const char *name);

/* Write as MSH 4.1 ASCII (see above).  Nodes no element uses are left
 * out, and periodic pairs that name them.
 *   path          [in] ending in .msh or not: the format is always MSH 4.1
 *   m             [in] the model
 *   log, log_user [in] messages (log may be NULL)
 * Returns SLS_OK; SLS_ERR_IO (logged; the temporary file is removed and
 * path is left as it was); SLS_ERR_INVALID_ARGUMENT (path or m is NULL,
 * or an element uses a node out of range, logged; nothing written);
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_msh_write_file(const char *path, const sls_msh_t *m, sls_log_fn log, void *log_user);

/* Nodes per element of a gmsh type.
 *   type [in] the gmsh element type
 * Returns the count for types 1..31, 92 and 93, 0 when unknown. */
size_t sls_msh_type_nodes(int type);

#ifdef __cplusplus
}
#endif
#endif
