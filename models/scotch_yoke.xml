<!--
  Spring-balanced Scotch yoke (Arakelian, Le Baron, Mkrtchyan 2016, Figure 1 and eq. 23).

  Plane of motion x-y; hinge axes and gravity along z (the paper: gravity perpendicular to
  the plane of motion). Links and joints carry the paper's names:
    frame (0)   the world body: base plate, rail bushings, spring seats
    crank (1)   l_OA = 0.1 m, m1 = 3 kg, centre of mass at l/2, I_S1 = m1 l^2 / 12; joint O (hinge)
    block (2)   m2 = 0.5 kg, slides in the yoke's slot (joint "slot", along x), never rotates
    yoke  (3)   m3 = 5 kg, translates on the rail (joint "rail", along y): s = l sin(phi) (eq. 2)
    joint A     the crank pin in the block: the connect equality "A" between the sites
                crank_pin and block_centre closes the loop crank - block - yoke - frame.
  Springs: two pairs of compression springs between frame and yoke (eq. 14: each pair has total
  stiffness k = m3 w^2 / (x_max/l)^2; here x_max = l). The upper pair works for s > 0, the lower
  pair for s < 0: each spring's springlength is a dead band [free length, 1 m], so it pushes
  only when compressed below its free length, which equals its length at s = 0.
  All geoms are visual (no collisions). Numbers that depend on the parameters (crank length,
  masses, spring stiffness) are rewritten by scotch_yoke_sim.plant through MjSpec; the values here
  are the paper's.

  Solver settings, see README "Numerical settings": semi-implicit Euler (the model has no damping,
  where implicitfast would differ, and Euler's step is 8 % cheaper), dt = 1e-4 s, equality solref
  time constant 2 dt with solimp close to 1, Newton solver to 1e-12 (one iteration a step here),
  collision detection off (no geom collides: its stage is 5 % of a step for nothing). plant.py
  sets the timestep, the equalities' solref/solimp and every joint's friction solref from its
  Numerics; benchmarks/engine_settings.py measures each choice.
-->
<mujoco model="scotch_yoke">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" integrator="Euler" gravity="0 0 -9.81" solver="Newton"
          iterations="50" tolerance="1e-12">
    <flag contact="disable"/>
  </option>
  <!-- The arena of each MjData (constraint rows, the stack): a run uses under 2 kB (maxuse_arena
       1336 B, maxuse_stack 456 B over 20 000 steps); MuJoCo's default for this model reserves
       13.6 MB per MjData, which a 1024-variant sweep turned into 18.8 GB of address space. -->
  <size memory="1M"/>

  <visual>
    <global azimuth="90" elevation="-89"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0" density="0"/>
    <site size="0.004" rgba="1 1 0 0.6"/>
    <equality solref="0.0002 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
    <tendon limited="false" width="0.004" rgba="0.6 0.6 0.6 1"/>
  </default>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <!-- frame (0): base plate, rail bushings above and below the yoke, spring seats -->
    <geom name="base_plate" type="box" pos="0 0 -0.06" size="0.3 0.45 0.005" rgba="0.25 0.25 0.28 1"/>
    <geom name="bearing_O" type="cylinder" pos="0 0 -0.045" size="0.03 0.01" rgba="0.4 0.4 0.45 1"/>
    <geom name="rail_bushing_upper" type="box" pos="0 0.38 0.02" size="0.03 0.02 0.02" rgba="0.4 0.4 0.45 1"/>
    <geom name="rail_bushing_lower" type="box" pos="0 -0.38 0.02" size="0.03 0.02 0.02" rgba="0.4 0.4 0.45 1"/>
    <geom name="seat_upper" type="box" pos="0 0.245 0.02" size="0.14 0.005 0.02" rgba="0.4 0.4 0.45 1"/>
    <geom name="seat_lower" type="box" pos="0 -0.245 0.02" size="0.14 0.005 0.02" rgba="0.4 0.4 0.45 1"/>
    <site name="seat_upper_left" pos="-0.1 0.24 0.02"/>
    <site name="seat_upper_right" pos="0.1 0.24 0.02"/>
    <site name="seat_lower_left" pos="-0.1 -0.24 0.02"/>
    <site name="seat_lower_right" pos="0.1 -0.24 0.02"/>

    <!-- crank (1), joint O -->
    <body name="crank" pos="0 0 0">
      <joint name="O" type="hinge" axis="0 0 1"/>
      <inertial pos="0.05 0 0" mass="3" diaginertia="1e-5 0.0025 0.0025"/>
      <geom name="crank_hub" type="cylinder" pos="0 0 -0.03" size="0.02 0.01" rgba="0.2 0.45 0.8 1"/>
      <geom name="crank_arm" type="capsule" fromto="0 0 -0.03 0.1 0 -0.03" size="0.012" rgba="0.2 0.45 0.8 1"/>
      <geom name="crank_pin" type="cylinder" pos="0.1 0 -0.01" size="0.008 0.02" rgba="0.85 0.85 0.9 1"/>
      <site name="O" pos="0 0 0"/>
      <site name="crank_pin" pos="0.1 0 0"/>
    </body>

    <!-- yoke (3) on the rail, carrying the block (2) in its slot -->
    <body name="yoke" pos="0 0 0">
      <joint name="rail" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="5" diaginertia="0.05 0.05 0.05"/>
      <geom name="yoke_bar_upper" type="box" pos="0 0.035 0.01" size="0.14 0.01 0.01" rgba="0.8 0.5 0.2 1"/>
      <geom name="yoke_bar_lower" type="box" pos="0 -0.035 0.01" size="0.14 0.01 0.01" rgba="0.8 0.5 0.2 1"/>
      <geom name="yoke_end_left" type="box" pos="-0.15 0 0.01" size="0.01 0.045 0.01" rgba="0.8 0.5 0.2 1"/>
      <geom name="yoke_end_right" type="box" pos="0.15 0 0.01" size="0.01 0.045 0.01" rgba="0.8 0.5 0.2 1"/>
      <geom name="yoke_rod_upper" type="capsule" fromto="0 0.045 0.02 0 0.34 0.02" size="0.008" rgba="0.8 0.5 0.2 1"/>
      <geom name="yoke_rod_lower" type="capsule" fromto="0 -0.045 0.02 0 -0.34 0.02" size="0.008" rgba="0.8 0.5 0.2 1"/>
      <site name="rail" pos="0 0 0"/>
      <site name="yoke_upper_left" pos="-0.1 0.045 0.02"/>
      <site name="yoke_upper_right" pos="0.1 0.045 0.02"/>
      <site name="yoke_lower_left" pos="-0.1 -0.045 0.02"/>
      <site name="yoke_lower_right" pos="0.1 -0.045 0.02"/>

      <body name="block" pos="0.1 0 0">
        <joint name="slot" type="slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>
        <geom name="block" type="box" pos="0 0 0.01" size="0.02 0.024 0.012" rgba="0.3 0.7 0.35 1"/>
        <site name="block_centre" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <connect name="A" site1="crank_pin" site2="block_centre"/>
    <!-- prescribed crank motion for the constant-speed study: phi = polycoef[0], which the run
         loop advances as phi_R(t); inactive under closed-loop torque control -->
    <joint name="drive" joint1="O" polycoef="0 0 0 0 0"/>
  </equality>

  <tendon>
    <!-- free length 0.195 m = length at s = 0; stiffness k/2 = 2467.4 N/m each, k per pair -->
    <spatial name="spring_upper_left" stiffness="2467.4011" springlength="0.195 1">
      <site site="seat_upper_left"/><site site="yoke_upper_left"/>
    </spatial>
    <spatial name="spring_upper_right" stiffness="2467.4011" springlength="0.195 1">
      <site site="seat_upper_right"/><site site="yoke_upper_right"/>
    </spatial>
    <spatial name="spring_lower_left" stiffness="2467.4011" springlength="0.195 1">
      <site site="seat_lower_left"/><site site="yoke_lower_left"/>
    </spatial>
    <spatial name="spring_lower_right" stiffness="2467.4011" springlength="0.195 1">
      <site site="seat_lower_right"/><site site="yoke_lower_right"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- torque motor on joint O, driven by the controller in closed-loop runs -->
    <motor name="crank_motor" joint="O" gear="1"/>
  </actuator>

  <sensor>
    <jointpos name="crank_angle" joint="O"/>
    <jointvel name="crank_speed" joint="O"/>
    <jointpos name="yoke_position" joint="rail"/>
    <jointvel name="yoke_speed" joint="rail"/>
    <jointpos name="block_position" joint="slot"/>
    <actuatorfrc name="motor_torque" actuator="crank_motor"/>
    <!-- force and torque sensors: the parent body's force on the site's body (cfrc_int), in the site's frame -->
    <force name="force_O" site="O"/>
    <torque name="torque_O" site="O"/>
    <force name="force_slot" site="block_centre"/>
    <force name="force_rail" site="rail"/>
    <torque name="torque_rail" site="rail"/>
    <tendonpos name="length_upper_left" tendon="spring_upper_left"/>
    <tendonpos name="length_upper_right" tendon="spring_upper_right"/>
    <tendonpos name="length_lower_left" tendon="spring_lower_left"/>
    <tendonpos name="length_lower_right" tendon="spring_lower_right"/>
  </sensor>

  <!-- The crank's bearing friction at O and A (eq. 20-21), from the reactions of the step before,
       the slot's and rail's dry friction and the prescribed drive: the engine plugin
       scotch_yoke.crank_friction (scotch_yoke_sim/model/_crank_friction_plugin.c), which
       `import mujoco` loads where scotch-yoke-sim is installed (or mujoco.mj_loadPluginLibrary).
       Its numeric: c_O, c_A = mu r / sqrt(1 + mu^2) [m] (eq. 21, mu = 0.2, r = 0.01 m), the block's
       mass [kg], t_on [s] (the friction acts from then), armed (0: off), the slot's and rail's
       friction coefficients, the rail's guide spacing [m], and driven (1: the drive equality's
       target moves as target0 [rad] + speed [rad/s] t, the next two). Where the plugin is not
       available, scotch_yoke_sim.model.plant parses this file without the block below, and a run
       applies the friction itself, step by step. -->
  <!-- friction-plugin: begin -->
  <extension>
    <plugin plugin="scotch_yoke.crank_friction">
      <instance name="crank_friction">
        <config key="numeric" value="scotch_yoke_crank_friction"/>
      </instance>
    </plugin>
  </extension>
  <!-- friction-plugin: end -->
  <custom>
    <numeric name="scotch_yoke_crank_friction" data="0.0019611613513818406 0.0019611613513818406 0.5 0 1 0 0 0.3 0 0 0"/>
  </custom>
</mujoco>
