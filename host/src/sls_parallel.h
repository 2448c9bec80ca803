/* Internal: a parallel loop over the host's cores, for the launchers' host
 * passes over large arrays (the float projector's shift-and-round, copies
 * into and out of pinned staging buffers). */
#ifndef SLS_PARALLEL_H
#define SLS_PARALLEL_H

#include <stddef.h>

/* fn(ctx, i0, i1) on contiguous pieces that cover [0, n), each at least
 * grain long, on up to one thread per online core (at most 16); in the
 * calling thread alone when n < 2 grain or a thread cannot start.  fn must
 * not fail. */
void sls_parallel_for(size_t n, size_t grain, void (*fn)(void *ctx, size_t i0, size_t i1), void *ctx);

#endif
