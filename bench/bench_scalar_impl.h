/* Included twice by bench_scalar.c with R = double / float and SFX = d / f. */
#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(name, SFX)

void FN(sls_bench_moments_)(size_t P, const size_t *loop_ptr, const size_t *pair_ptr, const R *x, const R *y, R *mom,
                            int *status)
{
  size_t p, l, i;
  for (p = 0; p < P; p++) {
    const size_t lb = loop_ptr[p], le = loop_ptr[p + 1], ib = pair_ptr[lb], ie = pair_ptr[le];
    const size_t m = ie - ib;
    R o[6] = {0, 0, 0, 0, 0, 0}, s[6] = {0, 0, 0, 0, 0, 0}, xx[6] = {0}, yx[9] = {0};
    R ax[3] = {0, 0, 0}, ay[3] = {0, 0, 0}, qy = 0, inv;
    R *M = mom + SLS_BENCH_MOM * p;
    int st = 0, fin = 1, a;
    if (m < 3 || le == lb)
      st = 1;
    for (l = lb; l < le; l++)
      if (pair_ptr[l + 1] - pair_ptr[l] < 3)
        st = 1;
    if (m > 0)
      for (a = 0; a < 3; a++) {
        o[a] = x[3 * ib + a];
        o[3 + a] = y[3 * ib + a];
      }
    for (i = ib; i < ie; i++)
      for (a = 0; a < 3; a++) {
        fin &= isfinite(x[3 * i + a]) && isfinite(y[3 * i + a]);
        s[a] += x[3 * i + a] - o[a];
        s[3 + a] += y[3 * i + a] - o[3 + a];
      }
    if (!fin && st == 0)
      st = 2;
    inv = m ? (R)1 / (R)m : (R)0;
    for (a = 0; a < 6; a++)
      s[a] *= inv;
    for (l = lb; l < le; l++) {
      const size_t b0 = pair_ptr[l], b1 = pair_ptr[l + 1];
      R ph[3] = {0, 0, 0}, pg[3] = {0, 0, 0};
      if (b1 > b0)
        for (a = 0; a < 3; a++) {
          ph[a] = (x[3 * (b1 - 1) + a] - o[a]) - s[a];
          pg[a] = (y[3 * (b1 - 1) + a] - o[3 + a]) - s[3 + a];
        }
      for (i = b0; i < b1; i++) {
        R h[3], g[3];
        for (a = 0; a < 3; a++) {
          h[a] = (x[3 * i + a] - o[a]) - s[a];
          g[a] = (y[3 * i + a] - o[3 + a]) - s[3 + a];
        }
        xx[0] += h[0] * h[0];
        xx[1] += h[0] * h[1];
        xx[2] += h[0] * h[2];
        xx[3] += h[1] * h[1];
        xx[4] += h[1] * h[2];
        xx[5] += h[2] * h[2];
        for (a = 0; a < 3; a++) {
          yx[3 * a] += g[a] * h[0];
          yx[3 * a + 1] += g[a] * h[1];
          yx[3 * a + 2] += g[a] * h[2];
        }
        ax[0] += ph[1] * h[2] - ph[2] * h[1];
        ax[1] += ph[2] * h[0] - ph[0] * h[2];
        ax[2] += ph[0] * h[1] - ph[1] * h[0];
        ay[0] += pg[1] * g[2] - pg[2] * g[1];
        ay[1] += pg[2] * g[0] - pg[0] * g[2];
        ay[2] += pg[0] * g[1] - pg[1] * g[0];
        qy += g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        for (a = 0; a < 3; a++) {
          ph[a] = h[a];
          pg[a] = g[a];
        }
      }
    }
    for (a = 0; a < 6; a++)
      M[a] = o[a] + s[a];
    for (a = 0; a < 6; a++)
      M[6 + a] = xx[a];
    for (a = 0; a < 9; a++)
      M[12 + a] = yx[a];
    for (a = 0; a < 3; a++) {
      M[21 + a] = ax[a];
      M[24 + a] = ay[a];
    }
    M[27] = (xx[0] + xx[3] + xx[5]) * inv;
    M[28] = qy * inv;
    M[29] = (R)m;
    status[p] = st;
  }
}

void FN(sls_bench_apply_)(size_t P, const size_t *inner_ptr, const R *z, const int *status, const R *map, R *out,
                          int *zbad)
{
  size_t p, i;
  for (p = 0; p < P; p++) {
    const R *m = map + SLS_BENCH_MAP * p;
    const int ok = status[p] == 0;
    int fin = 1;
    for (i = inner_ptr[p]; i < inner_ptr[p + 1]; i++) {
      const R d0 = z[3 * i] - m[9], d1 = z[3 * i + 1] - m[10], d2 = z[3 * i + 2] - m[11];
      R *o = out + 3 * i;
      fin &= isfinite(z[3 * i]) && isfinite(z[3 * i + 1]) && isfinite(z[3 * i + 2]);
      o[0] = ok ? m[0] * d0 + m[1] * d1 + m[2] * d2 + m[12] : (R)NAN;
      o[1] = ok ? m[3] * d0 + m[4] * d1 + m[5] * d2 + m[13] : (R)NAN;
      o[2] = ok ? m[6] * d0 + m[7] * d1 + m[8] * d2 + m[14] : (R)NAN;
    }
    zbad[p] = !fin;
  }
}

void FN(sls_bench_inner_)(const sls_sweep_plan_t *pl, R *out)
{
  size_t v;
  for (v = 0; v < pl->count; v++) {
    const sls_volume_t *vol = pl->vols[v];
    const size_t L = vol->nlayers, B = vol->nboundary, Q = vol->ninner;
    const double *maps = pl->maps + 15 * pl->slot_off[v];
    const double *res = pl->res + 3 * pl->res_off[v];
    const double *w = pl->weights + pl->w_off[v];
    size_t jj, kk, dir, i;
    R *bp, *rs;
    if (L < 2)
      continue;
    /* the cap boundaries and the residuals in the working precision, as the
     * device gets them */
    bp = malloc(6 * B * sizeof *bp + 1);
    rs = malloc(6 * (L - 1) * B * sizeof *rs + 1);
    if (!bp || !rs) {
      free(bp);
      free(rs);
      return;
    }
    for (dir = 0; dir < 2; dir++)
      for (i = 0; i < B; i++) {
        const double *q = sls_volume_boundary_position(vol, dir ? L : 0, i);
        bp[3 * (dir * B + i)] = (R)q[0];
        bp[3 * (dir * B + i) + 1] = (R)q[1];
        bp[3 * (dir * B + i) + 2] = (R)q[2];
      }
    for (i = 0; i < 6 * (L - 1) * B; i++)
      rs[i] = (R)res[i];
    for (jj = 0; jj < Q; jj++) {
      const size_t j = vol->inner[jj];
      for (dir = 0; dir < 2; dir++) {
        const double *cap = dir ? vol->target : vol->source;
        const R z0 = (R)cap[3 * j], z1 = (R)cap[3 * j + 1], z2 = (R)cap[3 * j + 2];
        const R *bl = bp + 3 * dir * B;
        for (kk = 1; kk < L; kk++) {
          const size_t sl = dir * (L - 1) + (kk - 1);
          const double *m = maps + 15 * sl;
          const R *e = rs + 3 * sl * B;
          const R d0 = z0 - (R)m[9], d1 = z1 - (R)m[10], d2 = z2 - (R)m[11];
          R f0 = (R)m[0] * d0 + (R)m[1] * d1 + (R)m[2] * d2 + (R)m[12];
          R f1 = (R)m[3] * d0 + (R)m[4] * d1 + (R)m[5] * d2 + (R)m[13];
          R f2 = (R)m[6] * d0 + (R)m[7] * d1 + (R)m[8] * d2 + (R)m[14];
          R sw = 0, c0 = 0, c1 = 0, c2 = 0, wk;
          R *o = out + 3 * (pl->out_off[v] + (kk - 1) * Q + jj);
          if (pl->correction) {
            for (i = 0; i < B; i++) {
              const R g0 = z0 - bl[3 * i], g1 = z1 - bl[3 * i + 1], g2 = z2 - bl[3 * i + 2];
              R dd = g0 * g0 + g1 * g1 + g2 * g2, wt;
              dd = dd > TINY2 ? dd : TINY2;
              wt = (R)1 / dd;
              sw += wt;
              c0 += wt * e[3 * i];
              c1 += wt * e[3 * i + 1];
              c2 += wt * e[3 * i + 2];
            }
            f0 += c0 / sw;
            f1 += c1 / sw;
            f2 += c2 / sw;
          }
          wk = dir ? (R)w[kk] : (R)1 - (R)w[kk];
          if (dir) {
            o[0] += wk * f0;
            o[1] += wk * f1;
            o[2] += wk * f2;
          } else {
            o[0] = wk * f0;
            o[1] = wk * f1;
            o[2] = wk * f2;
          }
        }
      }
    }
    free(bp);
    free(rs);
  }
}

#undef FN
#undef CAT
#undef CAT_
