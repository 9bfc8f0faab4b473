"""The coupled trial: MuJoCo steps the mechanics, the hydraulic circuit supplies the drive.

Each step: read the drive's position and velocity from MuJoCo, let the circuit
advance its pressures over the step (RK4 on the predicted path, see
:mod:`hydraulics.circuit`), apply its mean drive force (torque) as the
actuator's control, switch the linkage damper on while the linkage pushes,
and take one ``mj_step``.  Events end the trial (MODEL.md §1):

- ``end position reached``: x_s = L_ram (the ram's result, ``t_ram`` by cubic
  Hermite interpolation inside the step);
- ``fell back``: the shell, having left the retainer (by FALL_ARM = 50 µm),
  comes back onto it;
- ``stroke stop``: the rammer is on its front stop and the shell stops short;
- ``stalled``: rammer and shell both at rest for 50 ms;
- ``duration exceeded``: ``solver.duration`` reached.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from hydraulics import LinearCircuit, RotaryCircuit

from .config import Config, load_config
from .model import Handles, build_model
from .results import TrialResult, make_result
from .stability import check_timestep, resolve_timestep

__all__ = ["run_trial", "Simulation", "REASONS"]

REASONS = ("end position reached", "fell back", "stroke stop", "stalled", "duration exceeded")

_REST_SPEED = 1e-4       # m/s: below this both bodies count as at rest
_REST_TIME = 0.05        # s: how long at rest before "stalled"
_CHECK_EVERY = 10        # steps between the slower event checks
_CHUNK = 2000            # steps between progress reports
FALL_ARM = 5e-5          # m: the shell has left the retainer (both engines use it)
FALL_FIRE = 1e-5         # m: ... and is back on it


def _hermite_root(x0, v0, x1, v1, dt, target):
    """Time τ in [0, dt] at which the cubic Hermite path x(τ) reaches ``target``."""
    lo, hi = 0.0, dt
    for _ in range(60):
        tau = 0.5 * (lo + hi)
        s = tau / dt
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        x = h00 * x0 + h10 * dt * v0 + h01 * x1 + h11 * dt * v1
        if x < target:
            lo = tau
        else:
            hi = tau
    return 0.5 * (lo + hi)


class Simulation:
    """One trial's MuJoCo model, data and hydraulic circuit.

    ``offload=True`` is the paper's off-load condition (§6 item 7): no shell,
    the linkage spring and damper are off and the shell stays on its retainer;
    the trial runs until the rammer reaches its front stop.
    """

    def __init__(self, config: Config | None = None, *, offload: bool = False):
        self.config = cfg = config if config is not None else load_config()
        self.limits = check_timestep(cfg)
        self.offload = offload
        self.model = build_model(cfg)
        self.data = mujoco.MjData(self.model)
        self.handles = Handles(self.model)
        self.rotary = cfg["motor"] == "rotary"
        self.circuit = (RotaryCircuit if self.rotary else LinearCircuit).from_config(cfg)

    def run(self, progress: Callable[[float, float], None] | None = None) -> TrialResult:
        cfg, m, d, hd, circuit = self.config, self.model, self.data, self.handles, self.circuit
        dt = cfg["solver.timestep"]
        t_max = cfg["solver.duration"]
        L = cfg["mechanics.ram_length"]
        dx = cfg["mechanics.clearance"]
        h = cfg["linear.stroke"]
        c_link = cfg["mechanics.linkage_damping"]
        k_link = cfg["mechanics.linkage_stiffness"]
        i_r = cfg["rotary.pinion_radius"] if self.rotary else 1.0
        offload = self.offload

        link = hd.linkage
        m.tendon_stiffness[link] = 0.0 if offload else k_link
        m.tendon_damping[link] = 0.0
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        circuit.reset()
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        tendon_damping, tendon_stiffness = m.tendon_damping, m.tendon_stiffness
        ir, is_ = hd.rammer_qpos, hd.shell_qpos
        iv_r, iv_s = hd.rammer_dof, hd.shell_dof
        idrive_q = hd.rotor_qpos if self.rotary else ir
        idrive_v = hd.rotor_dof if self.rotary else iv_r
        advance = circuit.advance
        mj_step = mujoco.mj_step
        switch_link = c_link > 0.0 and not offload

        n_max = int(math.floor(t_max / dt + 1e-9))
        rec_q: list[list[float]] = []
        rec_v: list[list[float]] = []
        rec_h: list[tuple[float, float, float, float]] = []   # (drive, p1, p2, q_supply)
        add_q, add_v, add_h = rec_q.append, rec_v.append, rec_h.append

        drive_v_prev = 0.0
        t_engage = None
        link_state = "open"
        reason = "duration exceeded"
        rammed = False
        # "fell back": armed once the shell is FALL_ARM off the retainer, fired
        # when it is back within 10 µm (the soft retainer sinks in by microns)
        arm_line, fall_line = FALL_ARM, -math.inf
        front_stop = False
        rest_since = None
        n = 0
        q = qpos.tolist()
        v = qvel.tolist()
        next_report = _CHUNK
        ended = False
        while n < n_max and not ended:
            t = n * dt
            add_q(q)
            add_v(v)
            vd = v[idrive_v]
            hyd = advance(t, dt, q[idrive_q], vd, (vd - drive_v_prev) / dt if n else 0.0)
            ctrl[0] = hyd[0]
            add_h(hyd)
            drive_v_prev = vd
            if switch_link:
                # F_link = max(0, k c + c_RAM ċ) for c > 0 (MODEL.md §2): the tendon's
                # damping would act in the dead band too, and the spring must let go
                # while the damper would pull; so both are switched per step.
                comp = q[ir] - q[is_] - dx
                if comp <= 0.0:
                    state = "open"
                elif k_link * comp + c_link * (v[iv_r] - v[iv_s]) > 0.0:
                    state = "push"
                else:
                    state = "released"
                if state != link_state:
                    tendon_damping[link] = c_link if state == "push" else 0.0
                    tendon_stiffness[link] = 0.0 if state == "released" else k_link
                    link_state = state
            mj_step(m, d)
            n += 1
            q_prev, v_prev = q, v
            q = qpos.tolist()
            v = qvel.tolist()
            if t_engage is None and q[ir] - q[is_] > dx and not offload:
                t_engage = _engage_time(q_prev, v_prev, q, v, ir, is_, iv_r, iv_s, dx, t, dt)
            xs = q[is_]
            if xs >= L and not offload:
                rammed, reason, ended = True, "end position reached", True
            elif xs <= fall_line:
                reason, ended = "fell back", True
            elif xs > arm_line:
                arm_line, fall_line = math.inf, FALL_FIRE
            if n % _CHECK_EVERY == 0 and not ended:
                if progress is not None and n >= next_report:
                    progress(n * dt, t_max)
                    next_report += _CHUNK
                vs, xr, vr = v[iv_s], q[ir], v[iv_r]
                if xr >= h - 1e-4:
                    front_stop = True
                if front_stop and (vs < _REST_SPEED or offload):
                    reason, ended = "stroke stop", True
                elif abs(vs) < _REST_SPEED and abs(vr) < _REST_SPEED and n * dt > _REST_TIME:
                    if rest_since is None:
                        rest_since = n * dt
                    elif n * dt - rest_since >= _REST_TIME and (
                            t_engage is not None or n * dt > 0.5):
                        reason, ended = "stalled", True
                else:
                    rest_since = None
        circuit.sync()
        if progress is not None:
            progress(n * dt, t_max)
        if reason == "duration exceeded" and t_engage is None and not offload:
            reason = "stalled"  # the drive never took up the clearance

        t_end = n * dt
        qarr = np.asarray(rec_q)
        varr = np.asarray(rec_v)
        t_ram = v_s_end = v_r_end = None
        if rammed:
            # The step that crossed L: locate the crossing inside it.
            xs0, vs0 = rec_q[-1][is_], rec_v[-1][iv_s]
            tau = _hermite_root(xs0, vs0, q[is_], v[iv_s], dt, L)
            s = tau / dt
            t_ram = (n - 1) * dt + tau
            v_s_end = (1 - s) * vs0 + s * v[iv_s]
            v_r_end = (1 - s) * rec_v[-1][iv_r] + s * v[iv_r]
            t_end = t_ram
        hyd_arr = np.asarray(rec_h).reshape(-1, 4)
        p1, p2 = hyd_arr[:, 1], hyd_arr[:, 2]
        drive = circuit.drive(p1, p2) / i_r   # at the step starts, like the pressures
        x_r, x_s = qarr[:, ir], qarr[:, is_]
        v_r, v_s = varr[:, iv_r], varr[:, iv_s]
        comp = x_r - x_s - dx
        f_link = np.where(comp > 0, np.maximum(k_link * comp + c_link * (v_r - v_s), 0.0), 0.0)
        if offload:
            f_link[:] = 0.0
        series = {
            "t": np.arange(len(p1)) * dt,
            "x_rammer": x_r,
            "v_rammer": v_r,
            "x_shell": x_s,
            "v_shell": v_s,
            "p1": p1,
            "p2": p2,
            "force_ram": drive,
            "force_link": f_link,
            "q_supply": hyd_arr[:, 3],
        }
        if self.rotary:
            series["phi"] = qarr[:, hd.rotor_qpos]
            series["omega"] = varr[:, hd.rotor_dof]
        return make_result(
            cfg, "mujoco", series, rammed=rammed, t_ram=t_ram, v_shell_end=v_s_end,
            v_rammer_end=v_r_end, t_engage=t_engage, reason=reason,
            cavitation=circuit.cavitation, t_end=t_end,
            extra={"qpos": qarr, "model": m, "f_max": self.limits.f_max},
            warnings=self.limits.warnings)


def _engage_time(q0, v0, q1, v1, ir, is_, iv_r, iv_s, dx, t, dt):
    """When the compression x_r − x_s − δx crossed 0 within the last step."""
    c0 = q0[ir] - q0[is_] - dx
    c1 = q1[ir] - q1[is_] - dx
    tau = _hermite_root(c0, v0[iv_r] - v0[iv_s], c1, v1[iv_r] - v1[iv_s], dt, 0.0)
    return t + tau


def run_trial(config: Config | None = None, engine: str = "mujoco", *, offload: bool = False,
              progress: Callable[[float, float], None] | None = None) -> TrialResult:
    """Run one ram.  ``engine`` is ``"mujoco"`` (the simulation) or ``"reference"``.

    ``progress(t, t_max)`` is called now and then with the simulated time.
    """
    cfg = resolve_timestep(config if config is not None else load_config())  # engines take numbers
    if engine == "mujoco":
        return Simulation(cfg, offload=offload).run(progress)
    if engine == "reference":
        from .reference import run_reference

        check_timestep(cfg)
        return run_reference(cfg, offload=offload)
    raise ValueError(f"engine must be 'mujoco' or 'reference', not {engine!r}")
