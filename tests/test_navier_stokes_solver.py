"""Issue 22: the small-amplitude Navier-Stokes finite-element solver, against independent
results: Stokes' (1851) force on an oscillating sphere, the Stimson-Jeffery (1926) drag of
two spheres, the package's single-sphere streaming solution, the shipped Derr et al. series.

The CI set uses the default mesh at few points (about a minute on an idle core);
``benchmarks/navier_stokes_solver.py`` runs the whole Derr series and the fine mesh.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from twosphere_cli.solvers.navier_stokes import MESH_LEVELS, RTOL, solve_small_amplitude
from twosphere_cli.solvers.navier_stokes.mesh import pair_mesh, sphere_mesh
from twosphere_cli.solvers.navier_stokes.small_amplitude import (PairResponse, first_order_response,
                                                         mean_flow, mean_velocity)
from twosphere_cli.solvers.navier_stokes.stokes import discretize
from twosphere_cli.physics.streaming import single_sphere_streaming
from twosphere_cli.solvers import Status
from twosphere_cli.data import mesh_reference_document
from twosphere_cli.solvers.navier_stokes import error_estimate
from twosphere_cli.studies.navier_stokes import (data_mesh_refinement, data_reversal,
                                                 navier_stokes_series, navier_stokes_v2_table)

DEFAULT = MESH_LEVELS["default"]


def stokes_1851_force(R):
    """Force on a sphere oscillating with velocity ``Re(e^{-it})`` (Landau & Lifshitz
    Sec. 24: ``F = -6 pi eta a U (1 + a/delta) - 3 pi a^2 sqrt(2 eta rho/omega)
    (1 + 2a/(9 delta)) dU/dt``, ``delta = sqrt(2 nu/omega)``), units ``eta a^2 omega``."""
    inverse_delta = np.sqrt(R / 2.0)
    return (-6.0 * np.pi * (1.0 + inverse_delta)
            + 3.0j * np.pi * np.sqrt(2.0 * R) * (1.0 + 2.0 / 9.0 * inverse_delta))


def stimson_jeffery(delta, terms=400):
    """Drag of each of two equal spheres translating along their line of centres, over
    the Stokes drag ``6 pi eta a U`` (Stimson & Jeffery, Proc. R. Soc. A 111, 110 (1926),
    bispherical coordinates; ``cosh alpha = d/(2a)``)."""
    alpha = np.arccosh(delta / 2.0)
    n = np.arange(1, terms + 1, dtype=float)
    y = (n + 0.5) * alpha
    # 1 - [4 sinh^2 y - (2n+1)^2 sinh^2 alpha] / [2 sinh 2y + (2n+1) sinh 2 alpha], with
    # the large exponentials of numerator and denominator cancelled by hand
    with np.errstate(over="ignore"):
        denominator = 2.0 * np.sinh(2 * y) + (2 * n + 1) * np.sinh(2 * alpha)
    difference = (2.0 * (1.0 - np.exp(-2 * y)) + (2 * n + 1) * np.sinh(2 * alpha)
                  + (2 * n + 1) ** 2 * np.sinh(alpha) ** 2)
    term = n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * difference / denominator
    return 4.0 / 3.0 * np.sinh(alpha) * np.sum(term)


# --------------------------------------------------------------------- first-order flows
@pytest.mark.parametrize("R", [0.0, 1.0, 100.0])
def test_oscillating_sphere_force_is_stokes_1851(R):
    disc = discretize(sphere_mesh(R, DEFAULT))
    force = disc.solve(R, [[1.0, 0.0]]).force[0, 0]
    exact = stokes_1851_force(R)
    assert abs(force / exact - 1.0) < 1e-4


@pytest.mark.parametrize("delta", [2.5, 4.0])
def test_rigid_pair_drag_is_stimson_jeffery(delta):
    disc = discretize(pair_mesh(1.0, delta, 0.0, DEFAULT))
    force = disc.solve(0.0, [[1.0, 1.0]]).force[:, 0]
    exact = -6.0 * np.pi * stimson_jeffery(delta)
    assert np.all(np.abs(force / exact - 1.0) < 1e-4)


def test_stimson_jeffery_series_limits():
    """The reference itself: far apart each sphere feels the Oseen reflection
    ``1 - 3/(2 delta)``; the series converges."""
    assert abs(stimson_jeffery(200.0) - (1 - 1.5 / 200 + 2.25 / 200**2)) < 1e-5
    assert abs(stimson_jeffery(2.5, terms=200) - stimson_jeffery(2.5, terms=400)) < 1e-12


def test_free_pair_is_force_free_and_keeps_the_stroke():
    """First order: ``U_2 - U_1 = 1`` and Newton's law of the pair,
    ``-i R (m_1 U_1 + m_2 U_2) = F_1 + F_2``."""
    xi, R, sigma_a, sigma_b = 0.5, 10.0, 2.0, 0.5
    disc = discretize(pair_mesh(xi, 3.0, R, MESH_LEVELS["coarse"]))
    first = first_order_response(disc, R, sigma_a, sigma_b)
    forces = first.A @ first.U
    masses = 4 * np.pi / 3 * np.array([sigma_a, sigma_b * xi**3])
    assert first.U[1] - first.U[0] == pytest.approx(1.0)
    assert abs(-1j * R * masses @ first.U - forces.sum()) < 1e-10 * abs(forces).max()
    # the force matrix is symmetric (Lorentz reciprocity of the unsteady Stokes flow)
    assert abs(first.A[0, 1] / first.A[1, 0] - 1) < 1e-3


# --------------------------------------------------------------------- second order
def _single_sphere_axis_streaming(R, spec):
    disc = discretize(sphere_mesh(R, spec))
    flow = disc.solve(R, [[1.0, 0.0]])
    first = PairResponse(R=R, U=np.array([1.0, 0.0]), X=np.array([1j, 0.0]), A=flow.force,
                         u=flow.u[:, 0], p=flow.p[:, 0], residual=flow.residual[:, 0])
    mean = mean_flow(disc, first)
    axis = disc.ubasis.get_dofs(disc.pair.axis).all("u^2")
    z = disc.ubasis.doflocs[1, axis]
    keep = (z > 1.2) & (z < 40.0)
    order = np.argsort(z[keep])
    return z[keep][order], mean.u[axis[keep][order], 0]


@pytest.mark.parametrize("R", [5.0, 25.0])
def test_single_sphere_streaming_is_the_package_table(R):
    """The mean flow of one sphere from the solver's Reynolds force and wall slip against
    the package's own streaming solution (physics/streaming.py, an independent radial
    solver), on both sides of the far-field reversal at beta = 16.317 (Li et al. 2023)."""
    z, u = _single_sphere_axis_streaming(R, MESH_LEVELS["coarse"])
    table = single_sphere_streaming(R, z)[0]
    # measured: 8e-4 (R = 5) and 1.1e-3 (R = 25) on this mesh, 3e-4 and 4e-4 on the default
    assert np.abs(u - table).max() < 3e-3 * np.abs(table).max()
    far = z > 20
    # below beta = 16.317 the far flow comes in along the axis, above it goes out
    assert np.all(np.sign(u[far]) == (-1 if R < 16.317 else 1))


def test_wall_terms_by_traction_and_by_gradient_agree():
    """(A) evaluated with consistent tractions and with wall gradients: the same ``V``
    (measured 1.3 % apart on this mesh, 0.5 % on the default, 0.16 % on a finer one)."""
    disc = discretize(pair_mesh(0.5, 3.0, 1.0, MESH_LEVELS["coarse"]))
    hat = disc.solve(0.0, [[1.0, 1.0]])
    first = first_order_response(disc, 1.0, 1.0, 1.0)
    by_traction = mean_velocity(disc, first, hat, form="traction")
    by_gradient = mean_velocity(disc, first, hat, form="gradient")
    assert abs(by_gradient / by_traction - 1) < 0.02


def test_symmetric_swimmer_does_not_swim():
    """Equal spheres of equal density: ``v2 = 0`` by symmetry (the mesh is not symmetric,
    so this is a test of the discretization too)."""
    solution = solve_small_amplitude(1.0, 3.0, 1.0, 1.0, [10.0], mesh="coarse")
    reference = 0.004   # the size of v2 of the xi = 0.5 swimmer at this R
    assert abs(solution.v2[0]) < 1e-3 * reference


# --------------------------------------------------------------------- the Derr series
DERR_R = [20.0, 70.0, 100.0]


@pytest.fixture(scope="module")
def derr_delta_3():
    series = navier_stokes_series()[0]
    assert series.delta == 3.0
    keep = np.isin(series.R, DERR_R)
    return series, solve_small_amplitude(series.xi, series.delta, series.sigma_a,
                                         series.sigma_b, series.R[keep]), keep


def test_derr_series_points(derr_delta_3):
    """delta = 3 at R = 20, 70, 100 (the whole series: the benchmark).  Measured on the
    default mesh: -0.5 %, -2.0 %, +2.2 % against the shipped values, while the converged
    reference level (half the mesh size) moves them further from the data (-0.5 %, -2.2 %,
    +2.4 %): the differences are the data's own mesh error, which the same code on finer
    meshes removes (next test; docs/navier-stokes.md, Sec. 7).  Asserted: 1 % up to
    R = 20, and 1 % of the series' largest |v2| beyond, where |v2| is small (measured 0.5 % and 0.3 % of it).  Next to
    the reversal (R = 100, |v2| a seventh of the peak) the grid-convergence estimate,
    5e-5, is above 5 % of |v2|: that point may carry NOT_CONVERGED (its error against the
    reference is 1.9e-6)."""
    series, solution, keep = derr_delta_3
    reference = series.v2[keep]
    low = solution.R <= 20
    assert np.all(np.abs(solution.v2[low] / reference[low] - 1) < 0.01)
    scale = np.abs(series.v2[series.R <= 100]).max()
    assert np.all(np.abs(solution.v2 - reference) < 0.01 * scale)
    assert np.all(solution.status[solution.R < 100] == 0)
    assert np.all((solution.status == 0) | (solution.status == Status.NOT_CONVERGED))


def test_derr_series_reversal(derr_delta_3):
    """The reversal R (v2 = 0, interpolated as for the data) within 3 % (measured 0.4 %)."""
    series, solution, keep = derr_delta_3
    ours = data_reversal(type(series)(**{**series.__dict__, "R": solution.R,
                                         "v2": solution.v2, "mesh": series.mesh[keep]}))
    assert abs(ours / data_reversal(series) - 1) < 0.03


def _ours_on_refined_points(derr_delta_3):
    """Per refined point of the data: our default-mesh ``v2``, its estimate, and our
    converged reference level where the solver's cache has it (else ``None``).  The default
    is solved here where the fixture has the point (delta = 3, R = 20, 70, 100), else taken
    from the cache (tests/test_navier_stokes_reference.py re-solves part of it)."""
    _, solution, _ = derr_delta_3
    cached = {(p["delta"], p["R"]): p for p in mesh_reference_document()["point"]
              if p["xi"] == 0.5 and p["sigma_a"] == p["sigma_b"] == 1.0}
    ours = []
    for point in data_mesh_refinement():
        level = cached.get((point.delta, point.R))
        reference = None if level is None else level["reference"]
        if point.delta == 3.0 and point.R in solution.R:
            i = np.flatnonzero(solution.R == point.R)[0]
            ours.append((point, solution.v2[i], solution.error_estimate[i], reference))
        elif level is not None:
            ours.append((point, level["default"],
                         error_estimate(level["default"], level["coarse"]), reference))
    return ours


def test_derr_refined_points_converge_to_the_solver(derr_delta_3):
    """Derr's code re-run on finer meshes (``navier-stokes-derr-refined.toml``; docs
    Sec. 7): at every refined point that we have, each finer mesh brings the data closer to
    our converged reference level (to the default where the cache has no reference), and the
    finest is within 1 % of our default mesh (measured 0.00-0.24 %, where the shipped values
    are 0.06-5.9 % off) and within our error estimate of it.  So the shipped series'
    differences at R = 30-100 are its own mesh error, not ours."""
    ours = _ours_on_refined_points(derr_delta_3)
    assert len(ours) >= 7
    for point, default, estimate, reference in ours:
        target = default if reference is None else reference
        assert np.all(np.diff(np.abs(point.v2 - target)) < 0), (point, target)
        assert abs(point.finest / default - 1) < 0.01, (point, default)
        assert abs(point.finest - default) <= estimate, (point, default, estimate)


@pytest.mark.slow
def test_error_estimate_bounds_the_fine_mesh_difference(derr_delta_3):
    """The two-level estimate of the default mesh bounds its distance to the fine mesh (at
    R = 20 here; the benchmark checks every point).  Not so one level down: the coarse
    level's own estimate (against a level coarser still, outside the range of second-order
    convergence) is below its distance to the default at R = 100 (9e-6 against 2e-5)."""
    _, solution, _ = derr_delta_3
    fine = solve_small_amplitude(0.5, 3.0, 1.0, 1.0, [20.0], mesh="fine")
    i = np.flatnonzero(solution.R == 20.0)[0]
    assert abs(solution.v2[i] - fine.v2[0]) <= solution.error_estimate[i]
    assert fine.error_estimate[0] < solution.error_estimate[i]


# --------------------------------------------------------------------- API
def test_solution_status_and_table():
    table = navier_stokes_v2_table(0.5, 3.0, [0.0, 1e-4], mesh="coarse")
    assert list(table.columns) == ["xi", "delta", "sigma_a", "sigma_b", "R", "v2",
                                   "v2_coarse", "v2_error", "status", "note", "source",
                                   "seconds"]
    # R = 0: no inertia, no swimming (Purcell) - and R = 0 is outside the checked range
    assert abs(table["v2"].iloc[0]) < 1e-12
    assert table["status"].iloc[1] & Status.OUTSIDE_MODEL_RANGE
    assert "outside the range" in table["note"].iloc[1]


def test_not_converged_is_flagged():
    """A mesh far too coarse for R = 100 is caught by its own two-level estimate."""
    solution = solve_small_amplitude(0.5, 3.0, 1.0, 1.0, [100.0],
                                     mesh=MESH_LEVELS["coarse"].coarser(3.0))
    assert solution.error_estimate[0] > RTOL * abs(solution.v2[0])
    assert solution.status[0] & Status.NOT_CONVERGED
    assert "not converged" in solution.notes[0]


@pytest.mark.parametrize("kwargs, match", [
    ({"delta": 1.4}, "overlap"), ({"R": [-1.0]}, "R must"), ({"sigma_a": 0.0}, "positive"),
    ({"mesh": "finest"}, "mesh must")])
def test_bad_input_is_refused(kwargs, match):
    args = {"xi": 0.5, "delta": 3.0, "sigma_a": 1.0, "sigma_b": 1.0, "R": [1.0], **kwargs}
    with pytest.raises(ValueError, match=match):
        solve_small_amplitude(**args)


# --------------------------------------------------------------------- the process it runs in
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_meshing_leaves_the_signal_dispositions_as_they_were():
    """gmsh's initialization sets most signals back to their defaults under Python: a run
    that made a mesh then died of a write to a closed pipe (a stopped pool worker's,
    ``| head``; CI: pytest killed, exit 141) instead of seeing BrokenPipeError, and one
    under nohup would have died of SIGHUP.  The child starts as nohup and ``cmd &`` do."""
    script = textwrap.dedent("""
        import os
        from twosphere_cli.solvers.navier_stokes import MESH_LEVELS
        from twosphere_cli.solvers.navier_stokes.mesh import sphere_mesh

        def ignored():
            with open("/proc/self/status") as status:
                return next(line.split()[1] for line in status if line.startswith("SigIgn"))

        before = ignored()
        sphere_mesh(1.0, MESH_LEVELS["coarse"])
        print("unchanged" if ignored() == before else f"SigIgn {before} -> {ignored()}")
        read, write = os.pipe()
        os.close(read)
        try:
            os.write(write, b"x")
        except BrokenPipeError:
            print("BrokenPipeError")
    """)

    def as_nohup_in_the_background():
        for signum in (signal.SIGHUP, signal.SIGINT, signal.SIGQUIT):
            signal.signal(signum, signal.SIG_IGN)

    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120, preexec_fn=as_nohup_in_the_background)
    assert (done.returncode, done.stdout.split()) == (0, ["unchanged", "BrokenPipeError"]), done
