/* Mesh writers and readers: the project's own readers read what its
 * writers wrote (same counts, same coordinates bit for bit through %.17g,
 * same connectivity); files other programs write (VTK 5.1 layout, gmsh 2.2);
 * errors name file and line; nothing half-written under the asked name. */
#include <sweepls/gen.h>
#include <sweepls/mesh_io.h>

#include "sls_test.h"
#include "sls_testmesh.h"

static char logbuf[4096];

static void cap_log(void *user, sls_log_level_t level, const char *msg)
{
  (void)user;
  (void)level;
  snprintf(logbuf + strlen(logbuf), sizeof logbuf - strlen(logbuf), "%s\n", msg);
}

static void write_text(const char *path, const char *text)
{
  FILE *f = fopen(path, "wb");
  if (f) {
    fputs(text, f);
    fclose(f);
  }
}

static int file_exists(const char *path)
{
  FILE *f = fopen(path, "rb");
  if (f)
    fclose(f);
  return f != NULL;
}

static void same_mesh(const char *what, const sls_hexmesh_t *a, const sls_hexmesh_t *b)
{
  CHECK(a->nnodes == b->nnodes && a->nhex == b->nhex, "%s: counts %zu/%zu vs %zu/%zu", what, b->nnodes, b->nhex,
        a->nnodes, a->nhex);
  if (a->nnodes == b->nnodes && a->nhex == b->nhex) {
    CHECK(!memcmp(a->nodes, b->nodes, 3 * a->nnodes * sizeof(double)), "%s: coordinates differ", what);
    CHECK(!memcmp(a->hex, b->hex, 8 * a->nhex * sizeof(size_t)), "%s: connectivity differs", what);
  }
}

int main(void)
{
  sls_gen_params_t gp;
  sls_volume_t **v = NULL;
  size_t n = 0;
  sls_hexmesh_t *m = NULL, *r = NULL;
  const char *exts[2] = {".vtk", ".msh"};
  int e;

  sls_gen_params_init(&gp);
  gp.res = 6;
  gp.layers = 3;
  CHECK(sls_gen("twist", &gp, sls_test_log, NULL, &v, &n) == SLS_OK && n == 1, "gen");
  if (!v)
    return 1;
  m = sls_testmesh_from_volume(v[0]);
  CHECK(m != NULL, "mesh");
  if (!m)
    return 1;
  /* coordinates that need all 17 digits */
  m->nodes[0] = 0.1 + 1e-16;
  m->nodes[1] = -1.0 / 3.0;
  for (e = 0; e < 2; e++) {
    char path[64];
    snprintf(path, sizeof path, "test_mesh_io_rt%s", exts[e]);
    logbuf[0] = 0;
    CHECK(sls_hexmesh_write(path, m, cap_log, NULL) == SLS_OK, "write %s: %s", path, logbuf);
    CHECK(sls_hexmesh_read(path, cap_log, NULL, &r) == SLS_OK, "read %s: %s", path, logbuf);
    if (r)
      same_mesh(path, m, r);
    sls_hexmesh_destroy(r);
    r = NULL;
    remove(path);
  }
  CHECK(sls_hexmesh_write("test_mesh_io_rt.vtu", m, cap_log, NULL) == SLS_OK, "write vtu");
  {
    FILE *f = fopen("test_mesh_io_rt.vtu", "rb");
    char buf[512] = {0};
    CHECK(f && fread(buf, 1, sizeof buf - 1, f) > 0 && strstr(buf, "UnstructuredGrid") &&
              strstr(buf, "NumberOfCells=\"108\""),
          "vtu header: %s", buf);
    if (f)
      fclose(f);
  }
  remove("test_mesh_io_rt.vtu");

  /* a VTK 5.1 file (OFFSETS / CONNECTIVITY), with METADATA and FIELD
   * sections, one hex and one quad (skipped), and cell data */
  write_text("test_mesh_io_51.vtk",
             "# vtk DataFile Version 5.1\nwritten by hand like VTK 9 does\nASCII\nDATASET UNSTRUCTURED_GRID\n"
             "FIELD FieldData 1\nTimeValue 1 1 double\n0\n"
             "POINTS 8 float\n0 0 0 1 0 0 1 1 0 0 1 0\n0 0 1 1 0 1 1 1 1 0 1 1\n"
             "METADATA\nINFORMATION 0\n\n"
             "CELLS 3 12\nOFFSETS vtktypeint64\n0 8 12\nCONNECTIVITY vtktypeint64\n0 1 2 3 4 5 6 7\n0 1 2 3\n"
             "CELL_TYPES 2\n12\n9\nCELL_DATA 2\nSCALARS q double 1\nLOOKUP_TABLE default\n1 1\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_51.vtk", cap_log, NULL, &r) == SLS_OK, "read 5.1: %s", logbuf);
  if (r) {
    CHECK(r->nnodes == 8 && r->nhex == 1 && r->hex[6] == 6 && r->nodes[3 * 6 + 2] == 1.0, "5.1 content");
    CHECK(sls_hex_fshape(r->nodes) > 0.999999, "5.1 cube quality");
  }
  sls_hexmesh_destroy(r);
  r = NULL;
  remove("test_mesh_io_51.vtk");

  /* cell data sweep_layer and volume: the writer's SCALARS read back
   * (after f_shape and shape, which are skipped) */
  m->cell_layer = malloc(m->nhex * sizeof *m->cell_layer);
  m->cell_volume = malloc(m->nhex * sizeof *m->cell_volume);
  if (m->cell_layer && m->cell_volume) {
    size_t h;
    for (h = 0; h < m->nhex; h++) {
      m->cell_layer[h] = (int)(h / 36) - (h == 5); /* one -1: a hex the sweep did not make */
      m->cell_volume[h] = 7 + (int)(h % 3);
    }
    logbuf[0] = 0;
    CHECK(sls_hexmesh_write("test_mesh_io_cd.vtk", m, cap_log, NULL) == SLS_OK, "write cell data: %s", logbuf);
    CHECK(sls_hexmesh_read("test_mesh_io_cd.vtk", cap_log, NULL, &r) == SLS_OK, "read cell data: %s", logbuf);
    if (r) {
      same_mesh("cell data", m, r);
      CHECK(r->cell_layer && r->cell_volume && !r->f_shape && !r->shape, "cell data arrays read");
      if (r->cell_layer && r->cell_volume && r->nhex == m->nhex)
        CHECK(!memcmp(r->cell_layer, m->cell_layer, m->nhex * sizeof(int)) &&
                  !memcmp(r->cell_volume, m->cell_volume, m->nhex * sizeof(int)),
              "cell data values");
    }
    sls_hexmesh_destroy(r);
    r = NULL;
    remove("test_mesh_io_cd.vtk");
  }
  free(m->cell_layer);
  free(m->cell_volume);
  m->cell_layer = NULL;
  m->cell_volume = NULL;

  /* as meshio writes them: POINT_DATA first, FIELD arrays, a quad cell in
   * between (its value dropped); VECTORS and COLOR_SCALARS skipped */
#define CD_HEAD                                                                                                        \
  "# vtk DataFile Version 4.2\nmeshio\nASCII\nDATASET UNSTRUCTURED_GRID\n"                                             \
  "POINTS 12 double\n0 0 0 1 0 0 1 1 0 0 1 0\n0 0 1 1 0 1 1 1 1 0 1 1\n0 0 2 1 0 2 1 1 2 0 1 2\n"                      \
  "CELLS 3 23\n8 0 1 2 3 4 5 6 7\n4 4 5 6 7\n8 4 5 6 7 8 9 10 11\nCELL_TYPES 3\n12\n9\n12\n"
  write_text("test_mesh_io_cd.vtk",
             CD_HEAD "POINT_DATA 12\nFIELD FieldData 1\nnode_tag 1 12 int64\n"
                     "1 2 3 4 5 6 7 8 9 10 11 12\nVECTORS v double\n"
                     "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
                     "CELL_DATA 3\nCOLOR_SCALARS c 2\n0 0 0 0 0 0\n"
                     "FIELD FieldData 3\nf_shape 1 3 double\n1 0.5 1\n"
                     "sweep_layer 1 3 int64\n0 -1 1\nvolume 1 3 int64\n4 9 5\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_cd.vtk", cap_log, NULL, &r) == SLS_OK, "read meshio's: %s", logbuf);
  if (r) {
    CHECK(r->nhex == 2 && r->cell_layer && r->cell_volume, "meshio's cell data read");
    if (r->nhex == 2 && r->cell_layer && r->cell_volume)
      CHECK(r->cell_layer[0] == 0 && r->cell_layer[1] == 1 && r->cell_volume[0] == 4 && r->cell_volume[1] == 5,
            "meshio's cell data: the quad's value dropped: %d %d %d %d", r->cell_layer[0], r->cell_layer[1],
            r->cell_volume[0], r->cell_volume[1]);
  }
  sls_hexmesh_destroy(r);
  r = NULL;
  /* a "volume" that is not a volume index (a float) is left out, not an error */
  write_text("test_mesh_io_cd.vtk",
             CD_HEAD "CELL_DATA 3\nSCALARS volume float\nLOOKUP_TABLE default\n"
                     "0.125 0.25 0.125\nSCALARS sweep_layer int 1\nLOOKUP_TABLE default\n"
                     "0 0 1\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_cd.vtk", cap_log, NULL, &r) == SLS_OK, "read float volume: %s", logbuf);
  if (r)
    CHECK(!r->cell_volume && r->cell_layer && r->cell_layer[1] == 1 && strstr(logbuf, "'volume'"),
          "float volume left out: %s", logbuf);
  sls_hexmesh_destroy(r);
  r = NULL;
  /* values cut short, and a count that is not the grid's: errors with the line */
  write_text("test_mesh_io_cd.vtk", CD_HEAD "CELL_DATA 3\nSCALARS sweep_layer int 1\nLOOKUP_TABLE default\n0 0\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_cd.vtk", cap_log, NULL, &r) == SLS_ERR_PARSE && !r &&
            strstr(logbuf, "test_mesh_io_cd.vtk:20:") && strstr(logbuf, "sweep_layer"),
        "cut short: %s", logbuf);
  write_text("test_mesh_io_cd.vtk", CD_HEAD "CELL_DATA 2\nSCALARS sweep_layer int 1\nLOOKUP_TABLE default\n0 0\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_cd.vtk", cap_log, NULL, &r) == SLS_ERR_PARSE && !r &&
            strstr(logbuf, "test_mesh_io_cd.vtk:17:") && strstr(logbuf, "3 cells"),
        "cell count: %s", logbuf);
  remove("test_mesh_io_cd.vtk");
#undef CD_HEAD

  /* gmsh 2.2 with sparse node tags, a physical-names section and a quad */
  write_text("test_mesh_io_22.msh",
             "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"vol ume\"\n$EndPhysicalNames\n"
             "$Nodes\n8\n10 0 0 0\n20 1 0 0\n30 1 1 0\n40 0 1 0\n50 0 0 1\n60 1 0 1\n70 1 1 1\n80 0 1 1\n$EndNodes\n"
             "$Elements\n2\n1 3 2 1 1 10 20 30 40\n2 5 2 1 1 10 20 30 40 50 60 70 80\n$EndElements\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_22.msh", cap_log, NULL, &r) == SLS_OK, "read 2.2: %s", logbuf);
  if (r)
    CHECK(r->nnodes == 8 && r->nhex == 1 && r->hex[0] == 0 && r->hex[7] == 7 && sls_hex_fshape(r->nodes) > 0.999999,
          "2.2 content");
  sls_hexmesh_destroy(r);
  r = NULL;

  /* errors name file and line: an element with an unknown node tag (line 14) */
  write_text("test_mesh_io_22.msh",
             "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
             "$Nodes\n8\n10 0 0 0\n20 1 0 0\n30 1 1 0\n40 0 1 0\n50 0 0 1\n60 1 0 1\n70 1 1 1\n80 0 1 1\n$EndNodes\n"
             "$Elements\n1\n2 5 2 1 1 10 20 30 40 50 60 70 99\n$EndElements\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_22.msh", cap_log, NULL, &r) == SLS_ERR_PARSE &&
            strstr(logbuf, "test_mesh_io_22.msh:17:") && strstr(logbuf, "99"),
        "unknown tag: %s", logbuf);
  remove("test_mesh_io_22.msh");
  /* a truncated POINTS block (header says 8, file has 7 points) */
  write_text("test_mesh_io_bad.vtk",
             "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n"
             "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\nCELLS 1 9\n8 0 1 2 3 4 5 6 7\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_bad.vtk", cap_log, NULL, &r) == SLS_ERR_PARSE &&
            strstr(logbuf, "test_mesh_io_bad.vtk:13:"),
        "truncated points: %s", logbuf);
  /* a huge count in a header with no data behind it: an error, no big allocation */
  write_text("test_mesh_io_bad.vtk",
             "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 10000000000 double\n0 0 0\n");
  logbuf[0] = 0;
  CHECK(sls_hexmesh_read("test_mesh_io_bad.vtk", cap_log, NULL, &r) == SLS_ERR_PARSE && strstr(logbuf, "end of file"),
        "huge header: %s", logbuf);
  remove("test_mesh_io_bad.vtk");

  /* atomic writes: an invalid mesh writes nothing under the name (and
   * leaves no temp behind); a missing folder fails cleanly */
  remove("test_mesh_io_bad.msh");
  m->hex[3] = m->nnodes;
  logbuf[0] = 0;
  CHECK(sls_hexmesh_write("test_mesh_io_bad.msh", m, cap_log, NULL) == SLS_ERR_INVALID_ARGUMENT, "invalid mesh");
  CHECK(!file_exists("test_mesh_io_bad.msh") && !file_exists("test_mesh_io_bad.msh.sls-tmp0"), "nothing written");
  m->hex[3] = 0;
  CHECK(sls_hexmesh_write("no/such/dir/x.vtk", m, cap_log, NULL) == SLS_ERR_IO, "missing folder");
  CHECK(sls_hexmesh_write("x.obj", m, cap_log, NULL) == SLS_ERR_UNSUPPORTED, "unknown extension");

  sls_hexmesh_destroy(m);
  sls_volume_list_destroy(v, n);
  return sls_test_report("test_mesh_io");
}
