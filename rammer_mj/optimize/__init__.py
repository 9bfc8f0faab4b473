"""Design optimisation: the linkage, clearance and drive that seat the shell in every case.

``rammer-mj optimize OPT.toml`` and :func:`optimize`: design variables (any
numeric configuration key with bounds) are searched by SciPy's differential
evolution, then polished, so that every operating case (a grid or a seeded
Monte Carlo of elevations, frictions, tolerance ends) meets the constraints on
its summary, minimising one objective — or two, traced as a Pareto front by
the ε-constraint method.  Every design's trials run on the studies' executor
and are kept in the folder's store as they finish, so ``--resume`` computes
nothing twice.  One idea a file:

- :mod:`.problem` reads and checks OPT.toml; :mod:`.quantities` the summary keys
  and their people's units;
- :mod:`.evaluate` a design's objectives and violations over its cases;
  :mod:`.batch` designs to trials on the executor, through the store;
- :mod:`.de` differential evolution and the polish; :mod:`.pareto` the
  ε-constraint sweep; :mod:`.robustness` the Monte Carlo at the optimum;
- :mod:`.outputs` the files and the report; :mod:`.plots` convergence.png and
  pareto.png; :mod:`.run` :func:`optimize`; :mod:`.cli` the command.

Python::

    import rammer_mj
    res = rammer_mj.optimize("examples/optimize/seat_both_motors.toml", out="runs/opt")
    res.feasible, res.x, res.best.objectives, res.robustness.any_fail.text()
"""

from .evaluate import Evaluation
from .problem import Constraint, Objective, Problem, Variable, load_problem, problem_from_dict
from .run import OptimizeResult, check_problem, optimize

__all__ = ["Constraint", "Evaluation", "Objective", "OptimizeResult", "Problem", "Variable",
           "check_problem", "load_problem", "optimize", "problem_from_dict"]
