<!-- Predator-prey arena (template) of mj-predator-prey-v1. seac fills the
     double-brace placeholders with the bodies generated from predator/,
     prey/ and obstacle/ (one per entity); see predator_prey/README.md.
     Units: m, s, kg. -->
<mujoco model="predator_prey">
  <compiler angle="radian" autolimits="true"/>
  <!-- Planar world: particles slide in the z = 0 plane, so gravity plays no
       part. MPE's step (0.1 s) is split into substeps of {{timestep}} s;
       semi-implicit Euler, so that a velocity set in the first substep moves
       the particle by exactly step * velocity. No warm start: a step depends
       on positions and velocities only (the state JSON). -->
  <option timestep="{{timestep}}" gravity="0 0 0" integrator="Euler" cone="pyramidal">
    <flag warmstart="disable"/>
  </option>
  <size njmax="{{njmax}}" nconmax="{{nconmax}}"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality offsamples="0"/>
  </visual>

  <custom>
    <!-- simple_tag's parameters that MuJoCo has no field for (multiagent
         core.py World and scenarios/simple_tag.py make_world). seac applies
         them once per step, as MPE does: v' = clip_max_speed((1 - damping) v
         + accel u / m * control_period). -->
    <numeric name="control_period" data="0.1"/>
    <numeric name="damping" data="0.25"/>
    <numeric name="predator_accel" data="3.0"/>
    <numeric name="predator_max_speed" data="1.0"/>
    <numeric name="prey_accel" data="4.0"/>
    <numeric name="prey_max_speed" data="1.3"/>
  </custom>

  <default>
    <!-- No joint damping: MPE's damping is a per-step rule that seac applies
         (see the custom numerics), not a viscous force. -->
    <joint type="slide" damping="0" armature="0" limited="false"/>
    <!-- Frictionless contacts (condim 1), as MPE's collision force is normal
         only. Particles are contact type 1 and touch particles and
         obstacles; obstacles are type 2, so obstacle pairs (which cannot
         move) are never tested.
         The contact is MPE's penalty spring (100 N/m on each body): solref
         "timeconst dampratio" gives a stiffness 1 / (timeconst dampratio)^2
         per unit of contact mass, 200 /s^2 between two 1 kg particles and
         100 /s^2 against an obstacle (solmix 1e6: a particle-obstacle
         contact takes the obstacle's solref), and a damping 2 / timeconst of
         0.2 /s (MPE's contact has none; its 0.25 per step is applied by
         seac). timeconst 10 s is far above 2 timesteps (MuJoCo raises
         smaller ones). Impedance 0.02: 98% of the other forces along the
         normal pass the contact, as with a penalty force. Measured
         differences from MPE: predator_prey/README.md. -->
    <geom type="sphere" contype="1" conaffinity="1" condim="1" solref="10 0.01" solimp="0.02 0.02 0.001"/>
    <default class="predator">
      <geom size="0.075" mass="1" solref="10 0.0070711" rgba="0.85 0.35 0.35 1"/>
    </default>
    <default class="prey">
      <geom size="0.05" mass="1" solref="10 0.0070711" rgba="0.35 0.85 0.35 1"/>
    </default>
    <default class="obstacle">
      <geom size="0.2" contype="2" conaffinity="1" solref="10 0.01" solmix="1e6" rgba="0.25 0.25 0.25 1"/>
    </default>
    <default class="centre">
      <site type="sphere" size="0.01" rgba="1 1 1 0.5"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.92 0.92 0.92" rgb2="0.85 0.85 0.85"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="4 4"/>
  </asset>

  <worldbody>
    <light name="top" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <!-- floor and arena border are visual only (contype 0): MPE has no walls;
         leaving [-1, 1]^2 is penalised instead -->
    <geom name="floor" type="plane" size="1.6 1.6 0.1" pos="0 0 -0.2" material="floor"
          contype="0" conaffinity="0"/>
    <geom name="border_n" type="box" size="1.0 0.005 0.005" pos="0 1 -0.19" rgba="0.2 0.2 0.8 1" contype="0" conaffinity="0"/>
    <geom name="border_s" type="box" size="1.0 0.005 0.005" pos="0 -1 -0.19" rgba="0.2 0.2 0.8 1" contype="0" conaffinity="0"/>
    <geom name="border_e" type="box" size="0.005 1.0 0.005" pos="1 0 -0.19" rgba="0.2 0.2 0.8 1" contype="0" conaffinity="0"/>
    <geom name="border_w" type="box" size="0.005 1.0 0.005" pos="-1 0 -0.19" rgba="0.2 0.2 0.8 1" contype="0" conaffinity="0"/>
    <camera name="top" pos="0 0 3.2" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <camera name="perspective" pos="0 -3.0 2.4" xyaxes="1 0 0 0 0.62 0.78" fovy="45"/>
{{bodies}}
  </worldbody>
</mujoco>
