#pragma once
// A URDF robot parsed with urdfdom and validated into a plain description that both simulator
// backends build from (Bullet: a btMultiBody; MuJoCo: generated MJCF). No simulator header here.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace eqd {
namespace urdf_model {

// A rigid transform: child frame expressed in the parent frame.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Pose operator*(const Pose& other) const;
  Pose inverse() const;
  Eigen::Vector3d apply(const Eigen::Vector3d& point) const { return rotation * point + position; }
};

// One collision element. Cylinders run along their local z axis (URDF convention).
struct Shape {
  enum class Type { kBox, kCylinder, kSphere };
  Type type = Type::kSphere;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  // full extents (box)
  double radius = 0.0;                                 // cylinder, sphere
  double length = 0.0;                                 // cylinder: full length
  Pose origin;                                         // in the link frame
};

struct Link {
  std::string name;
  double mass = 0.0;        // kg, > 0
  Pose inertial;            // centre-of-mass frame in the link frame (URDF <inertial><origin>)
  Eigen::Matrix3d inertia;  // kg m^2, about the COM, in the inertial frame; symmetric positive definite
  std::vector<Shape> collisions;
  int parent_joint = -1;  // index into Robot::joints; -1 for the root
};

struct Joint {
  enum class Type { kRevolute, kFixed };
  std::string name;
  Type type = Type::kRevolute;
  int parent = -1;  // link indices
  int child = -1;
  Pose origin;  // child link frame (= joint frame) in the parent link frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint frame
  double lower = 0.0, upper = 0.0;                  // rad
  double effort = 0.0;                              // N m, > 0 (the motor torque limit)
  double velocity = 0.0;                            // rad/s (documented, not enforced by the backends)
};

// links[0] is the root; joints are in depth-first order, so a joint's parent link always comes
// from an earlier joint (or is the root).
struct Robot {
  std::string name;
  std::vector<Link> links;
  std::vector<Joint> joints;
  int joint_index(const std::string& name) const;  // -1 when absent
  double total_mass() const;
};

// Parses and validates. Throws std::invalid_argument naming the source, the element and the
// problem: a malformed document (with urdfdom's own message), a link without <inertial>, a
// non-positive mass or inertia, a joint type other than revolute/fixed, a revolute joint without
// <limit> or with lower > upper or effort <= 0, a zero axis, a mesh collision.
Robot parse_urdf_string(const std::string& xml, const std::string& source = "<string>");
// The same from a file; a missing or unreadable file throws std::invalid_argument naming the path.
Robot parse_urdf_file(const std::string& path);

// World poses of every link frame for the root at `root` and joint positions `q` (one per joint,
// fixed joints ignored).
std::vector<Pose> link_poses(const Robot& robot, const Pose& root, const std::vector<double>& q);
// Lowest world z over every collision shape at these poses.
double lowest_point(const Robot& robot, const std::vector<Pose>& poses);

// Default URDF folder: $EXTRACT_QD_URDF_DIR when set, else the package's urdf/ (compiled in).
std::string urdf_directory();

}  // namespace urdf_model
}  // namespace eqd
