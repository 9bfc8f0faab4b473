"""The configuration keys of MODEL.md §5, §7 and §8: defaults, units, ranges and sources.

The table a configuration is checked against (:mod:`rammer_mj.config` reads and checks
one); ``rammer-mj keys`` prints it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["PARAMS", "Param"]


@dataclass(frozen=True)
class Param:
    key: str
    default: Any
    kind: str  # "float", "optional" (a float or none), "bool" or "choice"
    unit: str = ""
    source: str = ""
    doc: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False  # True: the bound itself is not allowed
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    words: tuple[str, ...] = ()  # a float key's words besides numbers ("auto" for the step)

    def range_text(self) -> str:
        if self.words:
            return " or ".join(f'"{w}"' for w in self.words) + " or " + \
                _number_range(self, f" {self.unit}" if self.unit else "")
        if self.kind == "choice":
            return "one of " + ", ".join(f'"{c}"' for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        unit = f" {self.unit}" if self.unit else ""
        if self.kind == "optional":
            return f'"none" or {_number_range(self, unit)}'
        return _number_range(self, unit)


def _number_range(p: Param, unit: str) -> str:
    if p.lo is not None and p.hi is not None:
        left = ">" if p.lo_open else "≥"
        right = "<" if p.hi_open else "≤"
        return f"a number {left} {p.lo:g} and {right} {p.hi:g}{unit}"
    if p.lo is not None:
        return f"a number {'>' if p.lo_open else '≥'} {p.lo:g}{unit}"
    if p.hi is not None:
        return f"a number {'<' if p.hi_open else '≤'} {p.hi:g}{unit}"
    return f"a finite number{unit}"


def _f(key, default, unit, source, doc, lo=None, hi=None, lo_open=False, hi_open=False):
    return Param(key, float(default), "float", unit, source, doc, lo, hi, lo_open, hi_open)


# MODEL.md §5, in its order.  Ranges are what the model can meaningfully take.
PARAMS: tuple[Param, ...] = (
    _f("mechanics.rammer_mass", 15.0, "kg", "paper", "rammer mass m_r", 0, 1e4, lo_open=True),
    _f("ammunition.projectile_mass", 43.5, "kg", "paper",
       "projectile mass m_s (default: the preset's)", 0, 1e4, lo_open=True),
    Param("ammunition.preset", "152mm", "choice", "", "paper (152 mm); 122 mm assumed",
          "calibre preset: sets the projectile mass unless it is given",
          choices=("152mm", "122mm", "custom")),
    Param("ammunition.kind", "projectile", "choice", "", "paper (Table 1)",
          "what is rammed: selects Table 1's velocity band",
          choices=("projectile", "charge", "unitary")),
    _f("mechanics.clearance", 0.020, "m", "paper", "clearance δx, rammer head to shell base",
       0, 0.5),
    _f("mechanics.linkage_stiffness", 2.0e5, "N/m", "assumed", "linkage stiffness k_RAM", 0, 1e9,
       lo_open=True),
    _f("mechanics.linkage_damping", 0.0, "N·s/m", "paper", "linkage damping c_RAM", 0, 1e6),
    _f("mechanics.tray_friction", 0.15, "", "assumed", "shell-tray friction coefficient f", 0, 1.0),
    _f("mechanics.elevation_deg", 0.0, "°", "input", "elevation angle j", -5, 75),
    Param("mechanics.rammer_weight", True, "bool", "", "decided",
          "include the rammer's own weight along the tray (false: eq. 8's forces, without it)"),
    _f("mechanics.ram_length", 1.65, "m", "assumed", "shell travel to the end position L_ram",
       0, 100, lo_open=True),
    # below 10 kPa is no hydraulic drive; more likely MPa typed for Pa
    _f("source.pressure_mean", 3.9e6, "Pa", "paper", "mean source pressure p_mean", 1e4, 1e8),
    _f("source.pressure_amplitude", 0.2e6, "Pa", "paper", "source pulsation amplitude", 0, 1e8),
    _f("source.pulsation_frequency", 15.0, "Hz", "paper", "source pulsation frequency f_p", 0, 1e4),
    _f("linear.piston_diameter", 0.050, "m", "assumed", "piston diameter D", 0, 1, lo_open=True),
    _f("linear.rod_diameter", 0.045, "m", "assumed", "rod diameter d", 0, 1, lo_open=True),
    _f("linear.stroke", 1.747, "m", "paper", "rammer stroke h", 0, 100, lo_open=True),
    _f("linear.damping", 1380.0, "N·s/m", "paper", "motor damping b_D", 0, 1e7),
    _f("linear.R1", 2.2e11, "Pa·s²/m⁶", "paper", "input resistance R1", 0, 1e18, lo_open=True),
    _f("linear.R2", 1.14e12, "Pa·s²/m⁶", "paper", "output resistance R2", 0, 1e18, lo_open=True),
    _f("linear.C01", 2e-11, "m³/Pa", "paper", "cap-side base capacity C01", 0, 1e-6, lo_open=True),
    _f("linear.C02", 2e-12, "m³/Pa", "paper", "rod-side base capacity C02", 0, 1e-6, lo_open=True),
    _f("linear.liquid_compressibility", 6.8e-10, "1/Pa", "paper", "liquid compressibility b_L",
       0, 1e-6),
    _f("rotary.displacement", 3.9e-5, "m³/rev", "paper", "motor displacement V_G", 0, 1e-1,
       lo_open=True),
    _f("rotary.damping", 0.04, "N·m·s/rad", "paper", "motor damping b_DM", 0, 1e5),
    _f("rotary.C1", 8e-12, "m³/Pa", "paper (exponent decided)", "inlet capacity C1", 0, 1e-6,
       lo_open=True),
    _f("rotary.C2", 6e-12, "m³/Pa", "paper (exponent decided)", "outlet capacity C2", 0, 1e-6,
       lo_open=True),
    _f("rotary.R1", 9.33e12, "Pa·s²/m⁶", "paper", "inlet resistance at full opening", 0, 1e18,
       lo_open=True),
    _f("rotary.R2", 1.23e12, "Pa·s²/m⁶", "paper", "outlet resistance at full opening", 0, 1e18,
       lo_open=True),
    _f("rotary.R1_start", 2.8e13, "Pa·s²/m⁶", "paper", "inlet resistance at the start", 0, 1e18,
       lo_open=True),
    _f("rotary.R2_start", 7.35e12, "Pa·s²/m⁶", "paper", "outlet resistance at the start", 0, 1e18,
       lo_open=True),
    _f("rotary.opening_time", 0.040, "s", "paper", "distributor opening time", 0, 10),
    _f("rotary.pinion_radius", 0.022, "m", "assumed", "pinion radius i (x_r = i·φ)", 0, 1,
       lo_open=True),
    _f("rotary.rotor_inertia", 1.0e-3, "kg·m²", "assumed", "rotor and pinion inertia", 0, 100,
       lo_open=True),
    _f("rotary.tank_pressure", 0.0, "Pa", "decided", "tank pressure p_T", -1e5, 1e7),
    _f("hydraulics.loss_Z1", 0.0, "m³/(s·Pa)", "paper", "loss coefficient Z1", 0, 1e-6),
    _f("hydraulics.loss_Z2", 0.0, "m³/(s·Pa)", "paper", "loss coefficient Z2", 0, 1e-6),
    _f("hydraulics.orifice_transition", 5e3, "Pa", "assumed", "orifice laminar transition p_cr",
       0, 1e6, lo_open=True),
    _f("hydraulics.vapour_pressure", -1e5, "Pa", "assumed", "vapour pressure floor (gauge)",
       -101325, 0),
    # "auto": the largest step the checks allow with a margin (rammer_mj.stability.auto_timestep)
    Param("solver.timestep", 1e-4, "float", "s", "paper", "time step Δt (\"auto\": the largest "
          "accurate step, see rammer_mj.stability)", 0, 0.01, lo_open=True, words=("auto",)),
    _f("solver.duration", 6.0, "s", "assumed", "longest trial t_max (a whole cycle, §7)", 0, 600,
       lo_open=True),
    Param("motor", "linear", "choice", "", "decided", "drive train", choices=("linear", "rotary")),
    # MODEL.md §7: seating in the forcing cone, control, reversal and return
    _f("seating.engraving_stiffness", 7.5e5, "N/m", "assumed",
       "band-cone hardening k_e (F_band = k_e·s while swaged)", 0, 1e10, lo_open=True),
    _f("seating.retention_ratio", 0.3, "", "assumed",
       "retention ratio η (pull-out hold η·k_e·s_p)", 0, 1),
    Param("control.mode", "cycle", "choice", "", "decided",
          "cycle: seat, reverse and return (§7); ram: stop at the end position (the paper)",
          choices=("cycle", "ram")),
    _f("control.reverse_pressure", 3.51e6, "Pa", "assumed",
       "pressure switch: reverse when p1 stays at or above this (default 0.9 × "
       "source.pressure_mean)", 0, 1e8, lo_open=True),
    _f("control.reverse_delay", 0.02, "s", "assumed",
       "pressure switch: how long p1 must stay above reverse_pressure", 0, 10),
    _f("control.arm_position", 0.8, "m", "assumed",
       "rammer position that arms the pressure switch", 0, 100),
    Param("control.reverse_position", None, "optional", "m", "assumed",
          "flick ramming: reverse when the rammer reaches this (none: pressure switch)",
          0, 100, lo_open=True),
    _f("control.hold_timeout", 1.0, "s", "assumed",
       "reverse anyway this long after arming", 0, 600, lo_open=True),
    _f("control.switch_time", 0.04, "s", "assumed",
       "distributor switching time, extend to retract", 0, 10),
    _f("control.home_position", 0.15, "m", "assumed",
       "rotary: distributor to neutral this far from the back stop", 0, 100),
    # ---- MODEL.md §8: the supply behind p_G, the original cylinder, capacities from volumes.
    # The supply.* defaults and how they were chosen: docs/supply.md (hydraulics.supply).
    *(
        Param("source.kind", "pressure", "choice", "", "decided",
              "pressure: eq. 15's ideal source; pump: the §8 supply node (pump, accumulator, "
              "relief valve) whose p_s feeds the circuits", choices=("pressure", "pump")),
        _f("supply.pump_flow", 4.5e-3, "m³/s", "assumed",
           "pump full-stroke delivery Q_max", 0, 1.0, lo_open=True),
        _f("supply.pump_ripple", 0.67, "", "assumed",
           "pump flow ripple a_p at source.pulsation_frequency (gives eq. 15's ±0.2 MPa)", 0, 1),
        _f("supply.compensator_pressure", 3.76e6, "Pa", "assumed",
           "pump compensator setting p_c (full delivery below)", 0, 1e8),
        _f("supply.compensator_band", 0.6e6, "Pa", "assumed",
           "pump compensator band Δp_c (no delivery at p_c + Δp_c)", 0, 1e8, lo_open=True),
        _f("supply.relief_pressure", 4.5e6, "Pa", "assumed",
           "relief valve cracking pressure p_rv", 0, 1e8, lo_open=True),
        _f("supply.relief_resistance", 1e8, "Pa·s/m³", "assumed",
           "relief valve override R_rv (passes q at p_rv + q R_rv)", 0, 1e15, lo_open=True),
        _f("supply.accumulator_volume", 0.5e-3, "m³", "assumed",
           "accumulator gas volume at precharge V_0 (0: none)", 0, 10.0),
        _f("supply.accumulator_precharge", 3.0e6, "Pa", "assumed",
           "accumulator precharge p_0 (gauge), below supply.relief_pressure", 0, 1e8,
           lo_open=True),
        _f("supply.polytropic_exponent", 1.4, "", "assumed",
           "accumulator gas polytropic exponent n (1 isothermal, 1.4 adiabatic N₂)", 1.0, 1.67),
        _f("supply.line_capacity", 1e-11, "m³/Pa", "assumed",
           "supply line capacity C_line (pipe and hose to the distributor)", 0, 1e-6,
           lo_open=True),
        Param("linear.circuit", "regenerative", "choice", "", "decided",
              "regenerative: §3a (rod side feeds the cap side); differential: the original "
              "cylinder (rod side to tank)", choices=("regenerative", "differential")),
        # C01 = b_L V01 + b_H V_H1 (the paper's definition), C02 likewise: given instead of C0x
        Param("linear.V01", None, "optional", "m³", "input",
              "cap-side pipe volume V01 (gives linear.C01 = b_L V01 + b_H V_H1)", 0, 10.0),
        Param("linear.V_H1", None, "optional", "m³", "input",
              "cap-side hose volume V_H1 (see linear.V01)", 0, 10.0),
        Param("linear.V02", None, "optional", "m³", "input",
              "rod-side pipe volume V02 (gives linear.C02 = b_L V02 + b_H V_H2)", 0, 10.0),
        Param("linear.V_H2", None, "optional", "m³", "input",
              "rod-side hose volume V_H2 (see linear.V02)", 0, 10.0),
        _f("linear.hose_compressibility", 2e-9, "1/Pa", "assumed",
           "hose compressibility b_H (oil and wall; ~3× b_L for a rubber hose)", 0, 1e-6),
    ),
    # ---- end of §8 keys
)

_BY_KEY = {p.key: p for p in PARAMS}
