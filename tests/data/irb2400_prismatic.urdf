<?xml version="1.0"?>
<!-- Broken variant of abb_irb2400_ros_industrial.urdf, written for the loader tests: joint_3 is prismatic. --><robot name="abb_irb2400">
  <link name="base_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/base_link.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/collision/base_link.stl"/></geometry></collision>
  </link>
  <link name="link_1">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_1.dae"/></geometry></visual>
  </link>
  <link name="link_2">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_2.dae"/></geometry></visual>
  </link>
  <link name="link_3">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_3.dae"/></geometry></visual>
  </link>
  <link name="link_4">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_4.dae"/></geometry></visual>
  </link>
  <link name="link_5">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_5.dae"/></geometry></visual>
  </link>
  <link name="link_6">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/link_6.dae"/></geometry></visual>
  </link>
  <link name="tool0"/>
  <link name="base"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="0" velocity="2.618"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0.1 0 0.615" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.7453" upper="1.9199" effort="0" velocity="2.618"/>
  </joint>
  <joint name="joint_3" type="prismatic">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.705" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="1.1345" effort="0" velocity="2.618"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="0.258 0 0.135" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.49" upper="3.49" effort="0" velocity="6.2832"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0.497 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="0" velocity="6.2832"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/><child link="link_6"/>
    <origin xyz="0.085 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-6.9813" upper="6.9813" effort="0" velocity="7.854"/>
  </joint>
  <joint name="joint_6-tool0" type="fixed">
    <parent link="link_6"/><child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
  </joint>
  <joint name="base_link-base" type="fixed">
    <parent link="base_link"/><child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
