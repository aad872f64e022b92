<?xml version="1.0"?>
<!-- Written for the loader tests: the robot element is never closed. -->
<robot name="malformed">
  <link name="base_link"/>
  <link name="link_1">
