"""Axisymmetric (unsteady) Stokes flow around two coaxial spheres: P2-P1 Taylor-Hood.

Units: length ``a`` (sphere 1's radius), time ``1/omega``, velocity ``a omega``, stress
``eta omega``, force ``eta a^2 omega``.  A complex amplitude ``u(r, z)`` of the flow
``Re(u e^{-i t})`` obeys

    -i R u = -grad p + lap u,   div u = 0,            R = a^2 omega rho / eta,

(``R = 0``: steady Stokes flow), with the spheres' velocities prescribed along ``z``, no slip
on the outer half circle and symmetry on the axis (``u_r = 0``).  The weak form is written
with the symmetric gradient, weighted by ``r`` (axisymmetric, no swirl; the hoop strain
``u_r / r`` enters ``e : e``),

    a(u, v) = int 2 e(u) : e(v) r dr dz,   m(u, v) = int u . v r dr dz,
    b(v, q) = -int q (d_r v_r + v_r / r + d_z v_z) r dr dz,

so that the residual of the unconstrained rows is the traction the boundary exerts on the
fluid: the force on sphere ``i`` is ``-2 pi`` times the sum of the residuals of its ``u_z``
unknowns (the "reaction force" of the discrete system, which converges like the energy
norm squared; Brezzi & Fortin, *Mixed and Hybrid Finite Element Methods*; the skfem
assembly of Gustafsson & McBain, J. Open Source Softw. 5, 2369 (2020)).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .mesh import PairMesh

__all__ = ["Discretization", "discretize", "FlowSolution"]

#: Quadrature order of the assembly (P2 x P2 times ``r``: degree 5).
ASSEMBLY_ORDER = 5


@dataclasses.dataclass
class FlowSolution:
    """Flows of one linear system: ``u`` (velocity unknowns, one column per right-hand
    side), ``p`` (pressure unknowns), ``force`` (``force[i, k]``: the ``z`` force of the
    fluid on sphere ``i`` in flow ``k``, units ``eta a^2 omega``), ``residual`` (the
    velocity rows of the unconstrained system: ``int phi . sigma . n dS``, ``n`` out of the
    fluid, per radian)."""

    u: np.ndarray
    p: np.ndarray
    force: np.ndarray
    residual: np.ndarray


@dataclasses.dataclass
class Discretization:
    """The assembled Taylor-Hood matrices of a :class:`~.mesh.PairMesh`.

    ``viscous, mass`` act on the velocity unknowns, ``divergence`` maps them to the
    pressure rows; ``sphere_z`` holds the ``u_z`` unknowns of each sphere's surface,
    ``sphere_r`` the ``u_r`` ones; ``fixed`` all unknowns with a Dirichlet value (velocity
    on every boundary but the axis, ``u_r`` on the axis, one pressure on the outer circle,
    where ``p -> 0``).
    """

    pair: PairMesh
    ubasis: object
    pbasis: object
    viscous: sp.csr_matrix
    mass: sp.csr_matrix
    divergence: sp.csr_matrix
    sphere_z: tuple
    fixed: np.ndarray

    @property
    def n_u(self) -> int:
        return self.ubasis.N

    @property
    def n_p(self) -> int:
        return self.pbasis.N

    def system(self, R: float) -> sp.csr_matrix:
        """The saddle-point matrix ``[[A - i R M, B^T], [B, 0]]`` (real when ``R = 0``)."""
        block = self.viscous - 1j * R * self.mass if R else self.viscous
        return sp.bmat([[block, self.divergence.T], [self.divergence, None]], format="csr")

    def solve(self, R: float, sphere_velocities) -> FlowSolution:
        """Flows with sphere ``i`` moving at ``sphere_velocities[k][i]`` (z) in flow ``k``.

        One LU factorization (``scipy.sparse.linalg.splu``) serves all right-hand sides.
        """
        velocities = np.atleast_2d(np.asarray(sphere_velocities))
        values = np.zeros((self.n_u + self.n_p, velocities.shape[0]),
                          dtype=complex if np.iscomplexobj(velocities) else float)
        for i, dofs in enumerate(self.sphere_z):
            values[dofs, :] = velocities[:, i]
        return self.solve_general(R, values)

    def solve_general(self, R: float, values: np.ndarray, load=None) -> FlowSolution:
        """Flows with the Dirichlet values ``values[fixed]`` (columns: flows; the other rows
        are ignored) and the load vector ``load`` (velocity rows: ``int g . phi r``, where
        ``div sigma = -g``), one factorization for all columns."""
        K = self.system(R)
        n = K.shape[0]
        values = np.array(values)
        dtype = complex if (R or np.iscomplexobj(values) or np.iscomplexobj(load)) else float
        values = values.astype(dtype)
        forcing = np.zeros(values.shape, dtype=dtype)
        if load is not None:
            forcing[:self.n_u] = load.reshape(self.n_u, -1)
        free = np.setdiff1d(np.arange(n), self.fixed)
        K_ff = K[free][:, free].tocsc().astype(dtype)
        rhs = forcing[free] - K[free][:, self.fixed] @ values[self.fixed]
        values[free] = spla.splu(K_ff, permc_spec="COLAMD").solve(np.asarray(rhs))
        residual = K @ values - forcing
        force = np.array([-2.0 * np.pi * residual[dofs].sum(axis=0)
                          for dofs in self.sphere_z])
        return FlowSolution(u=values[:self.n_u], p=values[self.n_u:], force=force,
                            residual=residual[:self.n_u])

    def traction(self, residual: np.ndarray, facets: np.ndarray) -> np.ndarray:
        """The traction ``sigma . n`` (``n`` out of the sphere, into the fluid) on
        ``facets`` as a P2 trace: velocity unknowns, zero off the facets.

        The consistent boundary flux: ``t`` with ``int_S phi_k . t r dS = -residual_k`` for
        every unknown ``k`` of the facets (the residual is the traction of the boundary on
        the fluid).  It is far more accurate than the gradient of the discrete flow on the
        wall (Carey, Chow & Seager, Comput. Methods Appl. Mech. Eng. 50, 107 (1985)).
        """
        from skfem import BilinearForm, FacetBasis, asm

        @BilinearForm
        def wall_mass(u, v, w):
            return (u[0] * v[0] + u[1] * v[1]) * w.x[0]

        fb = FacetBasis(self.pair.mesh, self.ubasis.elem, facets=facets,
                        intorder=ASSEMBLY_ORDER)
        dofs = self.ubasis.get_dofs(facets).all()
        M = asm(wall_mass, fb).tocsr()[dofs][:, dofs].tocsc()
        out = np.zeros(residual.shape, dtype=residual.dtype)
        out[dofs] = spla.spsolve(M, -residual[dofs]).reshape(out[dofs].shape)
        return out


def discretize(pair: PairMesh) -> Discretization:
    """Assemble the axisymmetric Taylor-Hood matrices on ``pair``'s mesh (skfem)."""
    from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, asm

    ubasis = Basis(pair.mesh, ElementVector(ElementTriP2()), intorder=ASSEMBLY_ORDER)
    pbasis = ubasis.with_element(ElementTriP1())

    @BilinearForm
    def viscous(u, v, w):
        r = w.x[0]
        gu, gv = u.grad, v.grad        # g[i][j] = d u_i / d x_j, x = (r, z)
        shear_u = gu[0][1] + gu[1][0]
        shear_v = gv[0][1] + gv[1][0]
        return (2.0 * (gu[0][0] * gv[0][0] + gu[1][1] * gv[1][1] + u[0] * v[0] / r**2)
                + shear_u * shear_v) * r

    @BilinearForm
    def mass(u, v, w):
        return (u[0] * v[0] + u[1] * v[1]) * w.x[0]

    @BilinearForm
    def divergence(u, q, w):
        r = w.x[0]
        return -q * (u.grad[0][0] * r + u[0] + u.grad[1][1] * r)

    A = asm(viscous, ubasis).tocsr()
    M = asm(mass, ubasis).tocsr()
    B = asm(divergence, ubasis, pbasis).tocsr()
    n_u = ubasis.N
    sphere_z = tuple(ubasis.get_dofs(facets).all("u^2")
                     for facets in (pair.sphere1, pair.sphere2))
    velocity_fixed = np.concatenate([ubasis.get_dofs(np.concatenate(
        [pair.sphere1, pair.sphere2, pair.outer])).all(),
        ubasis.get_dofs(pair.axis).all("u^1")])
    pressure_pin = pbasis.get_dofs(pair.outer).all()[:1] + n_u
    fixed = np.unique(np.concatenate([velocity_fixed, pressure_pin]))
    return Discretization(pair=pair, ubasis=ubasis, pbasis=pbasis, viscous=A, mass=M,
                          divergence=B, sphere_z=sphere_z, fixed=fixed)
