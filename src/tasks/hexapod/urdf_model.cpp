#include "extract_qd/tasks/hexapod/urdf_model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#ifndef EXTRACT_QD_SOURCE_URDF_DIR
#define EXTRACT_QD_SOURCE_URDF_DIR "urdf"
#endif

namespace eqd {
namespace urdf_model {

Pose Pose::operator*(const Pose& other) const {
  Pose out;
  out.rotation = (rotation * other.rotation).normalized();
  out.position = rotation * other.position + position;
  return out;
}

Pose Pose::inverse() const {
  Pose out;
  out.rotation = rotation.conjugate();
  out.position = -(out.rotation * position);
  return out;
}

int Robot::joint_index(const std::string& joint_name) const {
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == joint_name) return static_cast<int>(j);
  return -1;
}

double Robot::total_mass() const {
  double m = 0.0;
  for (const Link& l : links) m += l.mass;
  return m;
}

std::string urdf_directory() {
  if (const char* env = std::getenv("EXTRACT_QD_URDF_DIR"); env && *env) return env;
  return EXTRACT_QD_SOURCE_URDF_DIR;
}

namespace {

// urdfdom reports parse errors through console_bridge, not through its return value. While we
// parse, a capturing handler collects them so the exception can carry urdfdom's own words.
class CaptureHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

std::mutex& console_mutex() {  // the console_bridge handler is process-global
  static std::mutex m;
  return m;
}

Pose to_pose(const urdf::Pose& p) {
  Pose out;
  out.position = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  out.rotation = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized();
  return out;
}

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::invalid_argument("URDF " + source + ": " + what);
}

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

Link convert_link(const urdf::Link& in, const std::string& source) {
  Link out;
  out.name = in.name;
  const std::string where = "link '" + in.name + "'";
  if (!in.inertial) fail(source, where + " has no <inertial> (every link needs a mass and an inertia)");
  const urdf::Inertial& i = *in.inertial;
  if (!positive_finite(i.mass)) fail(source, where + ": <mass value> must be positive, got " + std::to_string(i.mass));
  out.mass = i.mass;
  out.inertial = to_pose(i.origin);
  out.inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
  if (!out.inertia.allFinite()) fail(source, where + ": <inertia> has non-finite entries");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(out.inertia);
  if (eig.eigenvalues().minCoeff() <= 0.0)
    fail(source, where + ": <inertia> must be positive definite (smallest principal moment " +
                     std::to_string(eig.eigenvalues().minCoeff()) + ")");
  for (const auto& c : in.collision_array) {
    if (!c || !c->geometry) fail(source, where + " has a <collision> without <geometry>");
    Shape s;
    s.origin = to_pose(c->origin);
    switch (c->geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*c->geometry);
        s.type = Shape::Type::kBox;
        s.box_size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
        if (!(positive_finite(b.dim.x) && positive_finite(b.dim.y) && positive_finite(b.dim.z)))
          fail(source, where + ": <box size> must be positive");
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& y = static_cast<const urdf::Cylinder&>(*c->geometry);
        s.type = Shape::Type::kCylinder;
        s.radius = y.radius;
        s.length = y.length;
        if (!(positive_finite(y.radius) && positive_finite(y.length)))
          fail(source, where + ": <cylinder> radius and length must be positive");
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& p = static_cast<const urdf::Sphere&>(*c->geometry);
        s.type = Shape::Type::kSphere;
        s.radius = p.radius;
        if (!positive_finite(p.radius)) fail(source, where + ": <sphere radius> must be positive");
        break;
      }
      default: fail(source, where + ": mesh collisions are not supported (use box, cylinder or sphere)");
    }
    out.collisions.push_back(s);
  }
  return out;
}

Joint convert_joint(const urdf::Joint& in, int parent, int child, const std::string& source) {
  Joint out;
  out.name = in.name;
  out.parent = parent;
  out.child = child;
  out.origin = to_pose(in.parent_to_joint_origin_transform);
  const std::string where = "joint '" + in.name + "'";
  if (in.type == urdf::Joint::FIXED) {
    out.type = Joint::Type::kFixed;
    return out;
  }
  if (in.type != urdf::Joint::REVOLUTE) fail(source, where + ": only revolute and fixed joints are supported");
  out.type = Joint::Type::kRevolute;
  out.axis = Eigen::Vector3d(in.axis.x, in.axis.y, in.axis.z);
  if (!out.axis.allFinite() || out.axis.norm() < 1e-9) fail(source, where + ": <axis xyz> must be a non-zero vector");
  out.axis.normalize();
  if (!in.limits) fail(source, where + ": a revolute joint needs <limit>");
  out.lower = in.limits->lower;
  out.upper = in.limits->upper;
  out.effort = in.limits->effort;
  out.velocity = in.limits->velocity;
  if (!(std::isfinite(out.lower) && std::isfinite(out.upper) && out.lower <= out.upper))
    fail(source, where + ": <limit> needs lower <= upper");
  if (!positive_finite(out.effort))
    fail(source, where + ": <limit effort> must be positive (it limits the motor torque)");
  return out;
}

}  // namespace

Robot parse_urdf_string(const std::string& xml, const std::string& source) {
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    std::lock_guard<std::mutex> lock(console_mutex());
    CaptureHandler capture;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(xml);
    } catch (...) {
      console_bridge::useOutputHandler(previous);
      throw;
    }
    console_bridge::useOutputHandler(previous);
    messages = capture.messages;
  }
  if (!model) fail(source, "not a valid robot description" + (messages.empty() ? std::string() : ": " + messages));
  if (!model->getRoot()) fail(source, "has no root link");

  Robot robot;
  robot.name = model->getName();
  // Depth-first from the root, children in document order (urdfdom keeps child_joints ordered).
  std::function<void(const urdf::Link&, int)> visit = [&](const urdf::Link& link, int index) {
    for (const auto& joint : link.child_joints) {
      const auto child = model->getLink(joint->child_link_name);
      if (!child) fail(source, "joint '" + joint->name + "' names a missing child link");
      robot.links.push_back(convert_link(*child, source));
      const int child_index = static_cast<int>(robot.links.size()) - 1;
      robot.joints.push_back(convert_joint(*joint, index, child_index, source));
      robot.links[static_cast<std::size_t>(child_index)].parent_joint = static_cast<int>(robot.joints.size()) - 1;
      visit(*child, child_index);
    }
  };
  robot.links.push_back(convert_link(*model->getRoot(), source));
  visit(*model->getRoot(), 0);
  return robot;
}

Robot parse_urdf_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("URDF file '" + path + "' cannot be read (missing or not readable)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_urdf_string(text.str(), "'" + path + "'");
}

std::vector<Pose> link_poses(const Robot& robot, const Pose& root, const std::vector<double>& q) {
  if (q.size() != robot.joints.size())
    throw std::invalid_argument("link_poses: " + std::to_string(q.size()) + " joint positions for " +
                                std::to_string(robot.joints.size()) + " joints");
  std::vector<Pose> poses(robot.links.size());
  poses[0] = root;
  for (std::size_t j = 0; j < robot.joints.size(); ++j) {
    const Joint& joint = robot.joints[j];
    Pose motion;
    if (joint.type == Joint::Type::kRevolute) motion.rotation = Eigen::AngleAxisd(q[j], joint.axis);
    poses[static_cast<std::size_t>(joint.child)] =
        poses[static_cast<std::size_t>(joint.parent)] * joint.origin * motion;
  }
  return poses;
}

double lowest_point(const Robot& robot, const std::vector<Pose>& poses) {
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t l = 0; l < robot.links.size(); ++l) {
    for (const Shape& s : robot.links[l].collisions) {
      const Pose p = poses[l] * s.origin;
      const Eigen::Matrix3d r = p.rotation.toRotationMatrix();
      double reach = 0.0;  // how far the shape extends below its centre
      if (s.type == Shape::Type::kSphere) {
        reach = s.radius;
      } else if (s.type == Shape::Type::kBox) {
        for (int k = 0; k < 3; ++k) reach += 0.5 * s.box_size[k] * std::abs(r(2, k));
      } else {
        const double c = std::abs(r(2, 2));  // cosine between the cylinder axis and the vertical
        reach = 0.5 * s.length * c + s.radius * std::sqrt(std::max(0.0, 1.0 - c * c));
      }
      lowest = std::min(lowest, p.position.z() - reach);
    }
  }
  return lowest;
}

}  // namespace urdf_model
}  // namespace eqd
