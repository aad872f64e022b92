<?xml version="1.0"?>
<!-- Test fixture: the kinematics of ROS-Industrial's motoman/motoman_hc10_support/urdf/hc10_macro.xacro
     instantiated with an empty prefix by PyPI xacro, visuals, collisions and the materials include left out. -->
<robot name="motoman_hc10">
  <!-- link list -->
  <link name="base_link">
    </link>
  <link name="link_1_s">
    </link>
  <link name="link_2_l">
    </link>
  <link name="link_3_u">
    </link>
  <link name="link_4_r">
    </link>
  <link name="link_5_b">
    </link>
  <link name="link_6_t">
    </link>
  <link name="tool0"/>
  <!-- end of link list -->
  <!-- joint list -->
  <joint name="joint_1_s" type="revolute">
    <parent link="base_link"/>
    <child link="link_1_s"/>
    <origin rpy="0 0 0" xyz="0 0 0.275"/>
    <axis xyz="0 0 1"/>
    <limit effort="368.48" lower="-3.141592653589793" upper="3.141592653589793" velocity="2.2689280275926285"/>
  </joint>
  <joint name="joint_2_l" type="revolute">
    <parent link="link_1_s"/>
    <child link="link_2_l"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="368.48" lower="-3.141592653589793" upper="3.141592653589793" velocity="2.2689280275926285"/>
  </joint>
  <joint name="joint_3_u" type="revolute">
    <parent link="link_2_l"/>
    <child link="link_3_u"/>
    <origin rpy="0 0 0" xyz="0 0 0.700"/>
    <axis xyz="0 -1 0"/>
    <limit effort="141.12" lower="-0.08726646259971647" upper="6.19591884457987" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_4_r" type="revolute">
    <parent link="link_3_u"/>
    <child link="link_4_r"/>
    <origin rpy="0 0 0" xyz="0 0 -0.500"/>
    <axis xyz="0 0 1"/>
    <limit effort="39.20" lower="-3.141592653589793" upper="3.141592653589793" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_5_b" type="revolute">
    <parent link="link_4_r"/>
    <child link="link_5_b"/>
    <origin rpy="0 0 0" xyz="0 0.162 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="31.36" lower="-3.141592653589793" upper="3.141592653589793" velocity="4.363323129985824"/>
  </joint>
  <joint name="joint_6_t" type="revolute">
    <parent link="link_5_b"/>
    <child link="link_6_t"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="31.36" lower="-3.141592653589793" upper="3.141592653589793" velocity="4.363323129985824"/>
  </joint>
  <joint name="joint_6_t-tool0" type="fixed">
    <origin rpy="3.141592653589793 0 0" xyz="0 0 -0.130"/>
    <parent link="link_6_t"/>
    <child link="tool0"/>
  </joint>
  <!-- end of joint list -->
  <!-- ROS base_link to Robot Manufacturer World Coordinates transform -->
  <link name="base"/>
  <joint name="base_link-base" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.275"/>
    <parent link="base_link"/>
    <child link="base"/>
  </joint>
</robot>
