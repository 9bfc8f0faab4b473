"""rammer-mj: a physics model of the hydraulic rammer of the 152 mm SPH Mod. 77.

Public API::

    import rammer_mj
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": 45})
    model = rammer_mj.build_model(cfg)            # mujoco.MjModel
    result = rammer_mj.run_trial(cfg)             # or engine="reference"
    result.summary["v_shell_end"], result["v_shell"]
    # a result no device gives (unstable step, energy from nothing): rammer_mj.GuardError
    report = rammer_mj.inspect("inspection.toml", out="runs/insp")   # identify a gun, judge it
    best = rammer_mj.optimize("OPT.toml", out="runs/opt")     # design keys for every case

SI units throughout (m, kg, s, N, Pa, m³/s); elevation in degrees.
"""

from .config import PARAMS, Config, ConfigError, load_config
from .guards import GuardError
from .inspection import inspect
from .model import MODEL_PATH, build_model, build_spec
from .optimize import optimize  # the function; the package stays importable by name
from .results import COLUMNS, TABLE1_SEPARATE_PROJECTILE, TrialResult, verdict
from .simulation import REASONS, Simulation, run_trial
from .stability import check_timestep, resolve_timestep, step_limits
from .sweep import sweep  # the function; the module stays importable by name (importlib)

__version__ = "0.1.0"

__all__ = [
    "COLUMNS",
    "MODEL_PATH",
    "PARAMS",
    "REASONS",
    "TABLE1_SEPARATE_PROJECTILE",
    "Config",
    "ConfigError",
    "GuardError",
    "Simulation",
    "TrialResult",
    "build_model",
    "build_spec",
    "check_timestep",
    "inspect",
    "load_config",
    "optimize",
    "resolve_timestep",
    "run_trial",
    "step_limits",
    "sweep",
    "verdict",
]
