/* sweepls text batch format: reader and writer.
 *
 * The format (documented in README.md):
 *
 *   sweepls-batch 1
 *   problem NAME            # NAME: one token, no spaces
 *   loop K                  # K lines follow: sx sy sz  tx ty tz
 *   loop K2                 # more loops = holes (a multi-loop)
 *   inner Q                 # Q lines follow: zx zy zz  (optional)
 *   user ux uy uz vx vy vz  # optional: uX and uY for --functional H-user
 *   end
 *
 * '#' starts a comment; blank lines are ignored; numbers are whatever
 * strtod reads (so "nan" and "inf" parse, and give the problem the status
 * bad_value).  One data line per pair / inner point.  Counts are decimal,
 * at most SLS_BATCH_MAX_COUNT.  Nothing is preallocated from a count beyond
 * a modest amount: storage grows with the data actually read.
 *
 * Errors give SLS_ERR_PARSE (or SLS_ERR_IO / SLS_ERR_NO_MEMORY) and a
 * message "FILE:LINE: expected ..." in the caller's buffer.
 */
#ifndef SWEEPLS_BATCH_IO_H
#define SWEEPLS_BATCH_IO_H

#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SLS_BATCH_FORMAT_MAGIC "sweepls-batch"
#define SLS_BATCH_FORMAT_VERSION 1
/* Largest count accepted on a loop / inner line. */
#define SLS_BATCH_MAX_COUNT 1000000000ULL
/* Longest line accepted, in bytes (without the newline). */
#define SLS_BATCH_MAX_LINE 65536
/* Longest problem name accepted, in bytes. */
#define SLS_BATCH_MAX_NAME 256

/* Flags for the readers. */
enum {
  /* Every problem must carry a `user` line (for SLS_FUNCTIONAL_H_USER). */
  SLS_BATCH_READ_REQUIRE_USER = 1u << 0
};

/* Read a batch from a stream.
 *   f        [in]  the stream, read from where it is; not closed
 *   filename [in]  used in messages only (NULL gives "<input>")
 *   flags    [in]  SLS_BATCH_READ_* bits, or 0
 *   out      [out] on success a new batch (destroy it with
 *                  sls_batch_destroy); on failure NULL
 *   err      [out] [errlen]: "" on success; on failure a one-line message
 *                  naming the file and line (may be NULL when errlen is 0)
 *   errlen   [in]  size of err in bytes (0: no message)
 * Returns SLS_OK, SLS_ERR_PARSE, SLS_ERR_IO (a read error) or
 * SLS_ERR_NO_MEMORY, each with its message; SLS_ERR_INVALID_ARGUMENT
 * when f or out is NULL (then nothing is written). */
sls_status_t sls_batch_read_file(FILE *f, const char *filename, unsigned flags, sls_batch_t **out, char *err,
                                 size_t errlen);

/* Same, from len bytes of memory (need not be NUL-terminated).
 *   data [in] [len] the bytes (may be NULL when len is 0)
 *   len  [in] their number
 * The other parameters and the returns are those of sls_batch_read_file
 * (SLS_ERR_INVALID_ARGUMENT when out is NULL, or data is NULL with
 * len > 0). */
sls_status_t sls_batch_read_memory(const char *data, size_t len, const char *filename, unsigned flags,
                                   sls_batch_t **out, char *err, size_t errlen);

/* Open path ("-" = stdin) and read it.
 *   path [in] the file; also the name in messages ("<stdin>" for "-")
 * The other parameters and the returns are those of sls_batch_read_file;
 * SLS_ERR_IO also when the file cannot be opened (err says why), and
 * SLS_ERR_INVALID_ARGUMENT when path or out is NULL. */
sls_status_t sls_batch_read_path(const char *path, unsigned flags, sls_batch_t **out, char *err, size_t errlen);

/* Write a batch in the text format (doubles that read back exactly; NaN
 * and Inf as "nan", "inf").
 *   f         [in,out] the stream written to (not flushed or closed)
 *   b         [in]     the batch
 *   with_user [in]     non-zero: also write a `user` line for every
 *                      problem when the batch has user vectors (zeros where
 *                      a problem set none)
 * Returns SLS_OK; SLS_ERR_INVALID_ARGUMENT when f or b is NULL or a name
 * is not one token of at most SLS_BATCH_MAX_NAME bytes without '#'
 * (nothing written then); SLS_ERR_IO when the stream is in error after
 * writing (part of the batch may have been written). */
sls_status_t sls_batch_write_file(FILE *f, const sls_batch_t *b, int with_user);

#ifdef __cplusplus
}
#endif
#endif
