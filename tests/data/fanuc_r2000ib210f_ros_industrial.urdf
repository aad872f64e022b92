<?xml version="1.0"?>
<!-- Test fixture written for this project in the style of a ROS-Industrial support package
     (package:// meshes, base_link->base fixed at the J2 height, link_6->flange and
     flange->tool0). The kinematic numbers are those of
     fanuc_r2000ib_support/urdf/r2000ib210f_macro.xacro (fanuc_experimental; limits there in degrees). -->
<robot name="fanuc_r2000ib210f">
  <link name="base_link"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/base_link.stl"/></geometry></visual></link>
  <link name="link_1"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_1.stl"/></geometry></visual></link>
  <link name="link_2"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_2.stl"/></geometry></visual></link>
  <link name="link_3"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_3.stl"/></geometry></visual></link>
  <link name="link_4"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_4.stl"/></geometry></visual></link>
  <link name="link_5"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_5.stl"/></geometry></visual></link>
  <link name="link_6"><visual><geometry><mesh filename="package://fanuc_r2000ib_support/meshes/r2000ib210f/visual/link_6.stl"/></geometry></visual></link>
  <link name="base"/>
  <link name="flange"/>
  <link name="tool0"/>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.670" rpy="0 0 0"/><parent link="base_link"/><child link="link_1"/><axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="1.6580627893946132"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0.312 0 0" rpy="0 0 0"/><parent link="link_1"/><child link="link_2"/><axis xyz="0 1 0"/>
    <limit lower="-1.0471975511965976" upper="1.3264502315156903" effort="0" velocity="1.5707963267948966"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 0 1.075" rpy="0 0 0"/><parent link="link_2"/><child link="link_3"/><axis xyz="0 -1 0"/>
    <limit lower="-2.303834612632515" upper="4.014257279586958" effort="0" velocity="1.6580627893946132"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0 0.225" rpy="0 0 0"/><parent link="link_3"/><child link="link_4"/><axis xyz="-1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="2.0943951023931953"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="1.280 0 0" rpy="0 0 0"/><parent link="link_4"/><child link="link_5"/><axis xyz="0 -1 0"/>
    <limit lower="-2.1816615649929116" upper="2.1816615649929116" effort="0" velocity="2.0943951023931953"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0.235 0 0" rpy="0 0 0"/><parent link="link_5"/><child link="link_6"/><axis xyz="-1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.3161255787892263"/>
  </joint>
  <joint name="base_link-base" type="fixed"><origin xyz="0 0 0.670" rpy="0 0 0"/><parent link="base_link"/><child link="base"/></joint>
  <joint name="joint_6-flange" type="fixed"><parent link="link_6"/><child link="flange"/></joint>
  <joint name="link_6-tool0" type="fixed"><origin xyz="0 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/><parent link="flange"/><child link="tool0"/></joint>
</robot>
