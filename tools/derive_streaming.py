"""Derive the O(eps^2) steady streaming of one oscillating sphere symbolically (sympy), and
write the expressions as plain numpy code to ``twosphere_cli/physics/_streaming_source.py``.

Run once after changing the derivation (needs the ``derive`` extra, i.e. sympy; the package
itself never imports sympy):

    pip install -e '.[derive]'
    python tools/derive_streaming.py            # rewrites _streaming_source.py
    python tools/derive_streaming.py --check    # exit 1 if the committed file differs

Units: sphere radius 1, omega = 1, velocity amplitude W = 1, kinematic viscosity 1/beta.

First order (lab frame, ``e^{-it}``): the unsteady Stokes stream function of the oscillating
sphere (Stokes 1851; Landau & Lifshitz, Fluid Mechanics, Sec. 24)

    psi1 = sin^2(theta) g(r),  g = A/r + B (1 + 1/(lam r)) exp(-lam (r - 1)),
    lam = (1 - i) sqrt(beta/2),  B = -3/(2 lam),  A = 1/2 + 3/(2 lam) + 3/(2 lam^2)

(``g(1) = 1/2``, ``g'(1) = 1``: no slip on the sphere moving with unit velocity).

Second order, time mean (Eulerian, lab frame):  ``nu lap(u2) - grad p2 + f = 0`` with the
Reynolds force ``f = -<u1 . grad u1> = -(1/4)(u.grad conj(u) + conj(u).grad u)`` and, on the
mean sphere surface, ``u2 = -<(X . grad) u1>`` (``X`` the sphere's displacement).  The mean
stream function ``psi2 = F(r) sin^2(theta) cos(theta)`` obeys

    L3^2 F = r S(r) / nu,      L3 = d^2/dr^2 - 6/r^2,

with ``S`` the ``sin cos`` projection of ``curl f``, and ``F(1) = s_r``, ``F'(1) = -2 s_t``
from the surface displacement.  This script checks that the curl of the viscous term of the
``sin^2 cos`` mode is ``-L3^2 F / r`` and writes ``S`` and the two slip coefficients.
The numerical solution is :func:`twosphere_cli.physics.streaming.solve_single_sphere`.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

TARGET = (pathlib.Path(__file__).resolve().parents[1] / "twosphere_cli" / "physics"
          / "_streaming_source.py")

r, th = sp.symbols("r theta", positive=True)
A, B, lam, Ac, Bc, lamc = sp.symbols("A B lam Ac Bc lamc")


def velocity(psi):
    """(u_r, u_theta) of the axisymmetric stream function ``psi``."""
    return (sp.diff(psi, th) / (r**2 * sp.sin(th)), -sp.diff(psi, r) / (r * sp.sin(th)))


def advection(u, v):
    """``(u . grad) v`` in spherical components (axisymmetric, no swirl)."""
    ur, ut = u
    vr, vt = v
    return (ur * sp.diff(vr, r) + ut / r * sp.diff(vr, th) - ut * vt / r,
            ur * sp.diff(vt, r) + ut / r * sp.diff(vt, th) + ut * vr / r)


def scalar_laplacian(h):
    return (sp.diff(r**2 * sp.diff(h, r), r) / r**2
            + sp.diff(sp.sin(th) * sp.diff(h, th), th) / (r**2 * sp.sin(th)))


def vector_laplacian(u):
    ur, ut = u
    return (scalar_laplacian(ur) - 2 * ur / r**2 - 2 / (r**2 * sp.sin(th)) * sp.diff(ut * sp.sin(th), th),
            scalar_laplacian(ut) + 2 / r**2 * sp.diff(ur, th) - ut / (r**2 * sp.sin(th) ** 2))


def curl(v):
    """The azimuthal component of ``curl v``."""
    vr, vt = v
    return (sp.diff(r * vt, r) - sp.diff(vr, th)) / r


def d_dz(u):
    """``d/dz`` of the vector field ``u`` (spherical components in, spherical out)."""
    ur, ut = u
    uz = ur * sp.cos(th) - ut * sp.sin(th)
    uq = ur * sp.sin(th) + ut * sp.cos(th)

    def dz(h):
        return sp.cos(th) * sp.diff(h, r) - sp.sin(th) / r * sp.diff(h, th)

    duz, duq = dz(uz), dz(uq)
    return duq * sp.sin(th) + duz * sp.cos(th), duq * sp.cos(th) - duz * sp.sin(th)


def derive():
    """``(S, s_r, s_t)`` as sympy expressions in ``r, A, B, lam, Ac, Bc, lamc``."""
    g = A / r + B * (1 + 1 / (lam * r)) * sp.exp(-lam * (r - 1))
    gc = Ac / r + Bc * (1 + 1 / (lamc * r)) * sp.exp(-lamc * (r - 1))
    u1, u1c = velocity(sp.sin(th) ** 2 * g), velocity(sp.sin(th) ** 2 * gc)
    a1, a2 = advection(u1, u1c), advection(u1c, u1)
    force = (-(a1[0] + a2[0]) / 4, -(a1[1] + a2[1]) / 4)
    # the viscous term of the mean mode psi2 = F sin^2 cos is -L3^2 F / r (times sin cos)
    F = sp.Function("F")
    u2 = velocity(F(r) * sp.sin(th) ** 2 * sp.cos(th))
    viscous = sp.simplify(curl(vector_laplacian(u2)) / (sp.sin(th) * sp.cos(th)))

    def L3(y):
        return sp.diff(y, r, 2) - 6 * y / r**2

    assert sp.simplify(viscous + L3(L3(F(r))) / r) == 0, "the mean mode is not L3^2"
    weight = sp.sin(th) * sp.cos(th) * sp.sin(th)
    S = sp.integrate(sp.expand(curl(force) * weight), (th, 0, sp.pi)) / sp.integrate(
        (sp.sin(th) * sp.cos(th)) ** 2 * sp.sin(th), (th, 0, sp.pi))
    S = sp.powsimp(sp.expand(sp.simplify(S)), combine="exp")
    S = S.replace(lambda q: q.func == sp.exp, lambda q: sp.exp(sp.factor(sp.expand(q.args[0]))))
    # slip u2 = -(1/2) Im(d_z u1) at r = 1 (X = Re[i e^{-it}] z for unit velocity)
    dzu, dzuc = d_dz(u1), d_dz(u1c)
    slip_r = sp.simplify((-(dzu[0] - dzuc[0]) / (2 * sp.I) / 2).subs(r, 1))
    slip_t = sp.simplify((-(dzu[1] - dzuc[1]) / (2 * sp.I) / 2).subs(r, 1))
    # slip_r = s_r (3 cos^2 - 1), slip_t = s_t sin(2 theta)
    s_r = sp.simplify(slip_r.subs(sp.cos(th), 1) / 2)
    s_t = sp.simplify(slip_t.subs(th, sp.pi / 4))
    assert sp.simplify(slip_r - s_r * (3 * sp.cos(th) ** 2 - 1)) == 0
    assert sp.simplify(slip_t - s_t * sp.sin(2 * th)) == 0
    return S, s_r, s_t


HEADER = '''"""Generated by tools/derive_streaming.py (sympy) -- do not edit by hand.

The symbolic pieces of the O(eps^2) steady streaming of one sphere oscillating with unit
velocity amplitude (radius 1, omega = 1, nu = 1/beta; see the script for the derivation):
``reynolds_source`` is S(r) in ``L3^2 F = r S / nu``; ``slip_radial`` and
``slip_tangential`` are s_r, s_t of the surface condition ``F(1) = s_r``, ``F'(1) = -2 s_t``.
Arguments: the first-order constants ``A, B, lam`` and their complex conjugates.
"""

from numpy import exp

__all__ = ["reynolds_source", "slip_radial", "slip_tangential"]
'''


def source_text() -> str:
    S, s_r, s_t = derive()
    printer = NumPyPrinter({"fully_qualified_modules": False})
    body = [HEADER]
    for name, args, expr in (("reynolds_source", "r, A, B, lam, Ac, Bc, lamc", S),
                             ("slip_radial", "A, B, lam, Ac, Bc, lamc", s_r),
                             ("slip_tangential", "A, B, lam, Ac, Bc, lamc", s_t)):
        body.append(f"\n\ndef {name}({args}):  # noqa: E501\n    return ({printer.doprint(expr)})\n")
    return "".join(body)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare with the committed file instead of writing it")
    args = parser.parse_args(argv)
    text = source_text()
    if args.check:
        same = TARGET.read_text(encoding="utf-8") == text
        print(f"{TARGET.name}: {'up to date' if same else 'DIFFERS from the derivation'}")
        return 0 if same else 1
    TARGET.write_text(text, encoding="utf-8")
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
