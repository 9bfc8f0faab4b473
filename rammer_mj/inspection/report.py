"""report.html: the inspection on one A4 page, for the record.

Self-contained (the figures are embedded), printable: ``@page`` A4 with 10 mm
margins, sizes in mm, nothing that needs a screen.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping
from typing import Any

from .display import ci_text, shown, symbol, value_text
from .units import LABELS

__all__ = ["render_report"]

_STATUS = {"pass": ("PASS", "#2ca02c"), "fail": ("FAIL", "#d62728"),
           "incomplete": ("INCOMPLETE", "#e69f00")}

_CSS = """
@page { size: A4; margin: 9mm 10mm; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 7.6pt; color: #111;
       margin: 0; width: 190mm; }
h1 { font-size: 12pt; margin: 0 0 1mm 0; }
h2 { font-size: 8.6pt; margin: 2.2mm 0 0.8mm 0; border-bottom: 0.3mm solid #888; }
.meta { color: #444; font-size: 7pt; }
.banner { border: 0.6mm solid; border-radius: 1.5mm; padding: 1.2mm 2.5mm; margin: 1.5mm 0;
          display: flex; gap: 3mm; align-items: center; }
.banner b { font-size: 13pt; }
.row { display: flex; gap: 3mm; align-items: flex-start; }
.col { flex: 1 1 0; min-width: 0; }
table { border-collapse: collapse; width: 100%; }
th, td { padding: 0.35mm 1mm; text-align: right; border-bottom: 0.15mm solid #ddd;
         white-space: nowrap; }
th { background: #f0f0f0; font-weight: 600; }
td.l, th.l { text-align: left; }
img { width: 100%; display: block; }
ul { margin: 0.5mm 0 0 4mm; padding: 0; }
li { margin: 0.2mm 0; }
.warn { color: #8a5a00; }
.bad { color: #d62728; font-weight: 600; }
.good { color: #2ca02c; }
.small { font-size: 6.6pt; color: #444; }
"""


def _img(png: bytes, alt: str) -> str:
    return (f'<img alt="{html.escape(alt)}" src="data:image/png;base64,'
            f'{base64.b64encode(png).decode("ascii")}">')


def _e(x: Any) -> str:
    return html.escape(str(x))


def _param_table(doc: Mapping[str, Any]) -> str:
    flagged = {f["parameter"] for f in doc["identifiability"] if f["problem"] != "correlated"}
    rows = []
    for key, p in doc["parameters"].items():
        unit, _ = shown(key)
        lo, hi = p["ci95"]
        lo = float("inf") if lo is None else lo
        hi = float("inf") if hi is None else hi
        ci = ci_text(key, lo, hi, p["value"])
        cls = ' class="warn"' if key in flagged else ""
        rows.append(
            f"<tr{cls}><td class=l>{_e(symbol(key))}</td>"
            f"<td><b>{value_text(key, p['value'])}</b></td><td>{_e(ci)}</td>"
            f"<td>{value_text(key, p['stage1'])}</td><td>{value_text(key, p['start'])}</td>"
            f"<td class=l>{_e(unit)}</td></tr>")
    return ("<table><tr><th class=l>param.</th><th>fitted</th><th>95 % interval</th>"
            "<th>stage 1</th><th>start</th><th class=l>unit</th></tr>" + "".join(rows)
            + "</table>")


def _elevation_table(v: Mapping[str, Any]) -> str:
    seat = v.get("seating_modelled")
    head = ("<tr><th>elev.</th><th>v_end</th><th>95 % of draws</th><th>P(in band)</th>"
            "<th class=l>Table 1</th>" + ("<th class=l>outcome</th><th>margin</th>" if seat
                                          else "") + "</tr>")
    rows = []
    for r in v["elevations"]:
        span = "—" if r["v_end_p2_5"] is None else \
            f"{r['v_end_p2_5']:.3f}–{r['v_end_p97_5']:.3f}"
        vend = "not rammed" if r["v_end"] is None else f"{r['v_end']:.3f} m/s"
        cls = "good" if r["verdict"] == "within" else "bad"
        cells = (f"<td>{r['elevation_deg']:g}°</td><td>{vend}</td><td>{span}</td>"
                 f"<td>{r['p_inside']:.2f}</td><td class='l {cls}'>{_e(r['verdict'])}</td>")
        if seat:
            m = r.get("retention_margin")
            cells += (f"<td class=l>{_e(r.get('outcome'))}</td>"
                      f"<td>{'—' if m is None else f'{m:.2f}'}</td>")
        rows.append(f"<tr>{cells}</tr>")
    return "<table>" + head + "".join(rows) + "</table>"


def _rms_lines(doc: Mapping[str, Any]) -> str:
    """One line per run: each signal's residual RMS in units of its noise, and where σ is from."""
    out = []
    for run, sigs in doc["residual_rms"].items():
        parts = [f"{_e(LABELS[sig])} {d['rms_over_sigma']:.2f} ({d['samples']}, σ "
                 f"{_e(d['noise_source'].replace('estimated from the data', 'estimated'))})"
                 for sig, d in sigs.items()]
        out.append(f"<li><b>{_e(run)}</b>: " + "; ".join(parts) + "</li>")
    return "<ul class=small>" + "".join(out) + "</ul>"


def render_report(doc: Mapping[str, Any], figures: Mapping[str, bytes]) -> str:
    """The page (HTML text) for ``inspection.json``'s content and the PNG figures."""
    v = doc["verdict"]
    word, colour = _STATUS[doc["status"]]
    if doc["status"] == "pass" and doc["warnings"]:
        word, colour = "PASS, WITH WARNINGS", "#e69f00"
    runs = "; ".join(f"{r['name']} ({r['kind']}, {r['elevation_deg']:g}°, {r['motor']}, "
                     f"{', '.join(r['signals'])})" for r in doc["runs"])
    fit = doc["fit"]
    crit = "".join(
        f"<li><b>{_e(name)}</b>: {_e(c['status'])} — {_e(c['rule'])}"
        + (f"; <span class=bad>{_e('; '.join(c['failed']))}</span>" if c.get("failed") else "")
        + (f" ({_e(c['why'])})" if c.get("why") else "") + "</li>"
        for name, c in v["criteria"].items())
    flags = "".join(f"<li class={'warn' if f['severity'] == 'warning' else 'small'}>"
                    f"{_e(f['message'])}</li>" for f in doc["identifiability"])
    other = [w for w in doc["warnings"] if w not in {f["message"] for f in doc["identifiability"]}]
    warns = "".join(f"<li class=warn>{_e(w)}</li>" for w in other)
    run_figs = [k for k in figures if k.startswith("fit_")]
    fig_cols = "".join(f'<div class=col>{_img(figures[k], k)}</div>' for k in run_figs)
    verdict_fig = _img(figures["verdict.png"], "velocity over elevation") \
        if "verdict.png" in figures else "<p>no elevations judged</p>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{_e(doc['title'])}: inspection report</title>
<style>{_CSS}</style></head>
<body>
<h1>{_e(doc['title'])}</h1>
<div class=meta>Rammer inspection · {_e(doc['created'])} · rammer-mj {_e(doc['rammer_mj'])} ·
{_e(doc['inspection'])}<br>Runs: {_e(runs)}</div>
<div class=banner style="border-color:{colour}"><b style="color:{colour}">{_e(word)}</b>
<span>{_e(doc['reason'])}</span></div>
<div class=row>
<div class=col style="flex:1.05">
<h2>Fitted parameters (stage 2) with the paper's closed-form estimates (stage 1)</h2>
{_param_table(doc)}
<div class=small>Residual scale s² = {fit['residual_scale']:.3g} (1: the traces fit to their
noise); {fit['evaluations']} evaluations, {fit['jacobians']} Jacobians,
step {fit['timestep_s'] * 1e3:.3g} ms, {fit['wall_s']:.0f} s on {fit['workers']} worker(s).</div>
<h2>Acceptance</h2><ul>{crit}</ul>
{f"<h2>What these measurements do not settle</h2><ul>{flags}</ul>" if flags else ""}
{f"<h2>Warnings</h2><ul>{warns}</ul>" if warns else ""}
</div>
<div class=col style="flex:0.95">
<h2>Predicted end-position velocity over elevation</h2>
{verdict_fig}
{_elevation_table(v)}
</div>
</div>
<h2>Measured (grey) against fitted, and the residuals in units of the noise (right)</h2>
<div class=row>{fig_cols}</div>
<h2>Residual RMS per signal, in units of its noise (samples, where σ is from)</h2>
{_rms_lines(doc)}
</body></html>
"""
