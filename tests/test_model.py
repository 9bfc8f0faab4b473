"""The compiled MuJoCo model: geometry, linkage, friction, stops, retainer, drive trains."""

import math

import mujoco
import numpy as np
import pytest

from rammer_mj import MODEL_PATH, build_model, load_config, run_trial
from rammer_mj.model import GRAVITY, Handles

DEG = [0.0, 30.0, 60.0, 70.0]


def _model(**over):
    cfg = load_config(overrides={k.replace("__", "."): v for k, v in over.items()})
    m = build_model(cfg)
    return cfg, m, mujoco.MjData(m), Handles(m)


def test_the_mjcf_file_compiles_as_it_is():
    m = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    for name in ("cradle", "loading_tray", "rammer", "shell", "rotor"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


@pytest.mark.parametrize("motor", ["linear", "rotary"])
@pytest.mark.parametrize("clearance", [0.0, 0.005, 0.020, 0.080])
@pytest.mark.parametrize("elevation", [0.0, 45.0])
def test_geometric_gap_between_head_face_and_shell_base_is_the_clearance(
        motor, clearance, elevation):
    cfg, m, d, h = _model(motor=motor, mechanics__clearance=clearance,
                          mechanics__elevation_deg=elevation)
    mujoco.mj_forward(m, d)
    fromto = np.zeros(6)
    dist = mujoco.mj_geomDistance(m, d, h.head_face, h.shell_base, 1.0, fromto)
    assert dist == pytest.approx(clearance, abs=1e-9)
    # the gap lies along the tray axis, which rises at the elevation
    gap = fromto[3:] - fromto[:3]
    if clearance > 0:
        j = math.radians(elevation)
        assert gap / np.linalg.norm(gap) == pytest.approx([math.cos(j), 0, math.sin(j)], abs=1e-9)


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_drive_train_selection(motor):
    _, m, _, h = _model(motor=motor)
    names = {m.geom(i).name for i in range(m.ngeom)}
    assert m.nu == 1
    if motor == "linear":
        assert {"cylinder_barrel", "piston", "piston_rod"} <= names
        assert not {"pinion", "rack"} & names
        assert not h.rotary
    else:
        assert {"pinion", "rack", "motor_housing"} <= names
        assert not {"cylinder_barrel", "piston"} & names
        assert h.rotary and m.neq == 1


@pytest.mark.parametrize("k", [5e4, 2e5, 1e6])
def test_linkage_force_is_k_times_compression_and_never_pulls(k):
    cfg, m, d, h = _model(mechanics__linkage_stiffness=k, mechanics__clearance=0.02)
    for comp in (-0.01, 0.0, 0.001, 0.004, 0.012):
        d.qpos[h.rammer_qpos] = 0.5 + 0.02 + comp
        d.qpos[h.shell_qpos] = 0.5
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        f = max(comp, 0.0) * k
        # spring pushes the shell forward and the rammer back
        assert d.qfrc_passive[h.shell_dof] == pytest.approx(f, abs=1e-9)
        assert d.qfrc_passive[h.rammer_dof] == pytest.approx(-f, abs=1e-9)


def _slide_resistance(elevation, friction=0.15, mass=43.5):
    """Push the shell with a constant force; resistance = F − m·a while it slides."""
    cfg, m, d, h = _model(mechanics__elevation_deg=elevation, mechanics__tray_friction=friction,
                          ammunition__projectile_mass=mass)
    j = math.radians(elevation)
    expected = mass * GRAVITY * (math.sin(j) + friction * math.cos(j))
    push = 2.0 * expected + 200.0
    d.qfrc_applied[h.shell_dof] = push
    # hold the rammer far back so the linkage stays open
    for _ in range(1000):
        mujoco.mj_step(m, d)
    v0, t0 = d.qvel[h.shell_dof], d.time
    for _ in range(2000):
        mujoco.mj_step(m, d)
    a = (d.qvel[h.shell_dof] - v0) / (d.time - t0)
    return push - mass * a, expected


@pytest.mark.parametrize("elevation", DEG)
def test_sliding_resistance_is_weight_and_coulomb_friction(elevation):
    resist, expected = _slide_resistance(elevation)
    assert resist == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("elevation", DEG)
def test_a_resting_shell_on_the_retainer_does_not_creep(elevation):
    cfg, m, d, h = _model(mechanics__elevation_deg=elevation)
    j = math.radians(elevation)
    hold = cfg["mechanics.tray_friction"] * 43.5 * GRAVITY * math.cos(j)
    if elevation == 0.0:
        # a forward push just under the breakaway force: friction alone must hold
        d.qfrc_applied[h.shell_dof] = 0.9 * hold
    x = []
    for _ in range(10000):  # 1 s
        mujoco.mj_step(m, d)
        x.append(d.qpos[h.shell_qpos])
    assert max(abs(v) for v in x) < 1e-4


@pytest.mark.parametrize("weight", [True, False])
def test_rammer_weight_on_and_off(weight):
    cfg, m, d, h = _model(mechanics__elevation_deg=30.0, mechanics__rammer_weight=weight,
                          linear__damping=0.0)
    d.qpos[h.rammer_qpos] = 0.5
    d.qpos[h.shell_qpos] = 1.0  # shell ahead: linkage open
    mujoco.mj_forward(m, d)
    expected = -GRAVITY * 0.5 if weight else 0.0
    assert d.qacc[h.rammer_dof] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("direction", [+1, -1])
def test_stroke_stops_are_hard_and_inelastic(direction):
    """A rammer at ram speed (2 m/s) hits a stop: it stays, it does not bounce."""
    cfg, m, d, h = _model(linear__damping=1380.0)
    stroke = cfg["linear.stroke"]
    m.tendon_stiffness[h.linkage] = 0.0  # no shell in the way
    d.qpos[h.rammer_qpos] = 0.0 if direction > 0 else stroke
    d.ctrl[0] = direction * 1380.0 * 2.0  # steady 2 m/s against the motor damping
    x, v = [], []
    for _ in range(15000):
        mujoco.mj_step(m, d)
        x.append(d.qpos[h.rammer_qpos])
        v.append(d.qvel[h.rammer_dof])
    x, v = np.array(x), np.array(v)
    stop = stroke if direction > 0 else 0.0
    hit = np.argmax(direction * (x - stop) > -1e-4)
    v_impact = abs(v[hit - 1])
    assert v_impact == pytest.approx(2.0, rel=1e-3)
    assert np.max(direction * (x - stop)) < 5e-4            # a stiff stop
    assert np.max(-direction * v[hit:]) < 0.02 * v_impact   # restitution under 2 %
    assert abs(x[-1] - stop) < 1e-5 and abs(v[-1]) < 1e-6   # held there


def test_rotary_rack_and_pinion_hold_over_a_whole_ram():
    r = run_trial(load_config(overrides={"motor": "rotary"}))
    assert r.rammed
    i = r.config["rotary.pinion_radius"]
    err = np.abs(r["x_rammer"] - i * r["phi"])
    assert err.max() < 1e-6
    assert np.abs(r["v_rammer"] - i * r["omega"]).max() < 1e-4


@pytest.mark.parametrize("inertia,radius", [(1e-3, 0.022), (5e-3, 0.03)])
def test_rotary_reflected_inertia(inertia, radius):
    cfg, m, d, h = _model(motor="rotary", rotary__rotor_inertia=inertia,
                          rotary__pinion_radius=radius, rotary__damping=0.0)
    m.tendon_stiffness[h.linkage] = 0.0
    d.qpos[h.rotor_qpos] = 0.5 / radius
    d.qpos[h.rammer_qpos] = 0.5
    torque = 2.0
    d.ctrl[0] = torque
    mujoco.mj_forward(m, d)
    J = inertia + cfg["mechanics.rammer_mass"] * radius**2
    assert d.qacc[h.rotor_dof] == pytest.approx(torque / J, rel=1e-3)
    assert d.qacc[h.rammer_dof] == pytest.approx(radius * torque / J, rel=1e-3)


@pytest.mark.parametrize("elevation", [0.0, 5.0, 8.0])
def test_friction_alone_holds_a_shell_on_a_gentle_slope(elevation):
    """Off the retainer, with tan j < f: Coulomb friction must hold, not creep."""
    cfg, m, d, h = _model(mechanics__elevation_deg=elevation)
    assert math.tan(math.radians(elevation)) < cfg["mechanics.tray_friction"]
    d.qpos[h.shell_qpos] = 0.5
    d.qpos[h.rammer_qpos] = 0.0
    x0 = d.qpos[h.shell_qpos]
    for _ in range(10000):  # 1 s
        mujoco.mj_step(m, d)
    assert abs(d.qpos[h.shell_qpos] - x0) < 1e-4


def test_a_simulation_object_runs_the_same_ram_twice():
    from rammer_mj import Simulation

    sim = Simulation(load_config(overrides={"mechanics.linkage_damping": 5000.0}))
    a, b = sim.run(), sim.run()
    assert a.summary["t_ram"] == b.summary["t_ram"]
    assert np.array_equal(a["v_shell"], b["v_shell"])


def test_offload_leaves_the_shell_alone_even_with_a_linkage_damper():
    r = run_trial(load_config(overrides={"mechanics.linkage_damping": 5000.0}), offload=True)
    assert r.summary["reason"] == "stroke stop"
    assert np.abs(r["x_shell"]).max() < 1e-9
    assert r["force_link"].max() == 0.0
