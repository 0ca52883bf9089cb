"""MP approximation of the RHP-zero polynomial (thesis ch. 2.2.2, eqs. 2-16, 2-17, 5-6 … 5-9).

Optimisations use few starting points (``starts``) and a session cache to keep the runtime down;
the seeds are deterministic, so the results are too.
"""

from __future__ import annotations

import cmath
import json
import math

import numpy as np
import pytest
import yaml

from delaycomp.design import mp_approx
from delaycomp.design.mp_approx import (
    COSTS,
    THESIS_APPROXIMATIONS,
    check_approximation,
    mp_approximation,
    rescale_approximation,
    rhp_factor,
    score,
)
from delaycomp.errors import DesignError

Z = 12.449088  # eq. 5-8
N_P = (1.0, -Z)
EQ59 = THESIS_APPROXIMATIONS["5-9"]
EQ513 = THESIS_APPROXIMATIONS["5-13"]
EQ514 = THESIS_APPROXIMATIONS["5-14"]
PLANT_NUM = (-34.16, -144.4, 7047.0, 557.2)  # eq. 5-1
#: The prototype's forced non-causal optimum, as printed (rounded: ζ = 0.7495 < 0.75).
PROTO_FORCED = ((-0.183, -5.95, -86.1), (1.0, 5.49))


@pytest.fixture(scope="module")
def forced(cache_dir):
    """n2 fixed at eq. 5-9's −0.183, numerator damping ≥ 0.75 (eq. 5-9's is 0.752)."""
    return mp_approximation(N_P, fixed={"n2": -0.183}, min_damping=0.75, starts=1,
                            cache_dir=cache_dir)


@pytest.fixture(scope="module")
def degenerate(cache_dir):
    return mp_approximation(N_P, starts=2, cache_dir=cache_dir)


# ------------------------------------------------------------------------------ rhp_factor


def test_rhp_factor_of_the_tower_trainer_plant():
    n_p, zeros, rest = rhp_factor(PLANT_NUM)
    assert n_p[0] == 1.0
    assert n_p[1] == pytest.approx(-Z, rel=1e-7)
    assert len(zeros) == 1
    assert zeros[0].real == pytest.approx(Z, rel=1e-7)
    np.testing.assert_allclose(np.polymul(n_p, rest), PLANT_NUM, rtol=1e-12)
    assert np.all(np.roots(rest).real < 0)


def test_rhp_factor_two_zeros_complex_pair_and_none():
    num = 3.0 * np.polymul(np.poly([2.0, 7.0, -1.0]), np.real(np.poly([1 + 4j, 1 - 4j])))
    fac = rhp_factor(num)
    # N_P = (s − 1 − 4j)(s − 1 + 4j)(s − 2)(s − 7), monic, real coefficients
    np.testing.assert_allclose(fac.n_p, np.real(np.poly([1 + 4j, 1 - 4j, 2.0, 7.0])),
                               rtol=1e-10)
    np.testing.assert_allclose(fac.rest, [3.0, 3.0], rtol=1e-10)
    np.testing.assert_allclose(sorted(z.real for z in fac.zeros), [1, 1, 2, 7], rtol=1e-10)
    assert rhp_factor([1.0, 3.0, 2.0]) == ((1.0,), (), (1.0, 3.0, 2.0))


# ---------------------------------------------------------------------------------- scores


def test_cost_normalisation_reproduces_the_prototype_scores():
    # mean over linspace(0, min Re z, 200), modified weights exp(-10w) and 10 (the defaults)
    for cost in ("phase_difference", "wrapped_phase_difference"):
        assert score(N_P, EQ59.num, EQ59.den, cost=cost) == pytest.approx(1.2426, abs=5e-4)
        assert score(N_P, *PROTO_FORCED, cost=cost) == pytest.approx(0.6208, abs=5e-4)
        assert score(EQ514.n_p, EQ514.num, EQ514.den, cost=cost) == pytest.approx(19.4585,
                                                                                   abs=5e-4)
        # the prototype printed 8.57; this grid gives 8.774 (the DC sample dominates it)
        s13 = score(EQ513.n_p, EQ513.num, EQ513.den, cost=cost)
        assert s13 == pytest.approx(8.7739, abs=5e-4)
        assert s13 < score(EQ514.n_p, EQ514.num, EQ514.den, cost=cost)
    assert score(N_P, EQ59.num, EQ59.den, cost="literal") == pytest.approx(62.625, abs=1e-2)


def test_a_sum_is_n_omega_times_the_mean():
    # a constant weight and a constant residual make the mean exactly the pointwise value
    val = score((1.0, -1.0), (0.0, -1.0), (1.0,), x_amp=2.0, x_phase=0.0, n_omega=50)
    w = np.linspace(0, 1, 50)
    assert val == pytest.approx(np.mean(2.0 * w ** 2))


def test_thesis_5_9_dc_error_and_checks():
    c = check_approximation(N_P, EQ59.num, EQ59.den)
    assert c.dc_value == pytest.approx(-10.4308, abs=1e-3)
    assert c.dc_target == pytest.approx(-Z)
    assert c.dc_error == pytest.approx(0.162, abs=1e-3)  # 16 % DC error
    assert c.hurwitz_num
    assert c.hurwitz_den
    assert c.non_causal
    assert c.satisfied
    assert c.min_damping_num == pytest.approx(0.7524, abs=1e-4)


def test_the_causal_phase_match_beats_5_9_under_the_phase_readings():
    # A = −z²/(s + z) has exactly the phase of s − z: e = s²/(s + z)
    for cost in ("phase_difference", "wrapped_phase_difference"):
        assert score(N_P, (0.0, 0.0, -Z * Z), (1.0, Z), cost=cost) < 1e-6


def test_weights_forms_agree():
    ref = score(N_P, EQ59.num, EQ59.den)
    assert score(N_P, EQ59.num, EQ59.den, x_amp="exp(-10*w)", x_phase="10") == ref
    assert score(N_P, EQ59.num, EQ59.den, x_amp=lambda w: np.exp(-10 * w),
                 x_phase=lambda w: 10.0) == pytest.approx(ref, rel=1e-14)
    with pytest.raises(ValueError, match="unknown named weight"):
        score(N_P, EQ59.num, EQ59.den, x_amp="gauss(w)")
    with pytest.raises(ValueError, match="cost must be one of"):
        score(N_P, EQ59.num, EQ59.den, cost="l2")


# --------------------------------------------------------------------------- optimisation


def _independent_hurwitz(p) -> bool:
    p = np.trim_zeros(np.asarray(p, dtype=float), "f")
    return p.size <= 1 or bool(np.all(np.roots(p).real < 0))


def test_forced_non_causal_optimum(forced):
    # prototype: (−0.183s² − 5.95s − 86.1)/(s + 5.49), cost 0.62 (vs 1.24 for eq. 5-9)
    np.testing.assert_allclose(forced.num, (-0.183, -5.9546, -86.113), rtol=2e-4)
    np.testing.assert_allclose(forced.den, (1.0, 5.4896), rtol=2e-4)
    assert forced.cost == pytest.approx(0.6217, abs=1e-3)
    assert forced.cost <= 0.6208 + 2e-3
    assert forced.cost < forced.score_of(EQ59.num, EQ59.den) == pytest.approx(1.2426, abs=5e-4)
    c = forced.checks
    assert c.satisfied
    assert c.hurwitz_num
    assert c.hurwitz_den
    assert c.non_causal
    assert c.min_damping_num >= 0.75 - 1e-6
    assert _independent_hurwitz(forced.num)
    assert _independent_hurwitz(forced.den)
    assert forced.fixed == (("n2", -0.183),)


def test_non_causal_constraint_gives_a_hurwitz_non_causal_fit(cache_dir):
    r = mp_approximation(N_P, min_leading=0.183, min_damping=0.75, starts=1,
                         cache_dir=cache_dir)
    assert _independent_hurwitz(r.num)
    assert _independent_hurwitz(r.den)
    assert r.checks.hurwitz_num
    assert r.checks.hurwitz_den
    assert r.checks.non_causal
    assert abs(r.num[0]) >= 0.183 - 1e-6
    np.testing.assert_allclose([z.real for z in r.num_roots], np.roots(r.num).real, rtol=1e-12)
    assert r.cost <= 0.6208 + 2e-3  # no worse than the forced non-causal optimum


def test_degenerate_optimum_without_the_non_causal_constraint(degenerate):
    r = degenerate
    # the s² and s coefficients collapse (eq. 5-9: −0.183, −5.486): A → −z²/(s + z), causal
    assert abs(r.num[0]) < 1e-3
    assert abs(r.num[1]) < 0.1 * 5.486
    assert not r.checks.non_causal
    assert r.checks.leading_band_ratio < 1e-3
    assert r.cost < 1e-3
    assert r.den[1] == pytest.approx(Z, rel=0.1)
    assert abs(r.checks.dc_error) < 1e-2
    assert r.checks.satisfied
    assert _independent_hurwitz(r.den)


def test_literal_reading_is_degenerate_too(cache_dir):
    r = mp_approximation(N_P, cost="literal", starts=2, cache_dir=cache_dir)
    assert abs(r.num[0]) < 1e-3
    assert not r.checks.non_causal
    assert r.cost < score(N_P, EQ59.num, EQ59.den, cost="literal")
    # but its optimum is not −z²/(s + z): arg(e) asks e to be positive real, not small
    assert r.cost < score(N_P, (0.0, 0.0, -Z * Z), (1.0, Z), cost="literal")
    assert r.checks.dc_error < -0.5


def test_two_rhp_zeros(cache_dir):
    n_p = np.poly([5.0, 20.0])
    r = mp_approximation(n_p, num_degree=3, den_degree=2, min_leading=1.0, min_damping=0.5,
                         starts=2, seed=1, cache_dir=cache_dir)
    assert r.omega_max == pytest.approx(5.0)
    assert r.checks.satisfied
    assert r.checks.non_causal
    assert _independent_hurwitz(r.num)
    assert _independent_hurwitz(r.den)
    mirror = n_p * (-1.0) ** np.arange(2, -1, -1)  # N_P(−s)
    assert r.cost < 0.01 * score(n_p, mirror, (1.0,))
    assert abs(r.checks.dc_error) < 0.05


def test_complex_pair(cache_dir):
    n_p = np.real(np.poly([4 + 3j, 4 - 3j]))
    r = mp_approximation(n_p, num_degree=3, den_degree=2, min_leading=0.1, min_damping=0.5,
                         starts=2, seed=2, cache_dir=cache_dir)
    assert r.omega_max == pytest.approx(4.0)
    assert r.checks.satisfied
    assert r.checks.non_causal
    assert _independent_hurwitz(r.num)
    assert _independent_hurwitz(r.den)
    mirror = n_p * (-1.0) ** np.arange(2, -1, -1)
    assert r.cost < 0.05 * score(n_p, mirror, (1.0,))


def test_a_large_hurwitz_margin_is_feasible_and_met():
    # The margin Re(root) <= -1e5 rad/s is feasible (this test used to expect a DesignError,
    # which only the old interior point's failure at maxiter=1 produced): an explicit point
    # that meets it, checked independently, ...
    num = -Z * 2e5 * np.poly([-2e5, -2e5])         # A(0) = N_P(0), roots at -2e5
    den = (1.0, 2e5)
    assert check_approximation(N_P, num, den, min_root_real=1e5).satisfied
    assert max(np.roots(num).real) <= -1e5
    # ... and the solver's result meets it on its roots, whatever the iteration limit
    r = mp_approximation(N_P, min_root_real=1e5, starts=1, maxiter=1, cache_dir=False)
    assert r.checks.margin_ok
    assert r.checks.satisfied
    for poly in (r.num, r.den):
        assert np.all(np.roots(np.trim_zeros(poly, "f")).real <= -1e5 * (1 - 1e-9))


def test_infeasible_constraints_raise():
    # d0 = -1 puts the denominator's root at +1 rad/s: no Hurwitz D_approx has it
    with pytest.raises(DesignError, match="satisfied the constraints"):
        mp_approximation(N_P, fixed={"d0": -1.0}, starts=1, maxiter=20, cache_dir=False)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"fixed": {"d1": 2.0}}, "monic"),
    ({"fixed": {"n3": 1.0}}, "unknown coefficient"),
    ({"cost": "abs"}, "cost must be one of"),
    ({"num_degree": 1, "min_leading": 0.1}, "num_degree > den_degree"),
    ({"min_damping": 1.5}, "min_damping"),
    ({"n_omega": 1}, "n_omega"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        mp_approximation(N_P, cache_dir=False, **kwargs)


def test_n_p_must_be_rhp():
    with pytest.raises(ValueError, match="right half plane"):
        mp_approximation((1.0, 3.0), cache_dir=False)


# ----------------------------------------------------------------------------- result API


def test_cache_is_used_and_checks_are_recomputed(forced, cache_dir, monkeypatch):
    def boom(params):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(mp_approx, "_solve", boom)
    again = mp_approximation(N_P, fixed={"n2": -0.183}, min_damping=0.75, starts=1,
                             cache_dir=cache_dir)
    assert again == forced
    path = cache_dir / f"mp_approx_{forced.cache_key}.json"
    raw = json.loads(path.read_text())
    raw["den"] = [1.0, -5.0]  # a tampered entry is re-checked, not trusted
    path.write_text(json.dumps(raw))
    bad = mp_approximation(N_P, fixed={"n2": -0.183}, min_damping=0.75, starts=1,
                           cache_dir=cache_dir)
    assert not bad.checks.hurwitz_den
    assert not bad.checks.satisfied
    raw["den"] = list(forced.den)
    path.write_text(json.dumps(raw))


def test_cache_key_depends_on_inputs(cache_dir):
    key = mp_approx.design_key(N_P, seed=0)
    for change in ({"seed": 1}, {"cost": "literal"}, {"min_damping": 0.5},
                   {"fixed": {"n2": -0.183}}, {"omega_max": 10.0}, {"n_omega": 201},
                   {"max_magnitude_error_db": 6.0}):
        assert mp_approx.design_key(N_P, **change) != key
    assert mp_approx.design_key(N_P, x_amp=lambda w: np.ones_like(w)) is None  # not cached
    # the key is the one the cache uses
    assert mp_approximation(N_P, starts=2, cache_dir=cache_dir).cache_key == \
        mp_approx.design_key(N_P, starts=2)


def test_evaluate_bode_yaml_and_report(forced):
    w = np.array([0.0, 1.0, 12.449088])
    bode = forced.bode_data(w)
    np.testing.assert_allclose(bode.n_p, 1j * w - Z)
    np.testing.assert_allclose(bode.mirrored, -1j * w - Z)
    np.testing.assert_allclose(bode.approx, forced.evaluate(1j * w))
    np.testing.assert_allclose(forced.tf(1j * w[1]), forced.evaluate(1j * w[1]))
    assert bode.mag_db("n_p")[0] == pytest.approx(20 * np.log10(Z))
    assert bode.phase_deg("n_p")[-1] == pytest.approx(135.0)
    doc = yaml.safe_load(yaml.safe_dump(forced.to_yaml_dict()))
    assert doc["num"] == list(forced.num)
    assert doc["checks"]["non_causal"] is True
    text = forced.report()
    assert "(5-9)" in text
    assert "1.24258" in text
    assert "0.621735" in text


def test_costs_tuple():
    assert COSTS == ("literal", "phase_difference", "wrapped_phase_difference")


# ------------------------------------------------------------------ solver: optimum, not path

#: Costs the trust-constr solver (commit 9bbfda7, 8 starts) reached where it converged.
OLD_FORCED = 0.6217354122891408     # n2 = -0.183, min_damping 0.75
OLD_CLI = 0.19770854161595725       # min_leading 0.1, min_damping 0.75 (`design mp-approx`)


def test_the_old_solvers_optima_are_reached(forced, cache_dir):
    # same optimum (relative 1e-6), never worse; the coefficients the optimum determines
    assert forced.cost == pytest.approx(OLD_FORCED, rel=1e-6)
    assert forced.cost <= OLD_FORCED * (1 + 1e-12)
    cli = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, cache_dir=cache_dir)
    assert cli.cost == pytest.approx(OLD_CLI, rel=1e-6)
    assert cli.cost <= OLD_CLI * (1 + 1e-12)
    np.testing.assert_allclose(cli.num, (-0.1, -4.2535, -80.41), rtol=1e-4)
    np.testing.assert_allclose(cli.den, (1.0, 5.8354), rtol=1e-4)
    # both constraints active on the roots: |n2| = 0.1 and the zeros' damping 0.75
    zeros = np.roots(cli.num)
    assert np.min(-zeros.real / np.abs(zeros)) == pytest.approx(0.75, abs=1e-9)
    assert abs(cli.num[0]) == pytest.approx(0.1, rel=1e-12)


@pytest.mark.parametrize("kwargs", [
    {},                                                     # degenerate causal optimum
    {"min_leading": 0.1, "min_damping": 0.75},
    {"n_p": np.real(np.poly([4 + 3j, 4 - 3j])), "num_degree": 3, "den_degree": 2,
     "min_leading": 0.1, "min_damping": 0.5},
])
def test_the_optimum_does_not_depend_on_rounding_or_the_starts(kwargs):
    kw = dict(kwargs)
    n_p = np.asarray(kw.pop("n_p", N_P), dtype=float)
    ref = mp_approximation(n_p, cache_dir=False, **kw)
    # a 1e-12 perturbation of the factor, and other random starts
    runs = [mp_approximation(n_p * (1 + 1e-12), cache_dir=False, **kw),
            mp_approximation(n_p, seed=3, cache_dir=False, **kw),
            mp_approximation(n_p, starts=2, seed=7, cache_dir=False, **kw)]
    for r in runs:
        assert r.cost == pytest.approx(ref.cost, rel=1e-8, abs=1e-14)
        np.testing.assert_allclose(r.num, ref.num, rtol=1e-5, atol=1e-6 * np.max(np.abs(ref.num)))
        np.testing.assert_allclose(r.den, ref.den, rtol=1e-5)
        assert r.checks.satisfied


def test_degenerate_optimum_is_the_phase_match():
    # the causal optimum is -z^2/(s + z) up to its amplitude error: independent score of it
    r = mp_approximation(N_P, cache_dir=False)
    assert r.num[0] == 0.0
    assert r.num[1] == 0.0
    assert r.cost <= score(N_P, (0.0, 0.0, -Z * Z), (1.0, Z)) * (1 + 1e-9)
    assert r.den[1] == pytest.approx(Z, rel=1e-5)


# --------------------------------------------------------------------- warm start, rescaling


def test_warm_start_reaches_the_cold_optimum():
    cold = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, cache_dir=False)
    for z in (12.0, 13.0, 16.0):
        n_p = (1.0, -z)
        warm = mp_approximation(n_p, min_leading=0.1, min_damping=0.75, warm_start=cold,
                                cache_dir=False)
        ref = mp_approximation(n_p, min_leading=0.1, min_damping=0.75, cache_dir=False)
        assert warm.warm_started
        assert warm.cache_key is None
        assert warm.n_starts == 1
        assert warm.checks.satisfied
        assert warm.cost == pytest.approx(ref.cost, rel=1e-9)
    # a thesis set and a plain (num, den) pair work as warm starts too
    w59 = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, warm_start=EQ59,
                           cache_dir=False)
    wnd = mp_approximation(N_P, min_leading=0.1, min_damping=0.75,
                           warm_start=(EQ59.num, EQ59.den), cache_dir=False)
    assert w59.cost == pytest.approx(cold.cost, rel=1e-9)
    assert wnd.cost == pytest.approx(cold.cost, rel=1e-9)
    with pytest.raises(ValueError, match="warm_start has degrees 2/1"):
        mp_approximation(N_P, num_degree=3, den_degree=2, min_leading=0.1, warm_start=cold,
                         cache_dir=False)


def test_rescaling_is_a_frequency_scaling():
    a = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, cache_dir=False)
    kappa = 2.5
    b = rescale_approximation(a, (1.0, -kappa * Z))
    s = 1j * np.array([0.0, 1.0, 7.0, 30.0])
    np.testing.assert_allclose(b.evaluate(s), kappa * a.evaluate(s / kappa), rtol=1e-12)
    assert b.den[0] == 1.0
    assert b.omega_max == pytest.approx(kappa * Z)
    assert b.warm_started
    assert b.checks.satisfied                      # leading coefficient and damping invariant
    assert b.num[0] == pytest.approx(a.num[0])
    with pytest.raises(ValueError, match="not a frequency scaling"):
        rescale_approximation(a, (1.0, 3.0))
    with pytest.raises(ValueError, match="degree"):
        rescale_approximation(a, (1.0, -3.0, 2.0))
    # two zeros: every root ×κ
    two = np.poly([5.0, 20.0])
    c = mp_approximation(two, num_degree=3, den_degree=2, min_leading=1.0, min_damping=0.5,
                         cache_dir=False)
    d = rescale_approximation(c, np.poly([10.0, 40.0]))
    np.testing.assert_allclose(d.evaluate(s), 4.0 * c.evaluate(s / 2.0), rtol=1e-12)


def test_rescaling_is_the_optimum_when_the_weights_scale():
    # constant weights with x_amp ∝ 1/κ² make the problem exactly scale-invariant (module
    # docstring of rescale_approximation): the rescaled design is the re-optimised one
    kw = {"min_leading": 0.1, "min_damping": 0.75, "x_phase": 10.0, "cache_dir": False}
    a = mp_approximation((1.0, -10.0), x_amp=1.0, **kw)
    b = rescale_approximation(a, (1.0, -20.0))
    rescaled = score((1.0, -20.0), b.num, b.den, x_amp=0.25, x_phase=10.0)
    assert rescaled == pytest.approx(a.cost, rel=1e-12)
    again = mp_approximation((1.0, -20.0), x_amp=0.25, **kw)
    assert again.cost == pytest.approx(rescaled, rel=1e-6)
    np.testing.assert_allclose(again.num, b.num, rtol=1e-4)


# ----------------------------------------------------------------------------- magnitude


def _drift_db(n_p, num, den, w0, n=200):
    s = 1j * np.linspace(0.0, w0, n)
    return 20 * np.log10(np.abs(np.polyval(num, s) / np.polyval(den, s) / np.polyval(n_p, s)))


def test_magnitude_drift_is_reported():
    c = check_approximation(N_P, EQ59.num, EQ59.den)
    d = _drift_db(N_P, EQ59.num, EQ59.den, Z)
    assert c.max_magnitude_error_db == pytest.approx(np.max(np.abs(d)), rel=1e-12)
    assert c.magnitude_error_db_at_edge == pytest.approx(-9.787, abs=1e-3)   # eq. 5-9
    assert c.magnitude_ok
    assert not check_approximation(N_P, EQ59.num, EQ59.den, max_magnitude_error_db=3).satisfied


def test_magnitude_bound_is_kept():
    free = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, cache_dir=False)
    assert free.checks.max_magnitude_error_db == pytest.approx(9.2165, abs=1e-3)
    r = mp_approximation(N_P, min_leading=0.1, min_damping=0.75, max_magnitude_error_db=3.0,
                         cache_dir=False)
    d = _drift_db(N_P, r.num, r.den, Z)
    assert np.max(np.abs(d)) <= 3.0 + 1e-6
    assert r.checks.magnitude_ok
    assert r.checks.satisfied
    assert r.max_magnitude_error_db == 3.0
    assert r.cost > free.cost                       # the bound is active: it costs
    assert np.max(np.abs(d)) == pytest.approx(3.0, abs=1e-6)
    with pytest.raises(ValueError, match="max_magnitude_error_db"):
        mp_approximation(N_P, max_magnitude_error_db=0.0, cache_dir=False)


def test_closed_form_roots_give_the_same_optimum(monkeypatch):
    # The old solver's path changed with np.roots -> closed-form quadratic roots (agreeing to
    # 2e-15) enough to fail two tests. Here roots enter only the starting points' conversion.
    cases = [(N_P, {"min_leading": 0.1, "min_damping": 0.75}),
             (np.real(np.poly([4 + 3j, 4 - 3j])),
              {"num_degree": 3, "den_degree": 2, "min_leading": 0.1, "min_damping": 0.5})]
    ref = [mp_approximation(n_p, cache_dir=False, **kw) for n_p, kw in cases]
    original = mp_approx.polynomial_roots

    def closed_form(p):
        p = np.trim_zeros(np.asarray(p, dtype=float), "f")
        if p.size != 3:
            return original(p)
        a, b, c = p
        q = -0.5 * (b + math.copysign(1.0, b) * cmath.sqrt(b * b - 4 * a * c))
        return np.array([q / a, c / q], dtype=complex)

    monkeypatch.setattr(mp_approx, "polynomial_roots", closed_form)
    for (n_p, kw), r0 in zip(cases, ref, strict=True):
        r = mp_approximation(n_p, cache_dir=False, **kw)
        assert r.cost == pytest.approx(r0.cost, rel=1e-9)
        np.testing.assert_allclose(r.num, r0.num, rtol=1e-5)
