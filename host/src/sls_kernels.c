#include "sls_kernels.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *read_dir_file(const char *dir, const char *name, size_t *len)
{
  char path[4096];
  FILE *f = NULL;
  char *buf = NULL;
  long n;
  if (snprintf(path, sizeof path, "%s/%s", dir, name) >= (int)sizeof path)
    return NULL;
  f = fopen(path, "rb");
  if (!f)
    return NULL;
  if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0)
    goto cleanup;
  buf = malloc((size_t)n + 1);
  if (!buf)
    goto cleanup;
  if (fread(buf, 1, (size_t)n, f) != (size_t)n) {
    free(buf);
    buf = NULL;
    goto cleanup;
  }
  buf[n] = '\0';
  *len = (size_t)n;
cleanup:
  fclose(f);
  return buf;
}

char *sls_kernels_concat(const char *const *names, const char **missing)
{
  const char *dir = getenv("SWEEPLS_KERNEL_DIR");
  size_t total = 1, used = 0, i, k;
  char *out = NULL;
  char **parts = NULL;
  size_t *lens = NULL;
  size_t count = 0;

  *missing = NULL;
  while (names[count])
    count++;
  parts = calloc(count ? count : 1, sizeof *parts);
  lens = calloc(count ? count : 1, sizeof *lens);
  if (!parts || !lens)
    goto cleanup;
  for (i = 0; i < count; i++) {
    if (dir && *dir) {
      parts[i] = read_dir_file(dir, names[i], &lens[i]);
    } else {
      for (k = 0; k < sls_embedded_kernel_count; k++) {
        if (strcmp(sls_embedded_kernels[k].name, names[i]) == 0) {
          lens[i] = sls_embedded_kernels[k].size;
          parts[i] = malloc(lens[i] + 1);
          if (parts[i])
            memcpy(parts[i], sls_embedded_kernels[k].data, lens[i] + 1);
          break;
        }
      }
    }
    if (!parts[i]) {
      *missing = names[i];
      goto cleanup;
    }
    total += lens[i] + 64;
  }
  out = malloc(total);
  if (!out)
    goto cleanup;
  for (i = 0; i < count; i++) {
    used += (size_t)sprintf(out + used, "\n#line 1 \"%s\"\n", names[i]);
    memcpy(out + used, parts[i], lens[i]);
    used += lens[i];
  }
  out[used] = '\0';
cleanup:
  if (parts)
    for (i = 0; i < count; i++)
      free(parts[i]);
  free(parts);
  free(lens);
  return out;
}
