"""Make the example inspection data set: offload.csv and ram.csv from truth.toml and sensors.toml.

    python examples/inspection/make_data.py

The off-load run is the paper's b_D condition (no shell, to the front stop); the ram is
`rammer-mj trial --config truth.toml --set mechanics.elevation_deg=20 --measure sensors.toml`
(its measured.csv is ram.csv).  Both at the paper's step, 1e-4 s: the "real" gun is simulated
finer than the fit will simulate it.
"""

from pathlib import Path

import rammer_mj
from rammer_mj.inspection import load_sensors, measure, measured_csv

HERE = Path(__file__).resolve().parent


def main() -> None:
    truth = rammer_mj.load_config(HERE / "truth.toml")
    sensors = load_sensors(HERE / "sensors.toml")
    for name, offload, elevation in (("offload", True, 0.0), ("ram", False, 20.0)):
        cfg = truth.replace({"mechanics.elevation_deg": elevation, "solver.timestep": 1e-4})
        result = rammer_mj.run_trial(cfg, offload=offload)
        kind = "off-load (no shell)" if offload else "ram with the 152 mm shell"
        comment = (f"example inspection data set: {kind} at {elevation:g}°, made by make_data.py "
                   "from truth.toml with sensors.toml\nt = 0 is the distributor opening")
        text = measured_csv(measure(result.series, sensors), sensors, comment)
        (HERE / f"{name}.csv").write_text(text, encoding="utf-8")
        print(f"{name}.csv: {result.summary['reason']} at {result.summary['t_end']:.3f} s")


if __name__ == "__main__":
    main()
