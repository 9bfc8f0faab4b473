"""run_reference: one trial of the independent reference engine, as a TrialResult."""

from __future__ import annotations

import time

from ..config import Config
from ..results import TrialResult
from .chain import Run
from .sampling import sample
from .summary import summarise

__all__ = ["run_reference", "REASONS_RAM", "REASONS_CYCLE"]

REASONS_RAM = ("end position reached", "fell back", "stroke stop", "stalled", "duration exceeded")
REASONS_CYCLE = ("cycle complete", "stalled", "duration exceeded")


def run_reference(config: Config, *, offload: bool = False, rtol: float = 1e-9,
                  sample_dt: float | None = None) -> TrialResult:
    """Solve one trial of MODEL.md §2–§3 and §7 independently of MuJoCo (the accuracy reference).

    ``config["motor"]`` picks the linear motor (eqs. 8–14) or the rotary motor
    with rack and pinion (eqs. 17–28); the source is eq. 15.
    ``control.mode = "ram"`` ends at the end position (the paper's scope);
    ``"cycle"`` runs on through the seating, the reversal and the return
    (§7, CYCLE.md).  ``offload=True`` is the paper's off-load condition (no
    shell: the linkage never engages; the run ends on the rammer's front stop,
    "stroke stop", or at solver.duration), always in ram mode.

    Returns a :class:`~rammer_mj.results.TrialResult` (engine ``"reference"``)
    sampled on t_n = n·Δt (Δt = ``sample_dt`` or ``solver.timestep``) up to the
    end, with this engine's own summary (:mod:`.summary`); ``extra["events"]``
    lists every mode switch as ``(t, description)``, ``extra["impacts"]`` every
    stop the rammer hits as ``(t, "back" or "front", speed)``,
    ``extra["compression_at_end"]`` the linkage compression at t_ram.  Absolute tolerances are
    ~1e-12 m, 1e-10 m/s, 1e-3 Pa at rtol = 1e-9 and scale with ``rtol``.
    """
    if not 0.0 < rtol < 1e-3:
        raise ValueError(f"rtol = {rtol!r} must be in (0, 1e-3)")
    dt = config["solver.timestep"] if sample_dt is None else float(sample_dt)
    if not dt > 0.0:
        raise ValueError(f"sample_dt = {sample_dt!r} must be > 0")
    wall = time.perf_counter()
    run = Run(config, offload, rtol)
    segments, reason = run.solve()
    run.end_reason = reason
    assert reason in (REASONS_RAM if run.ram else REASONS_CYCLE), reason
    series = sample(run, segments, dt)
    summary, warnings = summarise(run, segments, reason, len(series["t"]))
    summary["warnings"] = warnings
    summary["config"] = config.to_dict()
    st = run.st
    extra = {
        "events": st.log,
        "impacts": st.impacts,
        "segments": len(segments),
        "wall_time": time.perf_counter() - wall,
        "rtol": rtol,
        # signed linkage compression x_r − x_s − δx at t_ram (engaged_at_end is its sign)
        "compression_at_end": (None if st.y_ram is None else
                               float(run.P.compression(st.y_ram)[0])),
    }
    return TrialResult(config, "reference", series, summary, extra)
