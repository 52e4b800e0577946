#include <ros/ros.h>

#include "extract_qd/ros/optimizer_node.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "optimizer");
  try {
    eqd::OptimizerNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    return node.run();
  } catch (const std::invalid_argument& e) {
    ROS_FATAL("optimizer: bad configuration: %s", e.what());
    return 2;
  } catch (const std::exception& e) {
    ROS_FATAL("optimizer: %s", e.what());
    return 1;
  }
}
