"""rammer-mj optimize: the problem file and the judging of a design (no simulation here).

Bad input is one line, exit status 2, nothing written; the constraints' violations and
what a missing (None) summary value means follow the definitions of optimize/evaluate.py.
"""

import math

import pytest

from rammer_mj.cli import main
from rammer_mj.config import ConfigError
from rammer_mj.optimize import load_problem
from rammer_mj.optimize.evaluate import OFFSET, Evaluation, case_violation, energy, judge
from rammer_mj.optimize.problem import Constraint

GOOD = """
[set]
"control.mode" = "ram"
[variables]
"source.pressure_mean" = [2.0e6, 5.0e6]
[cases]
"mechanics.elevation_deg" = [0, 30]
[[constraints]]
key = "v_shell_end"
max = 1.5
[objective]
minimize = "t_ram"
"""


def _write(tmp_path, text, name="opt.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p




def test_the_good_problem(tmp_path):
    p = load_problem(_write(tmp_path, GOOD))
    assert [v.key for v in p.variables] == ["source.pressure_mean"]
    assert p.cases == [{"mechanics.elevation_deg": 0.0}, {"mechanics.elevation_deg": 30.0}]
    assert p.base["solver.timestep"] == "auto"          # a study's default step
    assert p.objectives[0].terms == (("t_ram", 1.0),)
    # every trial states the same keys, so the store's study varies them all
    t = p.trial([3e6], p.cases[1])
    assert t == {"source.pressure_mean": 3e6, "mechanics.elevation_deg": 30.0}


BAD = [
    ("unknown key", GOOD.replace('"source.pressure_mean" = [', '"source.presure_mean" = ['),
     "source.presure_mean"),
    ("bounds reversed", GOOD.replace("[2.0e6, 5.0e6]", "[5.0e6, 2.0e6]"), "reversed"),
    ("outside the key's range", GOOD.replace("[2.0e6, 5.0e6]", "[2.0e6, 5.0e8]"),
     "outside what the key takes"),
    ("a constraint on a key not in the summary", GOOD.replace('key = "v_shell_end"',
                                                              'key = "v_shell_final"'),
     "not a summary key"),
    ("no objective", GOOD.replace('[objective]\nminimize = "t_ram"\n', ""), "no objective"),
    ("zero cases", GOOD.replace('"mechanics.elevation_deg" = [0, 30]',
                                '"mechanics.elevation_deg" = []'), "no values"),
    ("no cases at all", GOOD.replace('[cases]\n"mechanics.elevation_deg" = [0, 30]\n', ""),
     "zero operating cases"),
    ("a word constraint that cannot happen", GOOD.replace('key = "v_shell_end"\nmax = 1.5',
                                                          'key = "outcome"\nequals = "sat"'),
     "cannot happen"),
    ("a cycle key in ram mode", GOOD.replace('minimize = "t_ram"', 'minimize = "cycle_time"'),
     "control.mode"),
    ("a non-numeric variable", GOOD.replace('"source.pressure_mean" = [2.0e6, 5.0e6]',
                                            'motor = [0, 1]'), "not a numeric key"),
]


@pytest.mark.parametrize("why,text,says", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, why, text, says):
    prob = _write(tmp_path, text)
    out = tmp_path / "out"
    code = main(["optimize", str(prob), "--out", str(out), "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert says in err
    assert "Traceback" not in err
    assert not out.exists()


def test_a_missing_problem_file_is_one_line(tmp_path, capsys):
    assert main(["optimize", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_folder_of_other_files_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    code = main(["optimize", str(_write(tmp_path, GOOD)), "--out", str(out)])
    assert code == 2
    assert "other files" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


# -- judging a case's row ----------------------------------------------------------------

def _row(**kw):
    base = {"error": None, "rammed": True, "outcome": "seated", "v_shell_end": 1.5,
            "retention_margin": 2.0, "p1_max": 3e6}
    return {**base, **kw}


def test_a_maximum_misses_by_its_relative_excess():
    c = Constraint("p1_max", hi=4e6)
    assert case_violation(c, _row(p1_max=3e6)) == 0.0
    assert case_violation(c, _row(p1_max=5e6)) == pytest.approx(0.25)


def test_table1_with_a_margin_is_the_band_narrowed_at_both_ends():
    c = Constraint("v_shell_end", table1=True, margin=0.2)      # projectile: 0.3–3 m/s
    assert case_violation(c, _row(v_shell_end=0.5)) == 0.0
    assert case_violation(c, _row(v_shell_end=2.8)) == 0.0
    assert case_violation(c, _row(v_shell_end=0.4)) == pytest.approx(0.1 / 2.7)
    assert case_violation(c, _row(v_shell_end=3.0)) == pytest.approx(0.2 / 2.7)


def test_what_a_missing_value_means():
    m = Constraint("retention_margin", lo=1.5)
    # seated at j ≤ 0: nothing pulls the shell out, the margin is unbounded and holds
    assert case_violation(m, _row(retention_margin=None)) == 0.0
    # not rammed: there is no margin, the constraint misses
    assert case_violation(m, _row(retention_margin=None, rammed=False,
                                  outcome="not rammed")) == 1.0
    # ram mode (no outcome): no margin either
    assert case_violation(m, _row(retention_margin=None, outcome=None)) == 1.0
    # a velocity that does not exist misses; a failed trial misses every constraint
    assert case_violation(Constraint("v_shell_end", hi=2.0), _row(v_shell_end=None)) == 1.0
    assert case_violation(Constraint("outcome", equals="seated"), {"error": "boom"}) == 1.0


def test_energy_ranks_every_feasible_design_before_every_infeasible_one(tmp_path):
    p = load_problem(_write(tmp_path, GOOD))
    good = [_row(v_shell_end=1.4, t_ram=9.0), _row(v_shell_end=1.2, t_ram=8.0)]
    bad = [_row(v_shell_end=1.6, t_ram=0.5), _row(v_shell_end=1.0, t_ram=0.4)]
    js, v, misses = judge(p, good)
    assert v == 0.0 and js == [9.0]                         # the worst case over the cases
    jb, vb, mb = judge(p, bad)
    assert vb == pytest.approx(0.1 / 1.5) and mb[p.constraints[0].text()] == [0]
    e_good = Evaluation(0, (3e6,), "de", good, js, v, misses)
    e_bad = Evaluation(1, (4e6,), "de", bad, jb, vb, mb)
    assert energy(e_good) == 9.0 < energy(e_bad) == pytest.approx(OFFSET + 0.1 / 1.5)
    # an ε bound on a second objective is one more violation
    e_good.objectives = [9.0, 2.0]
    assert energy(e_good, 0, eps=1.0) == pytest.approx(OFFSET + 1.0)
    assert math.isfinite(energy(e_good, 0, eps=2.5)) and energy(e_good, 0, eps=2.5) == 9.0


def test_an_objective_without_a_value_is_a_violation(tmp_path):
    p = load_problem(_write(tmp_path, GOOD))
    js, v, _ = judge(p, [_row(v_shell_end=1.0, t_ram=None, rammed=False), _row(t_ram=1.0)])
    assert js == [None] and v >= 1.0


def test_a_problem_dict_gives_the_same_refusals():
    from rammer_mj.optimize import problem_from_dict

    with pytest.raises(ConfigError, match="no design variables"):
        problem_from_dict({"cases": {"mechanics.elevation_deg": [0]},
                           "objective": {"minimize": "t_ram"}})


def test_cases_as_a_list_and_as_seeded_draws_crossed_with_a_grid(tmp_path):
    listed = GOOD.replace('[cases]\n"mechanics.elevation_deg" = [0, 30]\n',
                          '[[case]]\nmotor = "rotary"\n"mechanics.elevation_deg" = 10\n'
                          '[[case]]\nmotor = "linear"\n')
    p = load_problem(_write(tmp_path, listed))
    assert p.cases == [{"motor": "rotary", "mechanics.elevation_deg": 10.0}, {"motor": "linear"}]
    drawn = GOOD.replace('"mechanics.elevation_deg" = [0, 30]',
                         'motor = ["linear", "rotary"]\n[cases.monte_carlo]\nsamples = 3\n'
                         'seed = 4\n"mechanics.tray_friction" = "uniform(0.1, 0.2)"')
    a = load_problem(_write(tmp_path, drawn, "a.toml"))
    b = load_problem(_write(tmp_path, drawn, "b.toml"))
    assert len(a.cases) == 6 and a.cases == b.cases                 # seeded: the same draws
    assert [c["motor"] for c in a.cases] == ["linear"] * 3 + ["rotary"] * 3
    f = [c["mechanics.tray_friction"] for c in a.cases]
    assert f[:3] == f[3:] and all(0.1 <= x <= 0.2 for x in f)       # the same draws per motor
    # a draw outside the key's range is refused as sweep refuses it
    with pytest.raises(ConfigError, match="outside the key's range"):
        load_problem(_write(tmp_path, drawn.replace("uniform(0.1, 0.2)", "normal(-0.5, 0.1)"),
                            "c.toml"))
