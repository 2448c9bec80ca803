/* Hex meshes in memory and their writers: .vtk (legacy ASCII), .vtu (XML
 * ASCII), .msh (gmsh 4.1). */
#include <sweepls/mesh_io.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"
#include "mesh_write_internal.h"
#include "sls_wbuf.h"

sls_status_t sls_hexmesh_new(size_t nnodes, size_t nhex, int with_quality, sls_hexmesh_t **out)
{
  sls_hexmesh_t *m;
  if (!out)
    return SLS_ERR_INVALID_ARGUMENT;
  *out = NULL;
  if (nnodes > SIZE_MAX / 24 || nhex > SIZE_MAX / 64)
    return SLS_ERR_NO_MEMORY;
  m = calloc(1, sizeof *m);
  if (!m)
    return SLS_ERR_NO_MEMORY;
  m->nnodes = nnodes;
  m->nhex = nhex;
  m->nodes = calloc(3 * (nnodes ? nnodes : 1), sizeof(double));
  m->hex = calloc(8 * (nhex ? nhex : 1), sizeof(size_t));
  if (with_quality) {
    m->f_shape = calloc(nhex ? nhex : 1, sizeof(double));
    m->shape = calloc(nhex ? nhex : 1, sizeof(double));
  }
  if (!m->nodes || !m->hex || (with_quality && (!m->f_shape || !m->shape))) {
    sls_hexmesh_destroy(m);
    return SLS_ERR_NO_MEMORY;
  }
  *out = m;
  return SLS_OK;
}

void sls_hexmesh_destroy(sls_hexmesh_t *m)
{
  if (!m)
    return;
  free(m->nodes);
  free(m->hex);
  free(m->f_shape);
  free(m->shape);
  free(m->cell_volume);
  free(m->cell_layer);
  free(m);
}

static sls_status_t check_mesh(const sls_hexmesh_t *m, const char *path, sls_log_fn log, void *user)
{
  size_t i;
  if (!m || !path || (m->nnodes && !m->nodes) || (m->nhex && !m->hex))
    return SLS_ERR_INVALID_ARGUMENT;
  for (i = 0; i < 8 * m->nhex; i++)
    if (m->hex[i] >= m->nnodes) {
      sls_io_logf(log, user, SLS_LOG_ERROR, "%s: hex %zu uses node %zu of %zu; nothing written", path, i / 8, m->hex[i],
                  m->nnodes);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  return SLS_OK;
}

/* ---- the in-memory source ---------------------------------------------- */

static void mem_xyz(const sls_mesh_src_t *s, sls_wbuf_t *w)
{
  const sls_hexmesh_t *m = s->ctx;
  sls_wb_lines(w, m->nnodes, SLS_WB_LINE_XYZ, sls_line_xyz, m->nodes);
}

static void mem_hexes(const sls_mesh_src_t *s, sls_wbuf_t *w, const sls_hexline_t *fmt)
{
  const sls_hexmesh_t *m = s->ctx;
  sls_hexline_t hl = *fmt;
  hl.hex = m->hex;
  sls_wb_lines(w, m->nhex, SLS_WB_LINE_HEX, sls_line_hex, &hl);
}

static void mem_reals(const sls_mesh_src_t *s, sls_wbuf_t *w, int which, int tagged, size_t tag0)
{
  const sls_hexmesh_t *m = s->ctx;
  sls_reals_t r;
  r.a = which == SLS_SRC_FSHAPE ? m->f_shape : m->shape;
  r.tag0 = tag0;
  if (tagged)
    sls_wb_lines(w, m->nhex, SLS_WB_LINE_ONE, sls_line_tagged_real, &r);
  else
    sls_wb_lines(w, m->nhex, SLS_WB_LINE_ONE, sls_line_real, r.a);
}

static void mem_ints(const sls_mesh_src_t *s, sls_wbuf_t *w, int which)
{
  const sls_hexmesh_t *m = s->ctx;
  sls_wb_lines(w, m->nhex, SLS_WB_LINE_ONE, sls_line_int, which == SLS_SRC_VOLUME ? m->cell_volume : m->cell_layer);
}

static void mem_source(const sls_hexmesh_t *m, sls_mesh_src_t *s)
{
  size_t i;
  memset(s, 0, sizeof *s);
  s->nnodes = m->nnodes;
  s->nhex = m->nhex;
  s->has_real[SLS_SRC_FSHAPE] = m->f_shape != NULL;
  s->has_real[SLS_SRC_SHAPE] = m->shape != NULL;
  s->has_int[SLS_SRC_VOLUME] = m->cell_volume != NULL;
  s->has_int[SLS_SRC_LAYER] = m->cell_layer != NULL;
  for (i = 0; i < 3 * m->nnodes; i++) {
    if (i < 3 || m->nodes[i] < s->box[i % 3])
      s->box[i % 3] = m->nodes[i];
    if (i < 3 || m->nodes[i] > s->box[3 + i % 3])
      s->box[3 + i % 3] = m->nodes[i];
  }
  s->ctx = m;
  s->xyz = mem_xyz;
  s->hexes = mem_hexes;
  s->reals = mem_reals;
  s->ints = mem_ints;
}

/* ---- the formats ----------------------------------------------------------- */

/* A writer's start: path's temporary file, or the caller's open stream f. */
static sls_status_t src_open(const char *path, FILE *f, sls_atomic_file_t *a, sls_wbuf_t *w, sls_log_fn log, void *user)
{
  if (f)
    return sls_wb_open(w, f);
  return sls_writer_open(path, a, w, log, user);
}

static sls_status_t src_finish(FILE *f, sls_wbuf_t *w, sls_atomic_file_t *a, sls_log_fn log, void *user)
{
  if (f)
    return sls_wb_close(w) ? SLS_OK : SLS_ERR_IO;
  return sls_wb_finish(w, a, SLS_OK, log, user);
}

static int any_cell_data(const sls_mesh_src_t *s)
{
  return s->has_real[0] || s->has_real[1] || s->has_int[0] || s->has_int[1];
}

sls_status_t sls_src_write_vtk(const char *path, FILE *f, const sls_mesh_src_t *s, sls_log_fn log, void *log_user)
{
  static const char *const real_name[2] = {"f_shape", "shape"}, *const int_name[2] = {"volume", "sweep_layer"};
  sls_atomic_file_t a;
  sls_wbuf_t w;
  sls_hexline_t hl = {NULL, 0, "8 ", 0, 0};
  sls_status_t st;
  size_t i;
  int k;
  if ((st = src_open(path, f, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w, "# vtk DataFile Version 4.2\nsweepls hexahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  sls_wb_printf(&w, "POINTS %zu double\n", s->nnodes);
  s->xyz(s, &w);
  sls_wb_printf(&w, "CELLS %zu %zu\n", s->nhex, 9 * s->nhex);
  s->hexes(s, &w, &hl);
  sls_wb_printf(&w, "CELL_TYPES %zu\n", s->nhex);
  for (i = 0; i < s->nhex; i++)
    sls_wb_puts(&w, "12\n");
  if (any_cell_data(s))
    sls_wb_printf(&w, "CELL_DATA %zu\n", s->nhex);
  for (k = 0; k < 2; k++)
    if (s->has_real[k]) {
      sls_wb_printf(&w, "SCALARS %s double 1\nLOOKUP_TABLE default\n", real_name[k]);
      s->reals(s, &w, k, 0, 0);
    }
  for (k = 0; k < 2; k++)
    if (s->has_int[k]) {
      sls_wb_printf(&w, "SCALARS %s int 1\nLOOKUP_TABLE default\n", int_name[k]);
      s->ints(s, &w, k);
    }
  return src_finish(f, &w, &a, log, log_user);
}

sls_status_t sls_src_write_vtu(const char *path, FILE *f, const sls_mesh_src_t *s, sls_log_fn log, void *log_user)
{
  static const char *const real_name[2] = {"f_shape", "shape"}, *const int_name[2] = {"volume", "sweep_layer"};
  sls_atomic_file_t a;
  sls_wbuf_t w;
  sls_hexline_t hl = {NULL, 0, NULL, 0, 0};
  sls_status_t st;
  size_t i;
  int k;
  if ((st = src_open(path, f, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w,
              "<?xml version=\"1.0\"?>\n"
              "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
              "  <UnstructuredGrid>\n");
  sls_wb_printf(&w, "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", s->nnodes, s->nhex);
  sls_wb_puts(&w, "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  s->xyz(s, &w);
  sls_wb_puts(&w,
              "        </DataArray>\n      </Points>\n      <Cells>\n"
              "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  s->hexes(s, &w, &hl);
  sls_wb_puts(&w, "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  sls_wb_lines(&w, s->nhex, SLS_WB_LINE_ONE, sls_line_offset, NULL);
  sls_wb_puts(&w, "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  for (i = 0; i < s->nhex; i++)
    sls_wb_puts(&w, "12\n");
  sls_wb_puts(&w, "        </DataArray>\n      </Cells>\n");
  if (any_cell_data(s)) {
    sls_wb_printf(&w, "      <CellData Scalars=\"%s\">\n",
                  s->has_real[0]       ? "f_shape"
                      : s->has_real[1] ? "shape"
                      : s->has_int[0]  ? "volume"
                                       : "sweep_layer");
    for (k = 0; k < 2; k++)
      if (s->has_real[k]) {
        sls_wb_printf(&w, "        <DataArray type=\"Float64\" Name=\"%s\" format=\"ascii\">\n", real_name[k]);
        s->reals(s, &w, k, 0, 0);
        sls_wb_puts(&w, "        </DataArray>\n");
      }
    for (k = 0; k < 2; k++)
      if (s->has_int[k]) {
        sls_wb_printf(&w, "        <DataArray type=\"Int32\" Name=\"%s\" format=\"ascii\">\n", int_name[k]);
        s->ints(s, &w, k);
        sls_wb_puts(&w, "        </DataArray>\n");
      }
    sls_wb_puts(&w, "      </CellData>\n");
  }
  sls_wb_puts(&w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
  return src_finish(f, &w, &a, log, log_user);
}

/* "$Entities" for one volume entity (tag 1) with the box. */
static void msh_box_line(sls_wbuf_t *w, const char *lead, const double box[6], const char *tail)
{
  sls_wb_puts(w, lead);
  sls_wb_doubles(w, box, 6, " ");
  w->n--; /* the line goes on */
  sls_wb_puts(w, tail);
}

sls_status_t sls_src_write_msh(const char *path, FILE *f, const sls_mesh_src_t *s, const sls_msh_part_t *part,
                               sls_log_fn log, void *log_user)
{
  static const char *const real_name[2] = {"f_shape", "shape"};
  sls_atomic_file_t a;
  sls_wbuf_t w;
  sls_hexline_t hl = {NULL, 1, NULL, 1, 0};
  size_t ntag0 = part ? part->node_tag0 : 0, etag0 = part ? part->elem_tag0 : 0;
  int ent = part ? 1 + part->part : 1, k;
  sls_status_t st;
  if (part && (part->part < 1 || part->part > part->nparts))
    return SLS_ERR_INVALID_ARGUMENT;
  if ((st = src_open(path, f, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n");
  msh_box_line(&w, "1 ", part ? part->box : s->box, " 0 0\n");
  sls_wb_puts(&w, "$EndEntities\n");
  if (part) { /* gmsh's layout of partition piece p: entity 1 + p, child of volume 1, on partition p */
    char lead[96];
    sls_wb_printf(&w, "$PartitionedEntities\n%d\n0\n0 0 0 1\n", part->nparts);
    snprintf(lead, sizeof lead, "%d 3 1 1 %d ", ent, part->part);
    msh_box_line(&w, lead, s->box, " 0 0\n");
    sls_wb_puts(&w, "$EndPartitionedEntities\n");
  }
  sls_wb_printf(&w, "$Nodes\n1 %zu %zu %zu\n3 %d 0 %zu\n", s->nnodes, s->nnodes ? ntag0 + 1 : (size_t)0,
                s->nnodes ? ntag0 + s->nnodes : (size_t)0, ent, s->nnodes);
  sls_wb_lines(&w, s->nnodes, SLS_WB_LINE_ONE, sls_line_tag, &ntag0);
  s->xyz(s, &w);
  sls_wb_puts(&w, "$EndNodes\n");
  sls_wb_printf(&w, "$Elements\n1 %zu %zu %zu\n3 %d 5 %zu\n", s->nhex, s->nhex ? etag0 + 1 : (size_t)0,
                s->nhex ? etag0 + s->nhex : (size_t)0, ent, s->nhex);
  hl.add = 1 + ntag0;
  hl.tag0 = etag0;
  s->hexes(s, &w, &hl);
  sls_wb_puts(&w, "$EndElements\n");
  for (k = 0; k < 2; k++)
    if (s->has_real[k]) {
      sls_wb_printf(&w, "$ElementData\n1\n\"%s\"\n1\n0\n3\n0\n1\n%zu\n", real_name[k], s->nhex);
      s->reals(s, &w, k, 1, etag0);
      sls_wb_puts(&w, "$EndElementData\n");
    }
  return src_finish(f, &w, &a, log, log_user);
}

/* ---- the in-memory writers ------------------------------------------------- */

sls_status_t sls_hexmesh_write_vtk(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_mesh_src_t s;
  sls_status_t st = check_mesh(m, path, log, log_user);
  if (st != SLS_OK)
    return st;
  mem_source(m, &s);
  return sls_src_write_vtk(path, NULL, &s, log, log_user);
}

sls_status_t sls_hexmesh_write_vtu(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_mesh_src_t s;
  sls_status_t st = check_mesh(m, path, log, log_user);
  if (st != SLS_OK)
    return st;
  mem_source(m, &s);
  return sls_src_write_vtu(path, NULL, &s, log, log_user);
}

sls_status_t sls_hexmesh_write_msh(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_mesh_src_t s;
  sls_status_t st = check_mesh(m, path, log, log_user);
  if (st != SLS_OK)
    return st;
  mem_source(m, &s);
  s.has_int[0] = s.has_int[1] = 0; /* .msh carries the qualities only */
  return sls_src_write_msh(path, NULL, &s, NULL, log, log_user);
}

sls_status_t sls_hexmesh_write_msh_part(const char *path, const sls_hexmesh_t *m, const sls_msh_part_t *part,
                                        sls_log_fn log, void *log_user)
{
  sls_mesh_src_t s;
  sls_status_t st = check_mesh(m, path, log, log_user);
  if (st != SLS_OK)
    return st;
  if (!part)
    return SLS_ERR_INVALID_ARGUMENT;
  mem_source(m, &s);
  s.has_int[0] = s.has_int[1] = 0;
  return sls_src_write_msh(path, NULL, &s, part, log, log_user);
}

/* ---- the .pvtu index ------------------------------------------------------- */

sls_status_t sls_pvtu_write(const char *path, const char *const *pieces, size_t npieces, unsigned cell_data,
                            sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_wbuf_t w;
  sls_status_t st;
  size_t i;
  if (!path || (npieces && !pieces))
    return SLS_ERR_INVALID_ARGUMENT;
  for (i = 0; i < npieces; i++)
    if (!pieces[i] || strlen(pieces[i]) > SLS_WB_LINE - 64 || strpbrk(pieces[i], "\"<>&"))
      return SLS_ERR_INVALID_ARGUMENT;
  if ((st = sls_writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(
      &w,
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PUnstructuredGrid GhostLevel=\"0\">\n"
      "    <PPoints>\n      <PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n    </PPoints>\n");
  if (cell_data) { /* in the order the pieces have them (sls_src_write_vtu) */
    sls_wb_printf(&w, "    <PCellData Scalars=\"%s\">\n",
                  cell_data & SLS_PVTU_QUALITY      ? "f_shape"
                      : cell_data & SLS_PVTU_VOLUME ? "volume"
                                                    : "sweep_layer");
    if (cell_data & SLS_PVTU_QUALITY)
      sls_wb_puts(&w,
                  "      <PDataArray type=\"Float64\" Name=\"f_shape\"/>\n"
                  "      <PDataArray type=\"Float64\" Name=\"shape\"/>\n");
    if (cell_data & SLS_PVTU_VOLUME)
      sls_wb_puts(&w, "      <PDataArray type=\"Int32\" Name=\"volume\"/>\n");
    if (cell_data & SLS_PVTU_LAYER)
      sls_wb_puts(&w, "      <PDataArray type=\"Int32\" Name=\"sweep_layer\"/>\n");
    sls_wb_puts(&w, "    </PCellData>\n");
  }
  for (i = 0; i < npieces; i++)
    sls_wb_printf(&w, "    <Piece Source=\"%s\"/>\n", pieces[i]);
  sls_wb_puts(&w, "  </PUnstructuredGrid>\n</VTKFile>\n");
  return sls_wb_finish(&w, &a, SLS_OK, log, log_user);
}

sls_status_t sls_hexmesh_write(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  char ext[16];
  if (!path)
    return SLS_ERR_INVALID_ARGUMENT;
  sls_path_ext(path, ext, sizeof ext);
  if (!strcmp(ext, ".vtk"))
    return sls_hexmesh_write_vtk(path, m, log, log_user);
  if (!strcmp(ext, ".vtu"))
    return sls_hexmesh_write_vtu(path, m, log, log_user);
  if (!strcmp(ext, ".msh"))
    return sls_hexmesh_write_msh(path, m, log, log_user);
  sls_io_logf(log, log_user, SLS_LOG_ERROR, "%s: unknown mesh format '%s' (use .vtk, .vtu or .msh)", path, ext);
  return SLS_ERR_UNSUPPORTED;
}
