/* mesh_msh: Gmsh MSH 4.1 ASCII reader (docs/mesh.md "Gmsh reader").
 *
 * The file is read into memory and split into whitespace-separated tokens with line numbers (quoted
 * strings are one token), so every error names file:line. Sections: $MeshFormat (4.1, ASCII),
 * $PhysicalNames, $Entities (entity -> physical tags), $Nodes (tags may be non-contiguous: compacted),
 * $Elements (tets 4/11 with a physical volume, triangles 2/9 with a physical surface; points and lines
 * skipped). Other sections are skipped. Inverted tets are an error (never silently fixed); boundary
 * triangles are re-oriented outward with their owning tet. Every physical volume name becomes a region
 * table entry and every physical surface name a boundary table entry (mesh.h: legacy names keep their
 * legacy tags, others get tags from MESH_REGION_NAMED / MESH_FACE_NAMED in order of first use); the
 * kinds of the surface groups come from their tets (mesh_classify_boundaries). */
#define _POSIX_C_SOURCE 200809L
#include "mesh/mesh.h"

#include "util/util.h"

#include <errno.h>
#include <math.h>
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  const char *path;
  char *buf;
  size_t len, pos;
  long line;      /* line at pos */
  const char *tok; /* last token */
  size_t ntok;
  long tok_line;
} msh_in;

typedef struct {
  int dim, tag;
  char name[MESH_NAME_MAX];
} msh_pname;

typedef struct {
  int dim, tag, nphys;
  int64_t phys_off;
} msh_entity;

typedef struct {
  msh_in in;
  int have_format, have_entities, have_nodes, have_elements;
  msh_pname *pn;
  int npn;
  msh_entity *ent;
  int64_t nent;
  int *phys;
  int64_t nnode;
  int64_t *node_tag; /* file order */
  double *node_xyz;
  int64_t map_min, map_len; /* dense tag -> index map if the tag range is small */
  int64_t *map;
  int64_t *sorted; /* else: pairs (tag, index) sorted by tag */
  int64_t ntet, nface;
  int64_t nelem_read; /* elements of every type read from the $Elements blocks */
  mesh_msh_check_fn check; /* called with the header counts before the element arrays are allocated */
  void *check_user;
  int64_t *tet, *face, *tet_gtag, *face_gtag;
  int *tet_region, *face_tag;
} msh_ctx;

/* ---- tokens -------------------------------------------------------------------------------- */
static int msh_next(msh_in *r) {
  while (r->pos < r->len && (r->buf[r->pos] == ' ' || r->buf[r->pos] == '\t' || r->buf[r->pos] == '\r' ||
                             r->buf[r->pos] == '\n')) {
    if (r->buf[r->pos] == '\n') r->line++;
    r->pos++;
  }
  if (r->pos >= r->len) return 0;
  r->tok_line = r->line;
  size_t s = r->pos;
  if (r->buf[s] == '"') { /* quoted string: up to the closing quote on the same line */
    size_t e = s + 1;
    while (e < r->len && r->buf[e] != '"' && r->buf[e] != '\n') e++;
    r->tok = r->buf + s + 1;
    r->ntok = e - s - 1;
    r->pos = e < r->len && r->buf[e] == '"' ? e + 1 : e;
    return 1;
  }
  size_t e = s;
  while (e < r->len && r->buf[e] != ' ' && r->buf[e] != '\t' && r->buf[e] != '\r' && r->buf[e] != '\n') e++;
  r->tok = r->buf + s;
  r->ntok = e - s;
  r->pos = e;
  return 1;
}

static int msh_tok_is(const msh_in *r, const char *s) { return r->ntok == strlen(s) && !memcmp(r->tok, s, r->ntok); }

static int msh_need(msh_in *r, const char *what) {
  if (!msh_next(r))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: unexpected end of file after this line while reading %s "
                      "(truncated file?)", r->path, r->tok_line > 0 ? r->tok_line : 1, what);
  return UTIL_OK;
}

static int msh_int(msh_in *r, const char *what, int64_t *v) {
  UTIL_CHECK(msh_need(r, what));
  char b[40], *end;
  int len = (int)(r->ntok < 40 ? r->ntok : 40);
  if (r->ntok < sizeof b) {
    memcpy(b, r->tok, r->ntok);
    b[r->ntok] = 0;
    errno = 0;
    long long x = strtoll(b, &end, 10);
    if (end == b + r->ntok && r->ntok > 0 && errno == 0) {
      *v = x;
      return UTIL_OK;
    }
  }
  return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s: expected an integer, found '%.*s'", r->path, r->tok_line, what, len,
                    r->tok);
}

static int msh_int32(msh_in *r, const char *what, int *v) {
  int64_t x;
  UTIL_CHECK(msh_int(r, what, &x));
  if (x < -2147483647 || x > 2147483647)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s: value %lld out of range", r->path, r->tok_line, what, (long long)x);
  *v = (int)x;
  return UTIL_OK;
}

static int msh_count(msh_in *r, const char *what, int64_t *v) {
  UTIL_CHECK(msh_int(r, what, v));
  if (*v < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s: negative count %lld", r->path, r->tok_line, what, (long long)*v);
  return UTIL_OK;
}

/* A header count that sizes an allocation: refused above MSH_MAX_COUNT, or when the rest of the file is
 * too short to hold that many entries of at least min_bytes bytes each (a wrong count or a truncated
 * file), before anything is allocated (docs/running.md "Input limits"). */
#define MSH_MAX_COUNT (INT64_C(1) << 31)
static int msh_count_bounded(msh_in *r, const char *what, int64_t min_bytes, int64_t *v) {
  UTIL_CHECK(msh_count(r, what, v));
  if (*v > MSH_MAX_COUNT)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s = %lld; allowed: at most 2^31 = %lld", r->path, r->tok_line, what,
                      (long long)*v, (long long)MSH_MAX_COUNT);
  int64_t left = (int64_t)(r->len - r->pos);
  if (*v > left / min_bytes)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s = %lld, but the rest of the file (%lld bytes) holds at most %lld "
                      "(at least %lld bytes each): wrong count in the header or truncated file", r->path,
                      r->tok_line, what, (long long)*v, (long long)left, (long long)(left / min_bytes),
                      (long long)min_bytes);
  return UTIL_OK;
}

static int msh_double(msh_in *r, const char *what, double *v) {
  UTIL_CHECK(msh_need(r, what));
  char b[64], *end;
  int len = (int)(r->ntok < 40 ? r->ntok : 40);
  if (r->ntok < sizeof b) {
    memcpy(b, r->tok, r->ntok);
    b[r->ntok] = 0;
    double x = strtod(b, &end);
    if (end == b + r->ntok && r->ntok > 0 && isfinite(x)) {
      *v = x;
      return UTIL_OK;
    }
  }
  return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s: expected a number, found '%.*s'", r->path, r->tok_line, what, len,
                    r->tok);
}

static int msh_expect(msh_in *r, const char *word) {
  UTIL_CHECK(msh_need(r, word));
  if (!msh_tok_is(r, word))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: expected '%s', found '%.*s' (wrong count or truncated section?)",
                      r->path, r->tok_line, word, (int)(r->ntok < 40 ? r->ntok : 40), r->tok);
  return UTIL_OK;
}

static int msh_load(const char *path, msh_in *r) {
  memset(r, 0, sizeof *r);
  r->path = path;
  r->line = 1;
  FILE *f; /* a regular file (no size limit; docs/running.md "Input limits") */
  int64_t n;
  UTIL_CHECK(util_open_regular(path, 0, "mesh file", &f, &n));
  r->buf = util_malloc((size_t)n + 1, 1);
  if (!r->buf) {
    fclose(f);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "cannot allocate %lld bytes to read the mesh file '%s'", (long long)n + 1,
                      path);
  }
  r->len = fread(r->buf, 1, (size_t)n, f);
  int bad = ferror(f);
  fclose(f);
  if (bad || r->len != (size_t)n) return UTIL_ERROR(UTIL_ERR_IO, "error reading '%s'", path);
  r->buf[r->len] = 0;
  return UTIL_OK;
}

/* ---- sections ------------------------------------------------------------------------------ */
/* $MeshFormat: "4.1 0 8" (version, file type 0 = ASCII, data size). */
static int msh_format(msh_ctx *c) {
  msh_in *r = &c->in;
  double version;
  int64_t type, dsize;
  UTIL_CHECK(msh_double(r, "MSH version", &version));
  long vline = r->tok_line;
  UTIL_CHECK(msh_int(r, "MSH file type", &type));
  if (type != 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: binary MSH files are not supported (file type %lld); write ASCII "
                      "(gmsh -format msh41 with Mesh.Binary = 0)", r->path, r->tok_line, (long long)type);
  if (fabs(version - 4.1) > 1e-9)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: MSH version %g is not supported (need 4.1: gmsh -format msh41)",
                      r->path, vline, version);
  UTIL_CHECK(msh_int(r, "MSH data size", &dsize));
  UTIL_CHECK(msh_expect(r, "$EndMeshFormat"));
  c->have_format = 1;
  return UTIL_OK;
}

static int msh_physical_names(msh_ctx *c) {
  msh_in *r = &c->in;
  int64_t n;
  UTIL_CHECK(msh_count_bounded(r, "number of physical names", 6, &n));
  free(c->pn);
  UTIL_CALLOC(c->pn, n > 0 ? n : 1);
  for (c->npn = 0; c->npn < n; c->npn++) {
    msh_pname *p = &c->pn[c->npn];
    UTIL_CHECK(msh_int32(r, "physical dimension", &p->dim));
    UTIL_CHECK(msh_int32(r, "physical tag", &p->tag));
    UTIL_CHECK(msh_need(r, "physical name"));
    int quoted = r->tok > r->buf && r->tok[-1] == '"';
    if (!quoted && r->tok[0] == '$')
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: expected a quoted physical name, found '%.*s'", r->path,
                          r->tok_line, (int)(r->ntok < 40 ? r->ntok : 40), r->tok);
    if (r->ntok >= sizeof p->name)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: physical name '%.*s...' longer than %zu characters", r->path,
                        r->tok_line, 40, r->tok, sizeof p->name - 1);
    snprintf(p->name, sizeof p->name, "%.*s", (int)r->ntok, r->tok);
    /* a name the data file can refer to: [region NAME] / [boundary NAME] take letters, digits, _ - . +
     * (docs/registry.md); refused here, where the user can still rename it, not later in the data file */
    for (const char *q = p->name; *q; q++)
      if (!isalnum((unsigned char)*q) && !strchr("_-.+", *q)) {
        char fix[MESH_NAME_MAX];
        snprintf(fix, sizeof fix, "%s", p->name);
        for (char *f = fix; *f; f++)
          if (!isalnum((unsigned char)*f) && !strchr("_-.+", *f)) *f = '_';
        return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: physical group \"%s\" (dimension %d, tag %d): character '%c' "
                          "cannot be used in [region NAME] / [boundary NAME]; rename the physical group in the .geo, "
                          "e.g. to \"%s\" (allowed: letters, digits, '_', '-', '.', '+')", r->path, r->tok_line,
                          p->name, p->dim, p->tag, *q, fix);
      }
  }
  return msh_expect(r, "$EndPhysicalNames");
}

/* One entity line: points "tag x y z nphys phys...", others "tag 6 x bbox nphys phys... nbound bound...". */
static int msh_entity_line(msh_ctx *c, int dim, int64_t *nphys_total) {
  msh_in *r = &c->in;
  msh_entity *e = &c->ent[c->nent];
  double x;
  int64_t np, nb, dummy;
  UTIL_CHECK(msh_int32(r, "entity tag", &e->tag));
  for (int k = 0; k < (dim == 0 ? 3 : 6); k++) UTIL_CHECK(msh_double(r, "entity coordinates", &x));
  UTIL_CHECK(msh_count_bounded(r, "number of physical tags", 2, &np));
  e->dim = dim;
  e->nphys = (int)np;
  e->phys_off = *nphys_total;
  int *ph = util_realloc(c->phys, (size_t)(*nphys_total + np + 1), sizeof *ph);
  if (!ph) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  c->phys = ph;
  for (int64_t k = 0; k < np; k++) UTIL_CHECK(msh_int32(r, "physical tag", &c->phys[(*nphys_total)++]));
  if (dim > 0) {
    UTIL_CHECK(msh_count_bounded(r, "number of bounding entities", 2, &nb));
    for (int64_t k = 0; k < nb; k++) UTIL_CHECK(msh_int(r, "bounding entity tag", &dummy));
  }
  c->nent++;
  return UTIL_OK;
}

static int msh_entities(msh_ctx *c) {
  msh_in *r = &c->in;
  int64_t n[4], tot = 0, nphys = 0;
  for (int d = 0; d < 4; d++) {
    UTIL_CHECK(msh_count_bounded(r, "number of entities", 10, &n[d]));
    tot += n[d];
  }
  free(c->ent);
  UTIL_CALLOC(c->ent, tot > 0 ? tot : 1);
  c->nent = 0;
  for (int d = 0; d < 4; d++)
    for (int64_t i = 0; i < n[d]; i++) UTIL_CHECK(msh_entity_line(c, d, &nphys));
  c->have_entities = 1;
  return msh_expect(r, "$EndEntities");
}

/* Node block: "dim tag parametric n", n tags, n rows of x y z (+ dim parametric coordinates). */
static int msh_node_block(msh_ctx *c, int64_t *filled) {
  msh_in *r = &c->in;
  int64_t dim, tag, param, n;
  UTIL_CHECK(msh_int(r, "node block entity dimension", &dim));
  UTIL_CHECK(msh_int(r, "node block entity tag", &tag));
  UTIL_CHECK(msh_int(r, "node block parametric flag", &param));
  UTIL_CHECK(msh_count_bounded(r, "number of nodes in block", 8, &n));
  if (*filled + n > c->nnode)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: node blocks hold more nodes than the %lld announced", r->path,
                      r->tok_line, (long long)c->nnode);
  for (int64_t i = 0; i < n; i++) UTIL_CHECK(msh_int(r, "node tag", &c->node_tag[*filled + i]));
  int extra = param ? (int)(dim < 0 ? 0 : dim > 3 ? 3 : dim) : 0;
  double u;
  for (int64_t i = 0; i < n; i++) {
    for (int k = 0; k < 3; k++) UTIL_CHECK(msh_double(r, "node coordinate", &c->node_xyz[3 * (*filled + i) + k]));
    for (int k = 0; k < extra; k++) UTIL_CHECK(msh_double(r, "node parametric coordinate", &u));
  }
  *filled += n;
  return UTIL_OK;
}

static int msh_pair_cmp(const void *a, const void *b) {
  int64_t x = ((const int64_t *)a)[0], y = ((const int64_t *)b)[0];
  return (x > y) - (x < y);
}

/* Node tag -> index map: dense array over [min, max] if that range is small, else sorted pairs. */
static int msh_node_map(msh_ctx *c, int64_t tmin, int64_t tmax) {
  msh_in *r = &c->in;
  for (int64_t i = 0; i < c->nnode; i++)
    if (c->node_tag[i] < tmin || c->node_tag[i] > tmax)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s: node tag %lld outside the announced range [%lld, %lld]", r->path,
                        (long long)c->node_tag[i], (long long)tmin, (long long)tmax);
  if (c->nnode > 0 && tmax - tmin < 4 * c->nnode + 1024) {
    c->map_min = tmin;
    c->map_len = tmax - tmin + 1;
    UTIL_ALLOC(c->map, c->map_len);
    for (int64_t i = 0; i < c->map_len; i++) c->map[i] = -1;
    for (int64_t i = 0; i < c->nnode; i++) {
      int64_t *slot = &c->map[c->node_tag[i] - tmin];
      if (*slot >= 0)
        return UTIL_ERROR(UTIL_ERR_INPUT, "%s: node tag %lld defined twice", r->path, (long long)c->node_tag[i]);
      *slot = i;
    }
    return UTIL_OK;
  }
  UTIL_ALLOC(c->sorted, 2 * (c->nnode > 0 ? c->nnode : 1));
  for (int64_t i = 0; i < c->nnode; i++) c->sorted[2 * i] = c->node_tag[i], c->sorted[2 * i + 1] = i;
  qsort(c->sorted, (size_t)c->nnode, 2 * sizeof(int64_t), msh_pair_cmp);
  for (int64_t i = 1; i < c->nnode; i++)
    if (c->sorted[2 * i] == c->sorted[2 * i - 2])
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s: node tag %lld defined twice", r->path, (long long)c->sorted[2 * i]);
  return UTIL_OK;
}

static int64_t msh_node_index(const msh_ctx *c, int64_t tag) {
  if (c->map) return tag < c->map_min || tag - c->map_min >= c->map_len ? -1 : c->map[tag - c->map_min];
  int64_t lo = 0, hi = c->nnode - 1;
  while (lo <= hi) {
    int64_t mid = lo + (hi - lo) / 2, t = c->sorted[2 * mid];
    if (t == tag) return c->sorted[2 * mid + 1];
    if (t < tag) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

static int msh_nodes(msh_ctx *c) {
  msh_in *r = &c->in;
  if (c->have_nodes) return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: second $Nodes section", r->path, r->tok_line);
  int64_t nblock, tmin, tmax, filled = 0;
  UTIL_CHECK(msh_count_bounded(r, "number of node blocks", 8, &nblock));
  UTIL_CHECK(msh_count_bounded(r, "number of nodes", 8, &c->nnode));
  UTIL_CHECK(msh_int(r, "minimum node tag", &tmin));
  UTIL_CHECK(msh_int(r, "maximum node tag", &tmax));
  UTIL_ALLOC(c->node_tag, c->nnode > 0 ? c->nnode : 1);
  UTIL_ALLOC(c->node_xyz, 3 * (c->nnode > 0 ? c->nnode : 1));
  for (int64_t b = 0; b < nblock; b++) UTIL_CHECK(msh_node_block(c, &filled));
  UTIL_CHECK(msh_expect(r, "$EndNodes"));
  if (filled != c->nnode)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: $Nodes announces %lld nodes but its blocks hold %lld", r->path,
                      r->tok_line, (long long)c->nnode, (long long)filled);
  UTIL_CHECK(msh_node_map(c, tmin, tmax));
  c->have_nodes = 1;
  return UTIL_OK;
}

/* Nodes per Gmsh element type (types 1..31), 0 = unknown. */
static int msh_type_nodes(int64_t type) {
  static const int n[32] = {0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1,
                            8, 20, 15, 13, 9, 10, 12, 15, 15, 21, 4, 5, 6, 20, 35, 56};
  return type >= 1 && type <= 31 ? n[type] : 0;
}

static const msh_entity *msh_find_entity(const msh_ctx *c, int dim, int tag) {
  for (int64_t i = 0; i < c->nent; i++)
    if (c->ent[i].dim == dim && c->ent[i].tag == tag) return &c->ent[i];
  return NULL;
}

static const char *msh_phys_name(const msh_ctx *c, int dim, int tag) {
  for (int i = 0; i < c->npn; i++)
    if (c->pn[i].dim == dim && c->pn[i].tag == tag) return c->pn[i].name;
  return NULL;
}

/* Re-raise the current error with the file name in front (post-read checks do not know the file). */
/* A defect of the file's mesh (UTIL_ERR_MESH from the checks of core/mesh) is bad input: UTIL_ERR_INPUT, exit status
 * 2 (docs/running.md "Exit status"); a generated mesh keeps UTIL_ERR_MESH (exit 1: a bug, not the user's input). */
static int msh_prefix_error(int st, const char *path, const char *what) {
  int code = st == UTIL_ERR_MESH ? UTIL_ERR_INPUT : st;
  char *msg = strdup(util_error_message());
  if (!msg) return st;
  util_error(code, __func__, __FILE__, __LINE__, "%s: %s: %s", path, what, msg);
  free(msg);
  return code;
}

/* Kind of a Gmsh region by its name: fluid for "fluid", "fluid..." and "lumen...", else solid. */
static int msh_region_kind_of_name(const char *name) {
  return !strncmp(name, "fluid", 5) || !strncmp(name, "lumen", 5) ? MESH_KIND_FLUID : MESH_KIND_SOLID;
}

/* Legacy region tag of a name ("wall" and "wall0".."wall9", "fluid", "atheroma"; table name in
 * `table`), -1 for any other name. */
static int msh_legacy_region(const char *name, char table[MESH_NAME_MAX]) {
  if (!strcmp(name, "fluid") || !strcmp(name, "atheroma")) {
    snprintf(table, MESH_NAME_MAX, "%s", name);
    return name[0] == 'f' ? MESH_REGION_FLUID : MESH_REGION_ATHEROMA;
  }
  if (!strcmp(name, "wall")) name = "wall0";
  if (!strncmp(name, "wall", 4) && name[4] >= '0' && name[4] <= '9' && name[5] == 0) {
    snprintf(table, MESH_NAME_MAX, "wall%c", name[4]);
    return MESH_REGION_WALL + (name[4] - '0');
  }
  return -1;
}

/* Next free tag >= first among the tags of a table (tags of n entries at stride bytes). */
static int msh_next_tag(const void *tab, int n, size_t stride, int first) {
  int t = first;
  for (int i = 0; i < n; i++) {
    int tag = *(const int *)((const char *)tab + (size_t)i * stride);
    if (tag >= t) t = tag + 1;
  }
  return t;
}

/* Physical volume name -> region tag, registered in the region table (legacy names keep their tags,
 * others get the next tag from MESH_REGION_NAMED). */
static int msh_region_of_name(mesh *m, const char *name, int *tag) {
  char table[MESH_NAME_MAX];
  *tag = msh_legacy_region(name, table);
  if (*tag < 0) {
    int i = mesh_region_find(m->region, m->nregion, name);
    *tag = i >= 0 ? m->region[i].tag : msh_next_tag(m->region, m->nregion, sizeof *m->region, MESH_REGION_NAMED);
    snprintf(table, sizeof table, "%s", name);
  }
  int kind = *tag == MESH_REGION_FLUID ? MESH_KIND_FLUID : *tag < MESH_REGION_NAMED ? MESH_KIND_SOLID
                                                                                    : msh_region_kind_of_name(name);
  return mesh_add_region(m, *tag, kind, table);
}

/* Physical surface name -> face tag, registered in the boundary table (legacy names keep their tags,
 * others get the next tag from MESH_FACE_NAMED; the kind is set by mesh_classify_boundaries). */
static int msh_face_of_name(mesh *m, const char *name, int *tag) {
  *tag = mesh_face_legacy_tag(name);
  if (*tag < 0) {
    int i = mesh_boundary_find(m->boundary, m->nboundary, name);
    *tag = i >= 0 ? m->boundary[i].tag
                  : msh_next_tag(m->boundary, m->nboundary, sizeof *m->boundary, MESH_FACE_NAMED);
  }
  return mesh_add_boundary(m, *tag, MESH_KIND_NONE, name);
}

/* Value (region or face tag) of entity (dim, tag) from its named physical groups (all the same). */
static int msh_entity_value(msh_ctx *c, mesh *m, int dim, int tag, int64_t first_elem, int *value) {
  msh_in *r = &c->in;
  const char *what = dim == 3 ? "volume" : "surface";
  if (!c->have_entities)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: $Elements before (or without) $Entities", r->path, r->tok_line);
  const msh_entity *e = msh_find_entity(c, dim, tag);
  if (!e || e->nphys == 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element %lld: %s entity %d has no physical group (name it with "
                      "Physical %s(\"...\"))", r->path, r->tok_line, (long long)first_elem, what, tag,
                      dim == 3 ? "Volume" : "Surface");
  *value = -1;
  for (int k = 0; k < e->nphys; k++) {
    int ptag = c->phys[e->phys_off + k], v;
    const char *name = msh_phys_name(c, dim, ptag);
    if (!name || !*name)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element %lld: physical %s %d of entity %d has no name in "
                        "$PhysicalNames", r->path, r->tok_line, (long long)first_elem, what, ptag, tag);
    int st = dim == 3 ? msh_region_of_name(m, name, &v) : msh_face_of_name(m, name, &v);
    if (st) {
      char where[96];
      snprintf(where, sizeof where, "element %lld: physical %s '%.40s'", (long long)first_elem, what, name);
      return msh_prefix_error(st, r->path, where);
    }
    if (*value >= 0 && v != *value)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: %s entity %d belongs to conflicting physical groups", r->path,
                        r->tok_line, what, tag);
    *value = v;
  }
  return UTIL_OK;
}

/* 6V = det[x1-x0, x2-x0, x3-x0] and the longest edge of 4 points. */
static double msh_det(const double *x[4], double *lmax) {
  double a[3][3];
  *lmax = 0;
  for (int i = 0; i < 4; i++)
    for (int j = i + 1; j < 4; j++) {
      double d2 = 0;
      for (int k = 0; k < 3; k++) d2 += (x[i][k] - x[j][k]) * (x[i][k] - x[j][k]);
      *lmax = fmax(*lmax, sqrt(d2));
    }
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) a[i][k] = x[i + 1][k] - x[0][k];
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

/* An inverted or flat tetrahedron of the file: an input error naming the line (exit 2). */
static int msh_tet_volume_check(msh_ctx *c, int64_t gtag, const int64_t *v, long line) {
  const double *x[4];
  double lmax;
  for (int k = 0; k < 4; k++) x[k] = c->node_xyz + 3 * v[k];
  double d = msh_det(x, &lmax);
  if (!(d > 1e-10 * lmax * lmax * lmax))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element %lld: %s volume %.3e (tetrahedron nodes %lld %lld %lld %lld)",
                      c->in.path, line, (long long)gtag, d < 0 ? "negative" : "zero (degenerate)", d / 6,
                      (long long)c->node_tag[v[0]], (long long)c->node_tag[v[1]], (long long)c->node_tag[v[2]],
                      (long long)c->node_tag[v[3]]);
  return UTIL_OK;
}

/* One element: tag and nn node tags; keeps the first nv (4 for tets, 3 for triangles) as indices. */
static int msh_element(msh_ctx *c, int nn, int nv, int64_t *gtag, int64_t *v) {
  msh_in *r = &c->in;
  UTIL_CHECK(msh_int(r, "element tag", gtag));
  long line = r->tok_line;
  for (int k = 0; k < nn; k++) {
    int64_t nt;
    UTIL_CHECK(msh_int(r, "element node tag", &nt));
    if (k >= nv) continue;
    v[k] = msh_node_index(c, nt);
    if (v[k] < 0)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element %lld: node %lld is not defined in $Nodes", r->path, line,
                        (long long)*gtag, (long long)nt);
  }
  if (nv == 4) UTIL_CHECK(msh_tet_volume_check(c, *gtag, v, line));
  return UTIL_OK;
}

static int msh_element_block(msh_ctx *c, mesh *m, int64_t nelem_total) {
  msh_in *r = &c->in;
  int64_t dim, etag, type, n, g, v[4];
  UTIL_CHECK(msh_int(r, "element block entity dimension", &dim));
  UTIL_CHECK(msh_int(r, "element block entity tag", &etag));
  UTIL_CHECK(msh_int(r, "element type", &type));
  long bline = r->tok_line;
  UTIL_CHECK(msh_count_bounded(r, "number of elements in block", 4, &n));
  int nn = msh_type_nodes(type);
  if (nn == 0) return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: unknown element type %lld", r->path, bline, (long long)type);
  if ((dim == 3 && type != 4 && type != 11) || (dim == 2 && type != 2 && type != 9))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element type %lld in a %lld-dimensional block is not supported (only "
                      "tetrahedra 4/11 and triangles 2/9)", r->path, bline, (long long)type, (long long)dim);
  if (c->nelem_read + n > nelem_total)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: element blocks hold more elements than the %lld announced", r->path,
                      bline, (long long)nelem_total);
  int value = -1;
  c->nelem_read += n;
  for (int64_t i = 0; i < n; i++) {
    UTIL_CHECK(msh_element(c, nn, dim == 3 ? 4 : dim == 2 ? 3 : 0, &g, v));
    if (i == 0 && dim >= 2) UTIL_CHECK(msh_entity_value(c, m, (int)dim, (int)etag, g, &value));
    if (dim == 3) {
      memcpy(c->tet + 4 * c->ntet, v, 4 * sizeof *v);
      c->tet_gtag[c->ntet] = g;
      c->tet_region[c->ntet++] = value;
    } else if (dim == 2) {
      memcpy(c->face + 3 * c->nface, v, 3 * sizeof *v);
      c->face_gtag[c->nface] = g;
      c->face_tag[c->nface++] = value;
    }
  }
  return UTIL_OK;
}

static int msh_elements(msh_ctx *c, mesh *m) {
  msh_in *r = &c->in;
  if (!c->have_nodes)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: $Elements before $Nodes", r->path, r->tok_line);
  if (c->have_elements) return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: second $Elements section", r->path, r->tok_line);
  int64_t nblock, ne, tmin, tmax;
  UTIL_CHECK(msh_count_bounded(r, "number of element blocks", 8, &nblock));
  UTIL_CHECK(msh_count_bounded(r, "number of elements", 4, &ne));
  long hline = r->tok_line;
  UTIL_CHECK(msh_int(r, "minimum element tag", &tmin));
  UTIL_CHECK(msh_int(r, "maximum element tag", &tmax));
  if (c->check) {
    int st = c->check(c->check_user, c->nnode, ne);
    if (st) {
      char where[64];
      snprintf(where, sizeof where, "line %ld: $Nodes and $Elements header counts", hline);
      return msh_prefix_error(st, r->path, where);
    }
  }
  int64_t cap = ne > 0 ? ne : 1;
  UTIL_ALLOC(c->tet, 4 * cap);
  UTIL_ALLOC(c->face, 3 * cap);
  UTIL_ALLOC(c->tet_gtag, cap);
  UTIL_ALLOC(c->face_gtag, cap);
  UTIL_ALLOC(c->tet_region, cap);
  UTIL_ALLOC(c->face_tag, cap);
  for (int64_t b = 0; b < nblock; b++) UTIL_CHECK(msh_element_block(c, m, ne));
  UTIL_CHECK(msh_expect(r, "$EndElements"));
  if (c->nelem_read != ne)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: $Elements announces %lld elements (line %ld) but its %lld blocks hold "
                      "%lld", r->path, r->tok_line, (long long)ne, hline, (long long)nblock,
                      (long long)c->nelem_read);
  c->have_elements = 1;
  return UTIL_OK;
}

static int msh_skip_section(msh_ctx *c, const char *name, size_t n) {
  msh_in *r = &c->in;
  long start = r->tok_line;
  char end[80];
  snprintf(end, sizeof end, "$End%.*s", (int)(n < 60 ? n : 60), name);
  while (msh_next(r))
    if (msh_tok_is(r, end)) return UTIL_OK;
  return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: section $%.*s has no %s (truncated file?)", r->path, start,
                    (int)(n < 60 ? n : 60), name, end);
}

static int msh_sections(msh_ctx *c, mesh *m) {
  msh_in *r = &c->in;
  if (!msh_next(r)) return UTIL_ERROR(UTIL_ERR_INPUT, "%s:1: empty file, not a Gmsh MSH file", r->path);
  if (!msh_tok_is(r, "$MeshFormat"))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: not a Gmsh MSH file (expected $MeshFormat, found '%.*s')", r->path,
                      r->tok_line, (int)(r->ntok < 40 ? r->ntok : 40), r->tok);
  UTIL_CHECK(msh_format(c));
  while (msh_next(r)) {
    if (r->ntok < 2 || r->tok[0] != '$')
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: expected a section header ($Name), found '%.*s'", r->path,
                        r->tok_line, (int)(r->ntok < 40 ? r->ntok : 40), r->tok);
    if (msh_tok_is(r, "$PhysicalNames")) UTIL_CHECK(msh_physical_names(c));
    else if (msh_tok_is(r, "$Entities")) UTIL_CHECK(msh_entities(c));
    else if (msh_tok_is(r, "$Nodes")) UTIL_CHECK(msh_nodes(c));
    else if (msh_tok_is(r, "$Elements")) UTIL_CHECK(msh_elements(c, m));
    else if (msh_tok_is(r, "$PartitionedEntities"))
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: partitioned MSH files are not supported (save unpartitioned)",
                        r->path, r->tok_line);
    else UTIL_CHECK(msh_skip_section(c, r->tok + 1, r->ntok - 1));
  }
  if (!c->have_nodes || !c->have_elements)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: missing $%s section", r->path, r->line,
                      !c->have_nodes ? "Nodes" : "Elements");
  if (c->ntet == 0) return UTIL_ERROR(UTIL_ERR_INPUT, "%s: no tetrahedra (element type 4 or 11)", r->path);
  return UTIL_OK;
}

/* Keep only nodes used by tets (drops e.g. P2 mid-edge nodes and geometry points), fill m. */
static int msh_build(msh_ctx *c, mesh *m) {
  int64_t *newi;
  UTIL_ALLOC(newi, c->nnode > 0 ? c->nnode : 1);
  for (int64_t i = 0; i < c->nnode; i++) newi[i] = -1;
  for (int64_t i = 0; i < 4 * c->ntet; i++) newi[c->tet[i]] = 0;
  m->nv = 0;
  for (int64_t i = 0; i < c->nnode; i++)
    if (newi[i] >= 0) newi[i] = m->nv++;
  int st = UTIL_OK;
  for (int64_t i = 0; i < 3 * c->nface && !st; i++)
    if (newi[c->face[i]] < 0)
      st = UTIL_ERROR(UTIL_ERR_MESH, "%s: element %lld: triangle node %lld is not a vertex of any tetrahedron",
                      c->in.path, (long long)c->face_gtag[i / 3], (long long)c->node_tag[c->face[i]]);
  m->xyz = st ? NULL : util_malloc((size_t)(3 * m->nv), sizeof *m->xyz);
  if (!st && !m->xyz) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  if (st) {
    free(newi);
    return st;
  }
  for (int64_t i = 0; i < c->nnode; i++)
    if (newi[i] >= 0) memcpy(m->xyz + 3 * newi[i], c->node_xyz + 3 * i, 3 * sizeof(double));
  for (int64_t i = 0; i < 4 * c->ntet; i++) c->tet[i] = newi[c->tet[i]];
  for (int64_t i = 0; i < 3 * c->nface; i++) c->face[i] = newi[c->face[i]];
  free(newi);
  m->ntet = c->ntet, m->tet = c->tet, m->tet_region = c->tet_region;
  m->nface = c->nface, m->face = c->face, m->face_tag = c->face_tag;
  c->tet = c->face = NULL;
  c->tet_region = c->face_tag = NULL;
  return UTIL_OK;
}

static int msh_finish(msh_ctx *c, mesh *m) {
  UTIL_CHECK(msh_build(c, m));
  int st = mesh_orient_faces(m, c->face_gtag);
  if (st) return msh_prefix_error(st, c->in.path, "boundary triangle (numbered by Gmsh element tag)");
  st = mesh_classify_boundaries(m, c->face_gtag);
  if (st) return msh_prefix_error(st, c->in.path, "physical surfaces");
  st = mesh_derive_interface(m);
  if (st) return msh_prefix_error(st, c->in.path, "interface");
  st = mesh_check(m);
  if (st) return msh_prefix_error(st, c->in.path, "mesh check (tets and faces numbered from 0 in file order)");
  return UTIL_OK;
}

static void msh_ctx_free(msh_ctx *c) {
  free(c->in.buf);
  free(c->pn);
  free(c->ent);
  free(c->phys);
  free(c->node_tag);
  free(c->node_xyz);
  free(c->map);
  free(c->sorted);
  free(c->tet);
  free(c->face);
  free(c->tet_gtag);
  free(c->face_gtag);
  free(c->tet_region);
  free(c->face_tag);
}

int mesh_read_msh(const char *path, mesh *m) { return mesh_read_msh_checked(path, NULL, NULL, m); }

int mesh_read_msh_checked(const char *path, mesh_msh_check_fn check, void *user, mesh *m) {
  memset(m, 0, sizeof *m);
  msh_ctx c;
  memset(&c, 0, sizeof c);
  c.check = check, c.check_user = user;
  int st;
  UTIL_CHECK_GOTO(st, msh_load(path, &c.in), done);
  UTIL_CHECK_GOTO(st, msh_sections(&c, m), done);
  UTIL_CHECK_GOTO(st, msh_finish(&c, m), done);
done:
  msh_ctx_free(&c);
  if (st) mesh_free(m);
  return st;
}
