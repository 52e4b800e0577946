#include <malloc.h>
#include <ros/ros.h>

#include <cstdio>

#include "extract_qd/ros/optimizer_node.hpp"

namespace {
// The run's output folder from the parameters, when the node could not be built (for status.json).
std::string output_folder(const ros::NodeHandle& private_nh) {
  std::string out;
  private_nh.getParam("run/output", out);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  // Keep freed memory instead of giving the top of the heap back after each large free: the run
  // allocates and frees a generation's worth of ledger entries and messages every generation,
  // and on a virtual machine each shrink of the heap costs a TLB shootdown on every core (1.5x
  // the optimizer's CPU per generation on the arm; bench/README.md "Through ROS"). The memory
  // kept is the node's peak. eqd_run's pattern does not trigger it (measured: no change).
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest; bigger blocks would be mmap'd and unmapped
  // No fastbins: the ledger's many small frees per job otherwise sit in them until a large
  // allocation (a message buffer) makes malloc_consolidate walk them all, the largest single
  // symbol in perf on this node. Measured (A/B through GLIBC_TUNABLES=glibc.malloc.mxfast=0, two
  // runs of bench/ros_throughput.sh): 8-15 % less optimizer CPU per generation, 1 to 8 workers.
  mallopt(M_MXFAST, 0);
  // Progress lines must reach roslaunch's log as they are written, also when its output goes to
  // a file or a pipe (stdio would otherwise hold them in a 4 kB buffer until the node exits).
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::setvbuf(stderr, nullptr, _IONBF, 0);
  ros::init(argc, argv, "optimizer");
  // The handles outlive the node: if the constructor throws, destroying the last handle would shut
  // ROS down (and rosconsole with it) before the catch could log why.
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  const std::string program = "optimizer_node " + ros::this_node::getName();
  try {
    eqd::OptimizerNode node{nh, private_nh};
    return node.run();
  } catch (const std::invalid_argument& e) {
    ROS_FATAL("optimizer: bad configuration: %s", e.what());
    eqd::write_run_status(output_folder(private_nh),
                          {"failed", 2, std::string("bad configuration: ") + e.what(), 0, 0, program});
    return 2;
  } catch (const std::exception& e) {
    ROS_FATAL("optimizer: %s", e.what());
    eqd::write_run_status(output_folder(private_nh), {"failed", 1, e.what(), 0, 0, program});
    return 1;
  }
}
