"""Which trials a study runs: --vary specs, grids, distributions, Monte Carlo and QMC samples."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from scipy import stats

from rammer_mj import ConfigError
from rammer_mj.studies import Choice, Normal, ScipyDistribution, Uniform, grid, monte_carlo
from rammer_mj.studies.vary import parse_vary

# ---------------------------------------------------------------------------------------------
# --vary


def test_parse_vary_grid_forms():
    assert parse_vary("mechanics.elevation_deg=0:70:5")[1] == [5.0 * i for i in range(15)]
    assert parse_vary("mechanics.tray_friction=0.1:0.3:0.1")[1] == [0.1, 0.2, 0.3]
    assert parse_vary("mechanics.elevation_deg=70:0:-35")[1] == [70.0, 35.0, 0.0]
    assert parse_vary("mechanics.elevation_deg=0:10:4")[1] == [0.0, 4.0, 8.0]
    assert parse_vary("mechanics.tray_friction=0.10,0.15,0.20")[1] == [0.10, 0.15, 0.20]
    assert parse_vary("motor=linear,rotary") == ("motor", ["linear", "rotary"])
    assert parse_vary("mechanics.rammer_weight=true,false")[1] == [True, False]
    assert parse_vary("control.reverse_position=none,1.2")[1] == [None, 1.2]
    assert parse_vary("control.reverse_position=0.5:1.5:0.5")[1] == [0.5, 1.0, 1.5]
    assert parse_vary("solver.timestep=auto,1e-4")[1] == ["auto", 1e-4]


def test_parse_vary_distributions():
    assert parse_vary("linear.R1=normal(2.2e11,1e10)")[1] == Normal(2.2e11, 1e10)
    assert parse_vary("mechanics.tray_friction=uniform(0.1,0.2)")[1] == Uniform(0.1, 0.2)
    assert parse_vary("motor=choice(linear,rotary)")[1] == Choice(("linear", "rotary"))
    d = parse_vary("mechanics.tray_friction=truncnorm(-2, 2, loc=0.15, scale=0.02)")[1]
    assert d == ScipyDistribution("truncnorm", (-2.0, 2.0), (("loc", 0.15), ("scale", 0.02)))
    assert str(d) == "truncnorm(-2.0,2.0,loc=0.15,scale=0.02)"
    assert parse_vary("linear.R1=lognorm(0.05,scale=2.2e11)")[1].frozen.median() == \
        pytest.approx(2.2e11)


@pytest.mark.parametrize("text, words", [
    ("mechanics.elevation_deg=0:80:10", "mechanics.elevation_deg = 80 is out of range"),
    ("mechanics.elevation_deg=-10,10", "≥ -5 and ≤ 75"),
    ("mechanics.clearance=20", "20 mm is 0.02"),
    ("mechanics.elevation_deg=0-70", "e.g. mechanics.elevation_deg=0:70:5"),
    ("mechanics.tray_friction=0.1..0.3", "e.g. mechanics.tray_friction=0.1:0.3:0.02"),
    ("source.pressure_mean=3e6 to 4e6", "start:end:step"),
    ("control.reverse_position=nowhere", '"none" or a number'),
    ("solver.timestep=fast", '"auto" or a number'),
    ("mechanics.tray_friction=truncnorm(1)", "write truncnorm(a, b, loc=0, scale=1)"),
    ("mechanics.tray_friction=triang(2,loc=0,scale=-1)", "invalid parameters"),
    ("mechanics.tray_friction=lognormal(0.1)", "did you mean lognorm?"),
    ("mechanics.tray_friction=norm(loc=0.1,0.2)", "a positional parameter after a keyword"),
])
def test_bad_specs_name_the_fix(text, words):
    with pytest.raises(ConfigError) as err:
        parse_vary(text)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_grid_is_the_product_last_key_fastest():
    trials = grid({"mechanics.elevation_deg": "0:70:35", "motor": "linear,rotary"})
    assert trials == [{"mechanics.elevation_deg": e, "motor": m}
                      for e in (0.0, 35.0, 70.0) for m in ("linear", "rotary")]
    with pytest.raises(ConfigError, match="mechanics.elevation_deg = 80 is out of range"):
        grid({"mechanics.elevation_deg": [0, 80]})


# ---------------------------------------------------------------------------------------------
# Monte Carlo


MC = {"linear.R1": "normal(2.2e11,1e10)", "mechanics.tray_friction": "uniform(0.1,0.2)",
      "motor": "choice(linear,rotary)"}


def test_monte_carlo_is_reproducible_and_follows_the_distributions():
    n = 4000
    a = monte_carlo(MC, n, seed=7)
    assert a == monte_carlo(MC, n, seed=7)
    assert a != monte_carlo(MC, n, seed=8)
    # A key's samples depend on the seed and the key only.
    assert [t["linear.R1"] for t in monte_carlo({"linear.R1": MC["linear.R1"]}, n, 7)] == \
        [t["linear.R1"] for t in a]
    r1 = [t["linear.R1"] for t in a]
    mu, sd = 2.2e11, 1e10
    assert abs(statistics.fmean(r1) - mu) < 4 * sd / math.sqrt(n)
    assert abs(statistics.stdev(r1) / sd - 1) < 4 / math.sqrt(2 * n)
    f = [t["mechanics.tray_friction"] for t in a]
    assert 0.1 <= min(f) and max(f) <= 0.2
    assert abs(statistics.fmean(f) - 0.15) < 4 * (0.1 / math.sqrt(12)) / math.sqrt(n)
    assert abs(statistics.pvariance(f) / (0.1**2 / 12) - 1) < 0.1
    share = sum(t["motor"] == "rotary" for t in a) / n
    assert abs(share - 0.5) < 4 * math.sqrt(0.25 / n)
    assert all(isinstance(v, float) for v in r1 + f)


@pytest.mark.parametrize("spec, dist", [
    ("truncnorm(-2,2,loc=0.15,scale=0.025)", stats.truncnorm(-2, 2, loc=0.15, scale=0.025)),
    ("triang(0.3,loc=0.1,scale=0.1)", stats.triang(0.3, loc=0.1, scale=0.1)),
    ("lognorm(0.2,scale=0.15)", stats.lognorm(0.2, scale=0.15)),
])
@pytest.mark.parametrize("sampling", ["random", "sobol", "lhs"])
def test_scipy_distributions_by_name_are_drawn_as_scipy_defines_them(spec, dist, sampling):
    n = 2048
    x = np.array([t["mechanics.tray_friction"] for t in
                  monte_carlo({"mechanics.tray_friction": spec}, n, seed=2, sampling=sampling)])
    lo, hi = dist.support()
    assert np.all((x >= lo) & (x <= hi))
    # the sample's distribution is scipy's: Kolmogorov–Smirnov at a strict level
    assert stats.kstest(x, dist.cdf).pvalue > 1e-3
    assert abs(x.mean() - dist.mean()) < 5 * dist.std() / math.sqrt(n)


def test_latin_hypercube_puts_one_sample_in_each_stratum_of_each_key():
    n = 64
    t = monte_carlo({"mechanics.tray_friction": "uniform(0.1,0.2)",
                     "mechanics.elevation_deg": "uniform(0,70)"}, n, seed=5, sampling="lhs")
    for key, (a, b) in (("mechanics.tray_friction", (0.1, 0.2)),
                        ("mechanics.elevation_deg", (0.0, 70.0))):
        strata = sorted(int((r[key] - a) / (b - a) * n) for r in t)
        assert strata == list(range(n))


def test_sobol_spreads_a_power_of_two_evenly_and_beats_random_on_a_smooth_mean():
    n = 256
    key = {"mechanics.tray_friction": "uniform(0,1)"}
    u = [r["mechanics.tray_friction"] for r in monte_carlo(key, n, seed=1, sampling="sobol")]
    assert sorted(int(x * n) for x in u) == list(range(n))          # one point per 1/n
    err_qmc = [abs(np.mean([r["mechanics.tray_friction"] ** 2 for r in
                            monte_carlo(key, n, seed=s, sampling="sobol")]) - 1 / 3)
               for s in range(8)]
    err_rand = [abs(np.mean([r["mechanics.tray_friction"] ** 2 for r in
                             monte_carlo(key, n, seed=s)]) - 1 / 3) for s in range(8)]
    assert max(err_qmc) < 0.2 * float(np.median(err_rand))


def test_qmc_is_reproducible_and_independent_of_the_order_of_vary():
    a = monte_carlo({"mechanics.tray_friction": "uniform(0.1,0.2)",
                     "mechanics.elevation_deg": "uniform(0,70)"}, 32, seed=9, sampling="sobol")
    b = monte_carlo({"mechanics.elevation_deg": "uniform(0,70)",
                     "mechanics.tray_friction": "uniform(0.1,0.2)"}, 32, seed=9, sampling="sobol")
    assert [dict(sorted(t.items())) for t in a] == [dict(sorted(t.items())) for t in b]
    assert a.sampling == "sobol"


def test_draws_outside_a_keys_range_refuse_the_study():
    with pytest.raises(ConfigError) as err:
        monte_carlo({"mechanics.tray_friction": "normal(0.05,0.05)"}, 200, seed=0)
    msg = str(err.value)
    assert "of 200 draws are outside the key's range" in msg and "truncnorm" in msg
    monte_carlo({"mechanics.tray_friction": "truncnorm(-1,3,loc=0.05,scale=0.05)"}, 200)


@pytest.mark.parametrize("args, words", [
    ((MC, 0), "--samples 0"), ((MC, 5, -1), "--seed -1"), ((MC, 5, 0, "halton"), "--sampling"),
])
def test_bad_monte_carlo_arguments(args, words):
    with pytest.raises(ConfigError, match=words):
        monte_carlo(*args)
