"""Runtime guards of a MuJoCo trial: a physically impossible result is an error, never a summary.

The step check (:mod:`rammer_mj.stability`) approves a step before the run from a
linearisation; these guards watch the run itself (issue 9 §1b).  Every
:data:`GUARD_EVERY` steps the trial hands its recorded rows to :class:`TrialGuard`,
which checks them in numpy (a few µs per chunk, next to nothing per step):

- MuJoCo's own warnings (``data.warning``: bad qacc, qvel, qpos, ctrl, a full
  constraint buffer) and any NaN or inf in the state or the pressures;
- a rammer or shell past its stops (further than :data:`STOP_SLACK` into a soft
  MuJoCo limit), a rack that left its pinion (:data:`MESH_SLACK`);
- a chamber pressure beyond what the source and the energy in the system can make:
  intensified by the area ratio at most (S1/S2 on the linear rod side) plus the
  pressure that the whole energy drawn so far could store in the chamber's oil,
  ½ C p² = E (:data:`PRESSURE_FACTOR` on top);
- kinetic energy beyond the energy drawn from the source (and gravity, on a tray
  that falls toward the breech): no speed a ram can reach (:data:`KE_FACTOR`);
- an energy balance that does not close (see :class:`TrialGuard`).

A failed guard raises :class:`GuardError`, whose one line names what broke, when,
the likely cause and a step that works; ``rammer-mj trial`` exits with
:data:`EXIT_GUARD`, a study writes the line as the trial's error row.  A trial
whose ``solver.timestep`` is "auto" is retried at smaller steps
(:func:`rammer_mj.simulation.run_trial`).

The guard also keeps the record bounded (issue 9 §2): rows are kept at a stride that
doubles whenever more than :data:`MAX_ROWS` would be kept, so a trial of any
accepted length holds at most MAX_ROWS rows (the steps between are checked, then
dropped).
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

__all__ = ["EXIT_GUARD", "GUARD_EVERY", "GuardError", "MAX_ROWS", "TrialGuard",
           "capture_mujoco_warnings"]

EXIT_GUARD = 4           # `rammer-mj trial`: the run was stopped by a guard (2: bad input)
GUARD_EVERY = 2000       # steps between the checks (the loop's lists hold at most this many)
# Rows kept in memory (88 B each): beyond, the record's stride doubles.  The environment
# variable exists for the bounded-memory test only, which must fill it in seconds.
MAX_ROWS = int(os.environ.get("RAMMER_MJ_MAX_ROWS", "200000"))
STOP_SLACK = 5e-3        # m into a stop: MuJoCo's soft limits give ~0.1 mm under a ram's loads
MESH_SLACK = 1e-3        # m of rack slip on the pinion (the soft equality holds it to µm)
PRESSURE_FACTOR = 2.0    # on the bound of what the source and the energy can make
KE_FACTOR = 1.5          # kinetic energy over the energy that came in
E_FLOOR = 1.0            # J: absolute slack of the energy checks (a ram draws ~10 kJ)
# The energy balance's tolerances, as shares of the energy that came in.  Measured
# (bench/bench_guards.py --balance) on the 26 validation cases (rammer_mj.validation, ram
# and cycle): hydraulic residual ≤ 3e-5, mechanical energy made ≤ 6e-6 (the mechanical
# residual is otherwise positive, up to 1.1e-3: the soft stops' impacts); the smallest
# divergence met, the rotary V_G = 0.0044 at 0.1 ms, made 4.4 % in 0.4 s; a step right at
# the step check's limit (a rotor of 1e-10 kg·m² at 0.055 ms) makes 1.3 % in the opening
# transient and then holds: stable, if not yet accurate, so it passes.
TOL_HYDRAULIC = 0.02
TOL_MECHANICAL = 0.02

_BAD_WARNINGS = {
    mujoco.mjtWarning.mjWARN_INERTIA: "a body's inertia is not physical",
    mujoco.mjtWarning.mjWARN_CONTACTFULL: "the contact buffer is full",
    mujoco.mjtWarning.mjWARN_CNSTRFULL: "the constraint buffer is full",
    mujoco.mjtWarning.mjWARN_BADQPOS: "NaN, inf or huge value in qpos",
    mujoco.mjtWarning.mjWARN_BADQVEL: "NaN, inf or huge value in qvel",
    mujoco.mjtWarning.mjWARN_BADQACC: "NaN, inf or huge value in qacc",
    mujoco.mjtWarning.mjWARN_BADCTRL: "NaN, inf or huge value in ctrl",
}
_last_mujoco_warning: list[str] = []


def capture_mujoco_warnings() -> None:
    """Route MuJoCo's warnings here instead of stderr and MUJOCO_LOG.TXT in the working
    folder (a trial writes nothing where it was not asked to); the guards read
    ``data.warning`` and name the warning in their error."""
    if mujoco.get_mju_user_warning() is not _keep:
        mujoco.set_mju_user_warning(_keep)


def _keep(text: str) -> None:
    _last_mujoco_warning[:] = [" ".join(str(text).split())]


class GuardError(RuntimeError):
    """A trial stopped by a runtime guard; ``str(err)`` is its one line.

    ``check`` names the guard ("mujoco", "finite", "stops", "mesh", "pressure", "speed",
    "energy"), ``t`` the simulated time [s], ``timestep`` the step that failed;
    ``retry``: a smaller step may pass (False for the rack slipping on a too light rotor,
    which no step cures).
    """

    exit_code = EXIT_GUARD

    def __init__(self, message: str, *, check: str, t: float, timestep: float,
                 retry: bool = True):
        super().__init__(message)
        self.check, self.t, self.timestep, self.retry = check, t, timestep, retry

    def __reduce__(self):   # across a process pool: the keywords too
        return (_guard_error, (str(self), self.check, self.t, self.timestep, self.retry))


def _guard_error(message, check, t, timestep, retry):
    return GuardError(message, check=check, t=t, timestep=timestep, retry=retry)


class TrialGuard:
    """The checks of one trial and its bounded record.

    The energy balance, per step from the recorded start-of-step states (trapezoids;
    the drive's work exactly, the step's constant control times its displacement):

    - hydraulic: ∫(p_G ΣQ_source − p_T ΣQ_tank − Σ Δp·q over the orifices − Z p²) dt
      = ∫ Σ p C dp (the oil's compression) + W_drive.  The orifice flows are recomputed
      from the pressures with the distributor's conductances at that time (MODEL.md §3,
      §7c).  Residual: the coupled step's own error, and the vapour floor's p_vap·ΔV.
    - mechanical: W_drive + W_gravity = ΔKE + ∫ b v² dt (joint damping) + ∫ F_link ċ dt
      (the linkage: spring and damper, and what it gives up on letting go) + the shell's
      friction on the tray f m_s g cos j |Δx_s| + the band's plastic work in the cone
      (k_e s_p on the way in, η k_e s_p on the way out, MODEL.md §7a) + the stops.
      The stops' soft impacts are not modelled here; they only dissipate, so this
      residual must not be negative: energy made from nothing.
    """

    def __init__(self, cfg, model: mujoco.MjModel, handles, circuit, *, offload: bool,
                 cycle: bool):
        self.cfg, self.circuit = cfg, circuit
        self.dt = cfg["solver.timestep"]
        self.rotary = rotary = cfg["motor"] == "rotary"
        hd = handles
        self.ir, self.is_, self.iv_r, self.iv_s = hd.rammer_qpos, hd.shell_qpos, hd.rammer_dof, \
            hd.shell_dof
        self.idq = hd.rotor_qpos if rotary else hd.rammer_qpos
        self.idv = hd.rotor_dof if rotary else hd.rammer_dof
        self.offload, self.cycle = offload, cycle
        d = mujoco.MjData(model)
        mujoco.mj_forward(model, d)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, d, M)
        self.M = M                                         # constant for slide/hinge joints
        self.Fg = -d.qfrc_bias.copy() + d.qfrc_gravcomp    # gravity on each dof (qvel = 0)
        self.damp = model.dof_damping.copy()               # joint damping (b_D, b_DM)
        self.h, self.L, self.dx = cfg["linear.stroke"], cfg["mechanics.ram_length"], \
            cfg["mechanics.clearance"]
        self.k_link = 0.0 if offload else cfg["mechanics.linkage_stiffness"]
        self.c_link = 0.0 if offload else cfg["mechanics.linkage_damping"]
        self.f_tray = float(model.dof_frictionloss[hd.shell_dof])
        self.k_e, self.eta = cfg["seating.engraving_stiffness"], cfg["seating.retention_ratio"]
        self.i_r = cfg["rotary.pinion_radius"]
        # the hydraulics (the same laws as hydraulics/, vectorised over a chunk)
        c1, c2 = circuit.chamber1, circuit.chamber2
        self.C = (c1.C0, c1.bLS, c1.l0, c1.sign, c2.C0, c2.bLS, c2.l0, c2.sign)
        self.Z1, self.Z2 = c1.Z, c2.Z
        self.pcr2 = circuit.p_cr ** 2
        self.p_T = circuit.tank_pressure
        src = circuit.source
        # MODEL.md §8: with the pump the circuits' p_G is the supply node's p_s, recorded
        # as the record's fifth column (drive, p1, p2, Q_load, p_s, Q_p)
        self.pump = getattr(circuit, "supply", None) is not None
        self.width = 6 if self.pump else 4
        self.balance = self.pump or all(hasattr(src, a) for a in ("p_mean", "p_amp", "frequency"))
        if self.pump:   # the pump delivers nothing above its compensator's band
            p_src = max(cfg["supply.compensator_pressure"] + cfg["supply.compensator_band"],
                        cfg["supply.relief_pressure"])
        else:
            p_src = (src.p_mean + abs(src.p_amp)) if self.balance else cfg["source.pressure_mean"]
        ratio = 1.0 if rotary else max(1.0, circuit.S1 / circuit.S2)
        self.p_static = ratio * max(p_src, self.p_T, 0.0)
        self.C_min = (c1.C0, c2.C0)
        # gravity can feed a ram that runs downhill: at most its weight over the travel
        span = self.h + self.L + 1.0
        self.E_grav = float(np.abs(self.Fg).sum()) * span \
            if cfg["mechanics.elevation_deg"] < 0 else 0.0
        # state carried between chunks
        self.carry: tuple | None = None   # (idx, q, v, h) of the last row checked
        self.tot = dict.fromkeys(("src", "tank", "orifice", "Z", "compress", "drive", "dKE",
                                  "dPE", "link", "damp", "tray", "band"), 0.0)
        self.s_p = 0.0
        self.stride = 1
        self.kept: list[tuple[np.ndarray, ...]] = []
        self.n_kept = 0
        self.t_reverse: float | None = None
        self.t_neutral: float | None = None
        capture_mujoco_warnings()
        _last_mujoco_warning.clear()

    # -- the record -----------------------------------------------------------------------

    def take(self, rec_q: list, rec_v: list, rec_h: list, n0: int, data, ctl=None) -> None:
        """Check the rows recorded since the last call (steps n0, n0 + 1, …), keep them at
        the record's stride and empty the lists."""
        if not rec_q:
            return
        if ctl is not None:
            self.t_reverse, self.t_neutral = ctl.t_reverse, ctl.t_neutral
        Q, V = np.asarray(rec_q, float), np.asarray(rec_v, float)
        H = np.asarray(rec_h, float).reshape(-1, self.width)
        idx = np.arange(n0, n0 + len(Q))
        del rec_q[:], rec_v[:], rec_h[:]
        self._check_mujoco(data, idx[-1])
        self._check(idx, Q, V, H)
        keep = idx % self.stride == 0
        self.kept.append((idx[keep], Q[keep], V[keep], H[keep]))
        self.n_kept += int(keep.sum())
        while self.n_kept > MAX_ROWS:
            self.stride *= 2
            self.kept = [tuple(a[i % self.stride == 0] for a in (i, *rest))
                         for i, *rest in self.kept]
            self.n_kept = sum(len(k[0]) for k in self.kept)

    def finish(self, rec_q, rec_v, rec_h, n0: int, data, q_end, v_end, p_end, n_end: int,
               ctl=None):
        """The last rows and the final state: checked; returns (idx, qpos, qvel, hyd) kept."""
        self.take(rec_q, rec_v, rec_h, n0, data, ctl)
        # the state after the last step closes the balance (its control is never applied)
        Q = np.asarray([q_end], float)
        V = np.asarray([v_end], float)
        H = np.zeros((1, self.width))
        H[0, 1:3] = p_end
        if self.pump:   # p_s after the last step (the trial synced the circuit before)
            H[0, 4] = self.circuit.supply.p
        self._check_mujoco(data, n_end)
        self._check(np.array([n_end]), Q, V, H)
        self._check_balance(n_end * self.dt, final=True)
        if not self.kept:
            return (np.zeros(0, int), np.zeros((0, len(q_end))), np.zeros((0, len(v_end))),
                    np.zeros((0, self.width)))
        return tuple(np.concatenate([k[j] for k in self.kept]) for j in range(4))

    # -- the checks -----------------------------------------------------------------------

    def _fail(self, check: str, t: float, what: str, cause: str, fix: str = "") -> None:
        dt = self.dt
        fix = fix or (f"use solver.timestep ≤ {dt / 4:.2g} s, or \"auto\" (it retries smaller "
                      "steps until these checks pass)")
        raise GuardError(f"trial stopped at t = {t:.4g} s: {what}; likely cause: {cause}; {fix}",
                         check=check, t=t, timestep=dt, retry=check != "mesh")

    def _check_mujoco(self, data, n: int) -> None:
        for w, text in _BAD_WARNINGS.items():
            if data.warning[int(w)].number > 0:
                said = f" (\"{_last_mujoco_warning[0][:120]}\")" if _last_mujoco_warning else ""
                self._fail("mujoco", n * self.dt,
                           f"MuJoCo reports {text}{said}",
                           "the step is too large for the stiffest part of the coupled system "
                           "(MuJoCo resets a state it cannot integrate, so nothing after it "
                           "is the device's)")

    def _check(self, idx, Q, V, H) -> None:
        dt = self.dt
        if not (np.isfinite(Q).all() and np.isfinite(V).all() and np.isfinite(H).all()):
            bad = int(np.argmin(np.isfinite(Q).all(1) & np.isfinite(V).all(1)
                                & np.isfinite(H).all(1)))
            self._fail("finite", idx[bad] * dt, "a position, speed or pressure is NaN or inf",
                       "the coupled step diverged")
        x_r, x_s = Q[:, self.ir], Q[:, self.is_]
        lo = min(float(x_r.min()), float(x_s.min()))
        if lo < -STOP_SLACK or float(x_r.max()) > self.h + STOP_SLACK:
            k = int(np.argmax((x_r < -STOP_SLACK) | (x_s < -STOP_SLACK)
                              | (x_r > self.h + STOP_SLACK)))
            self._fail("stops", idx[k] * dt,
                       f"the rammer at {x_r[k] * 1e3:.1f} mm, the shell at {x_s[k] * 1e3:.1f} mm: "
                       f"past the stops (0 … {self.h * 1e3:.0f} mm for the rammer, the retainer "
                       "at 0 for the shell)",
                       "the coupled step is unstable: a force that no oil pressure can make "
                       "drove a body through its stop")
        if self.rotary:
            slip = np.abs(x_r - self.i_r * Q[:, self.idq])
            if float(slip.max()) > MESH_SLACK:
                k = int(np.argmax(slip))
                J = self.cfg["rotary.rotor_inertia"]
                # the slip falls as 1/J (measured: 2 mm at 1e-8 kg·m², 0.2 mm at 1e-7)
                J_ok = float(f"{J * slip[k] / 1e-4:.1g}")
                self._fail("mesh", idx[k] * dt,
                           f"the rack slipped {slip[k] * 1e3:.1f} mm on the pinion",
                           "the rack-pinion mesh is a soft MuJoCo equality whose stiffness "
                           "scales with the rotor's reflected inertia J/i², and this rotor is "
                           "too light for it (no smaller step helps)",
                           f"use rotary.rotor_inertia ≥ {J_ok:g} kg·m²")
        self._energy(idx, Q, V, H)
        E_in = max(self.tot["src"], 0.0) + self.E_grav + E_FLOOR
        t_now = idx[-1] * dt
        for j, name in ((1, "p1"), (2, "p2")):
            bound = PRESSURE_FACTOR * (self.p_static + math.sqrt(2.0 * E_in / self.C_min[j - 1]))
            peak = float(np.abs(H[:, j]).max())
            if peak > bound:
                k = int(np.argmax(np.abs(H[:, j])))
                self._fail("pressure", idx[k] * dt,
                           f"{name} = {H[k, j] / 1e6:.4g} MPa, far beyond what the "
                           f"{self.p_static / 1e6:.3g} MPa source (times the area ratio) and the "
                           f"{E_in:.3g} J drawn so far can make (≤ {bound / 1e6:.3g} MPa)",
                           self._cause())
        KE = 0.5 * np.einsum("ki,ij,kj->k", V, self.M, V)
        if float(KE.max()) > KE_FACTOR * E_in:
            k = int(np.argmax(KE))
            self._fail("speed", idx[k] * dt,
                       f"rammer {V[k, self.iv_r]:.4g} m/s, shell {V[k, self.iv_s]:.4g} m/s: "
                       f"kinetic energy {KE[k]:.4g} J beyond the {E_in:.4g} J that came in, "
                       "a speed no ram reaches", self._cause())
        self._check_balance(t_now)

    def _cause(self) -> str:
        what = "rotor inertia or a large displacement" if self.rotary else "piston"
        return (f"the coupled hydraulic-mechanical step is unstable (the chambers' hydraulic "
                f"spring against the drive's mass, a small {what})")

    def _mechanical_cause(self) -> str:
        c = self.c_link
        if c > 0:
            m = 1.0 / (1.0 / self.M[self.iv_r, self.iv_r] + 1.0 / self.M[self.iv_s, self.iv_s])
            tau = m / c
            if tau < 10 * self.dt:
                return (f"the linkage damper's time constant m/c_RAM = {tau * 1e6:.3g} µs is not "
                        f"resolved by the {self.dt * 1e6:.3g} µs step (MuJoCo integrates it "
                        "explicitly)")
        return "a fast mechanical part (a stop, the linkage) is not resolved by the step"

    def _check_balance(self, t: float, final: bool = False) -> None:
        if not self.balance:
            return
        tt = self.tot
        scale = abs(tt["src"]) + abs(tt["tank"]) + self.E_grav + E_FLOOR
        r_h, r_m = self.residuals()
        if abs(r_h) > TOL_HYDRAULIC * scale:
            made = "made" if r_h < 0 else "lost"
            self._fail("energy", t,
                       f"the hydraulic energy balance does not close: {abs(r_h):.4g} J {made} "
                       f"between the source's {tt['src']:.4g} J and the oil's compression, the "
                       f"orifices and the drive's work ({abs(r_h) / scale:.1%}; at most "
                       f"{TOL_HYDRAULIC:.0%})", self._cause())
        if r_m < -TOL_MECHANICAL * scale:
            self._fail("energy", t,
                       f"the mechanical energy balance does not close: {-r_m:.4g} J made "
                       f"between the drive's work {tt['drive']:.4g} J and the kinetic, potential, "
                       f"linkage, damping, friction and band energy ({-r_m / scale:.1%}; at most "
                       f"{TOL_MECHANICAL:.0%})", self._mechanical_cause())

    def residuals(self) -> tuple[float, float]:
        """(hydraulic, mechanical) residuals so far [J] (see the class docstring)."""
        tt = self.tot
        r_h = tt["src"] - tt["tank"] - tt["orifice"] - tt["Z"] - tt["compress"] - tt["drive"]
        r_m = tt["drive"] - tt["dKE"] - tt["dPE"] - tt["link"] - tt["damp"] - tt["tray"] \
            - tt["band"]
        return r_h, r_m

    # -- the balance ------------------------------------------------------------------------

    def _energy(self, idx, Q, V, H) -> None:
        if self.carry is not None:
            ci, cq, cv, ch = self.carry
            idx, Q, V, H = (np.concatenate([[ci], idx]), np.vstack([cq, Q]), np.vstack([cv, V]),
                            np.vstack([ch, H]))
        self.carry = (idx[-1], Q[-1], V[-1], H[-1])
        if len(idx) < 2:
            return
        dt, tt = self.dt, self.tot
        t = idx * dt
        p1, p2, u = H[:, 1], H[:, 2], H[:, 0]
        x_r, x_s = Q[:, self.ir], Q[:, self.is_]
        v_r, v_s = V[:, self.iv_r], V[:, self.iv_s]

        def trap(f):
            return 0.5 * dt * float((f[1:] + f[:-1]).sum())

        # mechanics
        dq = np.diff(Q[:, self.idq])
        tt["drive"] += float((u[:-1] * dq).sum())               # constant control over a step
        KE = 0.5 * np.einsum("ki,ij,kj->k", V, self.M, V)
        tt["dKE"] += float(KE[-1] - KE[0])
        tt["dPE"] -= float((Q[-1] - Q[0]) @ self.Fg)
        tt["damp"] += trap((V * V) @ self.damp)
        tt["link"] += self._linkage_work(x_r - x_s - self.dx, v_r - v_s)
        ds = np.diff(x_s)
        tt["tray"] += self.f_tray * float(np.abs(ds).sum())
        if self.cycle:
            s = x_s - self.L
            s_p = np.maximum.accumulate(np.maximum(np.concatenate([[self.s_p], s]), 0.0))[1:]
            self.s_p = float(s_p[-1])
            sp = np.maximum(s_p, s + 0.5 * dt * v_s)[:-1]
            in_cone = s[:-1] > 0.0
            push = self.k_e * sp
            work = np.where(ds > 0, push, self.eta * push) * np.abs(ds)
            tt["band"] += float(work[in_cone].sum())
        if not self.balance:
            return
        # hydraulics: the five paths of hydraulics.valve.PATHS at each row's time
        if self.pump:
            pG = H[:, 4]
        else:
            src = self.circuit.source
            pG = src.p_mean + src.p_amp * np.sin(2.0 * math.pi * src.frequency * t)
        g = self._conductances(t)
        pT = self.p_T

        def q(dp, gk):
            return gk * dp / np.sqrt(np.sqrt(dp * dp + self.pcr2))

        drops = (pG - p1, pG - p2, p1 - pT, p2 - pT, p2 - p1)
        flows = [q(dp, gk) for dp, gk in zip(drops, g, strict=True)]
        tt["src"] += trap(pG * (flows[0] + flows[1]))
        tt["tank"] += trap(pT * (flows[2] + flows[3]))
        tt["orifice"] += trap(sum(dp * fq for dp, fq in zip(drops, flows, strict=True)))
        tt["Z"] += trap(self.Z1 * p1 * p1 + self.Z2 * p2 * p2)
        C01, b1, l1, s1, C02, b2, l2, s2 = self.C
        xd = x_r
        C1 = np.maximum(C01 + b1 * (l1 + s1 * xd), C01)
        C2 = np.maximum(C02 + b2 * (l2 + s2 * xd), C02)
        pc1, pc2 = p1 * C1, p2 * C2
        tt["compress"] += 0.5 * float(((pc1[1:] + pc1[:-1]) * np.diff(p1)).sum()
                                      + ((pc2[1:] + pc2[:-1]) * np.diff(p2)).sum())

    def _linkage_work(self, comp: np.ndarray, cdot: np.ndarray) -> float:
        """The work the bodies do on the linkage over each step, as the trial set it at the
        step's start (simulation.py: "open" the dead-band spring alone, "push" spring and
        damper, "released" neither): the spring's ½ k (c₁₊² − c₀₊²) exactly, the damper's
        c ∫ċ² dt exact for an exponential ċ (a damper of c_RAM = 1e6 N·s/m relaxes in 11 µs,
        a few steps: a trapezoid there makes a third too much) and linear across a zero."""
        k, c, dt = self.k_link, self.c_link, self.dt
        c0, c1 = comp[:-1], comp[1:]
        push = (c0 > 0) & (k * c0 + c * cdot[:-1] > 0)
        spring = (c0 <= 0) | push
        e1, e0 = np.maximum(c1, 0.0) ** 2, np.maximum(c0, 0.0) ** 2
        work = 0.5 * k * float((e1 - e0)[spring].sum())
        if c > 0 and push.any():
            a, b = cdot[:-1][push], cdot[1:][push]
            a2, b2 = a * a, b * b
            with np.errstate(divide="ignore", invalid="ignore"):
                expo = (a2 - b2) / np.log(a2 / b2)
            same = (a * b > 0) & (np.abs(a2 - b2) > 1e-12 * (a2 + b2))
            q = np.where(same, expo, np.where(a * b > 0, a2, (a2 + a * b + b2) / 3.0))
            work += c * dt * float(q.sum())
        return work

    def _conductances(self, t: np.ndarray) -> list[np.ndarray]:
        """The distributor's five path conductances at times t (MODEL.md §3, §7c)."""
        c = self.circuit
        if self.rotary:
            dist = c.distributor
            s = np.clip(t / dist.opening_time, 0.0, 1.0) if dist.opening_time > 0 else \
                np.ones_like(t)
            zero = np.zeros_like(t)
            ext = [dist.g1_start + dist.g1_gain * s, zero, zero, dist.g2_start + dist.g2_gain * s,
                   zero]
        else:
            ext = [np.full_like(t, gk) for gk in c.extend_conductances(0.0)]
        if self.t_reverse is None:
            return ext
        cfg = self.cfg
        tr = self.t_reverse
        g_at = np.array(c.extend_conductances(tr))
        g_ret = np.array(c.retract_conductances())
        T = cfg["control.switch_time"]
        u = np.clip((t - tr) / T, 0.0, 1.0) if T > 0 else np.where(t >= tr, 1.0, 0.0)
        moved = [np.where(t >= tr, a + (b - a) * u, e)
                 for a, b, e in zip(g_at, g_ret, ext, strict=True)]
        if self.t_neutral is None:
            return moved
        tn, T = self.t_neutral, cfg["rotary.opening_time"]
        un = np.clip((t - tn) / T, 0.0, 1.0) if T > 0 else np.where(t >= tn, 1.0, 0.0)
        u0 = min(max((tn - tr) / cfg["control.switch_time"], 0.0), 1.0) \
            if cfg["control.switch_time"] > 0 else 1.0
        g_home = g_at + (g_ret - g_at) * u0
        return [np.where(t >= tn, gh * (1.0 - un), m) for gh, m in zip(g_home, moved, strict=True)]
