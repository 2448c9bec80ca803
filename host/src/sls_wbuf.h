/* Internal: the writers' output path.  A 1 MiB buffer over the file, an
 * exact 17-digit double formatter (strtod reads every number back bit for
 * bit), and long sections formatted by several threads in blocks that are
 * written in order, so the file is the same as one thread's.  Used by the
 * hex mesh writers (mesh_write.c) and the gmsh model writer (msh_write.c). */
#ifndef SLS_WBUF_H
#define SLS_WBUF_H

#include <sweepls/sweepls.h>

#include <stdint.h>
#include <stdio.h>

#include "sls_io.h"

typedef struct sls_fmt_tab sls_fmt_tab_t; /* powers of ten, built by sls_wb_open */

/* Decimal digits of v at o; returns the count (at most 20). */
size_t sls_fmt_u64(char *o, uint64_t v);
/* x with 17 significant digits in %.17g's layout at o; returns the length
 * (at most 25).  Reads back exactly x; the last digit may differ from
 * printf's correctly rounded one. */
size_t sls_fmt_double(char *o, double x, const sls_fmt_tab_t *t);

typedef struct sls_wbuf {
  FILE *f;
  char *buf;
  size_t n, cap;
  int err;
  sls_fmt_tab_t *tab;
} sls_wbuf_t;
#define SLS_WB_LINE 512 /* room every put below asks for at most */

/* [out] w over the open file f; SLS_ERR_NO_MEMORY when the buffer cannot be had. */
sls_status_t sls_wb_open(sls_wbuf_t *w, FILE *f);
void sls_wb_flush(sls_wbuf_t *w);
/* Flushes and frees; 0 when every write went through. */
int sls_wb_close(sls_wbuf_t *w);
/* At least SLS_WB_LINE bytes of room at the returned pointer; advance w->n
 * by what was written there. */
char *sls_wb_room(sls_wbuf_t *w);
void sls_wb_puts(sls_wbuf_t *w, const char *s);
void sls_wb_printf(sls_wbuf_t *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* n values of a, sep[0] after each but the last, then a newline. */
void sls_wb_doubles(sls_wbuf_t *w, const double *a, size_t n, const char *sep);

/* A section of n lines, line i written by fn(ctx, i, out) (at most maxlen
 * bytes), formatted by up to 8 threads. */
typedef size_t (*sls_wb_line_fn)(const void *ctx, size_t i, char *out, const sls_fmt_tab_t *t);
void sls_wb_lines(sls_wbuf_t *w, size_t n, size_t maxlen, sls_wb_line_fn fn, const void *ctx);

/* Line functions: ctx a double[3 n] (xyz), a double[n] (real), an int[n]
 * (int), a const size_t *tag0 or NULL for 0 (tag: tag0 + i + 1), unused
 * (offset: 8 (i + 1)), an sls_hexline_t (hex), an sls_reals_t
 * (tagged_real: "tag0 + i + 1 value"). */
size_t sls_line_xyz(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);
size_t sls_line_real(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);
size_t sls_line_int(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t); /* ctx an int[n] */
size_t sls_line_tag(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);
size_t sls_line_offset(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);
/* The 8 indices of hex i (+ add), after lead (a fixed prefix) or after the
 * tag tag0 + i + 1 (tagged). */
typedef struct sls_hexline {
  const size_t *hex;
  size_t add;
  const char *lead;
  int tagged;
  size_t tag0;
} sls_hexline_t;
size_t sls_line_hex(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);
/* The line of hex i of that layout with nodes h[8] (add not yet added):
 * what sls_line_hex writes, for writers that make the hexes on the fly. */
size_t sls_put_hex(char *o, const sls_hexline_t *c, size_t i, const size_t *h);
typedef struct sls_reals {
  const double *a;
  size_t tag0;
} sls_reals_t;
size_t sls_line_tagged_real(const void *ctx, size_t i, char *o, const sls_fmt_tab_t *t);

/* longest lines: 3 doubles (3 x 25 + 3); a hex: lead + tag + 8 x 20 + 9 */
#define SLS_WB_LINE_XYZ 80
#define SLS_WB_LINE_HEX 220
#define SLS_WB_LINE_ONE 48

/* The temp file next to path and its buffer, as every writer starts (on
 * failure nothing is left behind). */
sls_status_t sls_writer_open(const char *path, sls_atomic_file_t *a, sls_wbuf_t *w, sls_log_fn log, void *user);
/* Ends a writer: the buffer, then the atomic file (renamed when st is
 * SLS_OK and every write went through, else removed).  Returns st, or the
 * closing error. */
sls_status_t sls_wb_finish(sls_wbuf_t *w, sls_atomic_file_t *a, sls_status_t st, sls_log_fn log, void *user);

#endif
