<?xml version="1.0"?>
<package format="3">
  <name>eqd_task_plugin_example</name>
  <version>0.1.0</version>
  <description>
    An example C++ task plugin for extract_qd: the noisy Rastrigin function with a 2-D descriptor,
    built as a shared library that extract_qd's eqd_run and simulator_node load by name
    (task.plugin: eqd_task_plugin_example) without editing extract_qd.
  </description>
  <maintainer email="maintainers@extract-qd.org">extract_qd maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>extract_qd</depend>
  <depend>libclass-loader-dev</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
</package>
