"""The O(eps^2) steady streaming of one oscillating sphere: the solver, the shipped table and
its interpolation (twosphere_cli/physics/streaming.py)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.conftest import REPO
from twosphere_cli.physics import streaming
from twosphere_cli.physics.streaming import (axial_field, shipped_table, single_sphere_streaming,
                                             solve_single_sphere)


def test_far_field_changes_sign_at_the_published_beta():
    """The far streaming 2 F_inf/r^2 changes sign at beta = 16.317 (Li, Collis, Brumley,
    Schneiders & Sader, J. Fluid Mech. 2023; Felderhof, arXiv 2307.05483)."""
    root = brentq(streaming.far_field, 10.0, 25.0, xtol=1e-6)
    assert root == pytest.approx(16.317, abs=5e-4)
    assert streaming.far_field(1.0) < 0 < streaming.far_field(100.0)


def test_thin_layer_limit_is_rileys():
    """At large beta F_inf tends to Riley's thin-layer value 45/32 like beta^(-1/2): the
    Richardson extrapolation from beta = 1e4 and 1e5 lands on it."""
    low, high = streaming.far_field(1e4), streaming.far_field(1e5)
    extrapolated = high + (high - low) / (np.sqrt(10.0) - 1)
    assert extrapolated == pytest.approx(45 / 32, rel=1e-2)
    assert low < high < 45 / 32


def test_solution_is_well_conditioned_at_large_beta():
    """F_p'(1) = 3 F_p(1) instead of a difference at the wall: a change of beta by an ulp
    changes F_inf by far less than the grid error (it was 1 % at 1e5 with the difference)."""
    beta = 1e5
    assert streaming.far_field(beta * (1 + 4e-16)) == pytest.approx(streaming.far_field(beta),
                                                                    rel=1e-8)
    fine = solve_single_sphere(beta, samples=640_000).F_inf
    assert streaming.far_field(beta) == pytest.approx(fine, rel=1e-4)


def test_first_order_field_moves_with_the_sphere_and_tends_to_stokes():
    phi, slope = axial_field(np.array([0.01, 1.0, 30.0, 1e4]), 1.0)
    np.testing.assert_allclose(phi, 1.0, atol=1e-12)  # no slip on the sphere
    r = np.array([1.5, 3.0, 10.0])
    stokes, stokes_slope = axial_field(1e-12, r)  # below STOKES_LIMIT_BETA
    np.testing.assert_allclose(stokes, 1.5 / r - 0.5 / r**3, rtol=1e-15)
    near, near_slope = axial_field(1e-7, r)
    np.testing.assert_allclose(near, stokes, rtol=2e-3)
    # the slope is d phi/dr (central differences)
    h = 1e-6
    for beta in (0.3, 20.0):
        plus, minus = axial_field(beta, r + h)[0], axial_field(beta, r - h)[0]
        np.testing.assert_allclose(axial_field(beta, r)[1], (plus - minus) / (2 * h),
                                   rtol=1e-7)


def _rounding_envelope(beta, r):
    """The solver's rounding error at ``beta``, measured: re-solved at ``beta`` moved by one
    and two ulps (a true change of 1e-16 relative) its profile moves only by rounding,
    which is what another CPU's elementary functions and summation order also change."""
    profile = solve_single_sphere(beta)
    U, L = profile.axial_velocity(r), profile.axial_laplacian(r)
    noise_U, noise_L = np.zeros_like(U), np.zeros_like(L)
    for ulps in (1, -1, 2, -2):
        moved = solve_single_sphere(beta * (1 + ulps * np.finfo(float).eps))
        noise_U = np.maximum(noise_U, np.abs(moved.axial_velocity(r) - U))
        noise_L = np.maximum(noise_L, np.abs(moved.axial_laplacian(r) - L))
    return profile, U, L, noise_U, noise_L


@pytest.mark.parametrize("row", [0, 20, 88, 120, 178])
def test_shipped_table_is_the_solver_at_its_grid(row):
    """The shipped table is reproducible from the committed solver (tools/streaming_table.py
    regenerates all of it the same way), to the solver's rounding error: ten times its
    measured envelope (:func:`_rounding_envelope`, the largest over five neighbouring radii)
    plus ``n eps`` of the row's largest value (the rounding of the ``n``-term cumulative
    integrals).  At large ``beta`` the Faxen Laplacian near the wall is a second difference
    of a profile that cancels ``beta^(3/2)``: its rounding there reaches 1e-2 relative
    (``beta = 10^4.1``, ``r = 1.05``; measured on an AMD EPYC against the table built on
    another CPU: 2.5e-3 there, at most 0.33 of this tolerance over 29 rows)."""
    from scipy.ndimage import maximum_filter1d

    table = shipped_table()
    beta = 10 ** table.log_beta[row]
    r = 10**table.log_r
    profile, U, L, noise_U, noise_L = _rounding_envelope(beta, r)
    floor = profile.r.size * np.finfo(float).eps
    for shipped, solved, noise in ((table.velocity[row], U, noise_U),
                                   (table.laplacian[row], L, noise_L)):
        tolerance = 10 * maximum_filter1d(noise, 5) + floor * np.max(np.abs(solved))
        assert np.all(np.abs(shipped - solved) <= tolerance)
    assert table.far_field[row] == pytest.approx(profile.F_inf, rel=floor)


def test_rounding_envelope_is_a_tolerance_not_a_pass():
    """The tolerance above is far below the solver's discretization error: a table built on
    a grid 1 % coarser fails it."""
    beta = 10 ** shipped_table().log_beta[120]
    r = 10**shipped_table().log_r
    profile, U, L, noise_U, _ = _rounding_envelope(beta, r)
    coarser = solve_single_sphere(beta, samples=int(profile.r.size * 0.99))
    tolerance = 10 * noise_U + profile.r.size * np.finfo(float).eps * np.max(np.abs(U))
    assert np.any(np.abs(coarser.axial_velocity(r) - U) > tolerance)


def test_interpolation_between_grid_points_and_beyond():
    """Bicubic in (log beta, log r): between the nodes U to 1e-5 and the Faxen Laplacian to
    2e-4 of the solver (measured 1e-6 and 3e-5 at these points; the bilinear interpolation
    it replaced was off by up to 3.5e-3 and 2e-2)."""
    beta, r = 3.3, np.array([2.1, 2.9, 7.3, 35.0])
    U, L = single_sphere_streaming(beta, r)
    profile = solve_single_sphere(beta)
    np.testing.assert_allclose(U, profile.axial_velocity(r), rtol=1e-5)
    np.testing.assert_allclose(L, profile.axial_laplacian(r), rtol=2e-4)
    # beyond the last radius: the stresslet far field, continuous at the edge
    edge = 10 ** shipped_table().log_r[-1]
    inside, outside = single_sphere_streaming(beta, [edge * (1 - 1e-9), edge * (1 + 1e-9)])[0]
    assert outside == pytest.approx(inside, rel=1e-3)


def test_interpolation_has_no_kink_at_the_nodes():
    """The slope of U in log beta is continuous at a node and is the solver's (the bilinear
    interpolation had a kink at every node, and the peak search over R settled on one)."""
    node, r = shipped_table().log_beta[136], np.array([2.0, 3.0, 6.0])  # beta = 10^0.5

    def U(exponent):
        return single_sphere_streaming(10**exponent, r)[0]

    h = 1e-5
    left, right = (U(node) - U(node - h)) / h, (U(node + h) - U(node)) / h
    np.testing.assert_allclose(left, right, rtol=1e-3)
    H = 0.01  # the solver's slope by a central difference (error ~ H^2)
    solver = (solve_single_sphere(10 ** (node + H)).axial_velocity(r)
              - solve_single_sphere(10 ** (node - H)).axial_velocity(r)) / (2 * H)
    np.testing.assert_allclose(right, solver, rtol=2e-3)


@pytest.mark.parametrize("beta", [2.2e-5, 3.7e-7])
def test_table_follows_the_solver_at_small_beta(beta):
    """Below 1e-4, where the table used to end and a rule linear in beta took over (the
    solver's U goes like sqrt(beta) there, so that rule was 68 % low a decade below)."""
    r = np.array([1.5, 2.0, 3.0, 6.0, 20.0])
    U, L = single_sphere_streaming(beta, r)
    profile = solve_single_sphere(beta)
    np.testing.assert_allclose(U, profile.axial_velocity(r), rtol=5e-5)
    np.testing.assert_allclose(L, profile.axial_laplacian(r), rtol=5e-5)


def test_streaming_vanishes_like_sqrt_beta_below_the_table():
    """The rule below the table's lowest beta, tried on a table that stops at 1e-6: carried
    to 1e-7 it meets the solver there to 2e-3 for r <= 6 (measured 2e-4 - 1.6e-3) and 7e-3
    at r = 20; no fluid inertia, no streaming."""
    r = np.array([1.5, 2.0, 3.0, 6.0, 20.0])
    partial = streaming.tabulate(log_beta=np.linspace(-6.0, -5.0, 5))
    U, L = single_sphere_streaming(1e-7, r, table=partial)
    profile = solve_single_sphere(1e-7)
    tolerance = np.array([2e-3, 2e-3, 2e-3, 2e-3, 8e-3])
    assert np.all(np.abs(U / profile.axial_velocity(r) - 1) < tolerance)
    assert np.all(np.abs(L / profile.axial_laplacian(r) - 1) < tolerance)
    zero = single_sphere_streaming(0.0, r)
    assert np.all(zero[0] == 0) and np.all(zero[1] == 0)


def test_generated_source_is_the_derivation():
    """_streaming_source.py is what tools/derive_streaming.py derives (needs sympy, the
    'derive' extra)."""
    pytest.importorskip("sympy")
    completed = subprocess.run([sys.executable, str(REPO / "tools" / "derive_streaming.py"),
                                "--check"], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stdout + completed.stderr
