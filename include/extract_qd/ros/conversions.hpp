#pragma once
// The one place where ROS messages and core types meet.
#include <XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

#include <extract_qd/Elite.h>
#include <extract_qd/EvaluationJob.h>
#include <extract_qd/GenerationStats.h>
#include <extract_qd/JobResult.h>
#include <sensor_msgs/Image.h>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/metrics.hpp"
#include "extract_qd/runner/archive_image.hpp"

namespace eqd::ros_conversions {

extract_qd::EvaluationJob to_msg(const Job& job);
Job from_msg(const extract_qd::EvaluationJob& msg);

extract_qd::JobResult to_msg(const EvaluationResult& result);
extract_qd::JobResult to_msg(EvaluationResult&& result);  // moves the samples and transitions out
EvaluationResult from_msg(const extract_qd::JobResult& msg);
EvaluationResult from_msg(extract_qd::JobResult&& msg);

extract_qd::Elite to_msg(const Individual& individual, std::size_t cell, std::size_t depth_rank);
extract_qd::Elite to_msg(const CorrectedElite& elite);

extract_qd::GenerationStats to_msg(const GenerationMetrics& metrics);

// The rendered archive heatmap as a sensor_msgs/Image (header left for the caller).
sensor_msgs::Image to_msg(const ArchiveImage& image);

// A rosparam tree (as from `rosparam load`) as YAML, so rosparam and eqd_run share one parser.
YAML::Node to_yaml(const XmlRpc::XmlRpcValue& value);

}  // namespace eqd::ros_conversions
