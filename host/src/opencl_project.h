/* Internal: the projector's launcher in steps, shared by
 * sls_project_opencl (opencl_project.c) and the bench's stage hooks
 * (opencl_stage.c), so that both run the same packing, kernels and
 * arguments.
 *
 * A run over a batch is planned into chunks of whole problems (each fits
 * the device memory budget).  Chunk c is packed and uploaded into buffer
 * set c mod nsets, its kernels are launched, its results downloaded, and
 * finishing it unpacks them into the caller's results and mapped points.
 *
 * Transfers: on a device that shares host memory the kernels work on the
 * caller's arrays in place (zero-copy, one set).  Otherwise, or with
 * SWEEPLS_TRANSFER=pipeline, two sets and three queues overlap the upload
 * of chunk c+1, the kernels of chunk c and the download of chunk c-1,
 * through pinned host staging buffers. */
#ifndef SLS_OPENCL_PROJECT_H
#define SLS_OPENCL_PROJECT_H

#include "opencl_layer.h"

typedef enum sls_cl_stage {
  SLS_CL_STAGE_MOMENTS = 0, /* sls_moments (+ _tail) and sls_combine */
  SLS_CL_STAGE_SOLVE,       /* sls_solve_<functional> */
  SLS_CL_STAGE_RESIDUAL,    /* sls_residual (+ _tail) */
  SLS_CL_STAGE_APPLY,       /* sls_apply (+ _tail) */
  SLS_CL_STAGE_COUNT,
  SLS_CL_STAGE_ALL = SLS_CL_STAGE_COUNT
} sls_cl_stage_t;

/* The most launches one stage (or all of them) enqueues for a chunk. */
#define SLS_CL_RUN_MAX_EVENTS 8

typedef struct sls_cl_run sls_cl_run_t;

/* Validate the call, pick the program and the segment shapes, plan the
 * chunks.  one_chunk: SLS_ERR_DEVICE_MEMORY unless the batch fits one
 * chunk (the stage hooks).  results [nproblems] and mapped [3 ninner] are
 * where finishing a chunk writes. */
sls_status_t sls_cl_run_new(sls_opencl_t *cl, const sls_batch_view_t *b, const sls_options_t *opt,
                            sls_result_t *results, double *mapped, int one_chunk, sls_cl_run_t **out);
size_t sls_cl_run_nchunks(const sls_cl_run_t *r);
/* 1 when chunks overlap (pipelined transfers). */
int sls_cl_run_pipelined(const sls_cl_run_t *r);
/* Bytes of a coordinate in the device's x, y, z and mapped arrays. */
size_t sls_cl_run_io_bytes(const sls_cl_run_t *r);
/* Pack chunk c into its set and enqueue the upload. */
sls_status_t sls_cl_run_upload(sls_cl_run_t *r, size_t c);
/* Enqueue chunk c's kernels of one stage, or all of them; ev (may be
 * NULL) gets the launches' events (up to SLS_CL_RUN_MAX_EVENTS, *nev of
 * them; the caller releases them). */
sls_status_t sls_cl_run_launch(sls_cl_run_t *r, size_t c, sls_cl_stage_t stage, cl_event *ev, size_t *nev);
/* Enqueue the download of chunk c's results. */
sls_status_t sls_cl_run_download(sls_cl_run_t *r, size_t c);
/* Wait for chunk c's download and unpack it. */
sls_status_t sls_cl_run_finish(sls_cl_run_t *r, size_t c);
/* Wait until every command the run enqueued (on every queue) is done. */
sls_status_t sls_cl_run_sync(sls_cl_run_t *r);
/* Waits for everything the run enqueued, then frees it. */
void sls_cl_run_free(sls_cl_run_t *r);

#endif
