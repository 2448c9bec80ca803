"""sweepls: the least-squares layer projection of Roca & Sarrate (IMR 2006)
for sweep meshing, batched on OpenCL devices, from Python.

numpy arrays in and out, over the C library (libsweepls, through ctypes):

- ``project(x, y, loop_ptr, ...)``: a whole batch of layer fits in one
  call, the batch arrays handed to the library without copies;
- ``read_batch(path)``: a ``sweepls-batch 1`` file into those arrays;
- ``sweep(source)``: volumes (volume files, arrays, gmsh models) into a
  hex mesh (meshio.Mesh with f_shape and shape; for models the CLI's
  conforming mesh with the .msh node tags) and its quality summary;
  ``to_pyvista(mesh)`` with PyVista;
- ``quality(points, hexes)``: f_shape and shape per hex, OpenCL kernel or
  reference; ``summarize(f_shape, shape)``; ``read_mesh(path)``;
- ``sweepls.report``: the HTML quality report (``python -m sweepls report``).

Whole-call failures raise SweeplsError with the library's status and
message; per-problem statuses stay in the results; bad arguments raise
ValueError naming the argument.
"""
from ._lib import SweeplsError, SweeplsWarning, library_path, version
from ._mesh import Volume, hexes_of, quality, read_mesh, summarize, sweep, sweep_layers, to_pyvista
from ._project import Batch, ProjectResult, project, read_batch

__version__ = version

__all__ = [
    "Batch",
    "ProjectResult",
    "SweeplsError",
    "SweeplsWarning",
    "Volume",
    "hexes_of",
    "library_path",
    "project",
    "quality",
    "read_batch",
    "read_mesh",
    "summarize",
    "sweep",
    "sweep_layers",
    "to_pyvista",
    "version",
]
