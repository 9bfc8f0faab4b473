"""What a sweep prints: the table of trials (small studies), then one summary per group.

Both motors over eight elevations are sixteen different rams; pooling them
("1.733 ± 0.193 m/s") hides both motors' trends.  The summary is per group of
the varied words and the keys other than the first numeric one (motor ×
friction × …), with the range over the swept key and the counts of each outcome
(seated, fell back, not rammed: MODEL.md §7d); a Monte Carlo study adds the
shares that fell back, were not rammed and lie outside Table 1, each with its
Wilson interval, per group too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..config import param
from .labels import identity, name, value_text
from .stats import FAILURES, OUTSIDE, group_summary, groups, share
from .study import Study

__all__ = ["group_keys", "print_report", "report_lines", "table_lines"]

MAX_TABLE_ROWS = 40


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:g}" if isinstance(v, float) else str(v)


def table_lines(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[str]:
    """One line per trial: its inputs, verdict, outcome, time, velocity, seating depth, peak
    p1, and any error or warning."""
    heads = ["#", *keys, "verdict", "outcome", "t_ram [s]", "v_end [m/s]", "s_max [mm]",
             "p1 max [MPa]", "note"]
    body = []
    for r in rows:
        cells = [str(r["index"]), *(_cell(r.get(k)) for k in keys)]
        if r.get("error"):
            cells += ["-", "-", "-", "-", "-", "-", "failed: " + r["error"][:70]]
        else:
            # a run with warnings is never shown as a clean verdict (README: suspect)
            verdict = r.get("verdict") or ""
            if r.get("suspect") or r.get("warnings"):
                verdict = f"{verdict} SUSPECT" if verdict else "SUSPECT"
            cells += [verdict, r.get("outcome") or "-",
                      f"{r['t_ram']:.3f}" if r.get("t_ram") is not None else "-",
                      f"{r['v_shell_end']:.3f}" if r.get("v_shell_end") is not None else "-",
                      f"{r['s_max'] * 1e3:.1f}" if r.get("s_max") is not None else "-",
                      f"{r['p1_max'] / 1e6:.2f}" if r.get("p1_max") is not None else "-",
                      "warnings: " + r["warnings"][:60] if r.get("warnings") else ""]
        body.append(cells)
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(heads)]
    out = ["  " + "  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True)).rstrip()]
    out += ["  " + "  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip()
            for b in body]
    return out


def group_keys(study: Study) -> tuple[str | None, list[str]]:
    """(the swept key, the keys that make groups) — the x axis of sweep.png and its lines."""
    distinct = {k: {repr(t.get(k)) for t in study.trials} for k in study.keys}
    varied = [k for k in study.keys if len(distinct[k]) > 1]
    if study.mode == "monte-carlo":
        return None, [k for k in varied if param(k).kind in ("choice", "bool")]
    numeric = [k for k in varied if param(k).kind in ("float", "optional")]
    x_key = numeric[0] if numeric else (varied[0] if varied else None)
    return x_key, [k for k in varied if k != x_key]


def _range(s: Mapping[str, float] | None, fmt: str, unit: str) -> str:
    if s is None:
        return "-"
    if s["min"] == s["max"]:
        return f"{s['min']:{fmt}} {unit}"
    return f"{s['min']:{fmt}}–{s['max']:{fmt}} {unit}"


def report_lines(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The printed report of a finished study (people's units)."""
    out: list[str] = [f"  {identity(study.base, study.keys)}"]
    if study.mode != "monte-carlo" and len(rows) <= MAX_TABLE_ROWS:
        out += table_lines(rows, study.keys)
    x_key, gkeys = group_keys(study)
    over = f" over {name(x_key)}" if x_key else ""
    for g, grows in groups(rows, gkeys).items():
        s = group_summary(grows)
        head = ", ".join(value_text(k, v) for k, v in zip(gkeys, g, strict=True)) or "all trials"
        verdicts = ", ".join(f"{v} {c}" for v, c in sorted(s["verdicts"].items())) or "none"
        if s["outcomes"]:
            verdicts += "; outcomes " + ", ".join(f"{o} {s['outcomes'][o]}" for o in
                                                  ("seated", *FAILURES) if o in s["outcomes"])
        extra = []
        if s["failed"]:
            extra.append(f"{s['failed']} failed")
        if s["warned"]:
            extra.append(f"{s['warned']} with warnings")
        out.append(f"  {head}: {s['n']} trials{over}; verdicts {verdicts}"
                   + (f"; {', '.join(extra)}" if extra else ""))
        if s["v_shell_end"] is not None:
            line = (f"    shell velocity {_range(s['v_shell_end'], '.3f', 'm/s')}, time to ram "
                    f"{_range(s['t_ram'], '.3f', 's')}, peak p1 "
                    f"{_range({k: v / 1e6 for k, v in s['p1_max'].items()}, '.2f', 'MPa')}")
            if study.mode == "monte-carlo":
                v = s["v_shell_end"]
                line = (f"    shell velocity {v['mean']:.3f} ± {v['sd']:.3f} m/s (min "
                        f"{v['min']:.3f}, max {v['max']:.3f}) over {s['rammed']} rammed trials")
            out.append(line)
        if study.mode == "monte-carlo":
            for o in FAILURES:     # none in ram mode: a ram has no outcome
                sh = s["shares"][o]
                if sh.n:
                    out.append(f"    {o:<16s} {sh.text()}")
            rammed = [r for r in grows if r.get("rammed") and r.get("engaged_at_end") is not None]
            if rammed:
                out.append("    still pushing    " + share(
                    rammed, lambda r: r["engaged_at_end"]).text()
                    + " of the rammed at the end position; the rest coast ahead")
            out.append("    outside Table 1  " + share(
                grows, lambda r: r.get("verdict") in OUTSIDE).text()
                + "; below, above or not rammed")
            marg = share(grows, lambda r: r.get("verdict") == "marginal")
            if marg.k:
                out.append(f"    marginal         {marg.text()}; inside some sources' limits")
    return out


def print_report(study: Study, rows: Sequence[Mapping[str, Any]]) -> None:
    for line in report_lines(study, rows):
        print(line)
