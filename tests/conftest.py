"""Shared fixtures and strategies."""

from __future__ import annotations

import contextlib
import pathlib
import signal
import time

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import strategies as st

from twosphere_cli.cli import main
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics.models import MODELS

#: The paper's three models (the registry also holds the extension, which is not one).
PAPER_MODELS = [name for name, model in MODELS.items() if model.paper_model]

REPO = pathlib.Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


def invoke(*args):
    """``twosphere ARGS`` through click's CliRunner (arguments turned into strings)."""
    return CliRunner().invoke(main, [str(a) for a in args])


def refused(result, *needles) -> str:
    """A CliRunner result refused as bad input: exit 2, no traceback, one error line that
    holds every needle (returned)."""
    assert result.exit_code == 2, (result.output, result.exception)
    assert "Traceback" not in result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(errors) == 1, result.output
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])
    return errors[0]


#: One solver point, ``navier-stokes --solve --R 1`` (the default swimmer), in JSON on
#: stdout: the run :func:`solved_at_R_1` shares.
SOLVE_AT_R_1 = ("navier-stokes", "--solve", "--R", 1, "--format", "json")


@pytest.fixture(scope="session")
def solved_at_R_1(tmp_path_factory):
    """``(result, out)`` of one run of :data:`SOLVE_AT_R_1` into its own directory, for every
    test that reads its output (a Navier-Stokes solve: seconds; read, never written to)."""
    out = tmp_path_factory.mktemp("solved-at-R-1")
    result = invoke(*SOLVE_AT_R_1, "--out", out)
    assert result.exit_code == 0, result.output
    return result, out


def swimmer_spread(seed: int = 1, n: int = 40, near_contact: bool = True) -> Swimmer:
    """A spread of dimensional swimmers, a != 1, including touching and tiny strokes."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.3, 3.0, n)
    b = a * rng.uniform(0.1, 4.0, n)
    gap = a * rng.uniform(0.05, 4.0, n)
    d = a + b + gap
    fraction = rng.uniform(0.0, 1.0, n)
    if near_contact:
        fraction[:5] = 1.0  # touching at closest approach
        fraction[5:8] = 1e-3  # tiny stroke
    return Swimmer.from_units(
        a=a, b=b, d=d, f=fraction * gap, eta=rng.uniform(0.1, 3.0, n),
        rho=rng.uniform(0.2, 3.0, n), rho_a=rng.uniform(0.0, 4.0, n),
        rho_b=rng.uniform(0.0, 4.0, n), omega=rng.uniform(0.2, 5.0, n),
    )


@pytest.fixture
def spread() -> Swimmer:
    return swimmer_spread()


@st.composite
def groups(draw, min_gap=0.3, max_xi=4.0):
    """Dimensionless groups of a valid swimmer (hypothesis strategy)."""
    xi = draw(st.floats(0.2, max_xi))
    gap = draw(st.floats(min_gap, 4.0))
    fraction = draw(st.floats(0.0, 0.95))
    return dict(
        xi=xi, delta=1 + xi + gap, eps=fraction * gap,
        R=10 ** draw(st.floats(-1.5, 1.5)),
        sigma_a=draw(st.floats(0.0, 3.0)), sigma_b=draw(st.floats(0.0, 3.0)),
    )


def spectral_derivative(values):
    """d/dtau of periodic samples on the phase grid (trailing axis)."""
    c = np.fft.rfft(values, axis=-1)
    k = np.arange(c.shape[-1])
    return np.fft.irfft(1j * k * c, n=values.shape[-1], axis=-1)


def coefficients_from_matrices(model, tau, swimmer):
    """``Z, M, I`` of Eq. 2.5 from the model's matrices alone, a route that shares nothing
    with the models' closed forms: ``Z = u.zeta.u``, ``M = u.m.u`` (Eq. 2.6) and
    ``I = -d/dt(u.m.d') - u.zeta.d' + F_s`` (Eqs. 2.7, 2.8) with the time derivative taken
    spectrally on the phase grid ``tau`` (``swimmer`` expanded against it)."""
    x = swimmer.d + swimmer.f * np.sin(tau)
    rate = swimmer.f * swimmer.omega * np.cos(tau)
    d_dot = np.stack([-rate / 2, rate / 2], axis=-1)
    zeta, m = model.friction_matrix(x, swimmer), model.mass_matrix(x, swimmer)
    m_d = np.einsum("...ij,...j->...i", m, d_dot).sum(-1)
    zeta_d = np.einsum("...ij,...j->...i", zeta, d_dot).sum(-1)
    drive = (-swimmer.omega * spectral_derivative(m_d) - zeta_d
             + model.streaming_force(tau, swimmer))
    return np.broadcast_arrays(zeta.sum(axis=(-2, -1)), m.sum(axis=(-2, -1)), drive)


#: The signals a run handles.  A test never assumes the dispositions it inherits: run from a
#: background non-interactive shell (``cmd &``, ``nohup``, many CI runners) SIGINT arrives
#: ignored, and a child process inherits that.
RUN_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def default_signals_in_child() -> None:
    """``preexec_fn`` of a child that is to see a terminal's dispositions: SIGINT, SIGTERM
    and SIGHUP at their defaults (Python then installs its own SIGINT handler)."""
    for signum in RUN_SIGNALS:
        signal.signal(signum, signal.SIG_DFL)


@contextlib.contextmanager
def default_signals():
    """In this process: the dispositions of an interactive run, restored afterwards."""
    previous = {signum: signal.getsignal(signum) for signum in RUN_SIGNALS}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def signal_set(field: str, pid="self") -> "int | None":
    """A signal set of a process from ``/proc/PID/status`` (``"SigIgn"``: ignored,
    ``"SigCgt"``: caught; bit ``n - 1`` is signal ``n``), or None without one (not Linux,
    the process gone)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            return next(int(line.split()[1], 16) for line in status
                        if line.startswith(f"{field}:"))
    except (OSError, StopIteration):
        return None


def wait_for_guard(process, timeout: float = 60.0) -> bool:
    """Wait until a run's signal guard is in place (its SIGTERM handler shows in
    ``/proc/PID/status``), not a fixed time: a signal during the imports on a busy machine
    would meet Python's own handlers, not the tool's.  False if the run ended first."""
    if signal_set("SigCgt", process.pid) is None:  # no /proc: a fixed pause is all there is
        time.sleep(1.2)
        return process.poll() is None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        caught = signal_set("SigCgt", process.pid)
        if caught is None:
            return False
        if caught >> (signal.SIGTERM - 1) & 1:
            return True
        time.sleep(0.005)
    return False


@pytest.fixture(autouse=True)
def ignored_signals_unchanged():
    """No test (nor a library it calls) leaves this process's ignored signals changed: a
    SIGPIPE set back to its default (gmsh did) made a later test's write to a stopped
    worker's pipe kill pytest on CI, 30 tests further on."""
    before = signal_set("SigIgn")
    yield
    after = signal_set("SigIgn")
    if before is not None and after != before:
        pytest.fail(f"the ignored signals changed: SigIgn {before:x} -> {after:x}",
                    pytrace=False)
