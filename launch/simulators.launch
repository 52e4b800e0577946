<!-- COUNT simulator workers named simulator_1 .. simulator_COUNT (roslaunch has no loop:
     the file includes itself). Start it alone on a second machine, with ROS_MASTER_URI pointing
     at the optimizer's master, to add workers there:
       roslaunch extract_qd simulators.launch count:=4 prefix:=$(hostname)_ -->
<launch>
  <arg name="count" default="1"/>
  <arg name="threads" default="1" doc="evaluation threads per worker (0: every core)"/>
  <arg name="prefix" default="" doc="name prefix, to keep names unique across machines"/>
  <arg name="min_result_subscribers" default="1" doc="2 when a recorder must hear every result"/>
  <arg name="key_file" default="" doc="the run's shared key file (when the optimizer has one)"/>
  <node name="$(arg prefix)simulator_$(arg count)" pkg="extract_qd" type="simulator_node" output="log">
    <param name="threads" type="int" value="$(arg threads)"/>
    <param name="min_result_subscribers" type="int" value="$(arg min_result_subscribers)"/>
    <param name="key_file" type="str" value="$(arg key_file)"/>
  </node>
  <include file="$(find extract_qd)/launch/simulators.launch" if="$(eval int(arg('count')) > 1)">
    <arg name="count" value="$(eval int(arg('count')) - 1)"/>
    <arg name="threads" value="$(arg threads)"/>
    <arg name="prefix" value="$(arg prefix)"/>
    <arg name="min_result_subscribers" value="$(arg min_result_subscribers)"/>
    <arg name="key_file" value="$(arg key_file)"/>
  </include>
</launch>
