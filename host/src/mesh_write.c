/* Hex meshes in memory and their writers: .vtk (legacy ASCII), .vtu (XML
 * ASCII), .msh (gmsh 4.1). */
#include <sweepls/mesh_io.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sls_io.h"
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
      sls_io_logf(log, user, SLS_LOG_ERROR, "%s: hex %zu uses node %zu of %zu; nothing written", path, i / 8,
                  m->hex[i], m->nnodes);
      return SLS_ERR_INVALID_ARGUMENT;
    }
  return SLS_OK;
}

static void vtk_scalars(sls_wbuf_t *w, const char *name, const double *a, size_t n)
{
  sls_wb_printf(w, "SCALARS %s double 1\nLOOKUP_TABLE default\n", name);
  sls_wb_lines(w, n, SLS_WB_LINE_ONE, sls_line_real, a);
}

sls_status_t sls_hexmesh_write_vtk(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  sls_wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  if ((st = sls_writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w, "# vtk DataFile Version 4.2\nsweepls hexahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  sls_wb_printf(&w, "POINTS %zu double\n", m->nnodes);
  sls_wb_lines(&w, m->nnodes, SLS_WB_LINE_XYZ, sls_line_xyz, m->nodes);
  sls_wb_printf(&w, "CELLS %zu %zu\n", m->nhex, 9 * m->nhex);
  {
    sls_hexline_t hl = {m->hex, 0, "8 ", 0};
    sls_wb_lines(&w, m->nhex, SLS_WB_LINE_HEX, sls_line_hex, &hl);
  }
  sls_wb_printf(&w, "CELL_TYPES %zu\n", m->nhex);
  for (i = 0; i < m->nhex; i++)
    sls_wb_puts(&w, "12\n");
  if (m->f_shape || m->shape || m->cell_volume || m->cell_layer) {
    sls_wb_printf(&w, "CELL_DATA %zu\n", m->nhex);
    if (m->f_shape)
      vtk_scalars(&w, "f_shape", m->f_shape, m->nhex);
    if (m->shape)
      vtk_scalars(&w, "shape", m->shape, m->nhex);
    if (m->cell_volume) {
      sls_wb_puts(&w, "SCALARS volume int 1\nLOOKUP_TABLE default\n");
      sls_wb_lines(&w, m->nhex, SLS_WB_LINE_ONE, sls_line_int, m->cell_volume);
    }
    if (m->cell_layer) {
      sls_wb_puts(&w, "SCALARS sweep_layer int 1\nLOOKUP_TABLE default\n");
      sls_wb_lines(&w, m->nhex, SLS_WB_LINE_ONE, sls_line_int, m->cell_layer);
    }
  }
  return sls_wb_finish(&w, &a, SLS_OK, log, log_user);
}

static void vtu_array(sls_wbuf_t *w, const char *name, const double *a, size_t n)
{
  sls_wb_printf(w, "        <DataArray type=\"Float64\" Name=\"%s\" format=\"ascii\">\n", name);
  sls_wb_lines(w, n, SLS_WB_LINE_ONE, sls_line_real, a);
  sls_wb_puts(w, "        </DataArray>\n");
}

sls_status_t sls_hexmesh_write_vtu(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  sls_wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  if ((st = sls_writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w, "<?xml version=\"1.0\"?>\n"
              "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
              "  <UnstructuredGrid>\n");
  sls_wb_printf(&w, "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", m->nnodes, m->nhex);
  sls_wb_puts(&w, "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  sls_wb_lines(&w, m->nnodes, SLS_WB_LINE_XYZ, sls_line_xyz, m->nodes);
  sls_wb_puts(&w, "        </DataArray>\n      </Points>\n      <Cells>\n"
              "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  {
    sls_hexline_t hl = {m->hex, 0, NULL, 0};
    sls_wb_lines(&w, m->nhex, SLS_WB_LINE_HEX, sls_line_hex, &hl);
  }
  sls_wb_puts(&w, "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  sls_wb_lines(&w, m->nhex, SLS_WB_LINE_ONE, sls_line_offset, NULL);
  sls_wb_puts(&w, "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  for (i = 0; i < m->nhex; i++)
    sls_wb_puts(&w, "12\n");
  sls_wb_puts(&w, "        </DataArray>\n      </Cells>\n");
  if (m->f_shape || m->shape || m->cell_volume || m->cell_layer) {
    sls_wb_printf(&w, "      <CellData Scalars=\"%s\">\n",
                  m->f_shape ? "f_shape" : m->shape ? "shape" : m->cell_volume ? "volume" : "sweep_layer");
    if (m->f_shape)
      vtu_array(&w, "f_shape", m->f_shape, m->nhex);
    if (m->shape)
      vtu_array(&w, "shape", m->shape, m->nhex);
    if (m->cell_volume) {
      sls_wb_puts(&w, "        <DataArray type=\"Int32\" Name=\"volume\" format=\"ascii\">\n");
      sls_wb_lines(&w, m->nhex, SLS_WB_LINE_ONE, sls_line_int, m->cell_volume);
      sls_wb_puts(&w, "        </DataArray>\n");
    }
    if (m->cell_layer) {
      sls_wb_puts(&w, "        <DataArray type=\"Int32\" Name=\"sweep_layer\" format=\"ascii\">\n");
      sls_wb_lines(&w, m->nhex, SLS_WB_LINE_ONE, sls_line_int, m->cell_layer);
      sls_wb_puts(&w, "        </DataArray>\n");
    }
    sls_wb_puts(&w, "      </CellData>\n");
  }
  sls_wb_puts(&w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
  return sls_wb_finish(&w, &a, SLS_OK, log, log_user);
}

static void msh_data(sls_wbuf_t *w, const char *name, const double *a, size_t n)
{
  sls_wb_printf(w, "$ElementData\n1\n\"%s\"\n1\n0\n3\n0\n1\n%zu\n", name, n);
  sls_wb_lines(w, n, SLS_WB_LINE_ONE, sls_line_tagged_real, a);
  sls_wb_puts(w, "$EndElementData\n");
}

sls_status_t sls_hexmesh_write_msh(const char *path, const sls_hexmesh_t *m, sls_log_fn log, void *log_user)
{
  sls_atomic_file_t a;
  sls_status_t st = check_mesh(m, path, log, log_user);
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  sls_wbuf_t w;
  size_t i;
  if (st != SLS_OK)
    return st;
  for (i = 0; i < 3 * m->nnodes; i++) {
    if (i < 3 || m->nodes[i] < lo[i % 3])
      lo[i % 3] = m->nodes[i];
    if (i < 3 || m->nodes[i] > hi[i % 3])
      hi[i % 3] = m->nodes[i];
  }
  if ((st = sls_writer_open(path, &a, &w, log, log_user)) != SLS_OK)
    return st;
  sls_wb_puts(&w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n1 ");
  {
    double box[6] = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
    sls_wb_doubles(&w, box, 6, " ");
    w.n--; /* the line goes on */
  }
  sls_wb_puts(&w, " 0 0\n$EndEntities\n");
  sls_wb_printf(&w, "$Nodes\n1 %zu %zu %zu\n3 1 0 %zu\n", m->nnodes, m->nnodes ? (size_t)1 : (size_t)0, m->nnodes,
            m->nnodes);
  sls_wb_lines(&w, m->nnodes, SLS_WB_LINE_ONE, sls_line_tag, NULL);
  sls_wb_lines(&w, m->nnodes, SLS_WB_LINE_XYZ, sls_line_xyz, m->nodes);
  sls_wb_puts(&w, "$EndNodes\n");
  sls_wb_printf(&w, "$Elements\n1 %zu %zu %zu\n3 1 5 %zu\n", m->nhex, m->nhex ? (size_t)1 : (size_t)0, m->nhex,
            m->nhex);
  {
    sls_hexline_t hl = {m->hex, 1, NULL, 1};
    sls_wb_lines(&w, m->nhex, SLS_WB_LINE_HEX, sls_line_hex, &hl);
  }
  sls_wb_puts(&w, "$EndElements\n");
  if (m->f_shape)
    msh_data(&w, "f_shape", m->f_shape, m->nhex);
  if (m->shape)
    msh_data(&w, "shape", m->shape, m->nhex);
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
