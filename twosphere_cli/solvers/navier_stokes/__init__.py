"""Small-amplitude Navier-Stokes solver for the two-sphere swimmer (numeric layer).

Axisymmetric P2-P1 finite elements (scikit-fem) on graded gmsh meshes: the first-order
unsteady Stokes flow of the freely moving pair, then the mean swimming velocity ``v2 =
V/eps^2`` from the reciprocal theorem with the steady flow of the rigid pair.  Needs the
optional extra ``navier-stokes`` (``pip install 'twosphere[navier-stokes]'``).

:func:`solve_small_amplitude` is the entry point; :mod:`.small_amplitude` states the
equations, :mod:`.stokes` the discretization, :mod:`.mesh` the meshes.

(Not named ``twosphere_cli.navier_stokes``: importing a subpackage of that name would
replace the API function ``twosphere_cli.navier_stokes``.)
"""

from .mesh import MESH_LEVELS, MeshSpec, pair_mesh
from .solver import (COARSENING, ORDER, R_VALIDATED, RTOL, SAFETY, NavierStokesSolution,
                     error_estimate, solve_small_amplitude)

__all__ = ["solve_small_amplitude", "NavierStokesSolution", "MeshSpec", "MESH_LEVELS",
           "pair_mesh", "RTOL", "R_VALIDATED", "COARSENING", "ORDER", "SAFETY",
           "error_estimate"]
