/* Sweep volumes (ALGORITHM.md section 2): the source cap (a quad mesh),
 * the target cap (same connectivity), the number of element layers and the
 * cap's boundary nodes on every inner layer; the boundary loops derived
 * from the quads; the `sweepls-volume 1` text format.
 *
 * File format (one or more volumes one after another in a file; '#' starts
 * a comment that runs to the end of the line; blank lines are ignored):
 *
 *   sweepls-volume 1 [NAME]  # NAME: optional, one word
 *   nodes N                  # N lines: x y z of the source cap nodes
 *   quads F                  # F lines: i j k l, 0-based node indices,
 *                            #   consistently oriented
 *   target                   # N lines: x y z of the target cap nodes,
 *                            #   same numbering
 *   layers L                 # L >= 1 element layers; L-1 "layer" blocks follow
 *   layer                    # B lines: x y z of the cap's boundary nodes on
 *                            #   this layer, in increasing order of their
 *                            #   source-cap node index (layers 1 .. L-1)
 *   end
 *
 * Topology (sls_volume_analyse): an edge used by one quad is a boundary
 * edge, by two quads (in opposite directions) an inner edge; any other use
 * is an error.  Boundary edges, oriented as their quad runs them, are walked
 * into closed loops.  Each loop's pseudo-area (sum of x_i x x_{i+1}) is
 * projected on the cap's vector area (sum of the quads' vector areas): the
 * outer loop has the largest |projection| and runs the quads' way
 * (positive); every hole runs the other way (negative).  This is the
 * convention of ALGORITHM.md 1 (outer counter-clockwise, holes clockwise,
 * seen from the side the normal points to), so the loops can go to the
 * projector as they are.  The same test on the target cap (with the same
 * loops) must classify the loops the same way, else the target does not fit
 * its boundary.
 *
 * Errors are logged as "FILE:LINE: message" (or "NAME: ..." naming the
 * node, quad or edge for volumes not read from a file) and returned as
 * SLS_ERR_PARSE (format) or SLS_ERR_INVALID_ARGUMENT (topology/geometry of
 * a volume built in memory; the reader returns SLS_ERR_PARSE for both).
 */
#ifndef SWEEPLS_VOLUME_H
#define SWEEPLS_VOLUME_H

#include <stdint.h>
#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

/* boundary_index[] entry of a node that is not on the boundary */
#define SLS_NOT_BOUNDARY ((size_t)-1)

typedef struct sls_volume {
  char *name;     /* never NULL after _new; owned */
  size_t nnodes;  /* N: nodes of a cap */
  size_t nquads;  /* F */
  size_t nlayers; /* L >= 1 element layers (L+1 node layers, 0 = source, L = target) */
  double *source; /* [3N] */
  size_t *quads;  /* [4F], 0-based */
  double *target; /* [3N] */
  /* Inner layers' boundary nodes: layer k (1 <= k <= L-1), boundary node b
   * (position in boundary[]) at layers[3 * ((k - 1) * nboundary + b)].
   * NULL until sls_volume_analyse, which allocates it (zeroed) if needed. */
  double *layers;

  /* ---- topology, filled by sls_volume_analyse ---- */
  size_t nboundary;       /* B */
  size_t *boundary;       /* [B] source node indices, increasing */
  size_t *boundary_index; /* [N] position in boundary[] or SLS_NOT_BOUNDARY */
  size_t nloops;          /* 1 outer + holes */
  size_t *loop_ptr;       /* [nloops + 1]: loop l is loop_nodes[loop_ptr[l] .. loop_ptr[l+1]-1] */
  size_t *loop_nodes;     /* [B] node indices in loop order, outer loop first */
  size_t ninner;          /* N - B */
  size_t *inner;          /* [N - B] node indices, increasing */
} sls_volume_t;

/* A volume with room for N nodes, F quads, L layers (arrays zeroed;
 * layers and topology come with sls_volume_analyse).
 *   name                     [in]  copied; NULL gives "volume"
 *   nnodes, nquads, nlayers  [in]  N, F, L
 *   out                      [out] the volume (sls_volume_destroy)
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (out NULL) or SLS_ERR_NO_MEMORY. */
sls_status_t sls_volume_new(const char *name, size_t nnodes, size_t nquads, size_t nlayers, sls_volume_t **out);
/* [in] v: the volume and its arrays freed; NULL does nothing. */
void sls_volume_destroy(sls_volume_t *v);
/* [in] vols, count: destroys count volumes and the array (from the reader
 * or a generator); NULL entries are skipped. */
void sls_volume_list_destroy(sls_volume_t **vols, size_t count);

/* Derive the boundary, loops and inner nodes from quads + source, check the
 * target (finite, same loop classification), and allocate layers when NULL.
 * Errors: a quad index out of range or repeated in a quad, an edge used by
 * more than two quads or twice the same way, a node no quad uses, a
 * boundary node on two loops or a boundary that does not close, a cap with
 * no orientation, a hole running like the outer loop, non-finite
 * coordinates, L < 1.
 *   v             [in,out] the volume: its topology fields are filled
 *   log, log_user [in]     messages (log may be NULL)
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (the first error logged) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_volume_analyse(sls_volume_t *v, sls_log_fn log, void *log_user);

/* Checks the layers' boundary positions are finite (after filling them).
 *   v [in] an analysed volume
 * Returns SLS_OK or SLS_ERR_INVALID_ARGUMENT (the first bad node logged). */
sls_status_t sls_volume_check_layers(const sls_volume_t *v, sls_log_fn log, void *log_user);

/* Position of boundary node b (index into boundary[]) on node layer k,
 * 0 <= k <= L (0: source, L: target).
 *   v [in] an analysed volume;  k, b [in] the layer and boundary position
 * Returns a pointer to x y z inside v, or NULL when out of range. */
const double *sls_volume_boundary_position(const sls_volume_t *v, size_t k, size_t b);

/* Read every volume of a file (analysed and checked).
 *   path          [in]  the file; also the name in messages
 *   log, log_user [in]  messages (log may be NULL)
 *   vols, count   [out] a new array of *count volumes
 *                       (sls_volume_list_destroy); NULL and 0 on failure
 * Returns SLS_OK, SLS_ERR_IO (cannot open), SLS_ERR_PARSE (format or
 * topology, logged as "FILE:LINE: ..."; a file with no volume is one) or
 * SLS_ERR_NO_MEMORY. */
sls_status_t sls_volume_read_file(const char *path, sls_log_fn log, void *log_user, sls_volume_t ***vols,
                                  size_t *count);
/* The same from a stream.
 *   f    [in] read from where it is (not closed)
 *   name [in] used in messages ("FILE:LINE: ...") */
sls_status_t sls_volume_read_stream(FILE *f, const char *name, sls_log_fn log, void *log_user, sls_volume_t ***vols,
                                    size_t *count);

/* ---- one volume at a time (bounded memory), and an index of a file ----
 * The reader gives the volumes of a file one by one, each analysed and
 * checked as sls_volume_read_file does (same messages).  The index finds
 * where each volume starts, reading only the first bytes of every line, so
 * that a process can read just its own share of a big file. */
typedef struct sls_volume_index_entry {
  uint64_t offset;                /* byte offset of the volume's first line */
  size_t line;                    /* that line's number (1-based) */
  size_t index;                   /* the volume's place in the file (0-based; default names are FILE#index+1) */
  size_t nnodes, nquads, nlayers; /* from its "nodes N", "quads F", "layers L" lines (0 when missing:
                                   * reading it then says what is wrong) */
} sls_volume_index_entry_t;

typedef struct sls_volume_reader sls_volume_reader_t;

/* Open path for reading volumes one by one.
 *   out [out] the reader (sls_volume_reader_close)
 * Returns SLS_OK, SLS_ERR_IO (cannot open; logged) or SLS_ERR_NO_MEMORY. */
sls_status_t sls_volume_reader_open(const char *path, sls_log_fn log, void *log_user, sls_volume_reader_t **out);
/* The same over an open stream f, read from where it is (not closed by
 * the reader; sls_volume_reader_seek needs a seekable one).
 *   name [in] used in messages */
sls_status_t sls_volume_reader_open_stream(FILE *f, const char *name, sls_log_fn log, void *log_user,
                                           sls_volume_reader_t **out);
/* The next volume.
 *   out [out] the volume (the caller owns it), or NULL at the end of the file
 * Returns SLS_OK, or the reader's error (logged with the file and line);
 * a file with no volume at all is SLS_ERR_PARSE when its end is reached. */
sls_status_t sls_volume_reader_next(sls_volume_reader_t *r, sls_volume_t **out);
/* Go to the volume an index entry names (the next call reads it).
 *   r  [in,out] a reader over a seekable stream
 *   at [in]     an entry of sls_volume_index_* over the same file
 * Returns SLS_OK or SLS_ERR_IO. */
sls_status_t sls_volume_reader_seek(sls_volume_reader_t *r, const sls_volume_index_entry_t *at);
/* [in,out] r (it may read ahead).  Returns what comes next: 1 a volume
 * header, 0 the end of the file, -1 anything else (sls_volume_reader_next
 * then reports it). */
int sls_volume_reader_at_volume(sls_volume_reader_t *r);
/* [in] r.  Returns the bytes of the file read so far (for progress). */
uint64_t sls_volume_reader_offset(const sls_volume_reader_t *r);
/* [in] r: closed (its file too, unless opened over a stream); NULL does
 * nothing. */
void sls_volume_reader_close(sls_volume_reader_t *r);

/* Index every volume of a file.
 *   entries [out] a new array of *count entries (free()); the first entry
 *                 starts at the file's first content line, the others at
 *                 each "sweepls-volume" line
 * Returns SLS_OK, SLS_ERR_IO, SLS_ERR_NO_MEMORY, or SLS_ERR_PARSE for a
 * file with no content (logged).  The counts are only read, not checked. */
sls_status_t sls_volume_index_file(const char *path, sls_log_fn log, void *log_user, sls_volume_index_entry_t **entries,
                                   size_t *count);
/* The same from an open stream.
 *   f    [in] read from where it is to its end (offsets count from there)
 *   path [in] names it in messages */
sls_status_t sls_volume_index_stream(FILE *f, const char *path, sls_log_fn log, void *log_user,
                                     sls_volume_index_entry_t **entries, size_t *count);

/* Write one volume in the format above, doubles with %.17g.
 *   f [in] the stream (not closed; the caller checks it for errors)
 *   v [in] an analysed volume
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT (f or v NULL, v not analysed)
 * or SLS_ERR_IO (the stream's error flag is set). */
sls_status_t sls_volume_write(FILE *f, const sls_volume_t *v);
/* Write count volumes to path, under a temp name renamed on success.
 *   path          [in] the file (left as it was on failure)
 *   vols, count   [in] analysed volumes
 *   log, log_user [in] messages (log may be NULL)
 * Returns SLS_OK, SLS_ERR_INVALID_ARGUMENT or SLS_ERR_IO (logged). */
sls_status_t sls_volume_write_file(const char *path, sls_volume_t *const *vols, size_t count, sls_log_fn log,
                                   void *log_user);

#ifdef __cplusplus
}
#endif
#endif
