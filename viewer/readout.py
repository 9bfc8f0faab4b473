"""The HTML the viewer shows in words: status line, result table, playback clock.

The result table reads a trial's summary with ``.get``: a key a summary does
not carry (yet: the cycle's ``outcome``, ``suspect``, seating depth …) is a
row left out, not an error, so the viewer follows the summary as it grows.
A run with warnings is never shown as a clean pass: its verdict is amber,
marked "suspect", with the warnings beside it.  Colours are
:mod:`rammer_mj.signals`' (the same as the plot files').
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

from rammer_mj import table1
from rammer_mj.signals import AMBER, GREY, OUTCOME_COLOURS, VERDICT_COLOURS

__all__ = ["clock_html", "identity", "is_suspect", "outcome_colour", "outcome_line",
           "readout_html", "status_html", "verdict_colour", "verdict_line"]

_STATUS = {"info": ("#495057", ""), "error": ("#c92a2a", "⚠ "), "busy": ("#1864ab", "⏳ "),
           "ok": ("#2b8a3e", ""), "warn": ("#d9480f", "")}


def status_html(text: str, kind: str = "info") -> str:
    colour, icon = _STATUS.get(kind, _STATUS["info"])
    return (f'<div id="rammer-status" data-kind="{kind}" style="padding:0 0.75em 0.5em;'
            f'font-size:0.85em;color:{colour};overflow-wrap:anywhere">'
            f"{icon}{html.escape(text)}</div>")


def verdict_colour(verdict: str | None) -> str:
    return VERDICT_COLOURS.get(verdict or "", GREY)


def is_suspect(s: dict[str, Any]) -> bool:
    """A run to look at before believing: flagged so, or carrying warnings."""
    if "suspect" in s:
        return bool(s["suspect"])
    return bool(s.get("warnings"))


def _num(s: dict, key: str, fmt: str, unit: str, scale: float = 1.0) -> str | None:
    v = s.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return f"{v * scale:{fmt}} {unit}".rstrip()


def _verdict(s: dict) -> str:
    v = str(s.get("verdict", "—"))
    suspect = is_suspect(s)
    colour = AMBER if suspect and v == "within" else verdict_colour(v)
    word = (f'<span class="verdict" data-verdict="{html.escape(v)}" style="color:{colour};'
            f'font-weight:700">{html.escape(v)}</span>')
    if suspect:
        word += (f' <span class="suspect" style="color:{AMBER};font-weight:700">suspect</span>')
    if not s.get("rammed", True) and s.get("reason"):
        t_end = s.get("t_end")
        at = f" at {t_end:.3f} s" if isinstance(t_end, (int, float)) else ""
        word += f" ({html.escape(str(s['reason']))}{at})"
    return word


def outcome_colour(s: dict) -> str:
    """The outcome's colour as ram.png gives it: a suspect seated shell is amber, not green."""
    o = s.get("outcome")
    if is_suspect(s) and o == "seated":
        return AMBER
    return OUTCOME_COLOURS.get(o, GREY)


def _outcome(s: dict) -> str | None:
    if s.get("outcome") is None:        # a ram (control.mode = "ram") has none
        return None
    o = s["outcome"]
    colour = outcome_colour(s)
    return (f'<span class="outcome" data-outcome="{html.escape(str(o))}" style="color:{colour};'
            f'font-weight:700">{html.escape(str(o if o is not None else "—"))}</span>')


def _peaks(s: dict) -> str | None:
    p1, p2 = s.get("p1_max"), s.get("p2_max")
    if not all(isinstance(p, (int, float)) for p in (p1, p2)):
        return None
    return f"{p1 / 1e6:.2f} / {p2 / 1e6:.2f} MPa"


def _margin(s: dict) -> str | None:
    v = s.get("retention_margin")
    if v is None and "retention_margin" in s:
        # none for j ≤ 0 (nothing pulls a seated shell out), or nothing seated to hold
        seated = isinstance(s.get("f_retention"), (int, float)) and s.get("s_max")
        return "— (level tray)" if seated else "—"
    return None if not isinstance(v, (int, float)) else f"{v:.2f}×"


def _reversal(s: dict) -> str | None:
    t = _num(s, "t_reverse", ".3f", "s")
    if t is None:
        return None
    cause = s.get("reverse_cause")
    return f"{t} ({html.escape(str(cause))})" if cause else t


def _cycle(s: dict) -> str | None:
    t = _num(s, "cycle_time", ".3f", "s")
    if t is None and s.get("outcome") is not None:
        return f"not complete ({html.escape(str(s.get('reason')))})"
    return t


def _cavitation(s: dict) -> str | None:
    if "cavitation" not in s:
        return None
    return '<b style="color:#c92a2a">YES</b>' if s["cavitation"] else "no"


def _supply(s: dict) -> str | None:
    return _num(s, "q_supply_mean", ".3f", "L/s", 1e3)


# (row name, formatter of a summary): None from a formatter leaves the cell "—",
# and a row whose cells are all None is not shown.
ROWS: tuple[tuple[str, Callable[[dict], str | None]], ...] = (
    ("Outcome", _outcome),
    ("Verdict (Table 1)", _verdict),
    ("Time to ram", lambda s: _num(s, "t_ram", ".3f", "s")),
    ("Shell velocity at end", lambda s: _num(s, "v_shell_end", ".3f", "m/s")),
    ("Seating depth", lambda s: _num(s, "s_max", ".1f", "mm", 1e3)),
    ("Retention force", lambda s: _num(s, "f_retention", ".2f", "kN", 1e-3)),
    ("Retention margin", _margin),
    ("Band force peak", lambda s: _num(s, "f_band_max", ".2f", "kN", 1e-3)),
    ("Reversal at", _reversal),
    ("Held thrust", lambda s: _num(s, "f_held", ".2f", "kN", 1e-3)),
    ("Cycle time", _cycle),
    ("Oil per cycle", lambda s: _num(s, "oil_cycle", ".2f", "L", 1e3)),
    ("Mean supply flow", _supply),
    ("Cavitation", _cavitation),
    ("p1 / p2 peak", _peaks),
)


def identity(cfg: Any) -> str:
    """Which round, tray and supply a run is (issue 8: every readout says so)."""
    def get(key: str, default: Any = None) -> Any:
        try:
            return cfg[key]
        except Exception:  # noqa: BLE001 - a key this configuration does not have
            return default

    mass = get("ammunition.projectile_mass")
    preset = get("ammunition.preset")
    round_ = f"{mass:g} kg" if isinstance(mass, (int, float)) else "?"
    if preset and preset != "custom":
        round_ = f"{preset.replace('mm', ' mm')} ({round_})"
    parts = [f"round {round_}", f"f = {get('mechanics.tray_friction', float('nan')):g}",
             f"k_RAM = {get('mechanics.linkage_stiffness', float('nan')) / 1e3:g} kN/m",
             f"supply {get('source.pressure_mean', float('nan')) / 1e6:g} MPa"]
    mode = get("control.mode")
    if mode == "ram":
        parts.append("ram only")
    elif mode == "cycle":
        flick = get("control.reverse_position")
        parts.append("cycle, pressure switch" if flick is None
                     else f"cycle, flick at x_r = {flick:g} m")
    return ", ".join(parts)


def verdict_line(s: dict) -> tuple[str, str]:
    """(the Table 1 verdict in words, its colour): ram.png's words; suspect is amber."""
    lo, hi = s.get("table1_band") or (None, None)
    band = f" ({lo:g}–{hi:g} m/s)" if lo is not None else ""
    v = s.get("verdict")
    if s.get("rammed") and isinstance(s.get("v_shell_end"), (int, float)):
        text = f"Table 1: {v}{band}, {s['v_shell_end']:.2f} m/s at the end position"
    else:
        text = f"Table 1: not rammed ({s.get('reason')})"
    colour = verdict_colour(v)
    if is_suspect(s):
        text += " — SUSPECT (warnings)"
        if v in ("within", "marginal"):
            colour = AMBER
    return text, colour


def outcome_line(s: dict) -> tuple[str, str] | None:
    """(the cycle's outcome in words, its colour), None for a ram: ram.png's words."""
    if s.get("outcome") is None:
        return None
    text = str(s.get("outcome_detail") or s["outcome"])
    text = text[:1].upper() + text[1:]
    return text, outcome_colour(s)


def readout_html(current: Any, previous: Any = None) -> str:
    """The result table for the current run (and the previous one beside it)."""
    if current is None:
        return ('<div id="rammer-readout" style="padding:0 0.75em;font-size:0.85em;'
                'color:#868e96">No ram yet: press Ram.</div>')
    runs = [r for r in (current, previous) if r is not None]
    th = "text-align:left;font-weight:600;padding:1px 6px 1px 0"
    head = (f'<tr><th style="{th}"></th><th style="{th}">this run<br>'
            f'<span style="font-weight:400">{html.escape(current.label)}</span></th>')
    if previous is not None:
        head += (f'<th style="{th};opacity:0.7">previous<br><span style="font-weight:400">'
                 f"{html.escape(previous.label)}</span></th>")
    head += "</tr>"
    rows = []
    for name, fmt in ROWS:
        cells = [fmt(r.summary) for r in runs]
        if all(c is None for c in cells):
            continue
        row = f'<tr><td style="padding:1px 6px 1px 0;color:#868e96">{name}</td>'
        for i, c in enumerate(cells):
            attr = f' data-field="{name}"' if i == 0 else ""
            style = "padding:1px 6px 1px 0" + (";opacity:0.7" if i else "")
            row += f'<td{attr} style="{style}">{c if c is not None else "—"}</td>'
        rows.append(row + "</tr>")
    s = current.summary
    banner = []
    for line in (outcome_line(s), verdict_line(s)):
        if line is not None:
            banner.append(f'<div class="headline" style="color:{line[1]};font-weight:700">'
                          f"{html.escape(line[0])}</div>")
    for w in s.get("warnings") or []:     # beside the verdict they make suspect
        banner.append(f'<div class="warnings" style="color:{AMBER};font-size:0.95em">⚠ '
                      f"{html.escape(str(w))}</div>")
    notes = [html.escape(identity(current.config))]
    kind = _kind(current.config)
    try:
        band = table1.band(kind)
        notes.append(f"Table 1, {html.escape(band.label)}: {html.escape(band.text())}.")
    except ValueError:
        pass
    note = "".join(f'<div style="color:#868e96;margin-top:2px">{n}</div>' for n in notes)
    verdict = html.escape(str(s.get("verdict", "")))
    suspect = ' data-suspect="yes"' if is_suspect(s) else ""
    outcome = f' data-outcome="{html.escape(str(s["outcome"]))}"' if "outcome" in s else ""
    return (f'<div id="rammer-readout" data-verdict="{verdict}"{suspect}{outcome} '
            f'style="padding:0 0.75em;font-size:0.85em"><div id="rammer-headline" '
            f'style="margin-bottom:4px">{"".join(banner)}</div><table style="border-collapse:'
            f'collapse">{head}{"".join(rows)}</table>{note}</div>')


def _kind(cfg: Any) -> str:
    try:
        return str(cfg["ammunition.kind"])
    except Exception:  # noqa: BLE001
        return "projectile"


def band_state(run: Any, k: int) -> str | None:
    """The driving band at sample ``k`` in words: its depth s in the cone and its force."""
    s = run.result.series
    if "force_band" not in s or "x_shell" not in s:
        return None
    try:
        depth = float(s["x_shell"][k]) - float(run.config["mechanics.ram_length"])
    except Exception:  # noqa: BLE001 - a configuration without the key
        return None
    if depth <= 0.0:
        return None
    return f"band {depth * 1e3:.1f} mm in the cone, {float(s['force_band'][k]) / 1e3:.2f} kN"


def clock_html(run: Any, t: float) -> str:
    if run is None:
        text = "t = 0.000 s"
    else:
        k = run.index(t)
        s = run.result.series
        text = f"t = {t:.3f} s of {run.t_end:.3f} s"

        def at(col: str, digits: int) -> str:
            v = round(float(s[col][k]), digits)
            return f"{v + 0.0:.{digits}f}"       # no "-0.000" for a body at rest

        if "x_shell" in s and "v_shell" in s:
            text += f" · shell {at('x_shell', 3)} m, {at('v_shell', 2)} m/s"
        if "x_rammer" in s:
            text += f" · rammer {at('x_rammer', 3)} m"
            if "v_rammer" in s:                  # its sign says which way it goes
                text += f", {at('v_rammer', 2)} m/s"
        if "distributor" in s:
            text += f" · distributor {s['distributor'][k]}"
        band = band_state(run, k)
        if band is not None:
            text += f" · {band}"
    return (f'<div id="rammer-clock" style="padding:0 0.75em 0.5em;font-size:0.8em;'
            f'font-variant-numeric:tabular-nums;color:#495057">{text}</div>')
