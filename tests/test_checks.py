"""Issue 21: one check per rule.  The study tables (what ``ts.*`` call) and the case
resolver call the same check (:mod:`twosphere_cli.studies.checks`), so a rule refuses the
same input by either route, in the same words but for the names: the API's argument names,
the flags or case-file keys the user typed.  The resolver refuses before anything is
computed (it computes nothing)."""

from __future__ import annotations

import pytest

import twosphere_cli as ts
from twosphere_cli import cases
from twosphere_cli.errors import UserError
from twosphere_cli.solvers import resolve_method
from twosphere_cli.studies import checks

SWIMMER = {"xi": 0.5, "delta": 3.5}

#: (id, the API's call, the resolver's command and flags, the API's names -> the flags)
SAME_RULE = [
    ("harmonics", lambda: ts.sweep(**SWIMMER, eps=1, R=1, method="exact", harmonics=3),
     ("velocity", {"swimmer": {**SWIMMER, "eps": 1.0}, "fluid": {"R": 1.0},
                   "solver": {"method": "exact", "harmonics": 3}}),
     {"harmonics = 3": "--harmonics = 3", "with method": "with --method"}),
    ("overlap", lambda: ts.sweep(**SWIMMER, eps=[1, 2.5], R=1),
     ("velocity", {"swimmer": {**SWIMMER, "eps": [1.0, 2.5]}, "fluid": {"R": 1.0}}),
     {"(eps)": "(--eps)", "skip_invalid": "--skip-invalid"}),
    ("every-point-overlaps", lambda: ts.sweep(**SWIMMER, eps=3, R=[1, 2], skip_invalid=True),
     ("velocity", {"swimmer": {**SWIMMER, "eps": 3.0, "skip_invalid": True},
                   "fluid": {"R": [1.0, 2.0]}}),
     {"skip_invalid": "--skip-invalid"}),
    ("overflow", lambda: ts.sweep(**SWIMMER, eps=1, R=1e300, sigma_a=1e10),
     ("velocity", {"swimmer": {**SWIMMER, "eps": 1.0, "sigma_a": 1e10},
                   "fluid": {"R": 1e300}}),
     {"(R, sigma_a)": "(--R, --sigma-a)"}),
    ("curves", lambda: ts.sweep(**SWIMMER, eps=1, R=[1, 2], curves=["exact", "hubert"],
                                method="first-harmonic"),
     ("sweep-R", {"swimmer": {**SWIMMER, "eps": 1.0}, "fluid": {"R": [1.0, 2.0]},
                  "solver": {"method": "first-harmonic"},
                  "sweep": {"curves": ["exact", "hubert"]}}),
     {"curves": "--curve", "method": "--method"}),
    ("stroke-d-2a", lambda: ts.optimize(delta=1.8),
     ("optimize", {"swimmer": {"delta": 1.8}}), {": delta must": ": --delta must"}),
    ("stroke-d-a-b", lambda: ts.optimize(delta=1.0005, stroke="d-a-b"),
     ("optimize", {"swimmer": {"delta": 1.0005, "stroke": "d-a-b"}}),
     {": delta must": ": --delta must"}),
    ("fixed-eps", lambda: ts.optimize(delta=3, eps=2.5),
     ("optimize", {"swimmer": {"delta": 3.0, "eps": 2.5}}), {"(delta)": "(--delta)"}),
    ("small-amplitude", lambda: ts.optimize(delta=0.9, small_amplitude=True),
     ("optimize", {"swimmer": {"delta": 0.9}, "optimize": {"small_amplitude": True}}),
     {": delta must": ": --delta must"}),
    ("exact-delta-alone", lambda: ts.optimize(delta=3.5, method="exact", exact_delta=4),
     ("optimize", {"swimmer": {"delta": 3.5}, "solver": {"method": "exact"},
                   "optimize": {"exact_delta": 4.0}}),
     {"exact_delta": "--exact-delta", "method": "--method", "as delta": "as --delta"}),
    ("exact-delta-no-costly", lambda: ts.optimize(delta=3.5, exact_delta=4),
     ("optimize", {"swimmer": {"delta": 3.5}, "optimize": {"exact_delta": 4.0}}),
     {"exact_delta": "--exact-delta", "method": "--method"}),
    ("exact-delta-low", lambda: ts.optimize(delta=3.5, method=["first-harmonic", "exact"],
                                            exact_delta=1.5),
     ("optimize", {"swimmer": {"delta": 3.5}, "solver": {"method": ["first-harmonic", "exact"]},
                   "optimize": {"exact_delta": 1.5}}),
     {": exact_delta must": ": --exact-delta must"}),
    ("expand-single", lambda: ts.expand(**SWIMMER, R=[1, 2]),
     ("expand", {"swimmer": SWIMMER, "fluid": {"R": [1.0, 2.0]}}), {"R must": "--R must"}),
    ("expand-one-model", lambda: ts.expand(**SWIMMER, R=1, model=["oseen", "oseen-star"]),
     ("expand", {"swimmer": SWIMMER, "fluid": {"R": 1.0},
                 "solver": {"model": ["oseen", "oseen-star"]}}), {"model names": "--model names"}),
    ("apart-at-rest", lambda: ts.expand(xi=1, delta=2, R=1),
     ("expand", {"swimmer": {"xi": 1.0, "delta": 2.0}, "fluid": {"R": 1.0}}),
     {"(delta, xi)": "(--delta, --xi)"}),
    ("power-single", lambda: ts.power(xi=[0.5, 0.6]),
     ("power", {"swimmer": {"xi": [0.5, 0.6]}}), {"xi must": "--xi must"}),
    ("power-R_a", lambda: ts.power(R_a=[-1, 2]),
     ("power", {"power": {"R_a": [-1.0, 2.0]}}), {"; R_a must": "; --R-a must"}),
    ("power-S_a", lambda: ts.power(S_a=[0, 2]),
     ("power", {"power": {"S_a": [0.0, 2.0]}}), {"; S_a must": "; --S-a must"}),
    ("power-pairs", lambda: ts.power(R_a=[1, 2, 3], S_a=[1, 2], grid=False),
     ("power", {"power": {"R_a": [1.0, 2.0, 3.0], "S_a": [1.0, 2.0], "grid": False}}),
     {"(R_a, S_a)": "(--R-a, --S-a)"}),
    ("comparison-R", lambda: ts.navier_stokes(R=[0, 1]),
     ("navier-stokes", {"navier_stokes": {"R": [0.0, 1.0]}}), {"; R must": "; --R must"}),
]


def _refusal(call) -> str:
    with pytest.raises(UserError) as caught:
        call()
    return str(caught.value)


@pytest.mark.parametrize("api,resolved,names", [r[1:] for r in SAME_RULE],
                         ids=[r[0] for r in SAME_RULE])
def test_a_rule_refuses_by_both_routes_in_the_same_words(api, resolved, names):
    from_api = _refusal(api)
    command, flags = resolved
    from_flags = _refusal(lambda: cases.resolve(command, flags=flags))
    expected = from_api
    for argument, flag in names.items():
        assert argument in expected, (argument, from_api)
        expected = expected.replace(argument, flag)
    assert from_flags == expected
    assert "--" not in from_api and "\n" not in from_api and "\n" not in from_flags


def test_a_case_file_key_is_named_with_its_file(tmp_path):
    path = tmp_path / "pairs.toml"
    path.write_text('[power]\nR_a = [1.0, 2.0, 3.0]\nS_a = [1.0, 2.0]\ngrid = false\n')
    message = _refusal(lambda: cases.resolve("power", path))
    assert f"({path}: power.R_a, {path}: power.S_a)" in message
    path.write_text('[swimmer]\ndelta = 1.5\n')
    message = _refusal(lambda: cases.resolve("optimize", path))
    assert message.endswith(f"{path}: swimmer.delta must be > 2")


def test_a_swimmer_in_units_is_named_by_its_units():
    units = {"swimmer": {"a": 1.0, "d": 1.5, "rho_a": 1.0, "rho_b": 1.0},
             "fluid": {"eta": 1.0, "rho": 1.0}}
    assert _refusal(lambda: cases.resolve("optimize", flags=units)).endswith(
        "--d must be > 2")  # delta = d/a, said by the key typed
    units["swimmer"].update(d=3.5, f=[1.0, 1.2])
    units["fluid"]["omega"] = 1.0  # the optimum at a given frequency: one stroke amplitude
    assert _refusal(lambda: cases.resolve("optimize", flags=units)).startswith(
        "--f must be a single number (2 given)")


class _Upper:
    """A caller's naming: upper case, and ``<key>`` where it only mentions a key."""

    def __call__(self, key):
        return key.upper()

    def label(self, key):
        return f"<{key}>"


def test_a_check_names_keys_as_its_caller_says():
    with pytest.raises(UserError, match=r"^EXACT_DELTA applies only beside <method> "
                                        r"first-harmonic .* as <delta>$"):
        checks.optimum([3.5], methods=["exact"], exact_delta=[4.0], name=_Upper())
    with pytest.raises(UserError, match=r"^EPS and STROKE are mutually exclusive"):
        checks.optimum([3.5], methods=["first-harmonic"], eps=1.0, stroke="d-2a",
                       name=_Upper())
    checks.optimum([3.5], methods=["first-harmonic", "exact"], exact_delta=[4.0])  # allowed
    checks.groups({"xi": 0.5, "delta": 3.5, "eps": [1.0, 2.0], "R": 1.0})  # allowed


def test_a_method_object_is_told_it_carries_its_options():
    method = resolve_method("exact")
    message = _refusal(lambda: ts.sweep(**SWIMMER, eps=1, R=1, method=method, harmonics=3))
    assert message.endswith("(methods: exact); a method object carries its own options")
