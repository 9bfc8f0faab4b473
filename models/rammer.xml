<!--
  The hydraulic rammer of the 152 mm SPH Mod. 77 (MODEL.md), real scale, SI units.

  Frames: the cradle turns about the trunnion (world y axis) by the elevation;
  every motion is along the cradle's x axis, positive toward the chamber.  The
  loading_tray frame has its origin at the shell base's start position, so
  x_shell and x_rammer are the slide joints' positions (both 0 at t = 0).

  This file is a complete model at the default configuration (elevation 0°,
  clearance 20 mm, L_ram 1.65 m, linear motor); rammer_mj.model.build_model
  edits it with MjSpec for any other configuration: it sets the elevation,
  masses, clearance, stiffness, friction and stops, and removes the drive
  train that is not used (the hydraulic cylinder, or the rotor and rack).

  Physics lives in: the two slide joints (stops = joint limits, tray friction
  = the shell joint's frictionloss, motor damping b_D = the rammer joint's
  damping), the linkage tendon (a compression-only spring with the clearance
  as its dead band), and the drive actuator, whose force the Python hydraulic
  model sets every step.  Geoms are geometry to look at and to measure
  (contype/conaffinity 0): no contact forces act.
-->
<mujoco model="rammer_152mm_sph_mod77">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720" azimuth="-120" elevation="-15"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0" group="0"/>
    <default class="steel">
      <geom rgba="0.55 0.57 0.60 1"/>
    </default>
    <default class="olive">
      <geom rgba="0.33 0.37 0.22 1"/>
    </default>
    <default class="shell">
      <geom rgba="0.42 0.45 0.30 1"/>
    </default>
    <default class="brass">
      <geom rgba="0.78 0.55 0.22 1"/>
    </default>
    <default class="hydraulic">
      <geom rgba="0.20 0.30 0.55 1"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -3 6" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="6 4 0.05" rgba="0.80 0.80 0.78 1"/>
    <camera name="overview" pos="-0.6 -5.2 3.2" xyaxes="1 0 0 0 0.45 0.89"/>

    <!-- Trunnion at the breech face; the builder sets quat from the elevation. -->
    <body name="cradle" pos="0 0 3.3">
      <geom name="trunnion" class="olive" type="cylinder" fromto="0 -0.35 0 0 0.35 0" size="0.06"/>
      <geom name="breech_ring" class="olive" type="box" pos="0.15 0 0.076" size="0.15 0.20 0.20"
            rgba="0.33 0.37 0.22 0.35"/>
      <geom name="chamber" class="steel" type="cylinder" fromto="0 0 0.076 0.49 0 0.076"
            size="0.092" rgba="0.35 0.36 0.38 0.35"/>
      <geom name="forcing_cone" class="steel" type="cylinder" fromto="0.49 0 0.076 0.55 0 0.076"
            size="0.085" rgba="0.35 0.36 0.38 0.6"/>
      <geom name="barrel" class="olive" type="cylinder" fromto="0.55 0 0.076 3.5 0 0.076"
            size="0.11" rgba="0.33 0.37 0.22 0.5"/>

      <!-- Origin: shell base at the start.  pos.x = -(L_ram - 0.40): the
           chamber mouth (breech face) lies 0.40 m behind the end position of
           the shell base, which leaves the shell's driving band at the forcing
           cone when x_shell = L_ram. -->
      <body name="loading_tray" pos="-1.25 0 0">
        <geom name="tray" class="olive" type="box" pos="0.525 0 -0.012" size="0.80 0.11 0.012"/>
        <geom name="tray_rail_left" class="olive" type="box" pos="0.525 0.085 0.030"
              size="0.80 0.008 0.030"/>
        <geom name="tray_rail_right" class="olive" type="box" pos="0.525 -0.085 0.030"
              size="0.80 0.008 0.030"/>
        <geom name="retainer" class="steel" type="box" pos="0.005 0.0 -0.004" size="0.005 0.05 0.012"/>
        <geom name="rammer_bed" class="olive" type="box" pos="-1.00 0 -0.012"
              size="1.00 0.07 0.012"/>
        <!-- Hydraulic cylinder (linear motor), behind the head's start position. -->
        <geom name="cylinder_barrel" class="hydraulic" type="cylinder"
              fromto="-1.887 0 0.0761 -0.070 0 0.0761" size="0.036" rgba="0.20 0.30 0.55 0.45"/>
        <geom name="cylinder_cap" class="hydraulic" type="cylinder"
              fromto="-1.907 0 0.0761 -1.887 0 0.0761" size="0.042"/>
        <geom name="cylinder_gland" class="hydraulic" type="cylinder"
              fromto="-0.070 0 0.0761 -0.050 0 0.0761" size="0.042"/>

        <!-- Rotary motor and pinion (rotary drive); phi > 0 drives the rack forward. -->
        <body name="rotor" pos="-0.070 0 0.1651">
          <joint name="rotor_hinge" type="hinge" axis="0 -1 0"/>
          <inertial pos="0 0 0" mass="2.0" diaginertia="1e-3 1e-3 1e-3"/>
          <geom name="pinion" class="steel" type="cylinder" fromto="0 -0.015 0 0 0.015 0"
                size="0.022"/>
          <geom name="pinion_mark" class="brass" type="box" pos="0.011 0 0"
                size="0.011 0.016 0.003"/>
          <geom name="rotor_shaft" class="steel" type="cylinder" fromto="0 0.015 0 0 0.13 0"
                size="0.010"/>
        </body>
        <geom name="motor_housing" class="hydraulic" type="cylinder"
              fromto="-0.070 0.13 0.1651 -0.070 0.26 0.1651" size="0.055"/>

        <!-- The rammer: piston, rod and head (and the rack of the rotary drive).
             Head face at the body origin; its start is the clearance behind the shell base. -->
        <body name="rammer" pos="-0.020 0 0.0761">
          <joint name="rammer_slide" type="slide" axis="1 0 0" range="0 1.747" damping="1380"
                 solreflimit="0.0002 5" solimplimit="0.99 0.9999 0.0001"/>
          <inertial pos="-0.9 0 0" mass="15" diaginertia="0.1 4 4"/>
          <geom name="rammer_head" class="steel" type="cylinder" fromto="-0.040 0 0 0 0 0"
                size="0.060"/>
          <geom name="rammer_pad" class="brass" type="cylinder" fromto="-0.004 0 0 0 0 0"
                size="0.050"/>
          <geom name="piston_rod" class="steel" type="cylinder" fromto="-1.807 0 0 -0.040 0 0"
                size="0.0225"/>
          <geom name="piston" class="hydraulic" type="cylinder" fromto="-1.847 0 0 -1.807 0 0"
                size="0.0249"/>
          <geom name="rack" class="steel" type="box" pos="-0.9235 0 0.0555" size="0.8835 0.012 0.0115"/>
        </body>

        <!-- The 152 mm projectile: base at the body origin, nose toward the chamber. -->
        <body name="shell" pos="0 0 0.0761">
          <joint name="shell_slide" type="slide" axis="1 0 0" range="0 2.35" frictionloss="64.0"
                 solreflimit="0.0002 5" solimplimit="0.99 0.9999 0.0001"
                 solreffriction="0.0002 1" solimpfriction="0.9999 0.9999 0.0001"/>
          <inertial pos="0.30 0 0" mass="43.5" diaginertia="0.13 1.9 1.9"/>
          <geom name="shell_base" class="shell" type="cylinder" fromto="0 0 0 0.012 0 0"
                size="0.074"/>
          <geom name="shell_body" class="shell" type="cylinder" fromto="0.012 0 0 0.42 0 0"
                size="0.076"/>
          <geom name="driving_band" class="brass" type="cylinder" fromto="0.050 0 0 0.080 0 0"
                size="0.0775"/>
          <geom name="shell_nose" class="shell" type="ellipsoid" pos="0.42 0 0"
                size="0.28 0.076 0.076"/>
          <geom name="fuze" class="steel" type="cylinder" fromto="0.66 0 0 0.705 0 0" size="0.018"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Linkage: length x_rammer - x_shell; dead band up to the clearance, so the
         spring k_RAM acts on the compression c = x_r - x_s - δx only (MODEL.md §2). -->
    <fixed name="linkage" stiffness="2e5" springlength="-10 0.020">
      <joint joint="rammer_slide" coef="1"/>
      <joint joint="shell_slide" coef="-1"/>
    </fixed>
    <!-- Rack and pinion mesh: x_r − i·φ (the builder sets −i). -->
    <fixed name="rack_mesh">
      <joint joint="rammer_slide" coef="1"/>
      <joint joint="rotor_hinge" coef="-0.022"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Rack and pinion: x_r = i·φ (eqs. 17-24), as the rack_mesh tendon held at
         zero length.  A tendon equality rather than a joint equality: MuJoCo
         scales a constraint's softness by an approximate inverse inertia, which
         for a joint coupling ignores the gear ratio (1/I_rotor instead of the
         reflected value) and lets the mesh slip by millimetres; the tendon's is
         computed from its real Jacobian, so solimp 0.9999 means a stiff mesh.
         Inactive in this file (linear default); the builder activates it for
         motor = "rotary" and removes the cylinder, or removes rotor and rack. -->
    <tendon name="rack_pinion" tendon1="rack_mesh" active="false"
            solref="0.0002 1" solimp="0.9999 0.9999 0.0001"/>
  </equality>

  <actuator>
    <!-- The hydraulic drive: a force on the rammer (linear motor, eq. 9)
         or a torque on the rotor (rotary motor, eq. 23), set every step. -->
    <motor name="ram_cylinder" joint="rammer_slide" gear="1"/>
    <motor name="rotary_motor" joint="rotor_hinge" gear="1"/>
  </actuator>
</mujoco>
