/* Internal: what the sweep pipeline hands to its inner-node pass. */
#ifndef SLS_SWEEP_INTERNAL_H
#define SLS_SWEEP_INTERNAL_H

#include <sweepls/sweep.h>

#include <sweepls/opencl.h>

typedef struct sls_sweep_plan {
  sls_volume_t *const *vols;
  size_t count;
  sls_sweep_mode_t mode;
  int correction;
  /* per volume v: fit slots slot_off[v] .. (2 (L-1) of them: dir*(L-1) + k-1),
   * residual rows res_off[v] .. (B per slot), weights w_off[v] .. (L+1),
   * inner output points out_off[v] .. ((L-1) Q, layer-major) */
  size_t *slot_off, *res_off, *w_off, *out_off;
  double *maps;    /* 15 per slot: A (9), c (3), e (3); phi(z) = A (z - c) + e */
  double *res;     /* 3 per residual row */
  double *weights; /* w_k */
} sls_sweep_plan_t;

/* The inner-node pass on the device: fills out (3 per inner output point). */
sls_status_t sls_sweep_inner_cl(sls_opencl_t *cl, const sls_sweep_plan_t *pl, const sls_options_t *opt, double *out);

#endif
