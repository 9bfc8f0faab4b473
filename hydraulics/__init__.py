"""Hydraulic chamber models of the rammer's drives (MODEL.md §3), pure Python.

Each physical part is a small piece that can be used and tested alone:

- :mod:`hydraulics.orifice`: the regularised square-root orifice (eqs. 13, 14, 27, 28);
- :mod:`hydraulics.source`: the pulsating pressure source (eq. 15);
- :mod:`hydraulics.chamber`: a compressible oil volume with the vapour-pressure floor
  (eqs. 10, 11, 25, 26);
- :mod:`hydraulics.circuit`: the linear regenerative circuit (§3a) and the rotary
  motor with its distributor (§3b), which the simulation steps once per time step;
- :mod:`hydraulics.pump`, :mod:`hydraulics.accumulator`, :mod:`hydraulics.relief`,
  :mod:`hydraulics.supply`: the supply behind p_G (MODEL.md §8), a node at p_s fed by a
  pressure-compensated pump, buffered by a gas accumulator and capped by a relief valve;
- :mod:`hydraulics.valve`: the distributor's five paths as conductances ramping in
  time, and :mod:`hydraulics.reversal`: its positions and moves for the reversal and
  the return stroke (§7c: switching, the linear retract circuit, the rotary port
  swap, closed-centre neutral);
- :mod:`hydraulics.ported`: the stepper for any distributor position;
- :mod:`hydraulics.differential`: the original cylinder without regeneration (§8);
- :mod:`hydraulics.supplied`: a drive fed by the supply node, p_s as its p_G (§8).

SI units throughout; gauge pressures (tank = 0 Pa).  Nothing here knows MuJoCo.
"""

from .accumulator import Accumulator
from .chamber import Chamber
from .circuit import Circuit, LinearCircuit, RotaryCircuit
from .differential import DifferentialCircuit
from .distributor import Distributor
from .orifice import Orifice, orifice_flow
from .pump import CompensatedPump
from .relief import ReliefValve
from .source import PulsatingSource
from .supplied import circuit_from_config
from .supply import SupplyNode
from .valve import CLOSED, PATHS, ValveRamp

__all__ = [
    "CLOSED",
    "PATHS",
    "Accumulator",
    "ValveRamp",
    "Chamber",
    "CompensatedPump",
    "Circuit",
    "DifferentialCircuit",
    "Distributor",
    "LinearCircuit",
    "Orifice",
    "PulsatingSource",
    "ReliefValve",
    "RotaryCircuit",
    "SupplyNode",
    "circuit_from_config",
    "orifice_flow",
]
