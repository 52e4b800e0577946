<!-- Planar biped walker (extract_qd), written for the `walker` and `qdrl_walker` tasks.
     Body dimensions, masses (capsules of density 1000), joint ranges and motor gears of the
     standard Walker2d benchmark robot: torso, thigh, leg and foot per leg, 6 actuated hinges.
     Local coordinates; the root z slide has ref 1.25 so that qpos[1] is the torso height and
     qpos[2] the torso pitch, the quantities of the health condition.
     Generalised coordinates: qpos = [x, z, pitch, thigh, leg, foot, thigh_left, leg_left,
     foot_left] (nq 9), qvel the same order (nv 9). Only robot-floor contacts exist (robot geoms
     have conaffinity 0). The foot geoms `right_foot` and `left_foot` define the feet-contact
     descriptor. -->
<mujoco model="walker">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <size njmax="200" nconmax="50"/>
  <default>
    <joint armature="0.01" damping="0.1" limited="true"/>
    <geom type="capsule" contype="1" conaffinity="0" condim="3" density="1000" friction="0.7 0.1 0.1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="100"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="100 5 0.1" contype="1" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 1.25">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" ref="1.25" limited="false" armature="0" damping="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <geom name="torso_geom" fromto="0 0 0.2 0 0 -0.2" size="0.05" friction="0.9 0.1 0.1"/>
      <!-- right leg: thigh 0.45 m (r 0.05), leg 0.5 m (r 0.04), foot 0.2 m forward (r 0.06) -->
      <body name="thigh" pos="0 0 -0.2">
        <joint name="thigh_joint" axis="0 -1 0" range="-150 0"/>
        <geom name="thigh_geom" fromto="0 0 0 0 0 -0.45" size="0.05"/>
        <body name="leg" pos="0 0 -0.45">
          <joint name="leg_joint" axis="0 -1 0" range="-150 0"/>
          <geom name="leg_geom" fromto="0 0 0 0 0 -0.5" size="0.04"/>
          <body name="foot" pos="0 0 -0.5">
            <joint name="foot_joint" axis="0 -1 0" range="-45 45"/>
            <geom name="right_foot" fromto="0 0 0 0.2 0 0" size="0.06" friction="0.9 0.1 0.1"/>
          </body>
        </body>
      </body>
      <!-- left leg: same geometry; its foot has the benchmark's higher friction (1.9) -->
      <body name="thigh_left" pos="0 0 -0.2">
        <joint name="thigh_left_joint" axis="0 -1 0" range="-150 0"/>
        <geom name="thigh_left_geom" fromto="0 0 0 0 0 -0.45" size="0.05" rgba="0.7 0.3 0.6 1"/>
        <body name="leg_left" pos="0 0 -0.45">
          <joint name="leg_left_joint" axis="0 -1 0" range="-150 0"/>
          <geom name="leg_left_geom" fromto="0 0 0 0 0 -0.5" size="0.04" rgba="0.7 0.3 0.6 1"/>
          <body name="foot_left" pos="0 0 -0.5">
            <joint name="foot_left_joint" axis="0 -1 0" range="-45 45"/>
            <geom name="left_foot" fromto="0 0 0 0.2 0 0" size="0.06" friction="1.9 0.1 0.1" rgba="0.7 0.3 0.6 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thigh" joint="thigh_joint"/>
    <motor name="leg" joint="leg_joint"/>
    <motor name="foot" joint="foot_joint"/>
    <motor name="thigh_left" joint="thigh_left_joint"/>
    <motor name="leg_left" joint="leg_left_joint"/>
    <motor name="foot_left" joint="foot_left_joint"/>
  </actuator>
</mujoco>
