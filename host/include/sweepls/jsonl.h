/* sweepls JSON Lines output: one object per problem per line.
 *
 *   {"problem":"NAME","status":"ok","case":"3a",
 *    "A":[[a11,a12,a13],[a21,a22,a23],[a31,a32,a33]],"t":[t1,t2,t3],
 *    "cX":[..],"cY":[..],"uX":[..],"uY":[..],"sigma":[w1,w2,w3],
 *    "rms":R,"inner":[[x,y,z],...]}
 *
 * uX and uY are null for the cases F and G.  A problem with a non-ok
 * status gets {"problem":..,"status":..,["case":..,]"message":..} and no
 * map fields ("case" only when the status carries one, e.g. "3c").
 * Doubles are printed in the shortest of %.15g, %.16g, %.17g that reads
 * back (strtod) to the same bits; a non-finite value is written as null,
 * never as a bare NaN/Infinity token.  Names are JSON-escaped; bytes that
 * are not valid UTF-8 become U+FFFD.
 */
#ifndef SWEEPLS_JSONL_H
#define SWEEPLS_JSONL_H

#include <stdio.h>

#include <sweepls/sweepls.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Enough for any double printed by sls_jsonl_format_double. */
#define SLS_JSONL_DOUBLE_BUF 32

/* The sls_jsonl_write_* calls return SLS_OK, SLS_ERR_INVALID_ARGUMENT (a
 * needed pointer is NULL; nothing written) or SLS_ERR_IO when the stream is
 * in error after writing (a line may be cut short).  They do not flush f. */

/* Format a double as the lines print it.
 *   x   [in]  the value
 *   buf [out] at least SLS_JSONL_DOUBLE_BUF bytes: the number, NUL-ended;
 *             "null" when x is not finite
 * Returns the length written (without the NUL). */
int sls_jsonl_format_double(double x, char *buf);

/* Write s as a JSON string literal (with the quotes).
 *   f [in,out] the stream
 *   s [in]     a NUL-ended string (NULL is written as "") */
sls_status_t sls_jsonl_write_string(FILE *f, const char *s);

/* A one-sentence explanation of a per-problem status.
 *   s [in] any status
 * Returns static text (never NULL); sls_status_string(s) for a status
 * that is not a per-problem one. */
const char *sls_jsonl_status_message(sls_status_t s);

/* Write the line (with its '\n') of one problem.
 *   f      [in,out] the stream
 *   name   [in]     the problem's name (NULL is written as "")
 *   r      [in]     its result
 *   inner  [in]     the problem's 3*ninner mapped inner points (may be NULL
 *                   when ninner is 0; not written for a non-ok status)
 *   ninner [in]     their number */
sls_status_t sls_jsonl_write_result(FILE *f, const char *name, const sls_result_t *r, const double *inner,
                                    size_t ninner);

/* Write the lines of a whole batch, in input order.
 *   f       [in,out] the stream
 *   b       [in]     the batch (names and inner point counts)
 *   results [in]     [nproblems] as the backends fill them
 *   mapped  [in]     the 3 * ninner mapped inner points of the batch, as
 *                    the backends fill them (may be NULL when it has none)
 * On SLS_ERR_IO the lines stop after the problem that failed. */
sls_status_t sls_jsonl_write_batch(FILE *f, const sls_batch_t *b, const sls_result_t *results, const double *mapped);

#ifdef __cplusplus
}
#endif
#endif
