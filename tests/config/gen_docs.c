/* config_gen_docs: keeps the key reference in docs/data-file.md equal to the key table.
 *   config_gen_docs [file.md]            check (test): exit 1 if the generated block differs
 *   config_gen_docs --update [file.md]   rewrite the block between the markers in place
 * Default file: $LAMINA_SOURCE_DIR/docs/data-file.md. The block is delimited by CONFIG_DOC_BEGIN and
 * CONFIG_DOC_END (both lines included) and produced by config_write_reference_markdown. */
#include "io/config.h"
#include "util/util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Whole stream into a NUL-terminated heap buffer. */
static char *slurp(FILE *f) {
  size_t cap = 1 << 16, n = 0;
  char *buf = malloc(cap);
  if (!buf) return NULL;
  for (size_t got; (got = fread(buf + n, 1, cap - n - 1, f)) > 0;) {
    n += got;
    if (n + 1 == cap) {
      char *nb = realloc(buf, cap *= 2);
      if (!nb) return free(buf), NULL;
      buf = nb;
    }
  }
  buf[n] = '\0';
  return buf;
}

static char *generated(void) {
  FILE *t = tmpfile();
  if (!t || config_write_reference_markdown(t)) return NULL;
  rewind(t);
  char *s = slurp(t);
  fclose(t);
  return s;
}

/* Report the first differing line between the file's block and the generated one. */
static void first_difference(const char *a, const char *b) {
  int line = 1;
  while (*a && *a == *b) {
    if (*a == '\n') line++;
    a++, b++;
  }
  const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n');
  fprintf(stderr, "first difference at line %d of the block:\n  file:      %.*s\n  generated: %.*s\n", line,
          ea ? (int)(ea - a) : (int)strlen(a), a, eb ? (int)(eb - b) : (int)strlen(b), b);
}

int main(int argc, char **argv) {
  int update = 0;
  const char *path = NULL;
  char def[4096];
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--update"))
      update = 1;
    else
      path = argv[i];
  }
  if (!path) {
    const char *src = getenv("LAMINA_SOURCE_DIR");
    if (!src) {
      fprintf(stderr, "config_gen_docs: give the .md file or set LAMINA_SOURCE_DIR\n");
      return 1;
    }
    snprintf(def, sizeof def, "%s/docs/data-file.md", src);
    path = def;
  }
  char *gen = generated();
  FILE *f = fopen(path, "r");
  char *doc = f ? slurp(f) : NULL;
  if (f) fclose(f);
  if (!gen || !doc) {
    fprintf(stderr, "config_gen_docs: cannot read %s or generate the reference\n", path);
    return 1;
  }
  char *begin = strstr(doc, CONFIG_DOC_BEGIN);
  char *end = begin ? strstr(begin, CONFIG_DOC_END) : NULL;
  if (!end) {
    fprintf(stderr, "config_gen_docs: %s lacks the markers\n  %s\n  %s\n", path, CONFIG_DOC_BEGIN, CONFIG_DOC_END);
    return 1;
  }
  end += strlen(CONFIG_DOC_END);
  if (*end == '\n') end++;
  size_t blen = (size_t)(end - begin);
  int same = blen == strlen(gen) && !memcmp(begin, gen, blen);
  if (update) {
    if (same) return printf("%s is up to date\n", path), 0;
    FILE *o = fopen(path, "w");
    if (!o) return fprintf(stderr, "config_gen_docs: cannot write %s\n", path), 1;
    fwrite(doc, 1, (size_t)(begin - doc), o);
    fputs(gen, o);
    fputs(end, o);
    if (fclose(o)) return fprintf(stderr, "config_gen_docs: write error on %s\n", path), 1;
    printf("updated %s\n", path);
    return 0;
  }
  if (!same) {
    fprintf(stderr, "%s: the key reference is out of date with core/io/config.c\n", path);
    first_difference(begin, gen);
    fprintf(stderr, "regenerate with: build/tests/config_gen_docs --update %s\n", path);
    return 1;
  }
  printf("%s: key reference matches the key table (%d keys)\n", path, config_key_count());
  free(gen);
  free(doc);
  return 0;
}
