/* sweepls sweep: volumes -> hexahedral mesh + quality report; and the
 * volume half of sweepls check (both backends, node and quality diffs). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <sweepls/gen.h>
#include <sweepls/mesh_io.h>
#include <sweepls/quality.h>
#include <sweepls/quality_cl.h>
#include <sweepls/sweep.h>
#include <sweepls/volume.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sls_io.h"

/* Tolerances of `check VOLUME`, relative to the volume's size (its
 * bounding-box diagonal) for node positions, absolute for the qualities
 * (which are in [0, 1]).  Double: both routes agree to ~1e-13 of the size
 * on the generated volumes; 1e-9 leaves room for worse-conditioned fits.
 * Float: the kernels round every coordinate to 24 bits after shifting to
 * the volume's first node (6e-8 of the size) and the layer fits lose up
 * to ~1e-6 of the size; paper2 shows 8e-8; 1e-5 of the size bounds that.  A position
 * error e moves a quality by about e / h (h the element size, ~size/res),
 * so the quality tolerances are the node ones times 100. */
#define VCHECK_NODE_DOUBLE 1e-9
#define VCHECK_NODE_FLOAT 1e-5
#define VCHECK_QUALITY_DOUBLE 1e-7
#define VCHECK_QUALITY_FLOAT 1e-3

static void usage(FILE *f)
{
  fprintf(f,
          "usage: sweepls sweep [--mode caps|advancing] [--correction on|off]\n"
          "                     [--functional H|F|G] [--tau X] [--backend auto|opencl|reference]\n"
          "                     [--precision double|float] [--device I]\n"
          "                     [-o MESH] [--quality-json FILE] [--gen NAME] [VOLUME ...]\n"
          "\n"
          "Sweeps every volume of every VOLUME file (sweepls-volume format; with none and no\n"
          "--gen, the built-in paper2 volume) in one run: all layer fits in one batch, all\n"
          "inner nodes in one pass.  Prints the element count, the inverted count and the\n"
          "f_shape statistics with a 20-bin histogram.\n"
          "\n"
          "  --mode        caps (default: weighted projection from both caps) or advancing\n"
          "  --correction  on (default: inverse squared distance boundary correction) or off\n"
          "  --functional  H (default), F or G; --tau, --backend, --precision, --device as\n"
          "                for 'sweepls project'\n"
          "  -o MESH       write the mesh: .vtk (legacy 4.2), .vtu or .msh (gmsh 4.1), with\n"
          "                f_shape and shape as cell data in the VTK formats (.msh: the\n"
          "                mesh alone)\n"
          "  --quality-json FILE  write the quality summary as JSON\n"
          "  --gen NAME    sweep a built-in volume set (see 'sweepls gen --help')\n"
          "\n"
          "exit codes: 0 every volume swept; 1 some volumes failed (named on stderr; the\n"
          "others are written); 2 usage, input or set-up error (nothing written).\n");
}

typedef struct progress_state {
  int tty;
  double last;
} progress_state_t;

static void on_progress(void *user, const char *stage, double fraction)
{
  progress_state_t *ps = user;
  if (!ps->tty)
    return;
  if (fraction < 1.0 && fraction - ps->last < 0.01 && fraction > 0)
    return;
  ps->last = fraction >= 1.0 ? 0.0 : fraction;
  fprintf(stderr, "\rsweepls: %-6s %3.0f%%%s", stage, 100.0 * fraction, fraction >= 1.0 ? "\n" : "");
  fflush(stderr);
}

/* Volumes of all inputs, with the file each came from. */
typedef struct vol_set {
  sls_volume_t **v;
  const char **src;
  size_t n, cap;
} vol_set_t;

static int set_add(vol_set_t *s, sls_volume_t **vols, size_t count, const char *src)
{
  size_t k;
  if (s->n + count > s->cap) {
    size_t nc = (s->n + count) * 2;
    sls_volume_t **nv = realloc(s->v, nc * sizeof *nv);
    const char **ns;
    if (!nv)
      return -1;
    s->v = nv;
    ns = realloc(s->src, nc * sizeof *ns);
    if (!ns)
      return -1;
    s->src = ns;
    s->cap = nc;
  }
  for (k = 0; k < count; k++) {
    s->v[s->n] = vols[k];
    s->src[s->n++] = src;
  }
  return 0;
}

static void set_free(vol_set_t *s)
{
  size_t k;
  for (k = 0; k < s->n; k++)
    sls_volume_destroy(s->v[k]);
  free(s->v);
  free(s->src);
  memset(s, 0, sizeof *s);
}

static int load_volumes(vol_set_t *s, char **files, size_t nfiles, const char *gen)
{
  sls_volume_t **vols = NULL;
  size_t count = 0, f;
  if (gen || nfiles == 0) {
    sls_gen_params_t gp;
    sls_gen_params_init(&gp);
    if (!gen)
      gen = "paper2";
    if (sls_gen(gen, &gp, sls_cli_log, NULL, &vols, &count) != SLS_OK) {
      sls_cli_error("unknown or failed built-in volume '%s' (see 'sweepls gen --help')", gen);
      return -1;
    }
    if (set_add(s, vols, count, "<built-in>")) {
      sls_volume_list_destroy(vols, count);
      return -1;
    }
    free(vols);
  }
  for (f = 0; f < nfiles; f++) {
    vols = NULL;
    count = 0;
    if (sls_volume_read_file(files[f], sls_cli_log, NULL, &vols, &count) != SLS_OK) {
      /* the reader has named the file and line */
      return -1;
    }
    if (set_add(s, vols, count, files[f])) {
      sls_volume_list_destroy(vols, count);
      sls_cli_error("out of memory");
      return -1;
    }
    free(vols);
  }
  return 0;
}

/* The swept mesh of the volumes that succeeded, renumbered compactly
 * (volume by volume, k*N + j inside each).  steal != 0 and every volume
 * swept: the result's node and hex arrays are that numbering already, and
 * move into the mesh instead of being copied (r->nodes, r->hexes become
 * NULL). */
static sls_hexmesh_t *ok_mesh(sls_sweep_result_t *r, int steal)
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

/* Quality of every hex: the kernel when there is a device, else the
 * reference; auto falls back on a kernel failure. */
static sls_status_t mesh_quality(sls_cli_engine_t *e, const sls_cli_proj_t *p, sls_hexmesh_t *m)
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

static sls_status_t run_sweep(sls_cli_engine_t *e, const sls_cli_proj_t *p, const vol_set_t *s,
                              const sls_sweep_options_t *so, sls_sweep_result_t **r)
{
  sls_status_t st = sls_sweep(s->v, s->n, so, e->cl, r);
  if (st == SLS_OK || !e->cl || p->backend != SLS_CLI_BACKEND_AUTO)
    return st;
  sls_cli_warning("OpenCL sweep failed (%s); using the reference backend", sls_status_string(st));
  sls_opencl_destroy(e->cl);
  e->cl = NULL;
  e->fell_back = 1;
  return sls_sweep(s->v, s->n, so, NULL, r);
}

/* Options of sweep and check VOLUME; returns 1 consumed, 0 not ours, -1 bad. */
static int sweep_option(int argc, char **argv, int *i, sls_sweep_options_t *so)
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

int sls_cli_sweep(int argc, char **argv)
{
  sls_cli_proj_t p;
  sls_cli_engine_t eng;
  sls_sweep_options_t so;
  sls_sweep_result_t *r = NULL;
  sls_hexmesh_t *mesh = NULL;
  sls_quality_summary_t qs;
  vol_set_t set = {0};
  progress_state_t ps = {0, 0};
  const char *out = NULL, *qjson = NULL, *gen = NULL, *val;
  char **files = NULL;
  size_t nfiles = 0, v, nfailed = 0;
  int i, m, rc = SLS_CLI_EXIT_USAGE, have_eng = 0;
  sls_status_t st;

  memset(&eng, 0, sizeof eng);
  sls_cli_proj_init(&p);
  sls_sweep_options_init(&so);
  files = calloc((size_t)argc + 1, sizeof *files);
  if (!files)
    goto cleanup;
  for (i = 1; i < argc; i++) {
    if (sls_cli_is_help(argv[i])) {
      usage(stdout);
      rc = SLS_CLI_EXIT_OK;
      goto cleanup;
    }
    if ((m = sls_cli_proj_option(argc, argv, &i, ~0u, &p)) != 0) {
      if (m < 0)
        goto cleanup;
      continue;
    }
    if ((m = sweep_option(argc, argv, &i, &so)) != 0) {
      if (m < 0)
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--output", "-o", &val)) != 0) {
      if (m < 0)
        goto cleanup;
      out = val;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--quality-json", NULL, &val)) != 0) {
      if (m < 0)
        goto cleanup;
      qjson = val;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &i, "--gen", NULL, &val)) != 0) {
      if (m < 0)
        goto cleanup;
      gen = val;
      continue;
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sls_cli_error("sweep: unknown option '%s' (see 'sweepls sweep --help')", argv[i]);
      goto cleanup;
    }
    files[nfiles++] = argv[i];
  }
  if (p.opt.functional == SLS_FUNCTIONAL_H_USER) {
    sls_cli_error("sweep: --functional H-user needs per-layer uX, uY; use H, F or G");
    goto cleanup;
  }
  if (out) {
    char ext[16];
    sls_path_ext(out, ext, sizeof ext);
    if (strcmp(ext, ".vtk") && strcmp(ext, ".vtu") && strcmp(ext, ".msh")) {
      sls_cli_error("-o %s: the extension must be .vtk, .vtu or .msh", out);
      goto cleanup;
    }
  }
  if (load_volumes(&set, files, nfiles, gen))
    goto cleanup;
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  ps.tty = isatty(STDERR_FILENO);
  so.proj = p.opt;
  so.progress = on_progress;
  so.progress_user = &ps;
  st = run_sweep(&eng, &p, &set, &so, &r);
  if (st != SLS_OK) {
    sls_cli_error("sweep (%s backend): %s", sls_cli_engine_name(&eng), sls_status_string(st));
    goto cleanup;
  }
  for (v = 0; v < set.n; v++)
    if (r->status[v] != SLS_OK) {
      nfailed++;
      sls_cli_error("%s: volume %zu '%s': the layer fit to layer %zu failed: %s; volume left out", set.src[v],
                    v, set.v[v]->name, r->failed_layer[v], sls_status_string(r->status[v]));
    }
  mesh = ok_mesh(r, 1);
  if (!mesh) {
    sls_cli_error("out of memory for the mesh");
    goto cleanup;
  }
  st = mesh_quality(&eng, &p, mesh);
  if (st != SLS_OK) {
    sls_cli_error("quality: %s", sls_status_string(st));
    goto cleanup;
  }
  if (sls_quality_summarize(mesh->f_shape, mesh->shape, mesh->nhex, &qs) != SLS_OK) {
    sls_cli_error("quality summary failed");
    goto cleanup;
  }
  printf("sweepls sweep: %zu volume(s), %zu failed; %zu layer fits; %zu nodes, %zu hexes; backend %s%s, "
         "functional %s, mode %s, correction %s\n",
         set.n, nfailed, r->nproblems, mesh->nnodes, mesh->nhex, sls_cli_engine_name(&eng),
         eng.cl ? (p.opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng.cl) ? " (float)" : " (double)")
                : "",
         p.opt.functional == SLS_FUNCTIONAL_F ? "F" : p.opt.functional == SLS_FUNCTIONAL_G ? "G" : "H",
         so.mode == SLS_SWEEP_ADVANCING ? "advancing" : "caps", so.correction ? "on" : "off");
  sls_quality_print(stdout, &qs);
  fflush(stdout);
  if (qjson && sls_quality_write_json_file(qjson, &qs, sls_cli_log, NULL) != SLS_OK)
    goto cleanup;
  if (out) {
    /* .msh gets the mesh alone, as gmsh writes it: the quality is in the
     * summary, --quality-json and the VTK formats, and as $ElementData it
     * would add 40% to the file and to the writing time */
    sls_hexmesh_t wm = *mesh;
    char ext[16];
    sls_path_ext(out, ext, sizeof ext);
    if (!strcmp(ext, ".msh"))
      wm.f_shape = wm.shape = NULL;
    if (sls_hexmesh_write(out, &wm, sls_cli_log, NULL) != SLS_OK)
      goto cleanup;
  }
  rc = nfailed ? SLS_CLI_EXIT_FAILED : SLS_CLI_EXIT_OK;
cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_sweep_result_destroy(r);
  sls_hexmesh_destroy(mesh);
  set_free(&set);
  free(files);
  return rc;
}

/* ---- check VOLUME ---------------------------------------------------- */

int sls_cli_file_is_volume(const char *path)
{
  char buf[32] = "";
  FILE *f;
  size_t n;
  if (!path || !strcmp(path, "-"))
    return 0;
  f = fopen(path, "rb");
  if (!f)
    return 0;
  n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  {
    const char *s = buf;
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
      s++;
    return strncmp(s, "sweepls-volume", 14) == 0;
  }
}

int sls_cli_check_volume(int argc, char **argv)
{
  sls_cli_proj_t p, pref;
  sls_cli_engine_t eng, ref;
  sls_sweep_options_t so;
  sls_sweep_result_t *rc_ = NULL, *rr = NULL;
  sls_hexmesh_t *mc = NULL, *mr = NULL;
  vol_set_t set = {0};
  char **files = NULL;
  const char *gen = NULL, *val;
  size_t nfiles = 0, v, i, worst_v = 0;
  int k, m, rc = SLS_CLI_EXIT_USAGE, have_eng = 0, is_float, mism = 0;
  double dn = 0, df = 0, ds = 0, ntol, qtol;

  memset(&eng, 0, sizeof eng);
  memset(&ref, 0, sizeof ref);
  sls_cli_proj_init(&p);
  sls_sweep_options_init(&so);
  files = calloc((size_t)argc + 1, sizeof *files);
  if (!files)
    goto cleanup;
  for (k = 1; k < argc; k++) {
    if ((m = sls_cli_proj_option(argc, argv, &k,
                                 SLS_CLI_OPT_FUNCTIONAL | SLS_CLI_OPT_TAU | SLS_CLI_OPT_PRECISION | SLS_CLI_OPT_DEVICE,
                                 &p)) != 0) {
      if (m < 0)
        goto cleanup;
      continue;
    }
    if ((m = sweep_option(argc, argv, &k, &so)) != 0) {
      if (m < 0)
        goto cleanup;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &k, "--gen", NULL, &val)) != 0) {
      if (m < 0)
        goto cleanup;
      gen = val;
      continue;
    }
    if ((m = sls_cli_opt(argc, argv, &k, "--tol", NULL, &val)) != 0) {
      if (m < 0)
        goto cleanup;
      continue; /* batches only; check (cmd_check.c) has warned */
    }
    if (argv[k][0] == '-' && argv[k][1] != '\0') {
      sls_cli_error("check: unknown option '%s' for a volume (see 'sweepls check --help')", argv[k]);
      goto cleanup;
    }
    files[nfiles++] = argv[k];
  }
  if (load_volumes(&set, files, nfiles, gen))
    goto cleanup;
  p.backend = SLS_CLI_BACKEND_OPENCL;
  if (sls_cli_engine_open(&eng, &p))
    goto cleanup;
  have_eng = 1;
  pref = p;
  pref.backend = SLS_CLI_BACKEND_REFERENCE;
  is_float = p.opt.precision == SLS_PRECISION_FLOAT || !sls_opencl_has_fp64(eng.cl);
  ntol = is_float ? VCHECK_NODE_FLOAT : VCHECK_NODE_DOUBLE;
  qtol = is_float ? VCHECK_QUALITY_FLOAT : VCHECK_QUALITY_DOUBLE;
  so.proj = p.opt;
  if (sls_sweep(set.v, set.n, &so, eng.cl, &rc_) != SLS_OK || sls_sweep(set.v, set.n, &so, NULL, &rr) != SLS_OK) {
    sls_cli_error("check: a sweep failed as a whole");
    goto cleanup;
  }
  for (v = 0; v < set.n; v++) {
    const sls_volume_t *vol = set.v[v];
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, size = 0;
    if (rc_->status[v] != rr->status[v]) {
      mism++;
      printf("volume %zu '%s': status opencl %s, reference %s\n", v, vol->name, sls_status_string(rc_->status[v]),
             sls_status_string(rr->status[v]));
      continue;
    }
    if (rr->status[v] != SLS_OK)
      continue;
    for (i = rr->node_off[v]; i < rr->node_off[v + 1]; i++)
      for (k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], rr->nodes[3 * i + k]);
        hi[k] = fmax(hi[k], rr->nodes[3 * i + k]);
      }
    for (k = 0; k < 3; k++)
      size += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    size = sqrt(size);
    for (i = 3 * rr->node_off[v]; i < 3 * rr->node_off[v + 1]; i++) {
      double d = fabs(rc_->nodes[i] - rr->nodes[i]) / (size > 0 ? size : 1);
      if (!(d <= dn)) {
        dn = isnan(d) ? INFINITY : d;
        worst_v = v;
      }
    }
  }
  mc = ok_mesh(rc_, 0);
  mr = ok_mesh(rr, 0);
  if (!mc || !mr || mc->nhex != mr->nhex) {
    sls_cli_error("check: the two meshes differ in size");
    goto cleanup;
  }
  if (mesh_quality(&eng, &p, mc) != SLS_OK || mesh_quality(&ref, &pref, mr) != SLS_OK) {
    sls_cli_error("check: quality failed");
    goto cleanup;
  }
  for (i = 0; i < mr->nhex; i++) {
    double a = fabs(mc->f_shape[i] - mr->f_shape[i]), b = fabs(mc->shape[i] - mr->shape[i]);
    df = (a > df || isnan(a)) ? (isnan(a) ? INFINITY : a) : df;
    ds = (b > ds || isnan(b)) ? (isnan(b) ? INFINITY : b) : ds;
  }
  printf("sweepls check: %zu volume(s), %zu hexes; opencl on '%s' (%s) against the reference (double)\n", set.n,
         mr->nhex, sls_opencl_device_name(eng.cl), is_float ? "float" : "double");
  printf("%-8s %12s %10s  %s\n", "field", "max_diff", "tol", "verdict");
  printf("%-8s %12.3e %10.1e  %s   (relative to the volume's size; worst volume %zu)\n", "nodes", dn, ntol,
         dn <= ntol ? "ok" : "FAIL", worst_v);
  printf("%-8s %12.3e %10.1e  %s\n", "f_shape", df, qtol, df <= qtol ? "ok" : "FAIL");
  printf("%-8s %12.3e %10.1e  %s\n", "shape", ds, qtol, ds <= qtol ? "ok" : "FAIL");
  printf("status mismatches: %d\n", mism);
  rc = (dn <= ntol && df <= qtol && ds <= qtol && !mism) ? SLS_CLI_EXIT_OK : SLS_CLI_EXIT_FAILED;
  printf("result: %s\n", rc == SLS_CLI_EXIT_OK ? "PASS" : "FAIL");
cleanup:
  if (have_eng)
    sls_cli_engine_close(&eng);
  sls_sweep_result_destroy(rc_);
  sls_sweep_result_destroy(rr);
  sls_hexmesh_destroy(mc);
  sls_hexmesh_destroy(mr);
  set_free(&set);
  free(files);
  return rc;
}
