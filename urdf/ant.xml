<!-- Four-legged ant (extract_qd), written for the `ant` and `qdrl_ant` tasks.
     Body dimensions, masses (density 5), joint ranges and motor gears of the standard Ant
     benchmark robot: a sphere torso (r 0.25) on a free joint, four legs of a fixed hip segment,
     a thigh (hip joint, +-30 deg about z) and a lower leg (ankle joint, 30..70 deg in magnitude),
     capsules of radius 0.08, 8 motors of gear 150. Like the benchmark, the ankles start at 0,
     outside their range; the joint limits push them in during the first steps.
     qpos = [x, y, z, qw, qx, qy, qz, 8 joints] (nq 15), qvel = [vx, vy, vz, wx, wy, wz,
     8 joints] (nv 14). Lower-leg geoms `front_left_foot`, `front_right_foot`, `back_left_foot`,
     `back_right_foot` define the feet-contact descriptor. -->
<mujoco model="ant">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <size njmax="300" nconmax="100"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom type="capsule" contype="1" conaffinity="0" condim="3" density="5" friction="1 0.5 0.5" margin="0.01" size="0.08"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="100 100 0.1" contype="1" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 0.75">
      <freejoint name="root"/>
      <geom name="torso_geom" type="sphere" size="0.25"/>
      <body name="front_left_leg">
        <geom name="front_left_hip" fromto="0 0 0 0.2 0.2 0"/>
        <body name="front_left_thigh" pos="0.2 0.2 0">
          <joint name="hip_1" axis="0 0 1" range="-30 30"/>
          <geom name="front_left_thigh_geom" fromto="0 0 0 0.2 0.2 0"/>
          <body name="front_left_shin" pos="0.2 0.2 0">
            <joint name="ankle_1" axis="-1 1 0" range="30 70"/>
            <geom name="front_left_foot" fromto="0 0 0 0.4 0.4 0"/>
          </body>
        </body>
      </body>
      <body name="front_right_leg">
        <geom name="front_right_hip" fromto="0 0 0 -0.2 0.2 0"/>
        <body name="front_right_thigh" pos="-0.2 0.2 0">
          <joint name="hip_2" axis="0 0 1" range="-30 30"/>
          <geom name="front_right_thigh_geom" fromto="0 0 0 -0.2 0.2 0"/>
          <body name="front_right_shin" pos="-0.2 0.2 0">
            <joint name="ankle_2" axis="1 1 0" range="-70 -30"/>
            <geom name="front_right_foot" fromto="0 0 0 -0.4 0.4 0"/>
          </body>
        </body>
      </body>
      <body name="back_left_leg">
        <geom name="back_left_hip" fromto="0 0 0 -0.2 -0.2 0"/>
        <body name="back_left_thigh" pos="-0.2 -0.2 0">
          <joint name="hip_3" axis="0 0 1" range="-30 30"/>
          <geom name="back_left_thigh_geom" fromto="0 0 0 -0.2 -0.2 0"/>
          <body name="back_left_shin" pos="-0.2 -0.2 0">
            <joint name="ankle_3" axis="-1 1 0" range="-70 -30"/>
            <geom name="back_left_foot" fromto="0 0 0 -0.4 -0.4 0"/>
          </body>
        </body>
      </body>
      <body name="back_right_leg">
        <geom name="back_right_hip" fromto="0 0 0 0.2 -0.2 0"/>
        <body name="back_right_thigh" pos="0.2 -0.2 0">
          <joint name="hip_4" axis="0 0 1" range="-30 30"/>
          <geom name="back_right_thigh_geom" fromto="0 0 0 0.2 -0.2 0"/>
          <body name="back_right_shin" pos="0.2 -0.2 0">
            <joint name="ankle_4" axis="1 1 0" range="30 70"/>
            <geom name="back_right_foot" fromto="0 0 0 0.4 -0.4 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <!-- actuator order of the benchmark: back right, front left, front right, back left -->
  <actuator>
    <motor name="hip_4" joint="hip_4"/>
    <motor name="ankle_4" joint="ankle_4"/>
    <motor name="hip_1" joint="hip_1"/>
    <motor name="ankle_1" joint="ankle_1"/>
    <motor name="hip_2" joint="hip_2"/>
    <motor name="ankle_2" joint="ankle_2"/>
    <motor name="hip_3" joint="hip_3"/>
    <motor name="ankle_3" joint="ankle_3"/>
  </actuator>
</mujoco>
