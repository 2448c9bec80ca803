/* Projects a rigidly moved square through the installed library. */
#include <math.h>
#include <stdio.h>
#include <sweepls/sweepls.h>

int main(void)
{
  static const double sq[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.2}, {0, 1, 0}};
  sls_batch_t *b = NULL;
  sls_batch_view_t v;
  sls_options_t o;
  sls_result_t r;
  double z[3] = {0.5, 0.5, 0.1}, m[3];
  int i;
  if (sls_batch_new(&b) != SLS_OK)
    return 1;
  sls_batch_begin_problem(b, "square");
  sls_batch_begin_loop(b);
  for (i = 0; i < 4; i++) {
    double y[3] = {sq[i][0] + 1, sq[i][1] + 2, sq[i][2] + 3};
    sls_batch_add_pair(b, sq[i], y);
  }
  sls_batch_add_inner(b, z);
  v = sls_batch_view(b);
  sls_options_init(&o);
  if (sls_project_reference(&v, &o, &r, m) != SLS_OK || r.status != SLS_OK)
    return 1;
  printf("sweepls %s: %s %s inner -> %g %g %g\n", sls_version(), sls_status_string(r.status), sls_case_string(r.kase),
         m[0], m[1], m[2]);
  sls_batch_destroy(b);
  return fabs(m[0] - 1.5) + fabs(m[1] - 2.5) + fabs(m[2] - 3.1) < 1e-12 ? 0 : 1;
}
