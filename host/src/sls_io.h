/* Internal I/O helpers shared by the file modules (volume, quality,
 * mesh_io): formatted logging through the caller's callback, a line reader
 * and tokenizer that track line numbers, and an atomic file writer (temp
 * name in the same folder, renamed on success). */
#ifndef SLS_IO_H
#define SLS_IO_H

#include <sweepls/sweepls.h>

#include <stdio.h>

/* printf-style message through the callback (nothing when log is NULL). */
void sls_io_logf(sls_log_fn log, void *user, sls_log_level_t level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* ---- reading ------------------------------------------------------- */
typedef struct sls_reader {
  FILE *f;
  const char *name; /* file name for messages */
  char *buf;        /* current line, NUL-terminated, newline stripped */
  size_t cap;
  size_t line; /* number of the current line (1-based), 0 before the first */
  char *pos;   /* tokenizer position inside buf */
  int eof;
  int oom; /* a line could not be stored */
} sls_reader_t;

void sls_reader_init(sls_reader_t *r, FILE *f, const char *name);
void sls_reader_free(sls_reader_t *r);
/* Next raw line into r->buf; 1 when read, 0 at end of file (or on oom). */
int sls_reader_line(sls_reader_t *r);
/* Next line that is not blank; '#' starts a comment when hash_comments.
 * The comment is cut off.  Leading blanks are skipped in the returned
 * pointer; 0 at end of file. */
int sls_reader_content_line(sls_reader_t *r, int hash_comments, char **text);
/* Next whitespace-separated token, crossing lines; NULL at end of file.
 * The token is NUL-terminated in place (valid until the next call). */
char *sls_reader_token(sls_reader_t *r);
/* Drop what is left of the current line for the tokenizer. */
void sls_reader_skip_line(sls_reader_t *r);

/* Strict number parsing of a whole token. */
int sls_parse_double(const char *s, double *out);
int sls_parse_size(const char *s, size_t *out); /* non-negative integer */
int sls_parse_long(const char *s, long long *out);

/* Growable array: make room for need elements of elem bytes. 0 on success. */
int sls_grow(void **arr, size_t *cap, size_t need, size_t elem);

/* ---- atomic writing ------------------------------------------------ */
typedef struct sls_atomic_file {
  FILE *f;
  char *tmp;
  char *path;
} sls_atomic_file_t;

/* Opens a new temp file next to path.  SLS_ERR_IO (logged) on failure. */
sls_status_t sls_atomic_open(sls_atomic_file_t *a, const char *path, sls_log_fn log, void *user);
/* ok != 0: close, check for write errors and rename onto path.
 * ok == 0: close and remove the temp file.  Returns SLS_OK or SLS_ERR_IO. */
sls_status_t sls_atomic_close(sls_atomic_file_t *a, int ok, sls_log_fn log, void *user);

/* Lower-case extension of path including the dot ("" when none), into out. */
void sls_path_ext(const char *path, char *out, size_t cap);

#endif
