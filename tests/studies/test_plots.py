"""sweep.png as people read it (issue 10 §2): a pressure panel, time from 0, people's names."""

import pytest

import rammer_mj
from rammer_mj.studies import Study, grid, monte_carlo, sweep
from rammer_mj.studies.plot_sweep import study_figure
from rammer_mj.table1 import band

SHORT = {"control.mode": "ram"}


@pytest.fixture(scope="module")
def grid_rows():
    cfg = rammer_mj.load_config(overrides=SHORT)
    g = {"mechanics.elevation_deg": [0.0, 30.0, 60.0], "motor": ["linear", "rotary"]}
    return Study(cfg, grid(g)), sweep(cfg, g, workers=2, progress=False)


def test_a_grid_plot_has_velocity_time_and_pressure_panels_in_peoples_words(grid_rows):
    study, rows = grid_rows
    fig = study_figure(study, rows)
    ax_v, ax_t, ax_p = fig.axes
    assert "shell velocity" in ax_v.get_ylabel()
    assert ax_t.get_ylabel() == "time to ram [s]" and ax_t.get_ylim()[0] == 0.0
    assert "pressure [MPa]" in ax_p.get_ylabel() and ax_p.get_ylim()[0] == 0.0
    assert ax_p.get_xlabel() == "elevation [°]"
    title = ax_v.get_title()
    assert "elevation and motor" in title and "mechanics." not in title
    labels = [t.get_text() for t in ax_v.get_legend().get_texts()]
    assert "linear motor" in labels and "rotary motor" in labels
    # steady p1 and p2 of each motor: four lines with the data, and the source pressure
    p_lines = [ln for ln in ax_p.get_lines() if len(ln.get_xdata()) == 3]
    assert len(p_lines) == 4
    assert any(abs(y - 3.9) < 1e-9 for ln in ax_p.get_lines() for y in ln.get_ydata()[:1])


@pytest.mark.parametrize("kind", ["projectile", "unitary"])
def test_the_table1_band_follows_the_round_studied(kind):
    cfg = rammer_mj.load_config(overrides={**SHORT, "ammunition.kind": kind,
                                           "solver.duration": 0.05})
    rows = sweep(cfg, {"mechanics.elevation_deg": [0.0, 10.0]}, workers=1, progress=False)
    fig = study_figure(Study(cfg, grid({"mechanics.elevation_deg": [0.0, 10.0]})), rows)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    b = band(kind)
    assert any(b.text() in s and b.label in s for s in labels)


def test_a_monte_carlo_plot_says_its_shares_and_starts_time_at_0():
    cfg = rammer_mj.load_config(overrides=SHORT)
    samples = monte_carlo({"mechanics.tray_friction": "uniform(0.1,0.2)",
                           "motor": "choice(linear,rotary)"}, 16, seed=1, sampling="lhs")
    rows = sweep(cfg, samples, workers=2, progress=False)
    study = Study(cfg, list(samples), "monte-carlo", {"seed": 1, "sampling": "lhs"})
    fig = study_figure(study, rows)
    ax_v, ax_t, ax_p = fig.axes
    assert "outside Table 1" in ax_v.get_title() and "Wilson" in ax_v.get_title()
    assert "lhs, seed 1" in ax_v.get_title()
    assert ax_t.get_xlim()[0] == 0.0 and ax_p.get_xlabel() == "steady pressure [MPa]"
    labels = [t.get_text() for t in ax_p.get_legend().get_texts()]
    assert any(s.startswith("linear motor") for s in labels)
    assert any(s.startswith("rotary motor") for s in labels)


def test_every_study_title_says_which_run_it_is(grid_rows):
    """Issue 8: the round (mass, preset), tray friction, linkage stiffness and supply."""
    from rammer_mj.studies.labels import identity

    study, rows = grid_rows
    title = study_figure(study, rows).axes[0].get_title()
    for words in ("152mm round 43.5 kg", "tray friction f = 0.15", "k_RAM = 200 kN/m",
                  "supply 3.9 MPa"):
        assert words in title, title
    # what a study varies is on its axes, not in its identity
    cfg = study.base
    assert "tray friction" not in identity(cfg, ["mechanics.tray_friction"])
    assert "supply 3.9" not in identity(cfg, ["source.pressure_mean"])
    assert "pulsation ± 0.2 MPa" in identity(cfg, ["source.pressure_mean"])
