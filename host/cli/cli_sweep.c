/* What `sweep` and `check VOLUME` share: the inputs (volume files,
 * built-in volumes and gmsh models), the sweep options, the swept mesh and
 * its quality. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <sweepls/gen.h>
#include <sweepls/quality.h>
#include <sweepls/quality_cl.h>

#include <stdlib.h>
#include <string.h>

#include "sls_io.h"

#define NONE ((size_t)-1)

int sls_cli_file_is_volume(const char *path)
{
  char buf[32] = "";
  const char *s = buf;
  FILE *f;
  size_t n;
  if (!path || !strcmp(path, "-"))
    return 0;
  if (sls_msh_file_is_msh(path))
    return 1;
  f = fopen(path, "rb");
  if (!f)
    return 0;
  n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
    s++;
  return strncmp(s, "sweepls-volume", 14) == 0;
}

/* ---- inputs ------------------------------------------------------------ */

/* Room for extra more volumes. */
static int reserve(sls_cli_inputs_t *in, size_t extra)
{
  size_t nc = (in->n + extra) * 2;
  sls_volume_t **nv;
  const char **ns;
  long *nm;
  if (in->n + extra <= in->cap)
    return 0;
  if (!(nv = realloc(in->v, nc * sizeof *nv)))
    return -1;
  in->v = nv;
  if (!(ns = realloc(in->src, nc * sizeof *ns)))
    return -1;
  in->src = ns;
  if (!(nm = realloc(in->model, nc * sizeof *nm)))
    return -1;
  in->model = nm;
  in->cap = nc;
  return 0;
}

static int add_volumes(sls_cli_inputs_t *in, sls_volume_t **vols, size_t count, const char *src, long model)
{
  size_t k;
  if (reserve(in, count))
    return -1;
  for (k = 0; k < count; k++) {
    in->v[in->n] = vols[k];
    in->src[in->n] = src;
    in->model[in->n++] = model;
  }
  return 0;
}

static int read_gen(sls_cli_inputs_t *in, const char *gen)
{
  sls_volume_t **vols = NULL;
  size_t count = 0;
  sls_gen_params_t gp;
  sls_gen_params_init(&gp);
  if (sls_gen(gen, &gp, sls_cli_log, NULL, &vols, &count) != SLS_OK) {
    sls_cli_error("unknown or failed built-in volume '%s' (see 'sweepls gen --help')", gen);
    return -1;
  }
  if (add_volumes(in, vols, count, "<built-in>", -1)) {
    sls_volume_list_destroy(vols, count);
    sls_cli_error("out of memory");
    return -1;
  }
  free(vols);
  return 0;
}

static int read_model(sls_cli_inputs_t *in, const char *path)
{
  sls_msh_t *m = NULL;
  size_t n = in->nmodels + 1;
  sls_cli_model_t *nm = realloc(in->models, n * sizeof *nm);
  if (!nm) {
    sls_cli_error("out of memory");
    return -1;
  }
  in->models = nm;
  if (sls_msh_read_file(path, sls_cli_log, NULL, &m) != SLS_OK)
    return -1; /* the reader has named the file and line */
  memset(&nm[in->nmodels], 0, sizeof *nm);
  nm[in->nmodels].msh = m;
  nm[in->nmodels].path = path;
  nm[in->nmodels].first = in->n; /* its volumes come here, once prepared */
  in->nmodels = n;
  return 0;
}

int sls_cli_inputs_read(sls_cli_inputs_t *in, char **files, size_t nfiles, const char *gen)
{
  size_t f;
  memset(in, 0, sizeof *in);
  if ((gen || nfiles == 0) && read_gen(in, gen ? gen : "paper2"))
    return -1;
  for (f = 0; f < nfiles; f++) {
    sls_volume_t **vols = NULL;
    size_t count = 0;
    if (sls_msh_file_is_msh(files[f])) {
      if (read_model(in, files[f]))
        return -1;
      continue;
    }
    if (sls_volume_read_file(files[f], sls_cli_log, NULL, &vols, &count) != SLS_OK)
      return -1; /* the reader has named the file and line */
    if (add_volumes(in, vols, count, files[f], -1)) {
      sls_volume_list_destroy(vols, count);
      sls_cli_error("out of memory");
      return -1;
    }
    free(vols);
  }
  return 0;
}

/* Model k prepared: its volumes that are ready go into the list (at the
 * model's place among the inputs), the others are named. */
static int take_model_volumes(sls_cli_inputs_t *in, size_t k)
{
  sls_cli_model_t *cm = &in->models[k];
  sls_model_t *M = cm->model;
  size_t v, at = cm->first, nready = 0, i;
  cm->index = malloc((M->nvolumes ? M->nvolumes : 1) * sizeof *cm->index);
  if (!cm->index)
    return -1;
  for (v = 0; v < M->nvolumes; v++)
    nready += M->vols[v].status == SLS_OK;
  if (reserve(in, nready))
    return -1;
  if (nready && in->n > at) { /* the later inputs move up */
    memmove(in->v + at + nready, in->v + at, (in->n - at) * sizeof *in->v);
    memmove(in->src + at + nready, in->src + at, (in->n - at) * sizeof *in->src);
    memmove(in->model + at + nready, in->model + at, (in->n - at) * sizeof *in->model);
  }
  in->n += nready;
  for (i = k + 1; i < in->nmodels; i++)
    in->models[i].first += nready;
  for (v = 0; v < M->nvolumes; v++) {
    const sls_model_volume_t *V = &M->vols[v];
    if (V->status != SLS_OK) {
      cm->index[v] = NONE;
      in->nfailed++;
      sls_cli_error("%s: volume '%s' (entity %d): %s; volume left out", cm->path, V->name, V->tag, V->message);
      continue;
    }
    cm->index[v] = at;
    in->v[at] = V->vol;
    in->src[at] = cm->path;
    in->model[at++] = (long)k;
  }
  return 0;
}

int sls_cli_inputs_prepare(sls_cli_inputs_t *in, sls_cli_engine_t *e, const sls_cli_proj_t *p)
{
  size_t k;
  for (k = 0; k < in->nmodels; k++) {
    sls_cli_model_t *cm = &in->models[k];
    sls_msh_t *m = cm->msh;
    sls_status_t st;
    cm->msh = NULL;
    st = sls_model_prepare(m, &p->opt, e->cl, &cm->model);
    if (st != SLS_OK && st != SLS_ERR_INVALID_ARGUMENT && e->cl && p->backend == SLS_CLI_BACKEND_AUTO) {
      /* the made caps' projection failed on the device: again on the reference */
      sls_cli_warning("%s: OpenCL failed making the target caps (%s); using the reference backend", cm->path,
                      sls_status_string(st));
      sls_opencl_destroy(e->cl);
      e->cl = NULL;
      e->fell_back = 1;
      if (sls_msh_read_file(cm->path, sls_cli_log, NULL, &m) != SLS_OK)
        return -1;
      st = sls_model_prepare(m, &p->opt, NULL, &cm->model);
    }
    if (st != SLS_OK) {
      sls_cli_error("%s: %s", cm->path, sls_status_string(st));
      return -1;
    }
    if (cm->model->nmade)
      sls_cli_log(NULL, SLS_LOG_INFO, "made target caps in one projection batch per level");
    if (take_model_volumes(in, k)) {
      sls_cli_error("out of memory");
      return -1;
    }
  }
  return 0;
}

void sls_cli_inputs_free(sls_cli_inputs_t *in)
{
  size_t k;
  for (k = 0; k < in->n; k++)
    if (in->model[k] < 0)
      sls_volume_destroy(in->v[k]);
  for (k = 0; k < in->nmodels; k++) {
    sls_msh_destroy(in->models[k].msh);
    sls_model_destroy(in->models[k].model);
    free(in->models[k].index);
  }
  free(in->models);
  free(in->v);
  free(in->src);
  free(in->model);
  memset(in, 0, sizeof *in);
}

/* The conforming mesh of a run with models: each model's mesh (the first
 * keeps its tags; later ones are shifted above, with a warning), then the
 * volumes not from a model, each a new volume entity. */
sls_status_t sls_cli_inputs_mesh(const sls_cli_inputs_t *in, const sls_sweep_result_t *r, sls_msh_t **out)
{
  sls_msh_t *all = NULL, *one = NULL;
  size_t k, v, n = 0, *which = NULL;
  sls_status_t st = SLS_OK;
  for (k = 0; st == SLS_OK && k < in->nmodels; k++) {
    int shifted = 0;
    if ((st = sls_model_output(in->models[k].model, r, in->models[k].index, &one)) != SLS_OK)
      break;
    if (!all) { /* the first model's mesh is the start: no copy */
      all = one;
      one = NULL;
      continue;
    }
    st = sls_msh_append(all, one, &shifted);
    sls_msh_destroy(one);
    one = NULL;
    if (shifted)
      sls_cli_warning("%s: its node, element, entity and physical tags are shifted above the earlier model's",
                      in->models[k].path);
  }
  if (st == SLS_OK && !all)
    st = sls_msh_new("sweep", &all);
  if (st == SLS_OK && !(which = malloc((in->n + 1) * sizeof *which)))
    st = SLS_ERR_NO_MEMORY;
  for (v = 0; st == SLS_OK && v < in->n; v++)
    if (in->model[v] < 0)
      which[n++] = v;
  if (st == SLS_OK)
    st = sls_msh_add_swept_volumes(all, in->v, r, which, n);
  free(which);
  if (st != SLS_OK) {
    sls_msh_destroy(all);
    return st;
  }
  *out = all;
  return SLS_OK;
}

/* ---- sweep options, mesh, quality -------------------------------------- */

int sls_cli_sweep_option(int argc, char **argv, int *i, sls_sweep_options_t *so)
{
  const char *val;
  int m;
  if ((m = sls_cli_opt(argc, argv, i, "--mode", NULL, &val)) != 0) {
    if (m < 0)
      return -1;
    if (!strcmp(val, "caps"))
      so->mode = SLS_SWEEP_CAPS;
    else if (!strcmp(val, "advancing"))
      so->mode = SLS_SWEEP_ADVANCING;
    else {
      sls_cli_error("--mode: expected caps or advancing, got '%s'", val);
      return -1;
    }
    return 1;
  }
  if ((m = sls_cli_opt(argc, argv, i, "--correction", NULL, &val)) != 0) {
    if (m < 0)
      return -1;
    if (!strcmp(val, "on"))
      so->correction = 1;
    else if (!strcmp(val, "off"))
      so->correction = 0;
    else {
      sls_cli_error("--correction: expected on or off, got '%s'", val);
      return -1;
    }
    return 1;
  }
  return 0;
}

sls_hexmesh_t *sls_cli_ok_mesh(sls_sweep_result_t *r, int steal)
{
  sls_hexmesh_t *m = NULL;
  size_t v, nn = 0, nh = 0, on = 0, oh = 0, i, nok = 0;
  for (v = 0; v < r->nvolumes; v++)
    if (r->status[v] == SLS_OK) {
      nn += r->node_off[v + 1] - r->node_off[v];
      nh += r->hex_off[v + 1] - r->hex_off[v];
      nok++;
    }
  if (steal && nok == r->nvolumes && r->nodes && r->hexes) {
    m = calloc(1, sizeof *m);
    if (!m)
      return NULL;
    m->f_shape = malloc((nh ? nh : 1) * sizeof *m->f_shape);
    m->shape = malloc((nh ? nh : 1) * sizeof *m->shape);
    if (!m->f_shape || !m->shape) {
      sls_hexmesh_destroy(m);
      return NULL;
    }
    m->nnodes = nn;
    m->nhex = nh;
    m->nodes = r->nodes;
    m->hex = r->hexes;
    r->nodes = NULL;
    r->hexes = NULL;
    return m;
  }
  if (sls_hexmesh_new(nn, nh, 1, &m) != SLS_OK)
    return NULL;
  for (v = 0; v < r->nvolumes; v++) {
    size_t n0 = r->node_off[v], n1 = r->node_off[v + 1], h0 = r->hex_off[v], h1 = r->hex_off[v + 1];
    if (r->status[v] != SLS_OK)
      continue;
    memcpy(m->nodes + 3 * on, r->nodes + 3 * n0, 3 * (n1 - n0) * sizeof(double));
    for (i = 8 * h0; i < 8 * h1; i++)
      m->hex[8 * oh + (i - 8 * h0)] = r->hexes[i] - n0 + on;
    on += n1 - n0;
    oh += h1 - h0;
  }
  return m;
}

sls_status_t sls_cli_mesh_quality(sls_cli_engine_t *e, const sls_cli_proj_t *p, sls_hexmesh_t *m)
{
  sls_status_t st = SLS_OK;
  if (e->cl) {
    sls_quality_cl_t *q = NULL;
    st = sls_quality_cl_new(e->cl, p->opt.precision, sls_cli_log, NULL, &q);
    if (st == SLS_OK)
      st = sls_quality_cl_run(q, m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape);
    sls_quality_cl_destroy(q);
    if (st == SLS_OK || p->backend != SLS_CLI_BACKEND_AUTO)
      return st;
    sls_cli_warning("OpenCL quality kernel failed (%s); using the reference", sls_status_string(st));
  }
  return sls_hex_quality_reference(m->nodes, m->nnodes, m->hex, m->nhex, m->f_shape, m->shape);
}

/* ---- summary and output ------------------------------------------------ */

void sls_cli_print_summary(size_t nvolumes, size_t nfailed, size_t nproblems, int models, size_t made, size_t nnodes,
                           size_t nhex, const sls_cli_engine_t *eng, const sls_cli_proj_t *p,
                           const sls_sweep_options_t *so)
{
  printf("sweepls sweep: %zu volume(s), %zu failed; %zu layer fits", nvolumes, nfailed, nproblems);
  if (models)
    printf("; %zu target cap(s) made", made);
  printf("; %zu nodes, %zu hexes; backend %s%s, functional %s, mode %s, correction %s\n", nnodes, nhex,
         sls_cli_engine_name(eng),
         eng->cl ? (p->opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng->cl) ? " (float)" : " (double)")
                 : "",
         p->opt.functional == SLS_FUNCTIONAL_F       ? "F"
             : p->opt.functional == SLS_FUNCTIONAL_G ? "G"
                                                     : "H",
         so->mode == SLS_SWEEP_ADVANCING ? "advancing" : "caps", so->correction ? "on" : "off");
}

void sls_cli_piece_name(const char *out, int r, const char *ext, char *name, size_t namecap, char *path, size_t pathcap)
{
  const char *slash = strrchr(out, '/'), *base = slash ? slash + 1 : out, *dot = strrchr(base, '.');
  int dirlen = (int)(base - out), stemlen = (int)(dot ? (size_t)(dot - base) : strlen(base));
  snprintf(name, namecap, "%.*s_%d%s", stemlen, base, r, ext);
  snprintf(path, pathcap, "%.*s%.*s_%d%s", dirlen, out, stemlen, base, r, ext);
}

sls_status_t sls_cli_write_hexmesh(const char *out, const sls_hexmesh_t *mesh)
{
  sls_hexmesh_t wm = *mesh;
  char ext[16], name[1024], path[2048];
  const char *pieces[1];
  sls_status_t st;
  sls_path_ext(out, ext, sizeof ext);
  if (!strcmp(ext, ".msh"))
    wm.f_shape = wm.shape = NULL;
  if (strcmp(ext, ".pvtu"))
    return sls_hexmesh_write(out, &wm, sls_cli_log, NULL);
  sls_cli_piece_name(out, 0, ".vtu", name, sizeof name, path, sizeof path);
  if ((st = sls_hexmesh_write_vtu(path, &wm, sls_cli_log, NULL)) != SLS_OK)
    return st;
  pieces[0] = name;
  st = sls_pvtu_write(out, pieces, 1,
                      (wm.f_shape ? SLS_PVTU_QUALITY : 0) | (wm.cell_volume ? SLS_PVTU_VOLUME : 0) |
                          (wm.cell_layer ? SLS_PVTU_LAYER : 0),
                      sls_cli_log, NULL);
  if (st != SLS_OK)
    remove(path);
  return st;
}
