cmake_minimum_required(VERSION 3.16)
project(extract_qd LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(catkin REQUIRED COMPONENTS roscpp rosbag std_msgs std_srvs sensor_msgs message_generation)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(mujoco REQUIRED)   # Debian's libmujoco-dev (needs libqhull-dev to configure)
find_package(Bullet REQUIRED)   # Debian's libbullet-dev: btMultiBody, no URDF importer
find_package(urdfdom REQUIRED)  # URDF parsing for the Bullet and MuJoCo robots
find_package(Torch REQUIRED)    # Debian's libtorch-dev: the TD3 networks of the `pga` variation (src/pg/)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # Debian's libssl-dev: SHA-256 checksums, HMAC-SHA256 signing

# --- Python client (issue 14): module `extract_qd` from src/extract_qd/ (setup.py) ---
catkin_python_setup()
# --- end Python client ---

add_message_files(FILES
  EvaluationJob.msg EvaluationRequest.msg JobResult.msg EvaluationResults.msg Trajectory.msg
  WorkerStatus.msg GenerationStats.msg Elite.msg FarmDecision.msg WorkerRefusal.msg)
add_service_files(FILES GetArchive.srv GetCorrectedArchive.srv SaveCheckpoint.srv)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES extract_qd_core extract_qd_tasks extract_qd_runner extract_qd_ros
  CATKIN_DEPENDS message_runtime roscpp rosbag std_msgs std_srvs sensor_msgs
)

set(EQD_WARNINGS -Wall -Wextra -Wpedantic)

# Five libraries, each linking only what it uses (issue 16), so that a run of any preset but the
# `pga` ones never maps libtorch (which cost every run 0.8 s of CPU and 150 MB at start-up):
#  extract_qd_core    algorithm, operators, presets, metrics, algorithm state (Eigen, yaml-cpp)
#  extract_qd_tasks   the task registry and every task backend (MuJoCo, Bullet, urdfdom)
#  extract_qd_pg      the `pga` variation's TD3 learner (libtorch); dlopen'ed by the core
#  extract_qd_runner  eqd_run's pieces, checkpoints, the farm (OpenSSL's libcrypto)
#  extract_qd_ros     the ROS adapter layer (below)
# No ROS header in the first four.
add_library(extract_qd_core
  src/core/individual.cpp
  src/core/grid.cpp
  src/core/selection.cpp
  src/core/variation.cpp
  src/core/extraction.cpp
  src/core/orderings.cpp
  src/core/sequential_adaptive.cpp
  src/core/config.cpp
  src/core/module_registry.cpp
  src/core/algorithm.cpp
  src/core/algorithm_state.cpp
  src/core/metrics.cpp
  src/core/dispatcher.cpp
  src/core/policy_gradient.cpp
)
target_include_directories(extract_qd_core PUBLIC include)
target_link_libraries(extract_qd_core PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads PRIVATE ${CMAKE_DL_LIBS})
target_compile_options(extract_qd_core PRIVATE ${EQD_WARNINGS})

# Task backends live in src/tasks/ (one subfolder per simulator) and register themselves from
# static objects: a shared library runs them when loaded, which eqd_run and the nodes do since
# they call make_task (an archive would drop the unreferenced objects).
file(GLOB_RECURSE EQD_TASK_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tasks/*.cpp)
add_library(extract_qd_tasks SHARED ${EQD_TASK_SOURCES})
target_include_directories(extract_qd_tasks SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(extract_qd_tasks PUBLIC extract_qd_core
  PRIVATE mujoco::mujoco ${BULLET_LIBRARIES} ${urdfdom_LIBRARIES})
target_compile_options(extract_qd_tasks PRIVATE ${EQD_WARNINGS})
target_compile_definitions(extract_qd_tasks PRIVATE EXTRACT_QD_SOURCE_URDF_DIR="${PROJECT_SOURCE_DIR}/urdf")

# The only code that includes libtorch; its interface (core/policy_gradient.hpp) is torch-free.
# A plugin: the core dlopen's it when a configuration asks for `algorithm.variation.type: pga`,
# so nothing links it but the tests of its internals.
file(GLOB EQD_PG_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/pg/*.cpp)
add_library(extract_qd_pg SHARED ${EQD_PG_SOURCES})
target_link_libraries(extract_qd_pg PUBLIC extract_qd_core PRIVATE extract_qd_tasks torch)
target_compile_options(extract_qd_pg PRIVATE ${EQD_WARNINGS})

add_library(extract_qd_runner
  src/runner/thread_pool.cpp
  src/runner/experiment.cpp
  src/runner/limits.cpp
  src/runner/debug_task.cpp
  src/runner/checkpoint.cpp
  src/runner/digest.cpp
  src/runner/farm_messages.cpp
  src/runner/worker_health.cpp
  src/runner/distributed_run.cpp
  src/runner/distributed_receive.cpp
  src/runner/distributed_settle.cpp
  src/runner/run_status.cpp
  src/runner/outputs.cpp
  src/runner/archive_image.cpp
)
target_link_libraries(extract_qd_runner PUBLIC extract_qd_core extract_qd_tasks PRIVATE OpenSSL::Crypto)
target_compile_options(extract_qd_runner PRIVATE ${EQD_WARNINGS})
target_compile_definitions(extract_qd_runner PRIVATE EXTRACT_QD_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# --- Task plugins (issue 14): C++ tasks of other packages, loaded by name with class_loader ---
# Debian's libclass-loader-dev (ROS 2's class_loader); its CMake config runs Debian's python3
# (ament_package), so /usr/bin must come first on PATH (scripts/env.sh does it).
find_package(class_loader REQUIRED)
# In the tasks library, beside the registry that asks for them (the core links no loader).
target_sources(extract_qd_tasks PRIVATE src/plugins/task_plugins.cpp)
target_link_libraries(extract_qd_tasks PRIVATE class_loader::class_loader)
# --- end task plugins ---

add_executable(eqd_run src/runner/eqd_run_main.cpp)
target_link_libraries(eqd_run extract_qd_runner)
# The programs load the learner only for `pga`: build it with them all the same.
add_dependencies(eqd_run extract_qd_pg)
target_compile_options(eqd_run PRIVATE ${EQD_WARNINGS})

# ROS adapter layer: conversions and nodes. Only these targets see ROS headers.
add_library(extract_qd_ros src/ros/conversions.cpp src/ros/optimizer_node.cpp src/ros/optimizer_services.cpp
  src/ros/master_watch.cpp)
target_include_directories(extract_qd_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(extract_qd_ros PUBLIC extract_qd_runner ${catkin_LIBRARIES})
target_compile_options(extract_qd_ros PRIVATE ${EQD_WARNINGS})
add_dependencies(extract_qd_ros ${PROJECT_NAME}_generate_messages_cpp)

foreach(node optimizer_node simulator_node eqd_replay)
  if(node STREQUAL "optimizer_node")
    add_executable(${node} src/ros/optimizer_main.cpp)
  elseif(node STREQUAL "simulator_node")
    add_executable(${node} src/ros/simulator_node.cpp)
  else()
    add_executable(${node} src/ros/replay_main.cpp)
  endif()
  target_link_libraries(${node} extract_qd_ros)
  add_dependencies(${node} extract_qd_pg)
  target_compile_options(${node} PRIVATE ${EQD_WARNINGS})
endforeach()

install(TARGETS extract_qd_core extract_qd_tasks extract_qd_pg extract_qd_runner extract_qd_ros eqd_run optimizer_node simulator_node eqd_replay
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/extract_qd/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# `rosrun extract_qd run_experiment ...`: experiment.launch with the optimizer's exit status.
install(PROGRAMS scripts/run_experiment DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# --- Python client examples (issue 14): `rosrun extract_qd numpy_arm_evaluator.py` ---
catkin_install_python(PROGRAMS scripts/examples/numpy_arm_evaluator.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# --- end Python client examples ---

# Benchmarks (Google Benchmark); bench/run builds and runs them.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB EQD_BENCH_SOURCES ${PROJECT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(source ${EQD_BENCH_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} EXCLUDE_FROM_ALL ${source})
    target_link_libraries(${name} extract_qd_runner benchmark::benchmark)
    target_compile_options(${name} PRIVATE ${EQD_WARNINGS})
  endforeach()
  add_dependencies(startup_bench eqd_run)  # it measures eqd_run processes
endif()

if(CATKIN_ENABLE_TESTING)
  file(GLOB EQD_UNIT_TESTS ${PROJECT_SOURCE_DIR}/test/unit/*_test.cpp)
  catkin_add_gtest(eqd_unit_tests ${EQD_UNIT_TESTS})
  if(TARGET eqd_unit_tests)
    # extract_qd_pg too: policy_gradient_test reaches into its internals (src/pg/td3_probe.hpp).
    target_link_libraries(eqd_unit_tests extract_qd_runner extract_qd_pg)
    target_compile_options(eqd_unit_tests PRIVATE ${EQD_WARNINGS})
    target_compile_definitions(eqd_unit_tests PRIVATE EXTRACT_QD_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  endif()
  # The conversion layer needs ROS types but no roscore.
  catkin_add_gtest(eqd_ros_unit_tests test/ros_unit/conversions_test.cpp test/ros_unit/buffers_test.cpp
                   test/unit/main_test.cpp)
  if(TARGET eqd_ros_unit_tests)
    target_link_libraries(eqd_ros_unit_tests extract_qd_ros)
    target_compile_options(eqd_ros_unit_tests PRIVATE ${EQD_WARNINGS})
  endif()
  # Campaign and analysis scripts (python unittest under nose): needs eqd_run built.
  catkin_add_nosetests(test/python/test_campaign.py DEPENDENCIES eqd_run TIMEOUT 300)
  catkin_add_nosetests(test/python/test_campaign_slurm.py DEPENDENCIES eqd_run TIMEOUT 180)  # starts a real single-node Slurm (root)
  catkin_add_nosetests(test/python/test_analyse.py TIMEOUT 120)
  # What each library links, and the `pga` learner loaded only on demand (readelf, ldd, eqd_run).
  catkin_add_nosetests(test/python/test_libraries.py DEPENDENCIES eqd_run extract_qd_pg TIMEOUT 300)
  catkin_add_nosetests(test/python/test_beyond_eme.py TIMEOUT 180)
  # --- Python client (issue 14): its job handling without ROS running ---
  catkin_add_nosetests(test/python/test_evaluator_client.py TIMEOUT 60)
  # --- end Python client ---
  find_package(rostest REQUIRED)
  file(GLOB EQD_ROS_TESTS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(test_file ${EQD_ROS_TESTS})
    add_rostest(${test_file} DEPENDENCIES optimizer_node simulator_node eqd_replay eqd_run)
  endforeach()
endif()
