/* Applying the fitted maps: the RMS boundary residual (per problem) and the
 * mapped inner points (per point).  Both evaluate phi(z) = A (z - p) + q
 * with the difference first, so that a large common offset of the
 * coordinates cancels before it meets A. */

/* sqrt(sum |y_i - phi(x_i)|^2 / m) from the points themselves: the
 * expansion through the moments would cancel catastrophically when the fit
 * is good. */
__kernel void sls_residual(const uint nprob, const uint stride, __global const uint *prob_loop,
                           __global const uint *loop_pair, __global const real_t *x,
                           __global const real_t *y, __global const int *status,
                           __global real_t *map)
{
  const uint p = get_global_id(0);
  __global real_t *R;
  uint i, ib, ie;
  real_t sum = 0;
  if (p >= nprob)
    return;
  R = map + p;
  if (status[p] != SLS_ST_OK) {
    R[(size_t)24 * stride] = 0;
    return;
  }
  {
    const real_t A00 = R[(size_t)0 * stride], A01 = R[(size_t)1 * stride], A02 = R[(size_t)2 * stride];
    const real_t A10 = R[(size_t)3 * stride], A11 = R[(size_t)4 * stride], A12 = R[(size_t)5 * stride];
    const real_t A20 = R[(size_t)6 * stride], A21 = R[(size_t)7 * stride], A22 = R[(size_t)8 * stride];
    const real_t p0 = R[(size_t)9 * stride], p1 = R[(size_t)10 * stride], p2 = R[(size_t)11 * stride];
    const real_t q0 = R[(size_t)12 * stride], q1 = R[(size_t)13 * stride], q2 = R[(size_t)14 * stride];
    ib = loop_pair[prob_loop[p]];
    ie = loop_pair[prob_loop[p + 1]];
    for (i = ib; i < ie; i++) {
      const real_t h0 = x[3 * i] - p0, h1 = x[3 * i + 1] - p1, h2 = x[3 * i + 2] - p2;
      const real_t e0 = (y[3 * i] - q0) - (A00 * h0 + A01 * h1 + A02 * h2);
      const real_t e1 = (y[3 * i + 1] - q1) - (A10 * h0 + A11 * h1 + A12 * h2);
      const real_t e2 = (y[3 * i + 2] - q2) - (A20 * h0 + A21 * h1 + A22 * h2);
      sum += e0 * e0 + e1 * e1 + e2 * e2;
    }
    R[(size_t)24 * stride] = ie > ib ? sqrt(sum / (real_t)(ie - ib)) : (real_t)0;
  }
}

/* One work-item per inner point (owner = its problem), so the work is
 * balanced and vectorises whatever the per-problem counts are.  Points of a
 * problem without a map become NaN. */
__kernel void sls_apply(const uint ninner, const uint stride, __global const uint *owner, __global const real_t *z,
                        __global const int *status, __global const real_t *map,
                        __global real_t *out)
{
  const uint j = get_global_id(0);
  uint p;
  __global const real_t *R;
  real_t h0, h1, h2, o0, o1, o2;
  if (j >= ninner)
    return;
  p = owner[j];
  R = map + p;
  h0 = z[3 * j] - R[(size_t)9 * stride];
  h1 = z[3 * j + 1] - R[(size_t)10 * stride];
  h2 = z[3 * j + 2] - R[(size_t)11 * stride];
  o0 = R[(size_t)0 * stride] * h0 + R[(size_t)1 * stride] * h1 + R[(size_t)2 * stride] * h2 + R[(size_t)12 * stride];
  o1 = R[(size_t)3 * stride] * h0 + R[(size_t)4 * stride] * h1 + R[(size_t)5 * stride] * h2 + R[(size_t)13 * stride];
  o2 = R[(size_t)6 * stride] * h0 + R[(size_t)7 * stride] * h1 + R[(size_t)8 * stride] * h2 + R[(size_t)14 * stride];
  if (status[p] != SLS_ST_OK) {
    o0 = (real_t)NAN;
    o1 = (real_t)NAN;
    o2 = (real_t)NAN;
  }
  out[3 * j] = o0;
  out[3 * j + 1] = o1;
  out[3 * j + 2] = o2;
}
