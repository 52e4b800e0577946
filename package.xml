<?xml version="1.0"?>
<package format="3">
  <name>extract_qd</name>
  <version>0.1.0</version>
  <description>
    Extract-QD: Quality-Diversity optimisation under noisy evaluations (Extract-MAP-Elites and
    the Uncertain-QD methods of the Extract-QD framework) with a ROS-free core library,
    an in-process runner and ROS 1 nodes.
  </description>
  <maintainer email="maintainers@extract-qd.org">extract_qd maintainers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>

  <test_depend>gtest</test_depend>
  <test_depend>rosunit</test_depend>
</package>
