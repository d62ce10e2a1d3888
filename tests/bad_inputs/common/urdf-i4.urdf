<?xml version="1.0"?>
<!-- Mechanism 'i4' 1.0.0 drawn by pmcal after its URDF convention 1 (docs/urdf.md), at the reference pose X=0.75, Y=0, Z=-0.6, T=0.
     The tree reaches the platform through leg 1; every leg ends at a closure frame legN_B_leg that meets legN_B_platform
     when the passive joints are at 0 and the actuators at their values for the reference pose,
     leg1_actuator = -0.05250123875326296, leg2_actuator = 0.12930123875326283, leg3_actuator = -0.05250123875326296, leg4_actuator = 0.13170123875326278.
     `pmcal urdf import` reads the geometry back from joint origins and link geometry. -->
<robot name="i4">
  <pmcal mechanism="i4" mechanism_version="1.0.0" convention="1">
    <reference_pose>
      <coordinate name="X" value="0.75"/>
      <coordinate name="Y" value="0"/>
      <coordinate name="Z" value="-0.6000000000000001"/>
      <coordinate name="T" value="0"/>
    </reference_pose>
    <unlimited_stroke joint="leg1_actuator" side="both"/>
    <unlimited_stroke joint="leg2_actuator" side="both"/>
    <unlimited_stroke joint="leg3_actuator" side="both"/>
    <unlimited_stroke joint="leg4_actuator" side="both"/>
  </pmcal>
  <material name="pmcal_actuator"><color rgba="0.25 0.4 0.7 1"/></material>
  <material name="pmcal_rod"><color rgba="0.8 0.8 0.82 1"/></material>
  <material name="pmcal_platform"><color rgba="0.85 0.5 0.15 1"/></material>
  <link name="base"/>
  <link name="leg1_carriage">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry></collision>
  </link>
  <joint name="leg1_actuator" type="prismatic">
    <parent link="base"/><child link="leg1_carriage"/><origin xyz="0 -0.4 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.6954962030773584" upper="0.877755152160096" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_A1"/>
  <joint name="leg1_A1" type="revolute">
    <parent link="leg1_carriage"/><child link="leg1_A1"/><origin xyz="0 0 0" rpy="-2.4463735976227987 -0.6752390561190502 -0.48063066716031705"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg1_A2" type="revolute">
    <parent link="leg1_A1"/><child link="leg1_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_rod">
    <visual><origin xyz="-0.03460615596036728 1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="-0.03460615596036728 1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
    <visual><origin xyz="0.03460615596036728 -1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0.03460615596036728 -1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
  </link>
  <link name="leg1_B1"/>
  <joint name="leg1_B1" type="revolute">
    <parent link="leg1_rod"/><child link="leg1_B1"/><origin xyz="0 0 1.001" rpy="2.6180065799768624 -0.806369899820334 -4.0102078438610756e-17"/><axis xyz="-2.7755575615628914e-17 -0.8660317547072598 -0.499988999717658"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg1_B2" type="revolute">
    <parent link="leg1_B1"/><child link="leg1_B_leg"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0.6921231192073456 -0.36088178986914365 0.6250839316440132"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_B_leg"/>
  <link name="leg2_carriage">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry></collision>
  </link>
  <joint name="leg2_actuator" type="prismatic">
    <parent link="base"/><child link="leg2_carriage"/><origin xyz="1.4232 -0.4 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.800955152160096" upper="0.7722962030773584" effort="0" velocity="0"/>
  </joint>
  <link name="leg2_A1"/>
  <joint name="leg2_A1" type="revolute">
    <parent link="leg2_carriage"/><child link="leg2_A1"/><origin xyz="0 0 0" rpy="-2.4463735976227983 0.6752390561190503 0.48063066716031716"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg2_A2" type="revolute">
    <parent link="leg2_A1"/><child link="leg2_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg2_rod">
    <visual><origin xyz="-0.03460615596036728 1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="-0.03460615596036728 1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
    <visual><origin xyz="0.03460615596036728 -1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0.03460615596036728 -1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
  </link>
  <joint name="leg2_B_leg" type="fixed">
    <parent link="leg2_rod"/><child link="leg2_B_leg"/><origin xyz="0 0 1.001" rpy="2.6180065799768624 0.806369899820334 -4.0102078438610756e-17"/>
  </joint>
  <link name="leg2_B_leg"/>
  <link name="leg3_carriage">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry></collision>
  </link>
  <joint name="leg3_actuator" type="prismatic">
    <parent link="base"/><child link="leg3_carriage"/><origin xyz="0 0.4 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.6954962030773584" upper="0.877755152160096" effort="0" velocity="0"/>
  </joint>
  <link name="leg3_A1"/>
  <joint name="leg3_A1" type="revolute">
    <parent link="leg3_carriage"/><child link="leg3_A1"/><origin xyz="0 0 0" rpy="2.4463735976227987 -0.6752390561190502 0.48063066716031705"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg3_A2" type="revolute">
    <parent link="leg3_A1"/><child link="leg3_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg3_rod">
    <visual><origin xyz="-0.03460615596036728 -1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="-0.03460615596036728 -1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
    <visual><origin xyz="0.03460615596036728 1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0.03460615596036728 1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
  </link>
  <joint name="leg3_B_leg" type="fixed">
    <parent link="leg3_rod"/><child link="leg3_B_leg"/><origin xyz="0 0 1.001" rpy="-2.6180065799768624 -0.806369899820334 4.0102078438610756e-17"/>
  </joint>
  <link name="leg3_B_leg"/>
  <link name="leg4_carriage">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.032 0.032 0.032"/></geometry></collision>
  </link>
  <joint name="leg4_actuator" type="prismatic">
    <parent link="base"/><child link="leg4_carriage"/><origin xyz="1.4208 0.4 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.7985551521600961" upper="0.7746962030773583" effort="0" velocity="0"/>
  </joint>
  <link name="leg4_A1"/>
  <joint name="leg4_A1" type="revolute">
    <parent link="leg4_carriage"/><child link="leg4_A1"/><origin xyz="0 0 0" rpy="2.4463735976227983 0.6752390561190503 -0.48063066716031716"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg4_A2" type="revolute">
    <parent link="leg4_A1"/><child link="leg4_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg4_rod">
    <visual><origin xyz="-0.03460615596036728 -1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="-0.03460615596036728 -1.3877787807814458e-18 0.5365889729646984" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
    <visual><origin xyz="0.03460615596036728 1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0.03460615596036728 1.3877787807814458e-18 0.46441102703530146" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="1.001"/></geometry></collision>
  </link>
  <joint name="leg4_B_leg" type="fixed">
    <parent link="leg4_rod"/><child link="leg4_B_leg"/><origin xyz="0 0 1.001" rpy="-2.6180065799768624 0.806369899820334 4.0102078438610756e-17"/>
  </joint>
  <link name="leg4_B_leg"/>
  <link name="platform1">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.10429620968657075" length="0.016"/></geometry><material name="pmcal_platform"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.10429620968657075" length="0.016"/></geometry></collision>
  </link>
  <link name="platform2">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.10429620968657075" length="0.016"/></geometry><material name="pmcal_platform"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.10429620968657075" length="0.016"/></geometry></collision>
  </link>
  <joint name="platform1" type="fixed">
    <parent link="leg1_B_leg"/><child link="platform1"/><origin xyz="0.08 0.0536 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector">
    <visual name="pinion"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.025" length="0.02"/></geometry><material name="pmcal_platform"/></visual>
    <collision name="pinion"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.025" length="0.02"/></geometry></collision>
  </link>
  <joint name="end_effector" type="fixed">
    <parent link="platform1"/><child link="end_effector"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="platform2" type="fixed">
    <parent link="end_effector"/><child link="platform2"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="leg1_B_platform"/>
  <joint name="leg1_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg1_B_platform"/><origin xyz="-0.08 -0.0536 0" rpy="0 0 0"/>
  </joint>
  <link name="leg2_B_platform"/>
  <joint name="leg2_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg2_B_platform"/><origin xyz="0.08 -0.0536 0" rpy="0 0 0"/>
  </joint>
  <link name="leg3_B_platform"/>
  <joint name="leg3_B_platform" type="fixed">
    <parent link="platform2"/><child link="leg3_B_platform"/><origin xyz="-0.08 0.0536 0" rpy="0 0 0"/>
  </joint>
  <link name="leg4_B_platform"/>
  <joint name="leg4_B_platform" type="fixed">
    <parent link="platform2"/><child link="leg4_B_platform"/><origin xyz="0.08 0.0536 0" rpy="0 0 0"/>
  </joint>
</robot>
