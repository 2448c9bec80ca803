/* jsonl_lint [--lines N]: exit 0 when every line of stdin is one JSON
 * object (and, with --lines, when there are exactly N lines).  A helper of
 * the CLI tests, so that they need no Python. */
#include "json_lint.h"

#include <stdio.h>

int main(int argc, char **argv)
{
  static char line[1 << 20];
  long want = -1, n = 0;
  const char *err;
  size_t len;
  if (argc == 3 && !strcmp(argv[1], "--lines"))
    want = strtol(argv[2], NULL, 10);
  while (fgets(line, sizeof line, stdin)) {
    len = strlen(line);
    n++;
    if (len == 0 || line[len - 1] != '\n') {
      fprintf(stderr, "jsonl_lint: line %ld: too long or not ended by a newline\n", n);
      return 1;
    }
    if (!json_lint_object(line, len - 1, NULL, 0, NULL, &err)) {
      fprintf(stderr, "jsonl_lint: line %ld: %s\n", n, err);
      return 1;
    }
  }
  if (want >= 0 && n != want) {
    fprintf(stderr, "jsonl_lint: %ld lines, expected %ld\n", n, want);
    return 1;
  }
  return 0;
}
