#include <ros/ros.h>

#include "extract_qd/ros/optimizer_node.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "optimizer");
  // The handles outlive the node: if the constructor throws, destroying the last handle would shut
  // ROS down (and rosconsole with it) before the catch could log why.
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  try {
    eqd::OptimizerNode node{nh, private_nh};
    return node.run();
  } catch (const std::invalid_argument& e) {
    ROS_FATAL("optimizer: bad configuration: %s", e.what());
    return 2;
  } catch (const std::exception& e) {
    ROS_FATAL("optimizer: %s", e.what());
    return 1;
  }
}
