cmake_minimum_required(VERSION 3.16)
project(eqd_task_plugin_example LANGUAGES CXX)
# An extract_qd task plugin: one shared library registering an eqd::TaskPlugin with class_loader.
# extract_qd finds it as lib<name>.so on LD_LIBRARY_PATH (a sourced workspace puts devel/lib there).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(catkin REQUIRED COMPONENTS extract_qd)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(class_loader REQUIRED)  # Debian's libclass-loader-dev; needs /usr/bin first on PATH

catkin_package()

add_library(${PROJECT_NAME} SHARED src/noisy_rastrigin.cpp)
target_include_directories(${PROJECT_NAME} PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME} ${catkin_LIBRARIES} Eigen3::Eigen yaml-cpp class_loader::class_loader)
target_compile_options(${PROJECT_NAME} PRIVATE -Wall -Wextra -Wpedantic)
if(TARGET extract_qd_core)
  add_dependencies(${PROJECT_NAME} extract_qd_core)  # built in the same workspace
endif()

install(TARGETS ${PROJECT_NAME} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/plugin_same_archive.test DEPENDENCIES ${PROJECT_NAME})
endif()
