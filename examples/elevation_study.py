"""Elevation study: how the ram changes from 0° to 70° elevation, for both motors.

Run it as is from the repository (or anywhere rammer-mj is installed)::

    python examples/elevation_study.py            # results in rammer-runs/elevation-study
    python examples/elevation_study.py OUT_DIR

It runs 16 trials (8 elevations x 2 motors) in parallel processes, at
solver.timestep = "auto" (the largest accurate step), prints a table, and
writes OUT_DIR/results.csv, study.json, sweep.png (and results.parquet if
pyarrow is installed).  Running it again on the same folder
only runs what is missing (``resume=True``), so an interrupted study is
completed rather than repeated.  The same study from the shell::

    rammer-mj sweep --vary mechanics.elevation_deg=0:70:10 --vary motor=linear,rotary
"""

import sys
from pathlib import Path

import rammer_mj
from rammer_mj.studies import sweep


def main(out: Path) -> int:
    cfg = rammer_mj.load_config()  # the MODEL.md §5 defaults; try overrides={...}
    rows = sweep(
        cfg,
        {"mechanics.elevation_deg": "0:70:10", "motor": ["linear", "rotary"]},
        out=out,
        resume=True,      # keep what an earlier run of this script finished
    )                     # a Table: a list of row dicts (rows.to_pandas() for a DataFrame)
    lo, hi = rammer_mj.TABLE1_SEPARATE_PROJECTILE
    print(f"{'elevation':>9}  {'motor':6}  {'t_ram [s]':>9}  {'v_end [m/s]':>11}  verdict "
          f"(Table 1: {lo:g}-{hi:g} m/s)")
    for r in rows:
        if r["error"]:
            print(f"{r['mechanics.elevation_deg']:>8g}°  {r['motor']:6}  failed: {r['error']}")
        elif r["rammed"]:
            print(f"{r['mechanics.elevation_deg']:>8g}°  {r['motor']:6}  {r['t_ram']:9.3f}  "
                  f"{r['v_shell_end']:11.3f}  {r['verdict']}")
        else:
            print(f"{r['mechanics.elevation_deg']:>8g}°  {r['motor']:6}  not rammed: {r['reason']}")
    print(f"written {out}/results.csv and {out}/sweep.png")
    return 0


if __name__ == "__main__":  # the guard lets the worker processes import this file safely
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("rammer-runs/elevation-study")))
