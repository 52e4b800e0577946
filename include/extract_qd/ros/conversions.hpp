#pragma once
// The one place where ROS messages and core types meet.
#include <XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

#include <extract_qd/Elite.h>
#include <extract_qd/EvaluationJob.h>
#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>
#include <extract_qd/FarmDecision.h>
#include <extract_qd/WorkerStatus.h>
#include <extract_qd/GenerationStats.h>
#include <extract_qd/JobResult.h>
#include <sensor_msgs/Image.h>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/metrics.hpp"
#include "extract_qd/runner/archive_image.hpp"
#include "extract_qd/runner/distributed_run.hpp"

namespace eqd::ros_conversions {

extract_qd::EvaluationJob to_msg(const Job& job);
Job from_msg(const extract_qd::EvaluationJob& msg);
void from_msg(const extract_qd::EvaluationJob& msg, Job& into);  // reuses into's genotype storage

extract_qd::JobResult to_msg(const EvaluationResult& result);
extract_qd::JobResult to_msg(EvaluationResult&& result);  // moves the samples and transitions out
EvaluationResult from_msg(const extract_qd::JobResult& msg);
EvaluationResult from_msg(extract_qd::JobResult&& msg);

// The farm's traffic. Fields are copied as they are (a result's status too, so that the one
// validation path sees what was sent and the tags cover exactly the message's contents).
RequestBatch from_msg(const extract_qd::EvaluationRequest& msg);
extract_qd::EvaluationRequest to_msg(const RequestBatch& request);
// The same into `msg`, reusing its buffers (the optimiser fills one message per batch it sends).
void to_msg(const RequestBatch& request, extract_qd::EvaluationRequest& msg);
ResultBatch from_msg(extract_qd::EvaluationResults&& msg);
ResultBatch from_msg(const extract_qd::EvaluationResults& msg);
// The same into `into`, reusing the buffers its results hold (DistributedRun::result_buffers).
void from_msg(const extract_qd::EvaluationResults& msg, ResultBatch& into);
extract_qd::EvaluationResults to_msg(ResultBatch&& results);
Heartbeat from_msg(const extract_qd::WorkerStatus& msg);
extract_qd::WorkerStatus to_msg(const Heartbeat& heartbeat);  // stamp from Heartbeat::stamp
FarmDecision from_msg(const extract_qd::FarmDecision& msg);
extract_qd::FarmDecision to_msg(const FarmDecision& decision);

extract_qd::Elite to_msg(const Individual& individual, std::size_t cell, std::size_t depth_rank);
extract_qd::Elite to_msg(const CorrectedElite& elite);

extract_qd::GenerationStats to_msg(const GenerationMetrics& metrics);

// The rendered archive heatmap as a sensor_msgs/Image (header left for the caller).
sensor_msgs::Image to_msg(const ArchiveImage& image);

// A rosparam tree (as from `rosparam load`) as YAML, so rosparam and eqd_run share one parser.
YAML::Node to_yaml(const XmlRpc::XmlRpcValue& value);

}  // namespace eqd::ros_conversions
