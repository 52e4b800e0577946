// Hexapod robot description: URDF parsing and validation errors, kinematics of the plain model,
// and both simulators building the same kinematic tree from it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {
namespace {

using urdf_model::parse_urdf_file;
using urdf_model::parse_urdf_string;

#define EXPECT_THROW_NAMING(statement, type, text)                                               \
  do {                                                                                           \
    try {                                                                                        \
      statement;                                                                                 \
      ADD_FAILURE() << "no exception; expected one naming '" << (text) << "'";                   \
    } catch (const type& e) {                                                                    \
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << "message: " << e.what(); \
    }                                                                                            \
  } while (0)

const char* kInertial =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" "
    "izz=\"0.01\"/></inertial>";

// A two-link robot; `joint` is the joint element, `child_inertial` the child link's inertial.
std::string two_links(
    const std::string& joint, const std::string& child_inertial = kInertial,
    const std::string& child_collision = "<collision><geometry><sphere radius=\"0.1\"/></geometry></collision>") {
  return std::string("<robot name=\"r\"><link name=\"a\">") + kInertial + "</link><link name=\"b\">" + child_inertial +
         child_collision + "</link>" + joint + "</robot>";
}
const std::string kGoodJoint =
    "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0 0 -0.5\"/>"
    "<axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"2\" velocity=\"3\"/></joint>";

TEST(HexapodUrdf, ParsesAValidTwoLinkRobot) {
  const urdf_model::Robot r = parse_urdf_string(two_links(kGoodJoint));
  ASSERT_EQ(r.links.size(), 2u);
  ASSERT_EQ(r.joints.size(), 1u);
  EXPECT_EQ(r.links[1].parent_joint, 0);
  EXPECT_EQ(r.joints[0].child, 1);
  EXPECT_DOUBLE_EQ(r.joints[0].effort, 2.0);
  EXPECT_DOUBLE_EQ(r.total_mass(), 2.0);
  // The sphere of radius 0.1 hangs 0.5 below the root: lowest point -0.6.
  const auto poses = urdf_model::link_poses(r, urdf_model::Pose(), {0.0});
  EXPECT_NEAR(urdf_model::lowest_point(r, poses), -0.6, 1e-12);
}

TEST(HexapodUrdf, MissingFileNamesThePath) {
  EXPECT_THROW_NAMING(parse_urdf_file("/nonexistent/robot.urdf"), std::invalid_argument, "/nonexistent/robot.urdf");
}

TEST(HexapodUrdf, MalformedDocumentsCarryUrdfdomsMessage) {
  EXPECT_THROW_NAMING(parse_urdf_string("<robot name=\"r\"><link name=\"a\">", "bad.urdf"), std::invalid_argument,
                      "bad.urdf");
  // A joint without a child link: urdfdom's own complaint names the joint.
  const std::string no_child =
      "<joint name=\"broken_joint\" type=\"revolute\"><parent link=\"a\"/><axis xyz=\"0 1 0\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"2\" velocity=\"3\"/></joint>";
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(no_child)), std::invalid_argument, "broken_joint");
  // A revolute joint without <limit>.
  const std::string no_limit =
      "<joint name=\"limitless\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 1 "
      "0\"/></joint>";
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(no_limit)), std::invalid_argument, "limitless");
  // Not a robot at all.
  EXPECT_THROW_NAMING(parse_urdf_string("hello"), std::invalid_argument, "not a valid robot description");
}

TEST(HexapodUrdf, ValidationNamesTheLinkOrJoint) {
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(kGoodJoint, "")), std::invalid_argument,
                      "link 'b' has no <inertial>");
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(kGoodJoint,
                                                  "<inertial><mass value=\"0\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" "
                                                  "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>")),
                      std::invalid_argument, "link 'b': <mass value> must be positive");
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(kGoodJoint,
                                                  "<inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" "
                                                  "izz=\"-1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>")),
                      std::invalid_argument, "positive definite");
  EXPECT_THROW_NAMING(
      parse_urdf_string(
          two_links(kGoodJoint, kInertial, "<collision><geometry><mesh filename=\"x.stl\"/></geometry></collision>")),
      std::invalid_argument, "link 'b': mesh collisions are not supported");
  std::string prismatic = kGoodJoint;
  prismatic.replace(prismatic.find("revolute"), 8, "prismatic");
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(prismatic)), std::invalid_argument,
                      "joint 'j': only revolute and fixed");
  std::string weak = kGoodJoint;
  weak.replace(weak.find("effort=\"2\""), 10, "effort=\"0\"");
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(weak)), std::invalid_argument, "joint 'j': <limit effort>");
  std::string zero_axis = kGoodJoint;
  zero_axis.replace(zero_axis.find("0 1 0"), 5, "0 0 0");
  EXPECT_THROW_NAMING(parse_urdf_string(two_links(zero_axis)), std::invalid_argument, "joint 'j': <axis xyz>");
}

TEST(HexapodUrdf, TheTaskRefusesARobotThatIsNotAHexapod) {
  const std::string path = (std::filesystem::temp_directory_path() / "eqd_two_link_test.urdf").string();
  std::ofstream(path) << two_links(kGoodJoint);
  HexapodConfig c;
  c.urdf = path;
  EXPECT_THROW_NAMING(HexapodTask{c}, std::invalid_argument, "it needs exactly 18");
  std::filesystem::remove(path);
  c.urdf = "/nonexistent/hexapod.urdf";
  EXPECT_THROW_NAMING(HexapodTask{c}, std::invalid_argument, "/nonexistent/hexapod.urdf");
}

TEST(HexapodUrdf, ThePackageRobotHasSixThreeJointLegs) {
  const urdf_model::Robot r = parse_urdf_file(urdf_model::urdf_directory() + "/hexapod.urdf");
  EXPECT_EQ(r.links.size(), 19u);
  EXPECT_EQ(r.joints.size(), 18u);
  EXPECT_NEAR(r.total_mass(), 2.34, 1e-9);
  for (int leg = 0; leg < 6; ++leg)
    for (int k = 1; k <= 3; ++k)
      EXPECT_GE(r.joint_index("leg" + std::to_string(leg) + "_joint" + std::to_string(k)), 0);
  // At rest the femur is horizontal and the tibia vertical: feet 0.115 m below the body centre.
  const auto rest = urdf_model::link_poses(r, urdf_model::Pose(), std::vector<double>(18, 0.0));
  EXPECT_NEAR(urdf_model::lowest_point(r, rest), -0.115, 1e-9);
  // Positive joint 1 swings every foot forward (+x); positive joint 2 lifts it; joint 3 = -joint 2
  // keeps the tibia vertical.
  for (int leg = 0; leg < 6; ++leg) {
    const int tibia = r.joints[static_cast<std::size_t>(r.joint_index("leg" + std::to_string(leg) + "_joint3"))].child;
    std::vector<double> q(18, 0.0);
    q[static_cast<std::size_t>(r.joint_index("leg" + std::to_string(leg) + "_joint1"))] = 0.2;
    const double x_fwd = urdf_model::link_poses(r, urdf_model::Pose(), q)[static_cast<std::size_t>(tibia)].position.x();
    EXPECT_GT(x_fwd, rest[static_cast<std::size_t>(tibia)].position.x()) << "leg " << leg;
    q.assign(18, 0.0);
    q[static_cast<std::size_t>(r.joint_index("leg" + std::to_string(leg) + "_joint2"))] = 0.3;
    q[static_cast<std::size_t>(r.joint_index("leg" + std::to_string(leg) + "_joint3"))] = -0.3;
    const urdf_model::Pose lifted = urdf_model::link_poses(r, urdf_model::Pose(), q)[static_cast<std::size_t>(tibia)];
    EXPECT_NEAR(lifted.position.z(), 0.08 * std::sin(0.3), 1e-9) << "leg " << leg;
    EXPECT_NEAR((lifted.rotation * Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-12) << "leg " << leg;
  }
}

// Bullet's btMultiBody and MuJoCo's generated MJCF place every link where the plain model does,
// for an arbitrary root pose and joint configuration: the conversions keep frames, axes and signs.
TEST(HexapodUrdf, BothSimulatorsBuildTheSameKinematics) {
  urdf_model::Pose root;
  root.position = Eigen::Vector3d(0.3, -0.2, 0.5);
  root.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.4, 1.0).normalized()));
  std::vector<double> q(18);
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = 0.6 * std::sin(1.7 * static_cast<double>(j) + 0.3);
  for (const char* simulator : {"bullet", "mujoco"}) {
    SCOPED_TRACE(simulator);
    HexapodConfig c;
    c.simulator = simulator;
    const HexapodTask task(c);
    const auto expected = urdf_model::link_poses(task.setup().robot, root, q);
    const auto got = task.make_simulator()->kinematics(root, q);
    ASSERT_EQ(got.size(), expected.size());
    const double tol = std::string(simulator) == "bullet" ? 1e-5 : 1e-9;  // Bullet computes in float
    for (std::size_t l = 0; l < got.size(); ++l) {
      EXPECT_LT((got[l].position - expected[l].position).norm(), tol) << "link " << task.setup().robot.links[l].name;
      EXPECT_LT(got[l].rotation.angularDistance(expected[l].rotation), 10 * tol)
          << "link " << task.setup().robot.links[l].name;
    }
  }
}

TEST(HexapodUrdf, GeneratedMjcfHasAFreeJointAndEighteenServos) {
  const HexapodTask task(HexapodConfig{});
  const std::string xml = hexapod_mjcf(task.setup());
  EXPECT_NE(xml.find("<freejoint"), std::string::npos);
  std::size_t servos = 0;
  for (std::size_t at = xml.find("<general "); at != std::string::npos; at = xml.find("<general ", at + 1)) ++servos;
  EXPECT_EQ(servos, 18u);
  EXPECT_NE(xml.find("forcerange=\"-2 2\""), std::string::npos);  // the URDF effort limit
}

}  // namespace
}  // namespace eqd
