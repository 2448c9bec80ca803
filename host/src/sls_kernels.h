/* Internal: the OpenCL kernel sources embedded at build time. */
#ifndef SLS_KERNELS_H
#define SLS_KERNELS_H
#include <stddef.h>

typedef struct sls_embedded_kernel {
  const char *name; /* file name, e.g. "moments.cl" */
  const char *data; /* NUL-terminated */
  size_t size;      /* bytes, without the NUL */
} sls_embedded_kernel_t;

extern const sls_embedded_kernel_t sls_embedded_kernels[];
extern const size_t sls_embedded_kernel_count;

/* Concatenate the named kernel files (a NULL-terminated list) into one
 * malloc'ed, NUL-terminated program source.  When the environment variable
 * SWEEPLS_KERNEL_DIR is set, the files are read from that folder instead
 * (for kernel work without rebuilding).  Returns NULL when a file is
 * missing or memory runs out; *missing then names the file (or is NULL). */
char *sls_kernels_concat(const char *const *names, const char **missing);

#endif
