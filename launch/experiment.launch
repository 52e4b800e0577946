<!-- A whole experiment: one optimizer, K simulator workers, the optimizer optionally recording its traffic to a bag.
     Every name is relative: wrap the include in <group ns="..."> (or set ROS_NAMESPACE) to run
     several experiments on one master. Example:
       roslaunch extract_qd experiment.launch task:=arm_fitness_noise algorithm:=eme workers:=2 -->
<launch>
  <arg name="task" default="arm_fitness_noise" doc="config/tasks/TASK.yaml"/>
  <arg name="task_file" default="$(find extract_qd)/config/tasks/$(arg task).yaml"
       doc="the task's YAML; for a task plugin, its own package's file (find my_pkg)/config/my_task.yaml"/>
  <arg name="algorithm" default="eme" doc="config/algorithms/ALGORITHM.yaml"/>
  <arg name="workers" default="2" doc="simulator nodes started on this machine (0: only remote ones)"/>
  <arg name="worker_threads" default="1" doc="evaluation threads per simulator node"/>
  <arg name="seed" default="0"/>
  <!-- Empty budget args leave the value to the YAML (run_defaults: 1000 generations, R = 512; the
       presets: S = 1024) and to the config overlay; a value given here wins over both. -->
  <arg name="generations" default="" doc="run.generations; empty: from the configuration (1000)"/>
  <arg name="sampling_size" default="" doc="evaluations per generation, S; empty: from the configuration (1024)"/>
  <arg name="reevaluations" default="" doc="R for the corrected archive (tasks without ground truth); empty: from the configuration (512)"/>
  <arg name="record" default="false" doc="record requests, results and stats to OUTPUT_DIR/evaluations.bag"/>
  <arg name="output_dir" default="$(env HOME)/extract_qd_runs/$(arg task)_$(arg algorithm)_seed$(arg seed)"/>
  <arg name="exit_when_done" default="true" doc="false: keep answering services after the run"/>
  <arg name="min_workers" default="$(eval max(1, int(arg('workers'))))" doc="workers to wait for before starting"/>
  <arg name="checkpoint_every" default="0" doc="generations between checkpoints (0: never)"/>
  <arg name="resume_from" default="" doc="checkpoint file to continue from"/>
  <arg name="config" default="" doc="optional YAML overlay (algorithm/task/run sections) loaded last"/>
  <arg name="image_every" default="10" doc="generations between archive_image heatmaps (0: none)"/>
  <arg name="key_file" default="" doc="shared key file: requests, results and heartbeats signed (HMAC-SHA256); empty: unsigned"/>
  <arg name="audit_fraction" default="0.0" doc="share of jobs also evaluated by a second worker (liars are caught and banned)"/>
  <arg name="chunks_per_worker" default="2" doc="batches per live worker for each generation"/>
  <arg name="max_batches_in_flight" default="0" doc="unanswered batches a worker may hold (0: no limit; 1-2 with more chunks balance slow or uneven evaluations)"/>

  <node name="optimizer" pkg="extract_qd" type="optimizer_node" output="screen" required="$(arg exit_when_done)">
    <rosparam command="load" file="$(find extract_qd)/config/run_defaults.yaml"/>
    <rosparam command="load" file="$(find extract_qd)/config/algorithms/$(arg algorithm).yaml"/>
    <rosparam command="load" file="$(arg task_file)"/>
    <rosparam command="load" file="$(arg config)" if="$(eval arg('config') != '')"/>
    <param name="run/seed" type="int" value="$(arg seed)"/>
    <param name="run/generations" type="int" value="$(arg generations)" if="$(eval arg('generations') != '')"/>
    <param name="run/reevaluations" type="int" value="$(arg reevaluations)" if="$(eval arg('reevaluations') != '')"/>
    <param name="run/output" type="str" value="$(arg output_dir)"/>
    <param name="run/checkpoint_every" type="int" value="$(arg checkpoint_every)"/>
    <param name="run/resume_from" type="str" value="$(arg resume_from)"/>
    <param name="algorithm/sampling_size" type="int" value="$(arg sampling_size)" if="$(eval arg('sampling_size') != '')"/>
    <param name="min_workers" type="int" value="$(arg min_workers)"/>
    <param name="exit_when_done" type="bool" value="$(arg exit_when_done)"/>
    <param name="record_bag" type="str" value="$(arg output_dir)/evaluations.bag" if="$(arg record)"/>
    <param name="image_every" type="int" value="$(arg image_every)"/>
    <param name="key_file" type="str" value="$(arg key_file)"/>
    <param name="audit_fraction" type="double" value="$(arg audit_fraction)"/>
    <param name="chunks_per_worker" type="int" value="$(arg chunks_per_worker)"/>
    <param name="max_batches_in_flight" type="int" value="$(arg max_batches_in_flight)"/>
  </node>

  <include file="$(find extract_qd)/launch/simulators.launch" if="$(eval int(arg('workers')) > 0)">
    <arg name="count" value="$(arg workers)"/>
    <arg name="threads" value="$(arg worker_threads)"/>
    <arg name="key_file" value="$(arg key_file)"/>
  </include>

</launch>
