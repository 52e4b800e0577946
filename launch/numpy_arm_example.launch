<!-- An experiment against an external evaluator: the optimizer runs the external task numpy_arm
     (config/tasks/numpy_arm.yaml) with no simulator node; EVALUATORS Python evaluators
     (scripts/examples/numpy_arm_evaluator.py, built on extract_qd.Evaluator) answer its batches.
       roslaunch extract_qd numpy_arm_example.launch evaluators:=2 generations:=200 -->
<launch>
  <arg name="evaluators" default="2" doc="Python evaluator nodes started here (the run waits for this many)"/>
  <arg name="evaluator_workers" default="1" doc="parallel evaluations per evaluator"/>
  <arg name="evaluator_processes" default="false" doc="true: each evaluator evaluates on a process pool"/>
  <arg name="algorithm" default="eme"/>
  <arg name="seed" default="0"/>
  <arg name="generations" default="" doc="run.generations; empty: from the configuration (1000)"/>
  <arg name="reevaluations" default="" doc="R when has_ground_truth is false; empty: 512"/>
  <arg name="output_dir" default="$(env HOME)/extract_qd_runs/numpy_arm_$(arg algorithm)_seed$(arg seed)"/>
  <arg name="exit_when_done" default="true"/>
  <arg name="record" default="false"/>
  <arg name="config" default="" doc="optional YAML overlay (e.g. task: {evaluator: {fitness_noise: 0.05}})"/>
  <arg name="key_file" default=""/>
  <include file="$(find extract_qd)/launch/experiment.launch">
    <arg name="task" value="numpy_arm"/>
    <arg name="algorithm" value="$(arg algorithm)"/>
    <arg name="workers" value="0"/>
    <arg name="min_workers" value="$(arg evaluators)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="generations" value="$(arg generations)"/>
    <arg name="reevaluations" value="$(arg reevaluations)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="key_file" value="$(arg key_file)"/>
  </include>
  <include file="$(find extract_qd)/launch/evaluators.launch" if="$(eval int(arg('evaluators')) > 0)">
    <arg name="count" value="$(arg evaluators)"/>
    <arg name="workers" value="$(arg evaluator_workers)"/>
    <arg name="processes" value="$(arg evaluator_processes)"/>
    <arg name="key_file" value="$(arg key_file)"/>
  </include>
</launch>
