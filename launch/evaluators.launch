<!-- COUNT external evaluator nodes (any program that speaks docs/protocol.md, e.g. a Python
     client from `extract_qd.Evaluator`) named PREFIXevaluator_1 .. PREFIXevaluator_COUNT, the way
     simulators.launch starts simulator nodes (roslaunch has no loop: the file includes itself):
       roslaunch extract_qd evaluators.launch pkg:=my_robot type:=my_evaluator.py count:=2 -->
<launch>
  <arg name="pkg" default="extract_qd" doc="package of the evaluator program"/>
  <arg name="type" default="numpy_arm_evaluator.py" doc="the evaluator program (rosrun-style name)"/>
  <arg name="count" default="1"/>
  <arg name="prefix" default="" doc="name prefix, to keep names unique across machines"/>
  <arg name="workers" default="1" doc="parallel evaluations per evaluator (its ~workers)"/>
  <arg name="processes" default="false" doc="true: a process pool instead of threads (its ~processes)"/>
  <arg name="key_file" default="" doc="the run's shared key file (when the optimizer has one)"/>
  <arg name="output" default="log" doc="log | screen"/>
  <node name="$(arg prefix)evaluator_$(arg count)" pkg="$(arg pkg)" type="$(arg type)" output="$(arg output)">
    <param name="workers" type="int" value="$(arg workers)"/>
    <param name="processes" type="bool" value="$(arg processes)"/>
    <param name="key_file" type="str" value="$(arg key_file)"/>
  </node>
  <include file="$(find extract_qd)/launch/evaluators.launch" if="$(eval int(arg('count')) > 1)">
    <arg name="pkg" value="$(arg pkg)"/>
    <arg name="type" value="$(arg type)"/>
    <arg name="count" value="$(eval int(arg('count')) - 1)"/>
    <arg name="prefix" value="$(arg prefix)"/>
    <arg name="workers" value="$(arg workers)"/>
    <arg name="processes" value="$(arg processes)"/>
    <arg name="key_file" value="$(arg key_file)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
</launch>
