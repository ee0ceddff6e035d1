"""Graded triangular meshes of the meridian half-plane outside two coaxial spheres.

Coordinates ``(r, z)`` (``r >= 0``), lengths in units of the radius ``a`` of sphere 1.
Sphere 1 (radius 1) is centred at ``z = -d/2``, sphere 2 (radius ``xi``) at ``z = +d/2``;
the fluid is truncated by a half circle of radius ``far`` about the origin.  The mesh is made
by gmsh (its Python API, in memory) with an element size that grows linearly with the
distance from each sphere, ``h = h_i + growth * dist_i``, from a surface size ``h_i`` that
resolves the Stokes layer ``sqrt(2/R)``; skfem then gets a quadratic (isoparametric) mesh
whose edge midpoints on the spheres lie on the circles, so the geometry error is ``O(h^3)``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import signal
import threading

import numpy as np

__all__ = ["MeshSpec", "PairMesh", "pair_mesh", "sphere_mesh", "surface_sizes", "MESH_LEVELS"]


@dataclasses.dataclass(frozen=True)
class MeshSpec:
    """How fine a mesh is, in units of ``a``.

    Attributes
    ----------
    surface : float
        Element size on sphere 1 where no Stokes layer asks for less (sphere 2:
        ``surface * max(xi, 0.3)``; :func:`surface_sizes`).
    layer : float
        Element size on the spheres as a fraction of the Stokes-layer thickness
        ``sqrt(2/R)``.
    growth : float
        Increase of the element size per unit distance from the nearest sphere.
    far : float
        Radius of the outer boundary (no slip there: the steady Stokes drag of a body of
        size ``l`` carries a relative error of about ``2.25 l / far``; measured for two
        equal spheres at ``delta = 4``: 2e-4 at ``far = 2e4``, 3e-5 at ``2e6``, the rest
        being the discretization).
    """

    surface: float
    layer: float
    growth: float
    far: float = 1.0e6

    def coarser(self, factor: float) -> "MeshSpec":
        """The same mesh with every size multiplied by ``factor``."""
        return dataclasses.replace(self, surface=self.surface * factor,
                                   layer=self.layer * factor, growth=self.growth * factor)


#: The mesh levels (``coarse`` is ``default`` coarsened 1.5 times, the level of its error
#: estimate; ``fine`` is ``default`` refined 1/0.7 times; ``reference`` halves every size,
#: about 4 times the unknowns and 10-20 times the cost: the converged values the tests
#: compare with, benchmarks/navier_stokes_reference.py).
MESH_LEVELS = {
    "reference": MeshSpec(surface=0.025, layer=0.125, growth=0.09),
    "fine": MeshSpec(surface=0.035, layer=0.175, growth=0.125),
    "default": MeshSpec(surface=0.05, layer=0.25, growth=0.18),
    "coarse": MeshSpec(surface=0.075, layer=0.375, growth=0.27),
}


@dataclasses.dataclass(frozen=True)
class PairMesh:
    """A quadratic skfem mesh of the fluid with its boundary facets.

    ``z1, z2`` are the centres of the spheres (radii ``1`` and ``xi``); ``axis, sphere1,
    sphere2, outer`` are arrays of facet indices.
    """

    mesh: object
    xi: float
    delta: float
    z1: float
    z2: float
    far: float
    axis: np.ndarray
    sphere1: np.ndarray
    sphere2: np.ndarray
    outer: np.ndarray


def surface_sizes(spec: MeshSpec, xi: float, R: float) -> tuple[float, float]:
    """Element sizes on sphere 1 and sphere 2: the geometric size (scaled with the radius)
    capped by the Stokes-layer size ``layer * sqrt(2/R)``."""
    layer = spec.layer * np.sqrt(2.0 / R) if R > 0 else np.inf
    return (min(spec.surface, layer), min(spec.surface * max(xi, 0.3), layer))


def _triangulate(xi, delta, spec, R):
    """gmsh: the linear triangulation (points, triangles) of the meridian domain
    (``xi = 0``: sphere 1 alone, centred at the origin)."""
    import gmsh

    single = xi == 0
    z1, z2 = (0.0, 0.0) if single else (-0.5 * delta, 0.5 * delta)
    h1, h2 = surface_sizes(spec, xi, R)
    far = spec.far
    # interruptible=False: gmsh must not install its own SIGINT handler in our process
    with _signal_dispositions_kept():
        gmsh.initialize(argv=["twosphere"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("pair")
        geo = gmsh.model.geo
        # gmsh's x is r, its y is z
        p = {}
        points = {"far_s": (0, -far), "s1_s": (0, z1 - 1), "s1_c": (0, z1),
                  "s1_e": (1, z1), "s1_n": (0, z1 + 1), "far_n": (0, far), "far_e": (far, 0)}
        if single:
            points["o"] = points["s1_c"]
        else:
            points.update({"s2_s": (0, z2 - xi), "s2_c": (0, z2), "s2_e": (xi, z2),
                           "s2_n": (0, z2 + xi), "o": (0, 0)})
        for name, (x, y) in points.items():
            if name == "o" and single:
                p[name] = p["s1_c"]
            else:
                p[name] = geo.addPoint(x, y, 0)
        curves = [geo.addLine(p["far_s"], p["s1_s"]),
                  geo.addCircleArc(p["s1_s"], p["s1_c"], p["s1_e"]),
                  geo.addCircleArc(p["s1_e"], p["s1_c"], p["s1_n"])]
        if single:
            curves.append(geo.addLine(p["s1_n"], p["far_n"]))
        else:
            curves += [geo.addLine(p["s1_n"], p["s2_s"]),
                       geo.addCircleArc(p["s2_s"], p["s2_c"], p["s2_e"]),
                       geo.addCircleArc(p["s2_e"], p["s2_c"], p["s2_n"]),
                       geo.addLine(p["s2_n"], p["far_n"])]
        curves += [geo.addCircleArc(p["far_n"], p["o"], p["far_e"]),
                   geo.addCircleArc(p["far_e"], p["o"], p["far_s"])]
        loop = geo.addCurveLoop(curves)
        geo.addPlaneSurface([loop])
        geo.synchronize()
        field = gmsh.model.mesh.field
        sizes = []
        for zc, radius, h in ((z1, 1.0, h1),) + (() if single else ((z2, xi, h2),)):
            f = field.add("MathEval")
            field.setString(f, "F", f"{h} + {spec.growth} * abs(sqrt(x*x + (y - ({zc}))^2)"
                                    f" - {radius})")
            sizes.append(f)
        fmin = field.add("Min")
        field.setNumbers(fmin, "FieldsList", sizes)
        field.setAsBackgroundMesh(fmin)
        for option in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints",
                       "MeshSizeFromCurvature"):
            gmsh.option.setNumber(f"Mesh.{option}", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)   # Frontal-Delaunay: well-shaped triangles
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        types, _, nodes = gmsh.model.mesh.getElements(dim=2)
        triangles = np.asarray(nodes[list(types).index(2)], dtype=np.int64).reshape(-1, 3)
    finally:
        gmsh.finalize()
    index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    index[np.asarray(tags, dtype=np.int64)] = np.arange(tags.size)
    points = np.asarray(coords).reshape(-1, 3)[:, :2].T
    return points, index[triangles].T


#: The signals a process may set: gmsh's initialization sets most of them back to their
#: default (seen with gmsh 4.15: SIGPIPE, SIGHUP, SIGTERM, SIGQUIT, SIGSEGV, ...), so that a
#: later write to a closed pipe would kill this process instead of raising BrokenPipeError,
#: and a run under nohup would die when its terminal closes.
_KEPT_SIGNALS = tuple(sorted(set(signal.valid_signals()) - {
    getattr(signal, name) for name in ("SIGKILL", "SIGSTOP") if hasattr(signal, name)}))


@contextlib.contextmanager
def _signal_dispositions_kept():
    """Put back, after the block, the dispositions Python has recorded for every signal
    (only the main thread may set them; elsewhere nothing is done)."""
    kept = {signum: signal.getsignal(signum) for signum in _KEPT_SIGNALS}
    try:
        yield
    finally:
        if threading.current_thread() is threading.main_thread():
            for signum, handler in kept.items():
                if handler is not None:  # None: not set from Python, nothing to restore
                    signal.signal(signum, handler)


def sphere_mesh(R: float, spec: MeshSpec) -> PairMesh:
    """The mesh around sphere 1 alone, centred at the origin (``sphere2`` is empty)."""
    return _mesh(0.0, 0.0, R, spec)


def pair_mesh(xi: float, delta: float, R: float, spec: MeshSpec) -> PairMesh:
    """The quadratic mesh of the fluid around spheres of radii 1 and ``xi`` at centre
    distance ``delta``, graded for the Stokes layer at ``R`` (``R = 0``: steady Stokes)."""
    xi, delta = float(xi), float(delta)
    if not (xi > 0 and delta > 1.0 + xi):
        raise ValueError(f"the spheres overlap: delta = {delta} <= 1 + xi = {1 + xi}")
    return _mesh(xi, delta, R, spec)


def _mesh(xi, delta, R, spec):
    from skfem import MeshTri1, MeshTri2

    xi, delta, R = float(xi), float(delta), float(R)
    points, triangles = _triangulate(xi, delta, spec, R)
    # drop nodes gmsh keeps that no triangle uses (geometry points such as the centres)
    used = np.unique(triangles)
    renumber = np.full(points.shape[1], -1, dtype=np.int64)
    renumber[used] = np.arange(used.size)
    linear = MeshTri1(np.ascontiguousarray(points[:, used]),
                      np.ascontiguousarray(renumber[triangles]))
    mesh = MeshTri2.from_mesh(linear)
    z1, z2 = (-0.5 * delta, 0.5 * delta) if xi else (0.0, np.nan)
    mid = mesh.p[:, mesh.facets].mean(axis=1)   # facet midpoints of the linear mesh
    boundary = mesh.boundary_facets()
    r, z = mid[:, boundary]
    on_axis = r < 1e-9 * spec.far
    dist1 = np.hypot(r, z - z1) - 1.0
    dist2 = np.hypot(r, z - z2) - xi
    on_1 = ~on_axis & (np.abs(dist1) < 0.1)
    on_2 = ~on_axis & (np.abs(dist2) < 0.1 * xi) if xi else np.zeros_like(on_axis)
    on_outer = ~on_axis & ~on_1 & ~on_2 & (np.hypot(r, z) > 0.5 * spec.far)
    if not np.all(on_axis | on_1 | on_2 | on_outer):
        raise RuntimeError("a boundary facet of the mesh lies on no known boundary")
    # put the quadratic nodes of the sphere facets on the circles
    doflocs = mesh.doflocs.copy()
    for facets, zc, radius in ((boundary[on_1], z1, 1.0), (boundary[on_2], z2, xi),
                               (boundary[on_outer], 0.0, spec.far)):
        dofs = mesh.dofs.get_facet_dofs(facets).flatten()
        offset = doflocs[:, dofs] - np.array([[0.0], [zc]])
        doflocs[:, dofs] = (np.array([[0.0], [zc]])
                            + radius * offset / np.linalg.norm(offset, axis=0))
    mesh = dataclasses.replace(mesh, doflocs=doflocs)
    return PairMesh(mesh=mesh, xi=xi, delta=delta, z1=z1, z2=z2, far=spec.far,
                    axis=boundary[on_axis], sphere1=boundary[on_1], sphere2=boundary[on_2],
                    outer=boundary[on_outer])
