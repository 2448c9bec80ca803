/* Bounded-memory sweeps of volume files (cli.h): the volumes are read,
 * swept and spilled in groups that fit the --memory budget, and the mesh is
 * written from the spill (mesh_stream.h) once every group is in.  Under MPI
 * rank 0 indexes the files, every rank takes a run of volumes balanced by
 * hex count, reads only those, and writes its piece; the summary is reduced
 * exactly.  When one process reads everything in its first group, the run
 * goes on in memory as it always did. */
#define _GNU_SOURCE /* O_TMPFILE, linkat */
#include "cli.h"

#include <sweepls/mesh_stream.h>
#include <sweepls/quality_cl.h>

#include <errno.h>
#include <fcntl.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sls_io.h"

#define MIB (1024.0 * 1024.0)

int sls_cli_parse_size(const char *s, uint64_t *bytes)
{
  char *end;
  double v, mult = 1;
  errno = 0;
  v = strtod(s, &end);
  if (end == s || errno || !isfinite(v) || v < 0)
    return -1;
  switch (*end) {
  case '\0': break;
  case 'k':
  case 'K':
    mult = 1024.0;
    end++;
    break;
  case 'm':
  case 'M':
    mult = MIB;
    end++;
    break;
  case 'g':
  case 'G':
    mult = MIB * 1024.0;
    end++;
    break;
  case 't':
  case 'T':
    mult = MIB * MIB;
    end++;
    break;
  default: return -1;
  }
  if (mult > 1 && (!strcmp(end, "B") || !strcmp(end, "iB")))
    end += strlen(end);
  if (*end || v * mult >= 9.2e18)
    return -1;
  *bytes = (uint64_t)(v * mult);
  return 0;
}

uint64_t sls_cli_default_budget(const sls_cli_par_t *par)
{
  long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
  uint64_t mem = pages > 0 && psz > 0 ? (uint64_t)pages * (uint64_t)psz : (uint64_t)4 << 30;
  return mem / 2 / (uint64_t)(par->local_size > 0 ? par->local_size : 1);
}

/* ---- where the volumes come from ------------------------------------------ */

/* An index entry as it travels between ranks. */
typedef struct vol_at {
  uint64_t file, offset, line, index, nnodes, nquads, nlayers;
} vol_at_t;

typedef struct vsrc {
  char **files;
  size_t nfiles;
  int ranged; /* reading this rank's entries [pos, last) of at */
  const vol_at_t *at;
  size_t pos, last;
  size_t file; /* the file being read */
  sls_volume_reader_t *rd;
  size_t next;           /* the number of the next volume among all inputs */
  sls_volume_t *pending; /* read, not yet in a group */
  size_t pending_file, pending_no;
  int done; /* no volume left */
  uint64_t bytes_total, bytes_before;
} vsrc_t;

static sls_status_t vsrc_open(vsrc_t *s, size_t f)
{
  sls_volume_reader_close(s->rd);
  s->rd = NULL;
  s->file = f;
  return sls_volume_reader_open(s->files[f], sls_cli_log, NULL, &s->rd);
}

/* This rank's next index entry, checking that what follows it in the file
 * is a volume or the end (else the reader's message about it). */
static sls_status_t vsrc_ranged(vsrc_t *s, sls_volume_t **v, size_t *file, size_t *no)
{
  const vol_at_t *e = &s->at[s->pos];
  sls_volume_index_entry_t ie;
  sls_status_t st;
  if (!s->rd || s->file != e->file) {
    memset(&ie, 0, sizeof ie);
    ie.offset = e->offset;
    ie.line = (size_t)e->line;
    ie.index = (size_t)e->index;
    if ((st = vsrc_open(s, (size_t)e->file)) != SLS_OK || (st = sls_volume_reader_seek(s->rd, &ie)) != SLS_OK)
      return st;
  }
  if ((st = sls_volume_reader_next(s->rd, v)) != SLS_OK)
    return st;
  if (!*v) {
    sls_cli_error("%s: no volume at line %llu where the index found one (was the file changed?)", s->files[e->file],
                  (unsigned long long)e->line);
    return SLS_ERR_PARSE;
  }
  if (sls_volume_reader_at_volume(s->rd) < 0) {
    sls_volume_t *x = NULL;
    st = sls_volume_reader_next(s->rd, &x); /* reports what is there */
    sls_volume_destroy(x);
    if (st == SLS_OK)
      st = SLS_ERR_PARSE;
    sls_volume_destroy(*v);
    *v = NULL;
    return st;
  }
  *file = (size_t)e->file;
  *no = s->pos++;
  return SLS_OK;
}

/* The next volume of the inputs (*v NULL at the end). */
static sls_status_t vsrc_next(vsrc_t *s, sls_volume_t **v, size_t *file, size_t *no)
{
  sls_status_t st;
  *v = NULL;
  if (s->ranged)
    return s->pos < s->last ? vsrc_ranged(s, v, file, no) : SLS_OK;
  for (;;) {
    if (!s->rd) {
      if (s->file >= s->nfiles)
        return SLS_OK;
      if ((st = vsrc_open(s, s->file)) != SLS_OK)
        return st;
    }
    if ((st = sls_volume_reader_next(s->rd, v)) != SLS_OK)
      return st;
    if (*v) {
      *file = s->file;
      *no = s->next++;
      return SLS_OK;
    }
    s->bytes_before += sls_volume_reader_offset(s->rd);
    sls_volume_reader_close(s->rd);
    s->rd = NULL;
    s->file++;
  }
}

static double vsrc_progress(const vsrc_t *s)
{
  uint64_t at = s->bytes_before + (s->rd ? sls_volume_reader_offset(s->rd) : 0);
  return s->bytes_total ? (double)at / (double)s->bytes_total : 0.0;
}

/* ---- groups ----------------------------------------------------------------- */

typedef struct group {
  sls_volume_t **v;
  size_t *file, *no;
  size_t n, cap;
  double bytes; /* the estimate */
} group_t;

static void group_clear(group_t *g)
{
  size_t k;
  for (k = 0; k < g->n; k++)
    sls_volume_destroy(g->v[k]);
  g->n = 0;
  g->bytes = 0;
}

static void group_free(group_t *g)
{
  group_clear(g);
  free(g->v);
  free(g->file);
  free(g->no);
  memset(g, 0, sizeof *g);
}

static int group_push(group_t *g, sls_volume_t *v, size_t file, size_t no)
{
  if (g->n == g->cap) {
    size_t nc = g->cap ? 2 * g->cap : 64;
    sls_volume_t **nv = realloc(g->v, nc * sizeof *nv);
    size_t *nf, *nn;
    if (!nv)
      return -1;
    g->v = nv;
    if (!(nf = realloc(g->file, nc * sizeof *nf)))
      return -1;
    g->file = nf;
    if (!(nn = realloc(g->no, nc * sizeof *nn)))
      return -1;
    g->no = nn;
    g->cap = nc;
  }
  g->v[g->n] = v;
  g->file[g->n] = file;
  g->no[g->n++] = no;
  return 0;
}

/* The next group: volumes while their estimates fit the budget (at least
 * one; one alone over the budget is swept alone, with a warning).
 * s->done says whether the inputs are exhausted. */
static sls_status_t read_group(vsrc_t *s, uint64_t budget, int opencl, group_t *g)
{
  sls_status_t st;
  group_clear(g);
  for (;;) {
    double e;
    if (!s->pending) {
      if ((st = vsrc_next(s, &s->pending, &s->pending_file, &s->pending_no)) != SLS_OK)
        return st;
      if (!s->pending) {
        s->done = 1;
        return SLS_OK;
      }
    }
    e = (double)sls_sweep_estimate_bytes(s->pending, opencl);
    if (g->n && g->bytes + e > (double)budget)
      return SLS_OK;
    if (group_push(g, s->pending, s->pending_file, s->pending_no))
      return SLS_ERR_NO_MEMORY;
    s->pending = NULL;
    g->bytes += e;
    if (g->n == 1 && e > (double)budget) {
      sls_cli_warning("%s: volume %zu '%s' needs about %.0f MB, more than --memory %.0f MB: swept alone",
                      s->files[g->file[0]], g->no[0], g->v[0]->name, e / MIB, (double)budget / MIB);
      return SLS_OK;
    }
  }
}

/* ---- one run ------------------------------------------------------------------ */

typedef struct run {
  const sls_cli_sweep_args_t *a;
  const sls_cli_par_t *par;
  sls_cli_engine_t eng;
  sls_quality_cl_t *q;
  int q_failed; /* the quality kernel failed once: the reference from then on */
  sls_hexstream_t *hs;
  sls_quality_acc_t acc;
  uint64_t nvol, nfailed, nproblems;
  char ext[16];
} run_t;

/* OpenCL gave up in auto mode: the reference backend from now on. */
static void drop_opencl(run_t *R)
{
  sls_quality_cl_destroy(R->q);
  R->q = NULL;
  sls_opencl_destroy(R->eng.cl);
  R->eng.cl = NULL;
  R->eng.fell_back = 1;
}

static sls_status_t group_sweep(run_t *R, const group_t *g, sls_sweep_result_t **r)
{
  sls_sweep_options_t so = *R->a->so;
  sls_status_t st;
  so.proj = R->a->p->opt;
  so.progress = NULL;
  /* a group is a run of consecutive volumes: messages number them in the whole list */
  st = sls_sweep_numbered(g->v, g->n, g->no[0], &so, R->eng.cl, r);
  if (st == SLS_OK || !R->eng.cl || R->a->p->backend != SLS_CLI_BACKEND_AUTO)
    return st;
  sls_cli_warning("OpenCL sweep failed (%s); using the reference backend", sls_status_string(st));
  drop_opencl(R);
  return sls_sweep_numbered(g->v, g->n, g->no[0], &so, NULL, r);
}

static sls_status_t group_quality(run_t *R, sls_hexmesh_t *m)
{
  sls_status_t st = SLS_OK;
  if (R->eng.cl && !R->q_failed) {
    if (!R->q)
      st = sls_quality_cl_new(R->eng.cl, R->a->p->opt.precision, sls_cli_log, NULL, &R->q);
    if (st == SLS_OK)
      st = sls_quality_cl_run(R->q, m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape);
    if (st == SLS_OK || R->a->p->backend != SLS_CLI_BACKEND_AUTO)
      return st;
    sls_cli_warning("OpenCL quality kernel failed (%s); using the reference", sls_status_string(st));
    R->q_failed = 1;
  }
  return sls_hex_quality_reference(m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape);
}

/* Sweep a group, name its failures, add its mesh to the stream and its
 * hexes to the summary's first pass. */
static sls_status_t group_run(run_t *R, const group_t *g)
{
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t *m = NULL;
  size_t *N = NULL, *F = NULL, *L = NULL, v, k = 0;
  sls_status_t st = group_sweep(R, g, &r);
  if (st != SLS_OK) {
    sls_cli_error("sweep (%s backend): %s", sls_cli_engine_name(&R->eng), sls_status_string(st));
    return st;
  }
  for (v = 0; v < g->n; v++)
    if (r->status[v] != SLS_OK) {
      R->nfailed++;
      sls_cli_error("%s: volume %zu '%s': the layer fit to layer %zu failed: %s; volume left out",
                    R->a->files[g->file[v]], g->no[v], g->v[v]->name, r->failed_layer[v],
                    sls_status_string(r->status[v]));
    }
  R->nvol += g->n;
  R->nproblems += r->nproblems;
  N = malloc((g->n + 1) * sizeof *N);
  F = malloc((g->n + 1) * sizeof *F);
  L = malloc((g->n + 1) * sizeof *L);
  if (!N || !F || !L || !(m = sls_cli_ok_mesh(r, 1))) {
    st = SLS_ERR_NO_MEMORY;
    sls_cli_error("out of memory for the mesh of a group");
    goto done;
  }
  for (v = 0; v < g->n; v++)
    if (r->status[v] == SLS_OK) {
      N[k] = g->v[v]->nnodes;
      F[k] = g->v[v]->nquads;
      L[k++] = g->v[v]->nlayers;
    }
  sls_sweep_result_destroy(r); /* the mesh holds what is needed of it */
  r = NULL;
  if ((st = group_quality(R, m)) != SLS_OK) {
    sls_cli_error("quality: %s", sls_status_string(st));
    goto done;
  }
  sls_quality_acc_add(&R->acc, m->f_shape, m->shape, m->nhex);
  if ((st = sls_hexstream_add(R->hs, m, k, N, F, L)) != SLS_OK)
    sls_cli_error("the spilled mesh: %s", sls_status_string(st));
done:
  sls_sweep_result_destroy(r);
  sls_hexmesh_destroy(m);
  free(N);
  free(F);
  free(L);
  return st;
}

/* SWEEPLS_FAULT_KILL_RANK=r: rank r kills itself after its first group;
 * r:write: once its piece is written under its hidden name (the tests'
 * rank that dies mid-run). */
static void fault_kill(const sls_cli_par_t *par, const char *when)
{
  const char *k = getenv("SWEEPLS_FAULT_KILL_RANK"), *colon = k ? strchr(k, ':') : NULL;
  if (!par->mpi || !k || !*k || atoi(k) != par->rank)
    return;
  if ((colon && !strcmp(colon + 1, when)) || (!colon && !strcmp(when, "group")))
    raise(SIGKILL);
}

/* ---- the index and the shares of the ranks ------------------------------------- */

/* Rank 0 indexes every file; every rank gets the entries and its share. */
static int share_volumes(vsrc_t *s, const sls_cli_par_t *par, vol_at_t **at_out)
{
  vol_at_t *at = NULL;
  uint64_t n = 0, total = 0, cum = 0, head[2] = {0, 0};
  size_t f, k, cap = 0;
  int bad = 0;
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  if (par->rank == 0)
    for (f = 0; f < s->nfiles && !bad; f++) {
      sls_volume_index_entry_t *e = NULL;
      size_t ne = 0;
      if (sls_volume_index_file(s->files[f], sls_cli_log, NULL, &e, &ne) != SLS_OK ||
          sls_grow((void **)&at, &cap, (size_t)n + ne, sizeof *at)) {
        bad = 1;
        free(e);
        break;
      }
      for (k = 0; k < ne; k++, n++) {
        vol_at_t *x = &at[n];
        x->file = f;
        x->offset = e[k].offset;
        x->line = e[k].line;
        x->index = e[k].index;
        x->nnodes = e[k].nnodes;
        x->nquads = e[k].nquads;
        x->nlayers = e[k].nlayers;
      }
      free(e);
    }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  if (par->rank == 0 && !bad) {
    char msg[160];
    snprintf(msg, sizeof msg, "index: %llu volumes in %llu bytes, %.3f s", (unsigned long long)n,
             (unsigned long long)s->bytes_total,
             (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    sls_cli_log(NULL, SLS_LOG_INFO, msg);
  }
  head[0] = (uint64_t)bad;
  head[1] = n;
  sls_cli_par_bcast(par, head, sizeof head);
  if (head[0]) {
    free(at);
    return -1;
  }
  n = head[1];
  if (par->rank != 0 && !(at = malloc((size_t)(n ? n : 1) * sizeof *at)))
    bad = 1;
  if (sls_cli_par_max(par, bad)) {
    free(at);
    return -1;
  }
  sls_cli_par_bcast(par, at, (size_t)n * sizeof *at);
  /* contiguous runs of volumes, split where the hexes before reach r/R of all */
  for (k = 0; k < n; k++)
    total += at[k].nquads * (at[k].nlayers ? at[k].nlayers : 1) + 1;
  s->ranged = 1;
  s->at = at;
  s->pos = s->last = (size_t)n;
  for (k = 0; k <= n; k++) {
    if (s->pos == n && cum * (uint64_t)par->size >= (uint64_t)par->rank * total)
      s->pos = k;
    if (cum * (uint64_t)par->size >= (uint64_t)(par->rank + 1) * total && par->rank + 1 < par->size) {
      s->last = k;
      break;
    }
    if (k < n)
      cum += at[k].nquads * (at[k].nlayers ? at[k].nlayers : 1) + 1;
  }
  if (s->last < s->pos)
    s->last = s->pos;
  {
    char msg[160];
    uint64_t mine = 0;
    for (k = s->pos; k < s->last; k++)
      mine += at[k].nquads * at[k].nlayers;
    snprintf(msg, sizeof msg, "rank %d of %d: volumes %zu..%zu (%llu hexes)", par->rank, par->size, s->pos, s->last,
             (unsigned long long)mine);
    sls_cli_log(NULL, SLS_LOG_INFO, msg);
  }
  *at_out = at;
  return 0;
}

/* Every rank its own device when there are several on the node. */
static void pick_device(sls_cli_proj_t *p, const sls_cli_par_t *par)
{
  sls_device_info_t info[16];
  size_t n = 0;
  if (par->size < 2 || p->device >= 0 || p->backend == SLS_CLI_BACKEND_REFERENCE)
    return;
  if (sls_opencl_list_devices(info, 16, &n) == SLS_OK && n > 1)
    p->device = info[par->local_rank % (int)(n < 16 ? n : 16)].index;
}

/* ---- the output ------------------------------------------------------------------ */

static void dir_of(const char *path, char *dir, size_t cap)
{
  const char *slash = path ? strrchr(path, '/') : NULL;
  if (!path)
    snprintf(dir, cap, "%s", getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
  else if (!slash)
    snprintf(dir, cap, ".");
  else if (slash == path)
    snprintf(dir, cap, "/");
  else
    snprintf(dir, cap, "%.*s", (int)(slash - path), path);
}

/* One process: the file, or a .pvtu's one piece and its index. */
static sls_status_t write_single(run_t *R)
{
  char name[1024], path[2048];
  const char *pieces[1];
  sls_status_t st;
  if (strcmp(R->ext, ".pvtu"))
    return sls_hexstream_write(R->hs, R->a->out, 1, NULL, sls_cli_log, NULL);
  sls_cli_piece_name(R->a->out, 0, ".vtu", name, sizeof name, path, sizeof path);
  if ((st = sls_hexstream_write(R->hs, path, 1, NULL, sls_cli_log, NULL)) != SLS_OK)
    return st;
  pieces[0] = name;
  if ((st = sls_pvtu_write(R->a->out, pieces, 1, SLS_PVTU_QUALITY, sls_cli_log, NULL)) != SLS_OK)
    remove(path);
  return st;
}

/* The .pvtu index naming every rank's piece (rank 0). */
static sls_status_t write_index(const run_t *R)
{
  int r, n = R->par->size;
  char **names = calloc((size_t)n, sizeof *names), path[2048];
  sls_status_t st = SLS_ERR_NO_MEMORY;
  if (!names)
    return st;
  for (r = 0; r < n; r++) {
    if (!(names[r] = malloc(1024)))
      goto done;
    sls_cli_piece_name(R->a->out, r, ".vtu", names[r], 1024, path, sizeof path);
  }
  st = sls_pvtu_write(R->a->out, (const char *const *)names, (size_t)n, SLS_PVTU_QUALITY, sls_cli_log, NULL);
done:
  for (r = 0; r < n; r++)
    free(names[r]);
  free(names);
  return st;
}

/* A rank's piece, written where nobody sees it until every rank has
 * written its own: an unnamed file in the output's folder (O_TMPFILE: it
 * vanishes with the process, even one killed by SIGKILL), linked in place
 * at the end; where the file system has no unnamed files, a hidden name
 * (.PIECE) that a stopped process removes. */
typedef struct staged {
  FILE *anon;
  int anon_fd;
  char stage[4096]; /* the hidden name, when not anon */
  char path[2048];  /* the piece */
  int published;
} staged_t;

static void stage_open(staged_t *sp, const char *dir, const char *name)
{
  sp->anon = NULL;
  sp->anon_fd = -1;
  sp->published = 0;
  snprintf(sp->stage, sizeof sp->stage, "%s/.%s", dir, name);
#ifdef O_TMPFILE
  sp->anon_fd = open(dir, O_TMPFILE | O_RDWR, 0666);
  if (sp->anon_fd >= 0 && !(sp->anon = fdopen(sp->anon_fd, "w+b"))) {
    close(sp->anon_fd);
    sp->anon_fd = -1;
  }
#endif
  if (!sp->anon)
    sls_cli_par_doom(sp->stage);
}

static sls_status_t stage_write(run_t *R, staged_t *sp, const sls_msh_part_t *part)
{
  sls_status_t st;
  if (!sp->anon)
    return sls_hexstream_write(R->hs, sp->stage, 1, part, sls_cli_log, NULL);
  st = sls_hexstream_write_stream(R->hs, sp->anon, sp->path, 1, part, sls_cli_log, NULL);
  if (st == SLS_OK && (fflush(sp->anon) != 0 || ferror(sp->anon))) {
    sls_cli_error("%s: write failed: %s", sp->path, strerror(errno));
    st = SLS_ERR_IO;
  }
  return st;
}

/* The piece under its name: linked (through a temporary name, renamed onto
 * it) or renamed from the hidden one. */
static int stage_publish(staged_t *sp)
{
  char tmp[4096];
  if (sp->anon) {
    char proc[64];
    snprintf(proc, sizeof proc, "/proc/self/fd/%d", sp->anon_fd);
    snprintf(tmp, sizeof tmp, "%s.sls-tmp0", sp->path);
    sls_cli_par_doom(sp->path); /* covers tmp too */
    remove(tmp);
    if (linkat(AT_FDCWD, proc, AT_FDCWD, tmp, AT_SYMLINK_FOLLOW) != 0) {
      sls_cli_error("%s: cannot link the written piece in place: %s", sp->path, strerror(errno));
      return -1;
    }
    if (rename(tmp, sp->path) != 0) {
      sls_cli_error("%s: cannot rename %s onto it: %s", sp->path, tmp, strerror(errno));
      remove(tmp);
      return -1;
    }
  } else if (rename(sp->stage, sp->path) != 0) {
    sls_cli_error("%s: cannot rename %s onto it: %s", sp->path, sp->stage, strerror(errno));
    return -1;
  } else
    sls_cli_par_doom(sp->path);
  sp->published = 1;
  return 0;
}

static void stage_close(staged_t *sp, int keep)
{
  if (!keep) {
    if (!sp->anon)
      remove(sp->stage);
    if (sp->published)
      remove(sp->path);
  }
  if (sp->anon)
    fclose(sp->anon);
  sp->anon = NULL;
}

/* Every rank its piece, in two steps so that no piece appears unless all
 * were written: each writes its piece unseen; when all have, each puts its
 * own in place; then rank 0 writes the .pvtu index.  A failure anywhere
 * removes every piece. */
static sls_status_t write_pieces(run_t *R, const uint64_t *before, const double *box)
{
  const sls_cli_par_t *par = R->par;
  int msh = !strcmp(R->ext, ".msh"), bad;
  char name[1024], dir[2048];
  sls_msh_part_t part;
  staged_t sp;
  sls_status_t st;
  sls_cli_piece_name(R->a->out, msh ? par->rank + 1 : par->rank, msh ? ".msh" : ".vtu", name, sizeof name, sp.path,
                     sizeof sp.path);
  dir_of(R->a->out, dir, sizeof dir);
  memset(&part, 0, sizeof part);
  part.part = par->rank + 1;
  part.nparts = par->size;
  part.node_tag0 = (size_t)before[0];
  part.elem_tag0 = (size_t)before[1];
  memcpy(part.box, box, sizeof part.box);
  stage_open(&sp, dir, name);
  st = stage_write(R, &sp, msh ? &part : NULL);
  fault_kill(par, "write");
  bad = sls_cli_par_max(par, st != SLS_OK);
  if (!bad)
    bad = sls_cli_par_max(par, stage_publish(&sp) != 0);
  if (!bad && !msh) {
    int ibad = par->rank == 0 ? write_index(R) != SLS_OK : 0;
    sls_cli_par_bcast(par, &ibad, sizeof ibad);
    bad = ibad;
  }
  stage_close(&sp, !bad);
  if (bad && par->rank == 0)
    sls_cli_error("%s: a rank could not write its piece; no piece is left", R->a->out);
  sls_cli_par_spare_all();
  return bad ? SLS_ERR_IO : SLS_OK;
}

/* ---- after the last group ----------------------------------------------------------- */

static int finish(run_t *R)
{
  const sls_cli_par_t *par = R->par;
  uint64_t tot[5], mine[2], before[2];
  double lo[3], hi[3], box[6];
  sls_quality_summary_t qs;
  int k, bad = 0;
  tot[0] = R->nvol;
  tot[1] = R->nfailed;
  tot[2] = R->nproblems;
  tot[3] = mine[0] = sls_hexstream_nnodes(R->hs);
  tot[4] = mine[1] = sls_hexstream_nhex(R->hs);
  sls_cli_par_sum(par, tot, 5);
  sls_cli_par_exscan(par, mine, before, 2);
  sls_hexstream_box(R->hs, box);
  for (k = 0; k < 3; k++) { /* a rank without nodes has no say */
    lo[k] = mine[0] ? box[k] : INFINITY;
    hi[k] = mine[0] ? box[3 + k] : -INFINITY;
  }
  sls_cli_par_minmax(par, lo, hi, 3);
  for (k = 0; k < 3; k++) {
    box[k] = tot[3] ? lo[k] : 0;
    box[3 + k] = tot[3] ? hi[k] : 0;
  }
  sls_cli_par_quality(par, &R->acc, 1);
  bad = sls_hexstream_quality_dev(R->hs, &R->acc, sls_quality_acc_mean(&R->acc)) != SLS_OK;
  if (sls_cli_par_max(par, bad))
    return SLS_CLI_EXIT_USAGE;
  sls_cli_par_quality(par, &R->acc, 2);
  sls_quality_acc_finish(&R->acc, &qs);
  if (par->rank == 0) {
    sls_cli_print_summary((size_t)tot[0], (size_t)tot[1], (size_t)tot[2], 0, 0, (size_t)tot[3], (size_t)tot[4], &R->eng,
                          R->a->p, R->a->so);
    sls_quality_print(stdout, &qs);
    fflush(stdout);
    if (R->a->qjson && sls_quality_write_json_file(R->a->qjson, &qs, sls_cli_log, NULL) != SLS_OK)
      bad = 1;
  }
  sls_cli_par_bcast(par, &bad, sizeof bad);
  if (bad)
    return SLS_CLI_EXIT_USAGE;
  if (R->a->out) {
    /* under MPI .pvtu and .msh are pieces; .vtk and .vtu (one rank only) one file */
    int pieces = par->mpi && (!strcmp(R->ext, ".pvtu") || !strcmp(R->ext, ".msh"));
    sls_status_t st = pieces ? write_pieces(R, before, box) : write_single(R);
    if (st != SLS_OK)
      return SLS_CLI_EXIT_USAGE;
  }
  return tot[1] ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;
}

/* The first group held everything: the in-memory sweep, as without a budget. */
static int in_memory(run_t *R, group_t *g)
{
  sls_cli_inputs_t in;
  size_t k;
  int rc;
  memset(&in, 0, sizeof in);
  in.v = g->v;
  in.n = in.cap = g->n;
  in.src = malloc((g->n + 1) * sizeof *in.src);
  in.model = malloc((g->n + 1) * sizeof *in.model);
  if (!in.src || !in.model) {
    free(in.src);
    free(in.model);
    sls_cli_error("out of memory");
    return SLS_CLI_EXIT_USAGE;
  }
  for (k = 0; k < g->n; k++) {
    in.src[k] = R->a->files[g->file[k]];
    in.model[k] = -1;
  }
  rc = sls_cli_sweep_in_memory(&in, &R->eng, R->a);
  free(in.src);
  free(in.model);
  return rc;
}

int sls_cli_sweep_stream(const sls_cli_sweep_args_t *a, const sls_cli_par_t *par)
{
  run_t R;
  vsrc_t src;
  group_t g;
  vol_at_t *at = NULL;
  sls_cli_proj_t p = *a->p;
  sls_cli_sweep_args_t args = *a;
  char dir[2048];
  size_t f, groups = 0;
  int rc = SLS_CLI_EXIT_USAGE, bad = 0, have_eng = 0, tty = isatty(STDERR_FILENO) && par->rank == 0;
  sls_status_t st = SLS_OK;

#if defined(M_MMAP_THRESHOLD)
  /* big arrays straight from mmap and back to the system when freed: glibc's
   * adaptive threshold would keep a group's freed arrays in the heap, where
   * the next group's do not always fit (the peak then grows with the groups) */
  mallopt(M_MMAP_THRESHOLD, 64 * 1024);
#endif
  memset(&R, 0, sizeof R);
  memset(&src, 0, sizeof src);
  memset(&g, 0, sizeof g);
  args.p = &p;
  R.a = &args;
  R.par = par;
  if (a->out)
    sls_path_ext(a->out, R.ext, sizeof R.ext);
  sls_quality_acc_init(&R.acc);
  src.files = a->files;
  src.nfiles = a->nfiles;
  for (f = 0; f < a->nfiles; f++) {
    struct stat sb;
    if (stat(a->files[f], &sb) == 0)
      src.bytes_total += (uint64_t)sb.st_size;
  }
  if (par->mpi && share_volumes(&src, par, &at))
    goto cleanup;
  pick_device(&p, par);
  bad = sls_cli_engine_open(&R.eng, &p) != 0;
  have_eng = !bad;
  if (sls_cli_par_max(par, bad))
    goto cleanup;
  st = read_group(&src, a->budget, R.eng.cl != NULL, &g);
  if (st == SLS_OK && !par->mpi && src.done) { /* everything in one group */
    rc = in_memory(&R, &g);                    /* the volumes stay g's */
    goto cleanup;
  }
  dir_of(a->out, dir, sizeof dir);
  if (st == SLS_OK)
    st = sls_hexstream_new(dir,
                           !a->out                     ? SLS_HEXSTREAM_NO_MESH
                               : strcmp(R.ext, ".msh") ? SLS_HEXSTREAM_SHAPE
                                                       : 0,
                           sls_cli_log, NULL, &R.hs);
  while (st == SLS_OK) {
    if (g.n) {
      if ((st = group_run(&R, &g)) != SLS_OK)
        break;
      groups++;
      fault_kill(par, "group");
      if (tty)
        fprintf(stderr, "\rsweepls: %zu group(s), %.0f%% of the input", groups, 100.0 * vsrc_progress(&src));
    }
    if (src.done)
      break;
    st = read_group(&src, a->budget, R.eng.cl != NULL, &g);
  }
  if (tty && groups)
    fputc('\n', stderr);
  group_free(&g);
  sls_cli_log(NULL, SLS_LOG_INFO, "swept in groups under the memory budget");
  if (sls_cli_par_max(par, st != SLS_OK))
    goto cleanup;
  rc = finish(&R);
cleanup:
  group_free(&g);
  sls_volume_destroy(src.pending);
  sls_volume_reader_close(src.rd);
  sls_hexstream_destroy(R.hs);
  sls_quality_cl_destroy(R.q);
  if (have_eng)
    sls_cli_engine_close(&R.eng);
  free(at);
  return rc;
}
