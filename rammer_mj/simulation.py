"""The coupled trial: MuJoCo steps the mechanics, the hydraulic circuit supplies the drive.

Each step: read the drive's position and velocity from MuJoCo, let the circuit
advance its pressures over the step (RK4 on the predicted path, see
:mod:`hydraulics.circuit`), apply its mean drive force (torque) as the
actuator's control, switch the linkage damper on while the linkage pushes,
and take one ``mj_step``.

``control.mode = "ram"`` (the paper's scope, MODEL.md §1) ends the trial at an event:

- ``end position reached``: x_s = L_ram (the ram's result, ``t_ram`` by cubic
  Hermite interpolation inside the step);
- ``fell back``: the shell, having left the retainer (by FALL_ARM = 50 µm),
  comes back onto it;
- ``stroke stop``: the rammer is on its front stop and the shell stops short;
- ``stalled``: neither body has moved forward by STALL_PROGRESS for STALL_WINDOW;
- ``duration exceeded``: ``solver.duration`` reached.

``control.mode = "cycle"`` (MODEL.md §7, the contract in CYCLE.md) records the
end position's crossing the same way and goes on: the driving band acts in the
forcing cone (:mod:`rammer_mj.seating`), the control (:class:`_Control`) reverses
the distributor, which the circuit ramps through switching to retract (and, rotary,
neutral near home: :mod:`hydraulics.reversal`), and the trial ends ``cycle
complete`` when the rammer is home and both bodies rest, ``stalled`` (only before
the switch is armed) or ``duration exceeded``.  Up to the end position a cycle
does exactly the arithmetic of a ram, so its series there are the ram's, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from hydraulics import circuit_from_config

from .config import Config, ConfigError, load_config
from .guards import GUARD_EVERY, GuardError, TrialGuard
from .model import GRAVITY, Handles, build_model
from .results import TrialResult, make_result
from .seating import band_force, step_set
from .stability import check_timestep, resolve_timestep

__all__ = ["run_trial", "Simulation", "REASONS", "CYCLE_REASONS"]

REASONS = ("end position reached", "fell back", "stroke stop", "stalled", "duration exceeded")
CYCLE_REASONS = ("cycle complete", "stalled", "duration exceeded")

_REST_SPEED = 1e-4       # m/s: the shell at rest on a rammer at its front stop ("stroke stop")
STALL_PROGRESS = 1e-3    # m: forward progress of either body that restarts the stall window
STALL_WINDOW = 0.5       # s: no such progress for this long: "stalled"
REST_SPEED_CYCLE = 1e-3  # m/s: both bodies at rest for the cycle's end ...
REST_TIME_CYCLE = 0.1    # s: ... for this long
HOME_LINEAR = 1e-3       # m: the linear rammer is on its back stop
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
        # the motor, its linear circuit, and (source.kind = "pump") the §8 supply node
        self.circuit = circuit_from_config(cfg)
        # the tray's Coulomb limit f m_s g cos j as compiled (the band adds to it, §7a)
        self.f_tray = float(self.model.dof_frictionloss[self.handles.shell_dof])
        self.m_s = cfg["ammunition.projectile_mass"]

    def run(self, progress: Callable[[float, float], None] | None = None) -> TrialResult:
        cfg, m, d, hd, circuit = self.config, self.model, self.data, self.handles, self.circuit
        if hasattr(progress, "attach"):   # a progress that reads the live state (cli.Progress)
            progress.attach(self)
        dt = cfg["solver.timestep"]
        t_max = cfg["solver.duration"]
        L = cfg["mechanics.ram_length"]
        dx = cfg["mechanics.clearance"]
        h = cfg["linear.stroke"]
        c_link = cfg["mechanics.linkage_damping"]
        k_link = cfg["mechanics.linkage_stiffness"]
        i_r = cfg["rotary.pinion_radius"] if self.rotary else 1.0
        offload = self.offload
        cycle = cfg["control.mode"] == "cycle" and not offload
        rotary = self.rotary

        link = hd.linkage
        m.tendon_stiffness[link] = 0.0 if offload else k_link
        m.tendon_damping[link] = 0.0
        mujoco.mj_resetData(m, d)
        iv_s = hd.shell_dof
        frictionloss, qfrc_applied = m.dof_frictionloss, d.qfrc_applied
        f_tray = self.f_tray
        frictionloss[iv_s] = f_tray
        mujoco.mj_forward(m, d)
        circuit.reset()
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        tendon_damping, tendon_stiffness = m.tendon_damping, m.tendon_stiffness
        ir, is_ = hd.rammer_qpos, hd.shell_qpos
        iv_r = hd.rammer_dof
        idrive_q = hd.rotor_qpos if rotary else ir
        idrive_v = hd.rotor_dof if rotary else iv_r
        advance = circuit.advance
        mj_step = mujoco.mj_step
        switch_link = c_link > 0.0 and not offload

        n_max = int(math.floor(t_max / dt + 1e-9))
        # issue 9: the runtime guards check the rows every GUARD_EVERY steps, keep a bounded record
        self.guard = guard = TrialGuard(cfg, m, hd, circuit, offload=offload, cycle=cycle)
        n_taken = 0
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
        # "stalled" (CYCLE.md): no forward progress of STALL_PROGRESS for STALL_WINDOW
        mark_r = mark_s = STALL_PROGRESS
        stall_steps = int(round(STALL_WINDOW / dt))
        n_stall = stall_steps
        n = 0
        q = qpos.tolist()
        q_prev = q
        v = qvel.tolist()
        next_report = _CHUNK
        ended = False
        end_state = None   # (x_r, v_r, v_s, t_ram) at the end position's crossing

        # the cycle (MODEL.md §7): control, distributor, band
        ctl = _Control(cfg, dt) if cycle else None
        pending = None       # a distributor move decided at one step, made at the next
        settled = True       # the distributor stands (extend, or a finished ramp)
        armed = False
        reversed_ = False
        in_cone = False
        s_p = 0.0
        sp_applied = -1.0
        half_dt = 0.5 * dt
        k_e, eta = cfg["seating.engraving_stiffness"], cfg["seating.retention_ratio"]
        t_left_cone = None
        x_home = cfg["control.home_position"]
        # home: the linear rammer on its back stop; the rotary one within x_home with
        # neutral's closing ramp finished (from step n_home on)
        x_back, n_home = (x_home, n_max + 1) if rotary else (HOME_LINEAR, 0)
        n_rest = None
        rest_steps = int(round(REST_TIME_CYCLE / dt))
        cycle_time = None

        while n < n_max and not ended:
            t = n * dt
            add_q(q)
            add_v(v)
            if cycle:   # (a ram has no reversal, no neutral, no ramp to finish)
                if reversed_ and rotary and ctl.t_neutral is None and q[ir] <= x_home:
                    # §7c neutral from the moment the returning rammer crossed x_home inside
                    # the last step (its ramp is linear in time, so a start in the past is
                    # exact from now on)
                    x_was = q_prev[ir]
                    t_home = t - dt + dt * (x_was - x_home) / (x_was - q[ir]) if x_was > x_home \
                        else t
                    circuit.neutral(t_home, cfg["rotary.opening_time"])
                    ctl.t_neutral = t_home
                    n_home = int(math.ceil((t_home + cfg["rotary.opening_time"]) / dt - 1e-9))
                    advance = circuit.advance
                    settled = False
                if pending is not None:
                    circuit.reverse(t, cfg["control.switch_time"])
                    ctl.t_reverse, ctl.cause, reversed_ = t, pending, True
                    advance = circuit.advance
                    pending = None
                    settled = False
                elif not settled and circuit.settle(t):
                    # the ramp is over: the standing distributor on its fast stepper
                    advance = circuit.advance
                    settled = True
            vd = v[idrive_v]
            hyd = advance(t, dt, q[idrive_q], vd, (vd - drive_v_prev) / dt if n else 0.0)
            ctrl[0] = hyd[0]
            add_h(hyd)
            drive_v_prev = vd
            if cycle:
                if not reversed_:
                    pending = ctl.decide(t, q[ir], hyd[1])
                    armed = ctl.armed
                if in_cone:
                    # MODEL.md §7a: the band's set [−F_hold, k_e s_p] as bias + frictionloss,
                    # with the plastic set at mid-step (seating.step_set); rewritten only
                    # when it changes (a shell at rest in the cone keeps its settings)
                    s_mid = q[is_] - L + half_dt * v[iv_s]
                    sp = s_p if s_p >= s_mid else s_mid
                    if sp != sp_applied:
                        _, bias, fl = step_set(q[is_] - L, v[iv_s], dt, s_p, k_e, eta, f_tray)
                        qfrc_applied[iv_s] = bias
                        frictionloss[iv_s] = fl
                        sp_applied = sp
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
            xs, xr = q[is_], q[ir]
            # the stalled rule (CYCLE.md): in ram mode always, in a cycle until armed
            if xr > mark_r or xs > mark_s:
                if xr > mark_r:
                    mark_r = xr + STALL_PROGRESS
                if xs > mark_s:
                    mark_s = xs + STALL_PROGRESS
                n_stall = n + stall_steps
            elif n >= n_stall and not armed and not offload:
                reason, ended = "stalled", True
            if cycle:
                if not rammed and xs >= L:
                    rammed = True
                    end_state = _crossing(q_prev, v_prev, q, v, ir, is_, iv_r, iv_s, dt, L, n)
                s_now = xs - L
                if s_now > 0.0:
                    in_cone = True
                    if s_now > s_p:
                        s_p = s_now
                elif in_cone:
                    in_cone = False
                    t_left_cone = t + dt * (q_prev[is_] - L) / (q_prev[is_] - xs)
                    qfrc_applied[iv_s] = 0.0
                    frictionloss[iv_s] = f_tray
                    sp_applied = -1.0
                if reversed_:
                    # "cycle complete": home, and both bodies at rest for REST_TIME_CYCLE.
                    # MuJoCo's stops are soft: a body pressed into its back stop (rammer)
                    # or retainer (shell) recovers its ~0.1 mm of penetration over ~20 ms,
                    # which is the constraint's, not a motion; the stop holds it, so it
                    # is at rest there, as at the reference's exact inelastic stop.
                    if xr <= x_back and n >= n_home \
                            and (abs(v[iv_r]) < REST_SPEED_CYCLE or xr <= 0.0) \
                            and (abs(v[iv_s]) < REST_SPEED_CYCLE or xs <= 0.0):
                        if n_rest is None:
                            n_rest = n
                        elif n - n_rest >= rest_steps:
                            reason, ended, cycle_time = "cycle complete", True, n_rest * dt
                    else:
                        n_rest = None
            elif xs >= L and not offload:
                rammed, reason, ended = True, "end position reached", True
            elif xs <= fall_line:
                reason, ended = "fell back", True
            elif xs > arm_line:
                arm_line, fall_line = math.inf, FALL_FIRE
            if n % _CHECK_EVERY == 0 and not ended:
                if n - n_taken >= GUARD_EVERY:
                    guard.take(rec_q, rec_v, rec_h, n_taken, d, ctl)
                    n_taken = n
                if progress is not None and n >= next_report:
                    progress(n * dt, t_max)
                    next_report += _CHUNK
                if not cycle:
                    if xr >= h - 1e-4:
                        front_stop = True
                    if front_stop and (v[iv_s] < _REST_SPEED or offload):
                        reason, ended = "stroke stop", True
        circuit.sync()
        frictionloss[iv_s] = f_tray
        qfrc_applied[iv_s] = 0.0
        if progress is not None:
            progress(n * dt, t_max)

        t_end = n * dt
        idx, qarr, varr, hyd_arr = guard.finish(rec_q, rec_v, rec_h, n_taken, d, q, v,
                                                (circuit.p1, circuit.p2), n, ctl)
        t_ram = v_s_end = v_r_end = x_r_end = None
        if rammed:
            if end_state is None:   # ram mode: the last step crossed L
                end_state = _crossing(q_prev, v_prev, q, v, ir, is_, iv_r, iv_s, dt, L, n)
            x_r_end, v_r_end, v_s_end, t_ram = end_state
            if not cycle:
                t_end = t_ram
        pump = circuit.supply is not None   # §8: (drive, p1, p2, Q_load, p_s, Q_p) a step
        p1, p2 = hyd_arr[:, 1], hyd_arr[:, 2]
        drive = circuit.drive(p1, p2) / i_r   # at the step starts, like the pressures
        x_r, x_s = qarr[:, ir], qarr[:, is_]
        v_r, v_s = varr[:, iv_r], varr[:, iv_s]
        comp = x_r - x_s - dx
        f_link = np.where(comp > 0, np.maximum(k_link * comp + c_link * (v_r - v_s), 0.0), 0.0)
        if offload:
            f_link[:] = 0.0
        f_band = np.zeros(len(p1))
        cone = np.zeros(0, dtype=int)
        sp_step = np.zeros(0)
        if cycle:
            # the band's steps and the s_p each used, as the loop had them: in the cone
            # at a step's start; s_p the deepest s so far, or the mid-step s if deeper
            s_all = x_s - L
            cone = np.nonzero(s_all > 0.0)[0]
            s_p_run = np.maximum.accumulate(np.maximum(s_all, 0.0))
            sp_step = np.maximum(s_p_run, s_all + half_dt * v_s)[cone]
            f_band[cone] = band_force(
                v_s[cone], f_link[cone], sp_step, k_e=k_e, eta=eta, m_s=self.m_s,
                g_sin=GRAVITY * math.sin(math.radians(cfg["mechanics.elevation_deg"])))
        series = {
            "t": idx * dt,
            "x_rammer": x_r,
            "v_rammer": v_r,
            "x_shell": x_s,
            "v_shell": v_s,
            "p1": p1,
            "p2": p2,
            "force_ram": drive,
            "force_link": f_link,
            "q_supply": hyd_arr[:, 3],
            "force_band": f_band,
        }
        if pump:   # MODEL.md §8: the supply pressure and the pump's delivery
            series["p_s"] = hyd_arr[:, 4]
            series["q_pump"] = hyd_arr[:, 5]
        series["distributor"] = distributor_column(series["t"], ctl, cfg)
        if rotary:
            series["phi"] = qarr[:, hd.rotor_qpos]
            series["omega"] = varr[:, hd.rotor_dof]
        events = None
        if cycle:
            events = {"t_reverse": ctl.t_reverse, "reverse_cause": ctl.cause,
                      "cycle_time": cycle_time, "t_left_cone": t_left_cone,
                      "x_shell_final": q[is_], "t_arm": ctl.t_arm}
        return make_result(
            cfg, "mujoco", series, rammed=rammed, t_ram=t_ram, v_shell_end=v_s_end,
            v_rammer_end=v_r_end, t_engage=t_engage, reason=reason,
            cavitation=circuit.cavitation, t_end=t_end, steps=n, record_every=guard.stride,
            extra={"qpos": qarr, "model": m, "f_max": self.limits.f_max,
                   "band_steps": (cone, sp_step)},
            warnings=self.limits.warnings, x_rammer_end=x_r_end, oil=circuit.oil,
            cycle=events)


class _Control:
    """MODEL.md §7b, read at each step boundary: arming, the switches, the timeout.

    :meth:`decide` sees the state at t_n (rammer position, inlet pressure p1)
    and returns the cause of a reversal, which the trial makes at t_(n+1).
    """

    def __init__(self, cfg: Config, dt: float):
        self.dt = dt
        self.x_arm = cfg["control.arm_position"]
        self.x_flick = cfg["control.reverse_position"]
        self.p_rev = cfg["control.reverse_pressure"]
        self.delay = cfg["control.reverse_delay"]
        self.t_hold = cfg["control.hold_timeout"]
        self.armed = False
        self.t_arm: float | None = None
        self.above_since: float | None = None
        self.t_prev = 0.0
        self.x_prev = 0.0
        self.p_prev = 0.0
        self.t_reverse: float | None = None
        self.cause: str | None = None
        self.t_neutral: float | None = None

    def decide(self, t: float, x_r: float, p1: float) -> str | None:
        cause = None
        if not self.armed and x_r >= self.x_arm:
            self.armed = True
            # armed when x_r crossed x_arm (linear interpolation within the step)
            dxr = x_r - self.x_prev
            self.t_arm = t - (self.dt * (x_r - self.x_arm) / dxr if dxr > 0 else 0.0)
        if self.armed:
            t_next = t + self.dt   # a reversal decided now starts at the next boundary
            if self.x_flick is not None:
                if x_r >= self.x_flick:
                    cause = "position switch"
            elif p1 >= self.p_rev:
                if self.above_since is None:
                    # the delay runs from the crossing, or from arming if p1 was above then
                    if self.p_prev >= self.p_rev:     # above already before arming
                        crossed = -math.inf
                    else:                             # crossed inside the last step
                        crossed = t - self.dt * (p1 - self.p_rev) / (p1 - self.p_prev)
                    self.above_since = max(crossed, self.t_arm)
                if t_next - self.above_since >= self.delay - 1e-12:
                    cause = "pressure switch"
            else:
                self.above_since = None
            if cause is None and t_next >= self.t_arm + self.t_hold - 1e-12:
                cause = "timeout"
        self.t_prev, self.x_prev, self.p_prev = t, x_r, p1
        return cause


def distributor_column(t: np.ndarray, ctl: _Control | None, cfg: Config) -> np.ndarray:
    """The distributor's position at each series time, in CYCLE.md's words."""
    out = np.full(len(t), "extend", dtype="<U9")
    if ctl is None or ctl.t_reverse is None:
        return out
    eps = 1e-9 * cfg["solver.timestep"]
    out[t >= ctl.t_reverse - eps] = "switching"
    out[t >= ctl.t_reverse + cfg["control.switch_time"] - eps] = "retract"
    if ctl.t_neutral is not None:
        out[t >= ctl.t_neutral - eps] = "neutral"
    return out


def _crossing(q0, v0, q1, v1, ir, is_, iv_r, iv_s, dt, L, n):
    """(x_r, v_r, v_s, t) where the shell crossed L inside the step ending at step n."""
    xs0, vs0 = q0[is_], v0[iv_s]
    tau = _hermite_root(xs0, vs0, q1[is_], v1[iv_s], dt, L)
    s = tau / dt
    x_r = _hermite(q0[ir], v0[iv_r], q1[ir], v1[iv_r], dt, s)
    return (x_r, (1 - s) * v0[iv_r] + s * v1[iv_r], (1 - s) * vs0 + s * v1[iv_s],
            (n - 1) * dt + tau)


def _hermite(x0, v0, x1, v1, dt, s):
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * x0 + h10 * dt * v0 + h01 * x1 + h11 * dt * v1


def _engage_time(q0, v0, q1, v1, ir, is_, iv_r, iv_s, dx, t, dt):
    """When the compression x_r − x_s − δx crossed 0 within the last step."""
    c0 = q0[ir] - q0[is_] - dx
    c1 = q1[ir] - q1[is_] - dx
    tau = _hermite_root(c0, v0[iv_r] - v0[iv_s], c1, v1[iv_r] - v1[iv_s], dt, 0.0)
    return t + tau


# solver.timestep = "auto": a trial that a runtime guard stops is run again at half the step,
# up to this many times (issue 9 §1b)
AUTO_RETRIES = 4


def run_trial(config: Config | None = None, engine: str = "mujoco", *, offload: bool = False,
              progress: Callable[[float, float], None] | None = None) -> TrialResult:
    """Run one ram.  ``engine`` is ``"mujoco"`` (the simulation) or ``"reference"``.

    ``progress(t, t_max)`` is called now and then with the simulated time.  A MuJoCo trial
    that a runtime guard (:mod:`rammer_mj.guards`) stops raises :class:`GuardError`; with
    ``solver.timestep = "auto"`` it is first retried at smaller steps, and a retried
    result says so in its warnings.
    """
    cfg = resolve_timestep(config if config is not None else load_config())  # engines take numbers
    if engine == "mujoco":
        return _guarded(cfg, offload, progress)
    if engine == "reference":
        from .reference import run_reference

        check_timestep(cfg)
        return run_reference(cfg, offload=offload)
    raise ValueError(f"engine must be 'mujoco' or 'reference', not {engine!r}")


def _guarded(cfg: Config, offload: bool, progress) -> TrialResult:
    from .stability import _round_down

    first: GuardError | None = None
    for attempt in range(AUTO_RETRIES + 1):
        try:
            result = Simulation(cfg, offload=offload).run(progress)
        except GuardError as err:
            first = first or err
            dt = _round_down(0.5 * cfg["solver.timestep"])
            if not (cfg.timestep_auto and err.retry) or attempt == AUTO_RETRIES:
                if first is err:
                    raise
                raise GuardError(f"{first} (\"auto\" retried down to {cfg['solver.timestep']:g} "
                                 f"s: {err.check} still fails)", check=err.check, t=err.t,
                                 timestep=err.timestep, retry=False) from None
            try:
                cfg = cfg.with_resolved_timestep(dt)
            except ConfigError:   # a smaller step is more than a trial may take
                raise first from None
            continue
        if first is not None:
            s = result.summary
            s["warnings"].append(
                f"solver.timestep = \"auto\" took {first.timestep:g} s, which a runtime check "
                f"stopped ({first.check} at t = {first.t:.3g} s); this trial ran at "
                f"{cfg['solver.timestep']:g} s, which passes them")
            s["suspect"] = True
        return result
    raise AssertionError("unreachable")
