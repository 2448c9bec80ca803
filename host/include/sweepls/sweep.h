/* Sweeping volumes into hexahedral meshes (ALGORITHM.md section 2).
 *
 * All layer projections of all volumes go to the projector as one batch
 * (2 (L-1) problems per volume: caps mode fits source->k and target->k,
 * advancing mode k-1->k and k+1->k).  Then one pass places every inner node
 * of every layer: map application, boundary error correction (inverse
 * squared distance) and the blend of the two fronts with the arc-length
 * weights.  With an sls_opencl_t that pass is one kernel launch (per chunk
 * of volumes that fits the device); without, scalar C in double.
 */
#ifndef SWEEPLS_SWEEP_H
#define SWEEPLS_SWEEP_H

#include <sweepls/opencl.h>
#include <sweepls/sweepls.h>
#include <sweepls/volume.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sls_sweep_mode {
  SLS_SWEEP_CAPS = 0, /* weighted projection from both caps (default) */
  SLS_SWEEP_ADVANCING /* layer by layer from both caps, blended */
} sls_sweep_mode_t;

typedef void (*sls_progress_fn)(void *user, const char *stage, double fraction);

typedef struct sls_sweep_options {
  sls_options_t proj;       /* functional, tau, precision, log, device_mem_cap */
  sls_sweep_mode_t mode;    /* default SLS_SWEEP_CAPS */
  int correction;           /* boundary error correction, default 1 */
  sls_progress_fn progress; /* may be NULL */
  void *progress_user;
} sls_sweep_options_t;

/* [out] opt: the defaults (caps mode, correction on, no progress, and
 * sls_options_init's projector options). */
void sls_sweep_options_init(sls_sweep_options_t *opt);

/* The swept mesh of every volume.  Node numbering: volume by volume; inside
 * volume v, node (k, j) (layer k, cap node j) is node_off[v] + k*N + j.
 * Hexes: by volume, then layer, then quad; 8 nodes each in VTK_HEXAHEDRON /
 * gmsh type-5 order, orientation fixed once per volume. */
typedef struct sls_sweep_result {
  size_t nvolumes;
  size_t nnodes;
  double *nodes; /* [3 nnodes] */
  size_t nhexes;
  size_t *hexes;        /* [8 nhexes] */
  size_t *node_off;     /* [nvolumes + 1] */
  size_t *hex_off;      /* [nvolumes + 1] */
  sls_status_t *status; /* [nvolumes]: SLS_OK, or the status of the first failed layer fit */
  size_t *failed_layer; /* [nvolumes]: the layer k of that fit (0 when ok) */
  int *reversed;        /* [nvolumes]: 1 when the quads were reversed for positive volumes */
  double *weights;      /* arc-length layer weights w_k, [sum over volumes of L+1] */
  size_t nproblems;     /* layer fits made */
} sls_sweep_result_t;

/* Sweep count volumes.
 *   vols, count [in]  the volumes, each analysed (sls_volume_analyse) and with
 *                     its layers filled; count 0 gives an empty result
 *   opt         [in]  options; NULL: sls_sweep_options_init's defaults
 *   cl          [in]  the OpenCL projector and launcher; NULL runs the scalar
 *                     reference route
 *   out         [out] the result (sls_sweep_result_destroy); NULL on failure
 * Returns SLS_OK even when volumes fail: a volume whose layer fit fails has
 * its status and failed_layer in the result and NaN inner nodes, and the
 * others are swept.  The call itself fails only as a whole:
 * SLS_ERR_INVALID_ARGUMENT (out NULL, a NULL or unanalysed volume, L < 1,
 * missing layers), SLS_ERR_NO_MEMORY, or the device's SLS_ERR_BUILD,
 * SLS_ERR_OPENCL or SLS_ERR_DEVICE_MEMORY (logged through opt->proj.log). */
sls_status_t sls_sweep(sls_volume_t *const *vols, size_t count, const sls_sweep_options_t *opt, sls_opencl_t *cl,
                       sls_sweep_result_t **out);
/* [in] r: the result and all its arrays freed; NULL does nothing. */
void sls_sweep_result_destroy(sls_sweep_result_t *r);
/* The same as sls_sweep, its messages numbering vols[v] as first + v (a
 * long list swept in groups names each volume by its place in the list).
 *   first [in] the place of vols[0] in the caller's list (0-based) */
sls_status_t sls_sweep_numbered(sls_volume_t *const *vols, size_t count, size_t first, const sls_sweep_options_t *opt,
                                sls_opencl_t *cl, sls_sweep_result_t **out);

/* About how many bytes sweeping v takes at its peak, with its mesh and
 * qualities: the volume, the batch of its layer fits and their results,
 * the inner nodes, the nodes and hexes, and (opencl != 0) the device's
 * copies, which on a CPU device are host memory too.  A model fitted to
 * measured peaks (bench/README.md, "Streaming"); for grouping volumes
 * under a memory budget.
 *   v      [in] an analysed volume
 *   opencl [in] non-zero when the OpenCL route will sweep it
 * Returns the estimate in bytes. */
size_t sls_sweep_estimate_bytes(const sls_volume_t *v, int opencl);

/* Arc-length weights of one volume: w[k], k = 0..L (w[0] = 0, w[L] = 1):
 * the mean over boundary nodes of the normalised arc length along the
 * node's linking-side column from layer 0 to layer k.
 *   v [in]  an analysed volume with its layers filled
 *   w [out] L + 1 doubles */
void sls_sweep_layer_weights(const sls_volume_t *v, double *w);

#ifdef __cplusplus
}
#endif
#endif
