"""The independent reference solution of MODEL.md §2–§3 and §7 (stiff ODE, exact mode switches).

This package proves the MuJoCo path right, so it shares no code with it (not
the ``hydraulics`` package, not the simulation, not ``results.make_result``):
every equation is re-derived here from MODEL.md, with the paper's equation
numbers, and the summary is computed from this engine's own dense solution.

The model is piecewise smooth.  Stops, the one-way retainer, Coulomb friction,
the push-only linkage, the vapour-pressure floor, the band in the forcing
cone, the control switches and the distributor's ramps switch the equations
of motion.  An implicit solver on a right-hand side with clamps or ``sign()``
can converge to a wrong answer, so this solver never sees one: the run is a
chain of *segments*.  Inside a segment the mode of every part is fixed and the
right-hand side is smooth; ``solve_ivp(method="Radau")`` integrates it with
terminal events on the boundaries of the mode, the event is located by root
finding on the dense output, and the integration restarts in the new mode from
the event state.

One idea per module:

- :mod:`.plant` — the smooth physics of every mode (§2, §3, §7a, §7c);
- :mod:`.valve` — the distributor's states, conductances linear in time;
- :mod:`.modes` — the modes of every part and the events that bound them;
- :mod:`.switching` — what each part does when an event fires;
- :mod:`.chain` — the segment chain (Radau between events), the stalled rule;
- :mod:`.sampling` — the series on the sample grid;
- :mod:`.summary` — the summary from the dense solution;
- :mod:`.run` — :func:`run_reference`.

End conditions (CYCLE.md): in ram mode "end position reached", "fell back",
"stroke stop", "stalled", "duration exceeded"; in cycle mode "cycle complete",
"stalled", "duration exceeded".
"""

from .plant import GRAVITY
from .run import run_reference
from .switching import ReferenceSolverError

__all__ = ["run_reference", "ReferenceSolverError", "GRAVITY"]
