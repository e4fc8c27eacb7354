<!--
  The 5-link planar arm of the thesis (section 5.2.3): five links of 1 m, hinge joints
  about z, base at the origin. Joint angles are relative (joint i turns link i against
  link i-1; joint 1 against the world x axis), so the start posture q0 = (pi/2, 0, 0, 0, 0)
  points the stretched arm along +y and puts the tip at (0, 5).

  Included by every task scene (models/<task>.xml); elements that code reads are named.

  Links: capsules of radius 0.05 and mass 1 kg. Tracking: each joint has a position
  actuator (kp = 1e4 N m/rad) whose force is limited to 8000 N m, plus joint damping
  (200 N m s/rad) and joint armature 1 kg m^2; the implicitfast integrator integrates the
  damping implicitly, so one 0.01 s physics step per control step is stable. Measured
  (tests/suite/test_tasks.py::test_tracking): 2 s minimum-jerk movements of up to 1.5 rad
  per joint are followed within 0.025 rad at every step and settle to 3e-4 rad 0.3 s later;
  halving the timestep to 0.005 s changes the tracking error by less than 0.002 rad, so
  0.01 s is kept (it is the largest lever on episode throughput). Heavier links (8.4 kg,
  density 1000) lagged by 0.27 rad with the same gains. No gravity: the arm moves in the
  horizontal plane.

  Stability under any set-points in ctrlrange (tests/suite/test_reliability.py): the
  damping is the joint's, not the actuator's (kv), so the force limit caps the spring
  only and the damping always acts; speeds then stay below about forcerange / damping
  plus what a contact adds. With kv inside the actuator and no limit, random set-points
  drove joint speeds past 1e3 rad/s and MuJoCo reset the state (mjWARN_BADQACC). Without
  the limit the two placements of the damping give the same motion; the limit is far above
  the torques of DMP movements before their first contact (those of weights drawn with
  sigma 1 and 2 are unchanged) and a limit of 15000 N m let random set-points diverge again.
-->
<mujoco model="arm5">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="implicitfast" gravity="0 0 0"/>

  <default>
    <default class="link">
      <geom type="capsule" size="0.05" fromto="0 0 0 1 0 0" mass="1"
            contype="1" conaffinity="1" condim="1" rgba="0.25 0.45 0.8 1"/>
      <joint type="hinge" axis="0 0 1" armature="1" damping="200"/>
    </default>
    <position kp="10000" kv="0" forcerange="-8000 8000" ctrlrange="-3.14159265 3.14159265"/>
  </default>

  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" class="link"/>
      <geom name="link1_geom" class="link"/>
      <body name="link2" pos="1 0 0">
        <joint name="joint2" class="link"/>
        <geom name="link2_geom" class="link"/>
        <body name="link3" pos="1 0 0">
          <joint name="joint3" class="link"/>
          <geom name="link3_geom" class="link"/>
          <body name="link4" pos="1 0 0">
            <joint name="joint4" class="link"/>
            <geom name="link4_geom" class="link"/>
            <body name="link5" pos="1 0 0">
              <joint name="joint5" class="link"/>
              <geom name="link5_geom" class="link"/>
              <site name="tip" pos="1 0 0" size="0.03" rgba="1 0.6 0 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="act1" joint="joint1"/>
    <position name="act2" joint="joint2"/>
    <position name="act3" joint="joint3"/>
    <position name="act4" joint="joint4"/>
    <position name="act5" joint="joint5"/>
  </actuator>

  <sensor>
    <framepos name="tip_pos" objtype="site" objname="tip"/>
    <!-- any contact between two arm geoms; MuJoCo already excludes parent-child pairs,
         so this fires exactly when two non-adjacent links touch -->
    <contact name="self_contact" subtree1="link1" subtree2="link1" data="found" reduce="mindist"/>
  </sensor>

  <keyframe>
    <key name="start" qpos="1.5707963267948966 0 0 0 0" ctrl="1.5707963267948966 0 0 0 0"/>
  </keyframe>
</mujoco>
