"""Small-amplitude mean swimming velocity of two coaxial spheres from Navier-Stokes.

Units and frame
---------------
Length ``a`` (sphere 1's radius), time ``1/omega``, velocity ``a omega``, force
``eta a^2 omega``; ``R = a^2 omega rho / eta``.  Sphere 1 (radius 1, density ``sigma_a rho``)
is centred at ``z = -delta/2``, sphere 2 (radius ``xi``, density ``sigma_b rho``) at
``z = +delta/2``.  The gap is prescribed, ``x(t) = delta + eps sin t`` (Felderhof, Eq. 1.1,
``eps = f/a``), and the fluid is at rest at infinity (laboratory frame).

First order (the unsteady Stokes flow of the pair at its mean position)
-----------------------------------------------------------------------
Every first-order quantity is ``Re(q e^{-i t})`` times ``eps``.  The displacements of the
spheres are ``X_i`` (velocities ``U_i = -i X_i``), with ``X_2 - X_1 = i`` (so ``x - delta =
eps sin t``, i.e. ``U_2 - U_1 = 1``).  The flow is linear in the ``U_i``: the basis flows
``u^(j)`` (sphere ``j`` moving at unit velocity, the other at rest; :mod:`.stokes`) give the
force matrix ``A_ij`` (the ``z`` force on sphere ``i`` in flow ``j``; it contains the Stokes
drag, the Basset force and the added mass of the pair).  Newton's law for each sphere, with
the internal force of the prescribed stroke equal and opposite on the two, summed:

    -i R (m_1 U_1 + m_2 U_2) = F_1 + F_2 = sum_ij A_ij U_j,
    m_1 = (4 pi / 3) sigma_a,   m_2 = (4 pi / 3) sigma_b xi^3,

(``m R`` is the sphere's mass in units of ``eta a / omega``), so

    U_1 = (c_2 + i R m_2) / (-i R (m_1 + m_2) - c_1 - c_2),   c_j = A_1j + A_2j,
    U_2 = U_1 + 1,    u_1 = U_1 u^(1) + U_2 u^(2).

Second order (the mean flow) and the reciprocal theorem
-------------------------------------------------------
The time mean of the ``O(eps^2)`` flow, ``u_2`` with stress ``sigma_2``, in the domain of
the mean configuration obeys

    div sigma_2 = f = R <u_1 . grad u_1>,   div u_2 = 0,
    u_2 = V e_z + s_i   on sphere i,   s_i = -<(X_i . grad) u_1>,

(the Reynolds stress, and the mean of the Taylor expansion of no slip on the moving surface;
both spheres have the same mean velocity ``V`` since their gap is prescribed).  The total
mean force on the swimmer vanishes (the mean of each sphere's ``m dU/dt`` is zero, the
motion being periodic, and the internal forces cancel); as the momentum flux
``R <u_1 u_1>`` dies out at infinity this says that ``u_2`` has no Stokeslet, ``int_{S_inf} sigma_2 . n = 0``.  The
auxiliary flow is the steady Stokes flow ``u_hat`` of the pair translating rigidly at unit
velocity (``sigma_hat``, total force ``F_hat < 0`` on the spheres); let ``w = u_hat - e_z``
(zero on the spheres, ``-e_z`` at infinity).  From ``div(sigma_2 . w - sigma_hat . (u_2 -
V e_z)) = f . w`` over the fluid, the boundary terms on the spheres vanish except the slip,
those at infinity leave ``V F_hat`` (no Stokeslet in ``u_2``), hence (the formulation of
Derr et al. 2022, written here from the equations)

    V F_hat = int f . w dV - sum_i int_{S_i} s_i . sigma_hat . n dS        (A)

with ``n`` out of the spheres.  Two evaluations of (A) are implemented.

``"traction"`` (the solver's): the Reynolds force is written as ``f = R grad <|u_1|^2/2> +
R <omega_1 x u_1>``; the gradient does nothing against the solenoidal ``w`` that vanishes on
the spheres, so only the vortical part (confined to the Stokes layers) is integrated.  On a
rigidly translating wall ``grad u_1 = n (x) d_n u_1`` with ``d_n u_1`` the tangential
traction ``tau_1`` of the first-order flow (``eta = 1``), so ``s_i = -n_z <X_i tau_1>``;
both ``tau_1`` and ``sigma_hat . n`` are the consistent boundary fluxes of the discrete
systems (:meth:`~.stokes.Discretization.traction`).  Gradients of the discrete flow on the
wall are a poor substitute: with a Stokes layer both wall terms are ``O(sqrt R)`` while
``V`` is ``O(1)``, and wall gradients carry an ``O((h/delta_s)^2)`` relative error
(measured: ``v2`` at ``R = 100`` moved by 40 % when the elements on the small sphere went
from 0.025 to 0.015; with the consistent tractions by 0.03 %).

``"gradient"``: (A) verbatim with the gradients of the discrete flows (``f`` in the
laboratory form ``R <u_1 . grad u_1>``, the wall terms from ``grad u_1`` and ``sigma_hat``
at the wall): an independent evaluation for the tests at small ``R``.

The swimming velocity is ``V`` along ``+z`` (towards sphere 2); with ``eps = 1`` in these
units ``v2 = V / eps^2 = V``.  Its sign is Felderhof's: positive when the swimmer moves with
sphere 2 in front (for ``xi < 1`` the small sphere).

References
----------
.. [1] N. Derr, T. Dombrowski, C. H. Rycroft and D. Klotsa, "Reciprocal swimming at
   intermediate Reynolds number", J. Fluid Mech. 952, A8 (2022), arXiv:2202.03669.
.. [2] B. U. Felderhof, arXiv:2206.05272 (2022), Eq. 1.1 (the stroke and the
   normalization of ``V``).
.. [3] L. D. Landau and E. M. Lifshitz, *Fluid Mechanics*, 2nd ed., Sec. 24 (the force on
   an oscillating sphere; used in the tests).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ...threads import single_blas_thread
from .mesh import MeshSpec, pair_mesh
from .stokes import Discretization, discretize

__all__ = ["PairResponse", "first_order_response", "mean_velocity", "point_v2", "mean_flow",
           "wall_slip"]

#: Quadrature order of the second-order integrals (P2 x P1 x P2 times ``r``).
EVALUATION_ORDER = 6


def _mean(a, b):
    """Time mean of the product of ``Re(a e^{-it})`` and ``Re(b e^{-it})``."""
    return 0.5 * np.real(a * np.conj(b))


@dataclasses.dataclass
class PairResponse:
    """The first-order motion at one ``R``: the sphere velocities ``U`` (``U_2 - U_1 = 1``),
    displacements ``X = i U``, the force matrix ``A`` and the flow ``(u, p)`` unknowns."""

    R: float
    U: np.ndarray
    X: np.ndarray
    A: np.ndarray
    u: np.ndarray
    p: np.ndarray
    residual: np.ndarray


def first_order_response(disc: Discretization, R: float, sigma_a: float,
                         sigma_b: float) -> PairResponse:
    """The ``O(eps)`` flow of the free pair with the prescribed stroke ``U_2 - U_1 = 1``."""
    basis = disc.solve(R, [[1.0, 0.0], [0.0, 1.0]])
    A = basis.force                       # A[i, j]: force on sphere i in basis flow j
    xi = disc.pair.xi
    m1, m2 = 4.0 * np.pi / 3.0 * sigma_a, 4.0 * np.pi / 3.0 * sigma_b * xi**3
    c1, c2 = A[:, 0].sum(), A[:, 1].sum()
    U1 = (c2 + 1j * R * m2) / (-1j * R * (m1 + m2) - c1 - c2)
    U = np.array([U1, U1 + 1.0])
    return PairResponse(R=R, U=U, X=1j * U, A=A, u=basis.u @ U, p=basis.p @ U,
                        residual=basis.residual @ U)


def _fields(u, p, basis, pbasis):
    """Values and gradients of a velocity and pressure at the quadrature points."""
    field = basis.interpolate(u)
    return np.array(field), field.grad, np.array(pbasis.interpolate(p))


def _stress(G, p):
    """``(sigma_rr, sigma_rz, sigma_zz)`` of gradient ``G[i][j] = d_j u_i`` and pressure."""
    return -p + 2.0 * G[0][0], G[0][1] + G[1][0], -p + 2.0 * G[1][1]


def _reynolds_vortical(R, u, G, w):
    """``R <omega_1 x u_1> . w`` (``omega = omega_theta e_theta``, ``omega x u =
    omega_theta (u_z e_r - u_r e_z)``)."""
    omega = G[0][1] - G[1][0]                  # omega_theta = d_z u_r - d_r u_z
    return R * (_mean(omega, u[1]) * w[0] - _mean(omega, u[0]) * w[1])


def _reynolds_laboratory(R, u, G, w):
    """``R <u_1 . grad u_1> . w`` (``G[k][j] = d_j u_k``)."""
    return sum(R * (_mean(u[0], G[k][0]) + _mean(u[1], G[k][1])) * w[k] for k in range(2))


def _wall_term(disc, first, hat, facets, X, form):
    """``-int_{S_i} s_i . sigma_hat . n dS`` (``n`` out of the sphere) on one sphere."""
    from skfem import ElementTriP1, FacetBasis

    fb = FacetBasis(disc.pair.mesh, disc.ubasis.elem, facets=facets,
                    intorder=EVALUATION_ORDER)
    n = -fb.normals                                # skfem's normals point into the sphere
    if form == "traction":
        t1 = np.array(fb.interpolate(disc.traction(first.residual, facets)))
        t_hat = np.array(fb.interpolate(disc.traction(hat.residual[:, 0], facets)))
        normal_1 = t1[0] * n[0] + t1[1] * n[1]
        tau = (t1[0] - normal_1 * n[0], t1[1] - normal_1 * n[1])
        slip = [-n[1] * _mean(X, tau[k]) for k in range(2)]
    else:
        fpb = fb.with_element(ElementTriP1())
        _, G1, _ = _fields(first.u, first.p, fb, fpb)
        _, Gh, ph = _fields(hat.u[:, 0], hat.p[:, 0], fb, fpb)
        h_rr, h_rz, h_zz = _stress(Gh, ph)
        t_hat = (h_rr * n[0] + h_rz * n[1], h_rz * n[0] + h_zz * n[1])
        slip = [-_mean(X, G1[k][1]) for k in range(2)]
    r = np.array(fb.global_coordinates())[0]
    return -float(np.sum((slip[0] * t_hat[0] + slip[1] * t_hat[1]) * 2.0 * np.pi * r * fb.dx))


def mean_velocity(disc: Discretization, first: PairResponse, hat, *,
                  form: str = "traction") -> float:
    """``V`` (``= v2``) from the reciprocal theorem (A) of the module notes.

    Parameters
    ----------
    disc : Discretization
    first : PairResponse
        The first-order flow (:func:`first_order_response`).
    hat : FlowSolution
        The steady rigid-pair flow (:meth:`~.stokes.Discretization.solve` at ``R = 0``
        with both spheres at unit velocity).
    form : {"traction", "gradient"}
        How (A) is evaluated (module notes).
    """
    from skfem import Basis, ElementTriP1

    if form not in ("traction", "gradient"):
        raise ValueError(f"form must be 'traction' or 'gradient', not {form!r}")
    basis = Basis(disc.pair.mesh, disc.ubasis.elem, intorder=EVALUATION_ORDER)
    pbasis = basis.with_element(ElementTriP1())
    r = np.array(basis.global_coordinates())[0]
    u, G, _ = _fields(first.u, first.p, basis, pbasis)
    w, _, _ = _fields(hat.u[:, 0], hat.p[:, 0], basis, pbasis)
    w = w - np.array([0.0, 1.0])[:, None, None]   # w = u_hat - e_z
    reynolds = (_reynolds_vortical if form == "traction" else _reynolds_laboratory)(
        first.R, u, G, w)
    total = float(np.sum(reynolds * 2.0 * np.pi * r * basis.dx))
    for facets, X in ((disc.pair.sphere1, first.X[0]), (disc.pair.sphere2, first.X[1])):
        total += _wall_term(disc, first, hat, facets, X, form)
    return total / float(hat.force[:, 0].sum())


def point_v2(xi, delta, sigma_a, sigma_b, R, spec: MeshSpec, *, form: str = "traction"):
    """``v2`` at one point on one mesh level (mesh, assembly, both problems, theorem)."""
    with single_blas_thread():  # see solver._Level.v2
        disc = discretize(pair_mesh(xi, delta, R, spec))
        hat = disc.solve(0.0, [[1.0, 1.0]])
        first = first_order_response(disc, R, sigma_a, sigma_b)
        return mean_velocity(disc, first, hat, form=form)


def wall_slip(disc: Discretization, first: PairResponse) -> np.ndarray:
    """The slip ``s_i = -<X_i d_z u_1> = -n_z <X_i tau_1>`` at the wall unknowns (P2 trace
    in velocity unknowns, zero elsewhere), from the consistent traction ``tau_1``."""
    ub = disc.ubasis
    slip = np.zeros(disc.n_u)
    for facets, X, zc, radius in ((disc.pair.sphere1, first.X[0], disc.pair.z1, 1.0),
                                  (disc.pair.sphere2, first.X[1], disc.pair.z2, disc.pair.xi)):
        if not facets.size:
            continue
        t = disc.traction(first.residual, facets)
        dofs = ub.get_dofs(facets)
        for kind in ("nodal", "facet"):
            ir, iz = getattr(dofs, kind)["u^1"], getattr(dofs, kind)["u^2"]
            n_r = ub.doflocs[0, ir] / radius
            n_z = (ub.doflocs[1, ir] - zc) / radius
            normal = t[ir] * n_r + t[iz] * n_z
            slip[ir] = -n_z * _mean(X, t[ir] - normal * n_r)
            slip[iz] = -n_z * _mean(X, t[iz] - normal * n_z)
    return slip


def mean_flow(disc: Discretization, first: PairResponse, V: float = 0.0):
    """The ``O(eps^2)`` mean flow itself (laboratory frame): the steady Stokes problem
    ``div sigma_2 = R <omega_1 x u_1>`` (the gradient part of the Reynolds force only
    changes the pressure), ``u_2 = V e_z + s_i`` on sphere ``i``, ``u_2 = 0`` far away.

    The swimmer's ``v2`` never needs it (the reciprocal theorem); the tests use it for the
    streaming of one sphere.  Returns a :class:`~.stokes.FlowSolution`.
    """
    from skfem import LinearForm, asm

    basis = disc.ubasis
    u = basis.interpolate(first.u)
    omega = u.grad[0][1] - u.grad[1][0]
    force_r = first.R * _mean(omega, np.array(u)[1])
    force_z = -first.R * _mean(omega, np.array(u)[0])

    @LinearForm
    def reynolds(v, w):
        return -(force_r * v[0] + force_z * v[1]) * w.x[0]

    values = np.zeros(disc.n_u + disc.n_p)
    values[:disc.n_u] = wall_slip(disc, first)
    for dofs in disc.sphere_z:
        values[dofs] += V
    return disc.solve_general(0.0, values[:, None], asm(reynolds, basis)[:, None])
