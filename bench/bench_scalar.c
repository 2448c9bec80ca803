/* Bench-only scalar steps (see bench_scalar.h). */
#include "bench_scalar.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "reference_internal.h"

#define R double
#define SFX d
#define TINY2 1e-280
#include "bench_scalar_impl.h"
#undef R
#undef SFX
#undef TINY2

#define R float
#define SFX f
#define TINY2 1e-30f
#include "bench_scalar_impl.h"
#undef R
#undef SFX
#undef TINY2

#define ORIENT_MIN 1e-3

/* C (3x3) times the pseudo-inverse of the symmetric S from its SVD (which is
 * its eigen-decomposition, S being positive semi-definite): C V W+ V^T with
 * the rank rule w_k > tau w_0. */
static int mul_pinv(const double C[9], const double S[9], double tau, double out[9])
{
  double U[9], w[3], V[9], inv[3];
  int r, c, k, rank = 0;
  sls_reference_svd3(S, tau, U, w, V);
  for (k = 0; k < 3; k++) {
    int keep = w[0] > 0 && (k == 0 || w[k] > tau * w[0]);
    inv[k] = keep ? 1.0 / w[k] : 0.0;
    rank += keep;
  }
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++) {
      double s = 0;
      for (k = 0; k < 3; k++) {
        const double cv = C[3 * r] * V[k] + C[3 * r + 1] * V[3 + k] + C[3 * r + 2] * V[6 + k];
        s += cv * inv[k] * V[3 * c + k];
      }
      out[3 * r + c] = s;
    }
  return rank;
}

void sls_bench_solve_d(size_t P, double tau, const double *mom, int *status, double *map)
{
  size_t p;
  for (p = 0; p < P; p++) {
    const double *M = mom + SLS_BENCH_MOM * p;
    double *out = map + SLS_BENCH_MAP * p;
    double S[9], C[9], AF[9], U[9], w[3], V[9], ux[3], uy[3], nx[3], ny[3];
    double nax, nay;
    int st = status[p], r = 0, a, c;
    S[0] = M[6];
    S[1] = M[7];
    S[2] = M[8];
    S[3] = M[7];
    S[4] = M[9];
    S[5] = M[10];
    S[6] = M[8];
    S[7] = M[10];
    S[8] = M[11];
    memcpy(C, M + 12, 9 * sizeof(double));
    mul_pinv(C, S, tau, AF);
    sls_reference_svd3(AF, tau, U, w, V);
    if (w[0] > 0)
      for (a = 0; a < 3; a++)
        r += a == 0 || w[a] > tau * w[0];
    nax = sqrt(M[21] * M[21] + M[22] * M[22] + M[23] * M[23]);
    nay = sqrt(M[24] * M[24] + M[25] * M[25] + M[26] * M[26]);
    for (a = 0; a < 3; a++) {
      nx[a] = M[21 + a] / nax;
      ny[a] = M[24 + a] / nay;
    }
    if (st == 0 && r <= 1)
      st = 3;
    if (st == 0 && !(nax > tau * M[27] && nay > tau * M[28]))
      st = 4;
    if (r == 3) {
      memcpy(ux, nx, sizeof ux);
      memcpy(uy, ny, sizeof uy);
    } else {
      double dx = 0, dy = 0;
      for (a = 0; a < 3; a++) {
        ux[a] = V[3 * a + 2];
        uy[a] = U[3 * a + 2];
        dx += ux[a] * nx[a];
        dy += uy[a] * ny[a];
      }
      if (st == 0 && (fabs(dx) < ORIENT_MIN || fabs(dy) < ORIENT_MIN))
        st = 5;
      for (a = 0; a < 3; a++) {
        ux[a] = dx < 0 ? -ux[a] : ux[a];
        uy[a] = dy < 0 ? -uy[a] : uy[a];
      }
    }
    /* STEP 4: A = A_F (I - uX uX^T) + uY uX^T */
    for (a = 0; a < 3; a++) {
      const double h = uy[a] - (AF[3 * a] * ux[0] + AF[3 * a + 1] * ux[1] + AF[3 * a + 2] * ux[2]);
      for (c = 0; c < 3; c++)
        out[3 * a + c] = st == 0 ? AF[3 * a + c] + h * ux[c] : 0.0;
    }
    for (a = 0; a < 3; a++) {
      out[9 + a] = st == 0 ? M[a] : 0.0;
      out[12 + a] = st == 0 ? M[3 + a] : 0.0;
    }
    status[p] = st;
  }
}
