"""Issue 9 §2: a long accepted trial stays in bounded memory (a real process, its peak RSS).

The record keeps at most rammer_mj.guards.MAX_ROWS rows, doubling its stride beyond; the
steps between are checked by the guards and dropped.  To fill the bound within seconds the
test lowers MAX_ROWS to 5,000 (RAMMER_MJ_MAX_ROWS, read at import) and runs the default
cycle at 20 µs (192,500 steps): before, every step was kept as Python lists (~0.5 kB a
step, ~100 MB here; the issue's 600 s CLI ram reached 15.6 GB).  The peak RSS of the long
trial may exceed that of a 5,000-step one by at most 40 MB.
"""

import json
import os
import subprocess
import sys

_RUN = """
import json, resource, sys
from rammer_mj import load_config, run_trial
cfg = load_config(overrides={{"solver.timestep": {dt}, "solver.duration": {dur},
                             "control.mode": "cycle"}})
r = run_trial(cfg)
r.write(sys.argv[1], plot=False)
s = r.summary
print(json.dumps({{"rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "steps": s["steps"], "every": s["record_every"], "rows": len(r["t"]),
                  "reason": s["reason"], "warnings": s["warnings"],
                  "t_last": float(r["t"][-1])}}))
"""


def _peak(tmp_path, name, dt, dur):
    env = {**os.environ, "RAMMER_MJ_MAX_ROWS": "5000"}
    p = subprocess.run([sys.executable, "-c", _RUN.format(dt=dt, dur=dur), str(tmp_path / name)],
                       capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_a_long_trial_stays_in_bounded_memory(tmp_path):
    short = _peak(tmp_path, "short", 2e-5, 0.1)             # 5,000 steps: the bound, full
    long = _peak(tmp_path, "long", 2e-5, 6.0)               # a whole cycle, 192,500 steps
    assert short["every"] == 1 and short["rows"] == short["steps"] == 5000
    assert long["reason"] == "cycle complete" and long["steps"] > 150_000
    assert long["rows"] <= 5000 and long["every"] >= 32
    assert long["t_last"] > 3.8                               # the record spans the whole run
    assert any("keeps every" in w for w in long["warnings"])  # and says it is thinned
    assert long["rss_mb"] - short["rss_mb"] < 40, (short, long)
    # the files hold what was kept
    rows = (tmp_path / "long" / "timeseries.csv").read_text().count("\n") - 1
    assert rows == long["rows"]
