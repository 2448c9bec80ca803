/* Internal: pieces of the reference backend that sweepls-bench times on
 * their own.  Thin wrappers over reference.c's static functions; they add
 * no behaviour. */
#ifndef SLS_REFERENCE_INTERNAL_H
#define SLS_REFERENCE_INTERNAL_H

/* SVD of a row-major 3x3 matrix M = U diag(w) V^T (w descending) by the
 * reference's one-sided Jacobi; tau is the rank rule used to complete U's
 * third column when w[2] is negligible (as in the projection). */
void sls_reference_svd3(const double M[9], double tau, double U[9], double w[3], double V[9]);

#endif
