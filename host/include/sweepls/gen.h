/* Built-in sweep volumes (ALGORITHM.md section 4 and issue 3 item 6).
 *
 *   paper1  the paper's first example: a square cap [-1,1]^2, sweep along z.
 *           The boundary loops are saddles z = t*H + (1-2t)*A*u*v (A = 0.15),
 *           mirrored about the mid plane z = H/2 (the mid loop is planar);
 *           both caps bulge the same way (+z) by C*(1-u^2)(1-v^2), C = 0.4.
 *           All loops are affine images of each other.  With the defaults
 *           H raises min f_shape over F in both modes, F has the higher max
 *           (as in the paper's figure 5).
 *   paper2  the second example: parallel caps z = 0 and z = H with planar
 *           rectangular boundaries [-1.5,1.5]x[-1,1] and a cosine bulge of
 *           height 1.2 layer spacings, the same way on both caps.  The
 *           linking side u = +1.5 is badly parameterised: on inner layer k
 *           its nodes slide by (-1)^k * 0.08 * spacing * (1 - v^2) along the
 *           sweep direction, so the inner loops are slightly non-planar,
 *           bent alternately towards and against the sweep direction (and
 *           every other loop an affine image of its neighbour).  F
 *           flattens the bulge and inverts hexes next to the caps; H keeps
 *           f_shape >= 0.95 when res >= 12 or so (the bulge's slope is
 *           1.2*pi/res; the default is 16).
 *   twist   a square cap with a bulge swept along a 45-degree arc, rotating
 *           by 45 degrees about the path and scaling to 0.7, with unevenly
 *           spaced layers (t_k = s(1+s)/2, s = k/L).
 *   holes   a square with two square holes, a block-structured grid with the
 *           holes cut out; both caps bulge by 0.3*(1-u^2)(1-v^2) (so the
 *           holes' loops are lifted off the outer loop's plane), the target
 *           tilted and turned by 15 degrees about the sweep axis.
 *   rotated the benchmark's volume (issue 5): the unit square [0,1]^2 at z = 0
 *           turned by 90 degrees about the line x = -1, z = 0, through L
 *           layers (defaults res 100, layers 100: 1 M hexes), as gmsh's
 *           Extrude {{0,1,0}, {-1,0,0}, angle} makes it (bench/peers/).
 *   bulk    count volumes cycling through the four above with varied
 *           amplitudes, placed side by side along x; with the defaults
 *           (res 20, layers 25) about 11,000 hexes each, so count 100 gives
 *           about 1.1 M hexes.
 *
 * The linking sides are meshed by transfinite interpolation between the
 * source and target boundary loops ((1-t) S + t T, plus the side's own
 * deformation where described).  The quads are counter-clockwise seen from
 * the side the sweep goes to, so hex (quad at k, quad at k+1) is positive.
 * Layer spacing is chosen close to the cap's cell size (near-cubic hexes).
 */
#ifndef SWEEPLS_GEN_H
#define SWEEPLS_GEN_H

#include <sweepls/volume.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sls_gen_params {
  int layers;    /* element layers L; 0 = the generator's default (10; paper2 16; bulk 25; rotated 100) */
  int res;       /* cells across the cap; 0 = default (10; paper2 16; bulk 20; rotated 100) */
  int count;     /* bulk only: number of volumes; 0 = 10 */
  unsigned seed; /* bulk only: variation of the amplitudes */
} sls_gen_params_t;

/* Set the defaults.
 *   p [out] layers, res and count 0 (each generator's default), seed 1;
 *           NULL does nothing */
void sls_gen_params_init(sls_gen_params_t *p);

/* NULL-terminated list of the names sls_gen accepts.
 * Returns static storage ("paper1", "paper2", "twist", "holes", "bulk",
 * "rotated", NULL). */
const char *const *sls_gen_names(void);

/* Generate the named volumes (analysed, layers filled).
 *   name          [in]  one of sls_gen_names()
 *   p             [in]  the parameters (NULL: defaults)
 *   log, log_user [in]  messages (log may be NULL)
 *   vols          [out] new array of *count volumes, free with
 *                       sls_volume_list_destroy; NULL on failure
 *   count         [out] the number of volumes (1; bulk: its count); 0 on
 *                       failure
 * Returns SLS_OK; SLS_ERR_INVALID_ARGUMENT for a NULL argument, or
 * (logged) for an unknown name or bad parameters (res < 2, layers < 1,
 * count < 1, res above 10^4, layers above 10^5, or sizes beyond 10^8
 * nodes); SLS_ERR_NO_MEMORY, or the error of analysing a volume
 * (logged). */
sls_status_t sls_gen(const char *name, const sls_gen_params_t *p, sls_log_fn log, void *log_user, sls_volume_t ***vols,
                     size_t *count);

#ifdef __cplusplus
}
#endif
#endif
