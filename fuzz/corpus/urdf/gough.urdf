<?xml version="1.0"?>
<!-- Mechanism 'gough' 1.0.0 drawn by pmcal after its URDF convention 1 (docs/urdf.md), at the reference pose x=0, y=0, z=0.85, rx=0, ry=0, rz=0.
     The tree reaches the platform through leg 1; every leg ends at a closure frame legN_B_leg that meets legN_B_platform
     when the passive joints are at 0 and the actuators at their values for the reference pose,
     leg1_actuator = 0.16251666673234333, leg2_actuator = 0.16251666673234333, leg3_actuator = 0.16251666673234333, leg4_actuator = 0.16251666673234333, leg5_actuator = 0.16251666673234333, leg6_actuator = 0.16251666673234333.
     `pmcal urdf import` reads the geometry back from joint origins and link geometry. -->
<robot name="gough">
  <pmcal mechanism="gough" mechanism_version="1.0.0" convention="1">
    <reference_pose>
      <coordinate name="x" value="0"/>
      <coordinate name="y" value="0"/>
      <coordinate name="z" value="0.85"/>
      <coordinate name="rx" value="0"/>
      <coordinate name="ry" value="0"/>
      <coordinate name="rz" value="0"/>
    </reference_pose>
  </pmcal>
  <material name="pmcal_actuator"><color rgba="0.25 0.4 0.7 1"/></material>
  <material name="pmcal_rod"><color rgba="0.8 0.8 0.82 1"/></material>
  <material name="pmcal_platform"><color rgba="0.85 0.5 0.15 1"/></material>
  <link name="base"/>
  <link name="leg1_A1"/>
  <joint name="leg1_A1" type="revolute">
    <parent link="base"/><child link="leg1_A1"/><origin xyz="0.492403876506104 -0.08682408883346517 0" rpy="0.17624509346397654 -0.32967811956201276 -0.05759177541644312"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg1_A2" type="revolute">
    <parent link="leg1_A1"/><child link="leg1_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg1_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg1_actuator" type="prismatic">
    <parent link="leg1_rod"/><child link="leg1_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_B1"/>
  <joint name="leg1_B1" type="revolute">
    <parent link="leg1_piston"/><child link="leg1_B1"/><origin xyz="0 0 0.75" rpy="-0.16666221447991628 0.33448976628933974 0"/><axis xyz="-0.3282872571225162 -0.15669767941254428 0.9314898357350435"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_B2"/>
  <joint name="leg1_B2" type="revolute">
    <parent link="leg1_B1"/><child link="leg1_B2"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0.9861439701537152 0.16589174219794126"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg1_B3" type="revolute">
    <parent link="leg1_B2"/><child link="leg1_B_leg"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0.9445779358057094 -0.05446014502543772 0.32373849908967167"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_B_leg"/>
  <link name="leg2_A1"/>
  <joint name="leg2_A1" type="revolute">
    <parent link="base"/><child link="leg2_A1"/><origin xyz="0.492403876506104 0.08682408883346517 0" rpy="-0.17624509346397654 -0.3296781195620127 0.057591775416443114"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg2_A2" type="revolute">
    <parent link="leg2_A1"/><child link="leg2_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg2_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg2_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg2_actuator" type="prismatic">
    <parent link="leg2_rod"/><child link="leg2_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <joint name="leg2_B_leg" type="fixed">
    <parent link="leg2_piston"/><child link="leg2_B_leg"/><origin xyz="0 0 0.75" rpy="0.16666221447991628 0.3344897662893397 0"/>
  </joint>
  <link name="leg2_B_leg"/>
  <link name="leg3_A1"/>
  <joint name="leg3_A1" type="revolute">
    <parent link="base"/><child link="leg3_A1"/><origin xyz="-0.17101007166283436 0.4698463103929542 0" rpy="0.22774738229302607 0.29712949660944427 0.06775255371468437"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg3_A2" type="revolute">
    <parent link="leg3_A1"/><child link="leg3_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg3_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg3_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg3_actuator" type="prismatic">
    <parent link="leg3_rod"/><child link="leg3_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <joint name="leg3_B_leg" type="fixed">
    <parent link="leg3_piston"/><child link="leg3_B_leg"/><origin xyz="0 0 0.75" rpy="-0.21760323314301389 -0.30453310869466643 -7.273572406479413e-18"/>
  </joint>
  <link name="leg3_B_leg"/>
  <link name="leg4_A1"/>
  <joint name="leg4_A1" type="revolute">
    <parent link="base"/><child link="leg4_A1"/><origin xyz="-0.3213938048432697 0.383022221559489 0" rpy="0.37140840094316735 0.026504888310686387 0.010321663347112486"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg4_A2" type="revolute">
    <parent link="leg4_A1"/><child link="leg4_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg4_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg4_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg4_actuator" type="prismatic">
    <parent link="leg4_rod"/><child link="leg4_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <joint name="leg4_B_leg" type="fixed">
    <parent link="leg4_piston"/><child link="leg4_B_leg"/><origin xyz="0 0 0.75" rpy="-0.3712716044533721 -0.028443292523760114 1.7354254263616436e-18"/>
  </joint>
  <link name="leg4_B_leg"/>
  <link name="leg5_A1"/>
  <joint name="leg5_A1" type="revolute">
    <parent link="base"/><child link="leg5_A1"/><origin xyz="-0.32139380484326974 -0.38302222155948895 0" rpy="-0.37140840094316724 0.026504888310686446 -0.010321663347112509"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg5_A2" type="revolute">
    <parent link="leg5_A1"/><child link="leg5_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg5_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg5_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg5_actuator" type="prismatic">
    <parent link="leg5_rod"/><child link="leg5_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <joint name="leg5_B_leg" type="fixed">
    <parent link="leg5_piston"/><child link="leg5_B_leg"/><origin xyz="0 0 0.75" rpy="0.371271604453372 -0.028443292523760176 1.7354254263616436e-18"/>
  </joint>
  <link name="leg5_B_leg"/>
  <link name="leg6_A1"/>
  <joint name="leg6_A1" type="revolute">
    <parent link="base"/><child link="leg6_A1"/><origin xyz="-0.17101007166283427 -0.4698463103929542 0" rpy="-0.22774738229302607 0.29712949660944427 -0.06775255371468437"/><axis xyz="1 0 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <joint name="leg6_A2" type="revolute">
    <parent link="leg6_A1"/><child link="leg6_rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="0"/>
  </joint>
  <link name="leg6_rod">
    <visual><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry><material name="pmcal_actuator"/></visual>
    <collision><origin xyz="0 0 0.26249999999999996" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.5249999999999999"/></geometry></collision>
  </link>
  <link name="leg6_piston">
    <visual><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry><material name="pmcal_rod"/></visual>
    <collision><origin xyz="0 0 0.48750000000000004" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.5249999999999999"/></geometry></collision>
  </link>
  <joint name="leg6_actuator" type="prismatic">
    <parent link="leg6_rod"/><child link="leg6_piston"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="0" velocity="0"/>
  </joint>
  <joint name="leg6_B_leg" type="fixed">
    <parent link="leg6_piston"/><child link="leg6_B_leg"/><origin xyz="0 0 0.75" rpy="0.21760323314301389 -0.30453310869466643 7.273572406479413e-18"/>
  </joint>
  <link name="leg6_B_leg"/>
  <link name="platform1">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.32000000000000006" length="0.04"/></geometry><material name="pmcal_platform"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.32000000000000006" length="0.04"/></geometry></collision>
  </link>
  <joint name="platform1" type="fixed">
    <parent link="leg1_B_leg"/><child link="platform1"/><origin xyz="-0.19283628290596178 0.22981333293569342 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
  <joint name="end_effector" type="fixed">
    <parent link="platform1"/><child link="end_effector"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="leg1_B_platform"/>
  <joint name="leg1_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg1_B_platform"/><origin xyz="0.19283628290596178 -0.22981333293569342 0" rpy="0 0 0"/>
  </joint>
  <link name="leg2_B_platform"/>
  <joint name="leg2_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg2_B_platform"/><origin xyz="0.1928362829059618 0.2298133329356934 0" rpy="0 0 0"/>
  </joint>
  <link name="leg3_B_platform"/>
  <joint name="leg3_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg3_B_platform"/><origin xyz="0.10260604299770064 0.2819077862357725 0" rpy="0 0 0"/>
  </joint>
  <link name="leg4_B_platform"/>
  <joint name="leg4_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg4_B_platform"/><origin xyz="-0.2954423259036624 0.05209445330007908 0" rpy="0 0 0"/>
  </joint>
  <link name="leg5_B_platform"/>
  <joint name="leg5_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg5_B_platform"/><origin xyz="-0.2954423259036624 -0.05209445330007914 0" rpy="0 0 0"/>
  </joint>
  <link name="leg6_B_platform"/>
  <joint name="leg6_B_platform" type="fixed">
    <parent link="platform1"/><child link="leg6_B_platform"/><origin xyz="0.1026060429977007 -0.2819077862357725 0" rpy="0 0 0"/>
  </joint>
</robot>
