<?xml version="1.0"?>
<package format="3">
  <name>extract_qd</name>
  <version>0.1.0</version>
  <description>
    Extract-QD: Quality-Diversity optimisation under noisy evaluations (Extract-MAP-Elites and
    the Uncertain-QD methods of the Extract-QD framework) with a ROS-free core library,
    an in-process runner and ROS 1 optimiser and simulator nodes.
  </description>
  <maintainer email="maintainers@extract-qd.org">extract_qd maintainers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>std_msgs</depend>
  <!-- the optimizer's `pause` service (std_srvs/SetBool) -->
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <!-- task backends: Bullet (hexapod), urdfdom (URDF parsing), MuJoCo 2.2 (Debian's libmujoco-dev;
       its CMake config needs libqhull-dev) -->
  <depend>bullet</depend>
  <depend>urdfdom</depend>
  <depend>libmujoco-dev</depend>
  <build_depend>libqhull-dev</build_depend>
  <!-- OpenSSL's libcrypto: SHA-256 checkpoint checksums, HMAC-SHA256 signed evaluation traffic -->
  <depend>libssl-dev</depend>
  <!-- libtorch (CMake's find_package(Torch)): the TD3 learner of the `pga` variation, built as
       libextract_qd_pg.so and loaded only by the presets that use it -->
  <depend>libtorch-dev</depend>
  <!-- task plugins of other packages, loaded by name at run time (Debian's libclass-loader-dev) -->
  <depend>libclass-loader-dev</depend>
  <!-- the Python client `extract_qd` (catkin_python_setup) and its examples -->
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <!-- scripts/campaign.py, analyse.py, live_view.py -->
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>python3-nose</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosservice</test_depend>
  <test_depend>liburdfdom-tools</test_depend>
  <test_depend>libmujoco-samples</test_depend>
</package>
