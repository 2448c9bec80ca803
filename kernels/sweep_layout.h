/* The sweep's inner-node pass: its per-volume descriptor, its map slots and
 * its buffers, named once for the host (host/src/sweep_cl.c includes this
 * file) and the kernels (the host puts it before kernels/sweep.cl in the
 * program).  Only enums, so that it is both C and OpenCL C.
 *
 * Every offset counts elements of its own array in the chunk's packed
 * arrays; "point" arrays hold 3 reals per element. */
#ifndef SLS_SWEEP_LAYOUT_H
#define SLS_SWEEP_LAYOUT_H

/* desc[SLS_SD_COUNT * v + SLS_SD_...]: volume v of the chunk. */
enum sls_sweep_desc {
  SLS_SD_OUT = 0, /* first output point: inner node jj of layer k (1 <= k <= L-1)
                   * goes to nodes[SLS_SD_OUT + (k-1) Q + jj] */
  SLS_SD_N,       /* cap nodes */
  SLS_SD_Q,       /* inner cap nodes */
  SLS_SD_L,       /* element layers */
  SLS_SD_B,       /* boundary nodes per layer */
  SLS_SD_QIDX,    /* first entry in qidx (cap node of each inner node) */
  SLS_SD_BPOS,    /* first boundary block: layer k's is bpos[3 (BPOS + k B) ..],
                   * B x, then B y, then B z; k = 0 .. L */
  SLS_SD_MAPS,    /* first map slot: slot dir (L-1) + (k-1), dir 0 and 1 */
  SLS_SD_CAPS,    /* first cap node: the source cap, the target cap right after */
  SLS_SD_WEIGHTS, /* first layer weight w_k, k = 0 .. L */
  SLS_SD_RES,     /* first residual row: slot s' has the block res[3 (RES + s' B) ..],
                   * laid out as the boundary blocks */
  SLS_SD_SCRATCH, /* first scratch real (caps mode keeping the weights): inner
                   * node jj's row of B weights is scratch[SCRATCH + jj B ..] */
  SLS_SD_COUNT
};

/* A map slot, SLS_SM_COUNT reals: phi(z) = A (z - c) + e, anchored so that
 * large coordinates cancel before the product.  Caps mode: dir 0 maps the
 * source cap (layer 0) to layer k, dir 1 the target cap (layer L) to layer
 * k.  Advancing: dir 0 maps layer k-1 to k, dir 1 layer k+1 to k. */
enum sls_sweep_map {
  SLS_SM_A = 0,  /* 9: row-major */
  SLS_SM_C = 9,  /* 3 */
  SLS_SM_E = 12, /* 3 */
  SLS_SM_COUNT = 15
};

/* The buffers of a launch, in the order of the kernels' arguments after
 * the first (nitems).  sls_sweep_inner takes advancing, correct and
 * keep_weights after them; sls_sweep_caps4 nothing more. */
enum sls_sweep_buf {
  SLS_SB_ITEM_VOL = 0, /* uint per work-item: its volume in the chunk */
  SLS_SB_ITEM_FIRST,   /* uint per volume: its first work-item */
  SLS_SB_DESC,         /* uint, SLS_SD_COUNT per volume */
  SLS_SB_QIDX,         /* uint per inner node: its cap node */
  SLS_SB_CAPS,         /* points: both caps, relative to the volume's origin */
  SLS_SB_BPOS,         /* reals: boundary blocks */
  SLS_SB_MAPS,         /* reals: SLS_SM_COUNT per slot */
  SLS_SB_RES,          /* reals: residual blocks */
  SLS_SB_WEIGHTS,      /* reals: layer weights */
  SLS_SB_NODES,        /* points: the output, read back (caps mode adds into it) */
  SLS_SB_SCRATCH,      /* reals: kept weights (one real when unused) */
  SLS_SB_COUNT
};

#endif
