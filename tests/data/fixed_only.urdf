<?xml version="1.0"?>
<!-- Written for the loader tests: links joined by fixed joints only, no revolute chain. -->
<robot name="fixed_only">
  <link name="base_link"/>
  <link name="plate"/>
  <link name="tool0"/>
  <joint name="base_link-plate" type="fixed"><parent link="base_link"/><child link="plate"/><origin xyz="0 0 0.1" rpy="0 0 0"/></joint>
  <joint name="plate-tool0" type="fixed"><parent link="plate"/><child link="tool0"/><origin xyz="0.2 0 0" rpy="0 0 0"/></joint>
</robot>
