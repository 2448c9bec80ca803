/* The batch: a CSR view over caller arrays, and an owning growable batch. */
#include <sweepls/sweepls.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

size_t sls_batch_view_npairs(const sls_batch_view_t *b)
{
  return b->nproblems ? b->pair_ptr[b->loop_ptr[b->nproblems]] : 0;
}

size_t sls_batch_view_ninner(const sls_batch_view_t *b) { return b->nproblems ? b->inner_ptr[b->nproblems] : 0; }

sls_status_t sls_batch_view_validate(const sls_batch_view_t *b)
{
  size_t p, l, nloops;
  if (!b)
    return SLS_ERR_INVALID_ARGUMENT;
  if (b->nproblems == 0)
    return SLS_OK;
  if (!b->loop_ptr || !b->pair_ptr || !b->inner_ptr)
    return SLS_ERR_INVALID_ARGUMENT;
  if (b->loop_ptr[0] != 0 || b->inner_ptr[0] != 0 || b->pair_ptr[0] != 0)
    return SLS_ERR_INVALID_ARGUMENT;
  for (p = 0; p < b->nproblems; p++)
    if (b->loop_ptr[p + 1] < b->loop_ptr[p] || b->inner_ptr[p + 1] < b->inner_ptr[p])
      return SLS_ERR_INVALID_ARGUMENT;
  nloops = b->loop_ptr[b->nproblems];
  for (l = 0; l < nloops; l++)
    if (b->pair_ptr[l + 1] < b->pair_ptr[l])
      return SLS_ERR_INVALID_ARGUMENT;
  if (b->pair_ptr[nloops] > 0 && (!b->x || !b->y))
    return SLS_ERR_INVALID_ARGUMENT;
  if (b->inner_ptr[b->nproblems] > 0 && !b->z)
    return SLS_ERR_INVALID_ARGUMENT;
  return SLS_OK;
}

struct sls_batch {
  size_t np, cap_p;  /* problems */
  size_t nl, cap_l;  /* loops */
  size_t nx, cap_x;  /* pairs */
  size_t nz, cap_z;  /* inner points */
  size_t *loop_ptr;  /* cap_p + 1 */
  size_t *pair_ptr;  /* cap_l + 1 */
  size_t *inner_ptr; /* cap_p + 1 */
  double *x, *y, *z, *u;
  char **names;
  int has_u;
};

/* Grow *arr (elem bytes each) so that it holds at least need elements. */
static int grow(void **arr, size_t *cap, size_t need, size_t elem, size_t extra)
{
  size_t ncap;
  void *p;
  if (need <= *cap)
    return 0;
  ncap = *cap ? *cap : 16;
  while (ncap < need) {
    if (ncap > ((size_t)-1) / 2 / elem)
      return -1;
    ncap *= 2;
  }
  if (ncap + extra < ncap || (ncap + extra) > ((size_t)-1) / elem)
    return -1;
  p = realloc(*arr, (ncap + extra) * elem);
  if (!p)
    return -1;
  *arr = p;
  *cap = ncap;
  return 0;
}

sls_status_t sls_batch_new(sls_batch_t **out)
{
  sls_batch_t *b;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  b = calloc(1, sizeof *b);
  if (!b)
    return SLS_ERR_NO_MEMORY;
  b->loop_ptr = calloc(1, sizeof(size_t));
  b->pair_ptr = calloc(1, sizeof(size_t));
  b->inner_ptr = calloc(1, sizeof(size_t));
  if (!b->loop_ptr || !b->pair_ptr || !b->inner_ptr) {
    sls_batch_destroy(b);
    return SLS_ERR_NO_MEMORY;
  }
  *out = b;
  return SLS_OK;
}

void sls_batch_destroy(sls_batch_t *b)
{
  size_t i;
  if (!b)
    return;
  for (i = 0; i < b->np; i++)
    free(b->names[i]);
  free(b->names);
  free(b->loop_ptr);
  free(b->pair_ptr);
  free(b->inner_ptr);
  free(b->x);
  free(b->y);
  free(b->z);
  free(b->u);
  free(b);
}

static int grow_problems(sls_batch_t *b, size_t need)
{
  size_t cap = b->cap_p, c2;
  if (need <= cap)
    return 0;
  c2 = cap;
  if (grow((void **)&b->loop_ptr, &c2, need, sizeof(size_t), 1))
    return -1;
  c2 = cap;
  if (grow((void **)&b->inner_ptr, &c2, need, sizeof(size_t), 1))
    return -1;
  c2 = cap;
  if (grow((void **)&b->names, &c2, need, sizeof(char *), 0))
    return -1;
  c2 = cap;
  if (grow((void **)&b->u, &c2, need, 6 * sizeof(double), 0))
    return -1;
  b->cap_p = c2;
  return 0;
}

static int grow_pairs(sls_batch_t *b, size_t need)
{
  size_t cap = b->cap_x, c2 = cap;
  if (need <= cap)
    return 0;
  if (grow((void **)&b->x, &c2, need, 3 * sizeof(double), 0))
    return -1;
  c2 = cap;
  if (grow((void **)&b->y, &c2, need, 3 * sizeof(double), 0))
    return -1;
  b->cap_x = c2;
  return 0;
}

sls_status_t sls_batch_reserve(sls_batch_t *b, size_t problems, size_t loops, size_t pairs, size_t inner)
{
  if (!b)
    return SLS_ERR_INVALID_ARGUMENT;
  if (grow_problems(b, problems) || grow((void **)&b->pair_ptr, &b->cap_l, loops, sizeof(size_t), 1) ||
      grow_pairs(b, pairs) || grow((void **)&b->z, &b->cap_z, inner, 3 * sizeof(double), 0))
    return SLS_ERR_NO_MEMORY;
  return SLS_OK;
}

sls_status_t sls_batch_begin_problem(sls_batch_t *b, const char *name)
{
  char buf[32];
  size_t len;
  char *copy;
  if (!b)
    return SLS_ERR_INVALID_ARGUMENT;
  if (grow_problems(b, b->np + 1))
    return SLS_ERR_NO_MEMORY;
  if (!name) {
    snprintf(buf, sizeof buf, "p%zu", b->np);
    name = buf;
  }
  len = strlen(name);
  copy = malloc(len + 1);
  if (!copy)
    return SLS_ERR_NO_MEMORY;
  memcpy(copy, name, len + 1);
  b->names[b->np] = copy;
  memset(b->u + 6 * b->np, 0, 6 * sizeof(double));
  b->np++;
  b->loop_ptr[b->np] = b->nl;
  b->inner_ptr[b->np] = b->nz;
  return SLS_OK;
}

sls_status_t sls_batch_begin_loop(sls_batch_t *b)
{
  if (!b || b->np == 0)
    return SLS_ERR_INVALID_ARGUMENT;
  if (grow((void **)&b->pair_ptr, &b->cap_l, b->nl + 1, sizeof(size_t), 1))
    return SLS_ERR_NO_MEMORY;
  b->nl++;
  b->pair_ptr[b->nl] = b->nx;
  b->loop_ptr[b->np] = b->nl;
  return SLS_OK;
}

sls_status_t sls_batch_add_pair(sls_batch_t *b, const double x[3], const double y[3])
{
  if (!b || b->np == 0 || b->nl == b->loop_ptr[b->np - 1] || !x || !y)
    return SLS_ERR_INVALID_ARGUMENT;
  if (grow_pairs(b, b->nx + 1))
    return SLS_ERR_NO_MEMORY;
  memcpy(b->x + 3 * b->nx, x, 3 * sizeof(double));
  memcpy(b->y + 3 * b->nx, y, 3 * sizeof(double));
  b->nx++;
  b->pair_ptr[b->nl] = b->nx;
  return SLS_OK;
}

sls_status_t sls_batch_add_inner(sls_batch_t *b, const double z[3])
{
  if (!b || b->np == 0 || !z)
    return SLS_ERR_INVALID_ARGUMENT;
  if (grow((void **)&b->z, &b->cap_z, b->nz + 1, 3 * sizeof(double), 0))
    return SLS_ERR_NO_MEMORY;
  memcpy(b->z + 3 * b->nz, z, 3 * sizeof(double));
  b->nz++;
  b->inner_ptr[b->np] = b->nz;
  return SLS_OK;
}

sls_status_t sls_batch_set_user_u(sls_batch_t *b, const double ux[3], const double uy[3])
{
  if (!b || b->np == 0 || !ux || !uy)
    return SLS_ERR_INVALID_ARGUMENT;
  memcpy(b->u + 6 * (b->np - 1), ux, 3 * sizeof(double));
  memcpy(b->u + 6 * (b->np - 1) + 3, uy, 3 * sizeof(double));
  b->has_u = 1;
  return SLS_OK;
}

size_t sls_batch_nproblems(const sls_batch_t *b) { return b ? b->np : 0; }

const char *sls_batch_name(const sls_batch_t *b, size_t p) { return (b && p < b->np) ? b->names[p] : NULL; }

sls_batch_view_t sls_batch_view(const sls_batch_t *b)
{
  sls_batch_view_t v;
  memset(&v, 0, sizeof v);
  if (!b)
    return v;
  v.nproblems = b->np;
  v.loop_ptr = b->loop_ptr;
  v.pair_ptr = b->pair_ptr;
  v.x = b->x;
  v.y = b->y;
  v.inner_ptr = b->inner_ptr;
  v.z = b->z;
  v.u = b->has_u ? b->u : NULL;
  return v;
}
