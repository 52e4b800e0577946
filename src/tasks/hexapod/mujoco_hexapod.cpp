// Hexapod on MuJoCo 2.2. MuJoCo compiles URDF but welds the root to the world and creates no
// actuators, so the validated URDF description is turned into MJCF text here (a free joint on
// the root, one position servo per joint with the same PD law and torque limit as the Bullet
// backend, a floor) and compiled once per task from an in-memory VFS. Each worker owns an mjData;
// mj_resetData before every rollout makes rollouts independent and deterministic. MuJoCo's
// built-in sensor noise (an unseeded global generator) is never used: noise is added by the task.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "../mujoco/mujoco_support.hpp"
#include "extract_qd/tasks/hexapod/hexapod.hpp"
#include "extract_qd/tasks/mujoco/error_guard.hpp"

namespace eqd {
namespace {

using urdf_model::Pose;
using urdf_model::Shape;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string vec3(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const Eigen::Quaterniond& q) {
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

void write_link(std::ostringstream& x, const HexapodSetup& s, int link, int depth) {
  const urdf_model::Robot& robot = s.robot;
  const urdf_model::Link& l = robot.links[static_cast<std::size_t>(link)];
  const std::string pad(static_cast<std::size_t>(2 * depth + 4), ' ');
  const Eigen::Matrix3d r = l.inertial.rotation.toRotationMatrix();
  const Eigen::Matrix3d inertia = r * l.inertia * r.transpose();  // in the link frame
  x << pad << "  <inertial pos=\"" << vec3(l.inertial.position) << "\" mass=\"" << num(l.mass) << "\" fullinertia=\""
    << num(inertia(0, 0)) << " " << num(inertia(1, 1)) << " " << num(inertia(2, 2)) << " " << num(inertia(0, 1)) << " "
    << num(inertia(0, 2)) << " " << num(inertia(1, 2)) << "\"/>\n";
  for (const Shape& g : l.collisions) {
    x << pad << "  <geom pos=\"" << vec3(g.origin.position) << "\" quat=\"" << quat(g.origin.rotation) << "\" ";
    if (g.type == Shape::Type::kBox)
      x << "type=\"box\" size=\"" << vec3(0.5 * g.box_size) << "\"/>\n";
    else if (g.type == Shape::Type::kCylinder)
      x << "type=\"cylinder\" size=\"" << num(g.radius) << " " << num(0.5 * g.length) << "\"/>\n";
    else
      x << "type=\"sphere\" size=\"" << num(g.radius) << "\"/>\n";
  }
  for (const urdf_model::Joint& j : robot.joints) {
    if (j.parent != link) continue;
    x << pad << "  <body name=\"" << robot.links[static_cast<std::size_t>(j.child)].name << "\" pos=\""
      << vec3(j.origin.position) << "\" quat=\"" << quat(j.origin.rotation) << "\">\n";
    if (j.type == urdf_model::Joint::Type::kRevolute)
      x << pad << "    <joint name=\"" << j.name << "\" type=\"hinge\" axis=\"" << vec3(j.axis)
        << "\" limited=\"true\" range=\"" << num(j.lower) << " " << num(j.upper) << "\"/>\n";
    write_link(x, s, j.child, depth + 1);
    x << pad << "  </body>\n";
  }
}

std::mutex& load_mutex() {  // keep MuJoCo's XML parser to one thread at a time
  static std::mutex m;
  return m;
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

class MujocoBackend;

class MujocoSimulator final : public HexapodSimulator {
 public:
  MujocoSimulator(std::shared_ptr<const HexapodSetup> setup, std::shared_ptr<const mjModel> model)
      : HexapodSimulator(setup->config), setup_(setup), model_(std::move(model)), data_(mj_makeData(model_.get())) {
    if (!data_) throw std::runtime_error("mujoco: mj_makeData failed");
    active_ = model_.get();
    for (const urdf_model::Link& l : setup_->robot.links)
      body_of_link_.push_back(mj_name2id(model_.get(), mjOBJ_BODY, l.name.c_str()));
  }

  bool reset(const HexapodPhysics& physics, std::string& error) override try {
    active_ = model_.get();
    if (physics.friction_scale != 1.0 || !physics.link_mass_scales.empty() || !physics.motor_gains.empty()) {
      // This rollout's robot: the worker's own copy of the model, varied (sensor_noise).
      if (!varied_) varied_.reset(mj_copyModel(nullptr, model_.get()));
      if (!varied_) {
        error = "mujoco: cannot copy the model";
        return false;
      }
      std::vector<double> bodies;  // per MuJoCo body after the world
      if (!physics.link_mass_scales.empty()) {
        bodies.assign(static_cast<std::size_t>(model_->nbody - 1), 1.0);
        for (std::size_t l = 0; l < body_of_link_.size(); ++l)
          bodies[static_cast<std::size_t>(body_of_link_[l] - 1)] = physics.link_mass_scales[l];
      }
      mujoco_detail::vary_model(model_.get(), varied_.get(), data_.get(), physics.friction_scale, bodies,
                                physics.motor_gains);  // actuators are in target order
      active_ = varied_.get();
    }
    mj_resetData(active_, data_.get());
    return true;
  } catch (const mujoco_guard::MujocoError& e) {  // a MuJoCo error fails this rollout only
    error = e.what();
    return false;
  }

  bool step(const double* targets, HexapodBaseState& state, std::string& error) override try {
    const mjModel* m = active_;
    mjData* d = data_.get();
    for (int t = 0; t < kHexapodJoints; ++t) d->ctrl[t] = targets[t];  // actuators are in target order
    for (std::uint64_t s = 0; s < setup_->config.substeps(); ++s) mj_step(m, d);
    if (d->warning[mjWARN_BADQACC].number > 0) {
      error = "mujoco: unstable simulation (bad acceleration)";
      return false;
    }
    if (d->warning[mjWARN_CONTACTFULL].number > 0 || d->warning[mjWARN_CNSTRFULL].number > 0) {
      error = "mujoco: contact or constraint buffer full";
      return false;
    }
    // Free joint at the base-link origin: qpos = position, quaternion (w x y z); qvel starts
    // with the linear velocity.
    state.x = d->qpos[0];
    state.y = d->qpos[1];
    state.z = d->qpos[2];
    const Eigen::Quaterniond q = Eigen::Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
    state.qw = q.w();
    state.qx = q.x();
    state.qy = q.y();
    state.qz = q.z();
    state.vx = d->qvel[0];
    state.vy = d->qvel[1];
    state.vz = d->qvel[2];
    return true;
  } catch (const mujoco_guard::MujocoError& e) {  // a MuJoCo error fails this rollout only
    error = e.what();
    return false;
  }

  std::vector<Pose> kinematics(const Pose& root, const std::vector<double>& q) override {
    const mjModel* m = model_.get();
    mjData* d = data_.get();
    mj_resetData(m, d);
    for (int k = 0; k < 3; ++k) d->qpos[k] = root.position[k];
    d->qpos[3] = root.rotation.w();
    d->qpos[4] = root.rotation.x();
    d->qpos[5] = root.rotation.y();
    d->qpos[6] = root.rotation.z();
    const urdf_model::Robot& robot = setup_->robot;
    for (std::size_t j = 0; j < robot.joints.size(); ++j) {
      if (robot.joints[j].type != urdf_model::Joint::Type::kRevolute) continue;
      const int id = mj_name2id(m, mjOBJ_JOINT, robot.joints[j].name.c_str());
      d->qpos[m->jnt_qposadr[id]] = q[j];
    }
    mj_kinematics(m, d);
    std::vector<Pose> poses;
    for (const urdf_model::Link& l : robot.links) {
      const int b = mj_name2id(m, mjOBJ_BODY, l.name.c_str());
      Pose p;
      p.position = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
      p.rotation = Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
      poses.push_back(p);
    }
    return poses;
  }

 private:
  std::shared_ptr<const HexapodSetup> setup_;
  std::shared_ptr<const mjModel> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
  std::unique_ptr<mjModel, ModelDeleter> varied_;  // this worker's varied copy, made on first need
  const mjModel* active_ = nullptr;                // the model of the current rollout
  std::vector<int> body_of_link_;                  // MuJoCo body of each URDF link
};

class MujocoBackend final : public HexapodBackend {
 public:
  explicit MujocoBackend(std::shared_ptr<const HexapodSetup> setup) : setup_(std::move(setup)) {
    const std::string xml = hexapod_mjcf(*setup_);
    const char* file = "hexapod.xml";
    auto vfs = std::make_unique<mjVFS>();  // large (all file slots inline): on the heap
    mj_defaultVFS(vfs.get());
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
      throw std::runtime_error("mujoco: cannot create the in-memory MJCF file");
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
    char error[1024] = "";
    mjModel* m = nullptr;
    {
      std::lock_guard<std::mutex> lock(load_mutex());
      m = mj_loadXML(file, vfs.get(), error, sizeof error);
    }
    mj_deleteVFS(vfs.get());
    if (!m)
      throw std::runtime_error(std::string("mujoco: the MJCF generated from the URDF does not compile: ") + error);
    model_ = std::shared_ptr<const mjModel>(m, ModelDeleter());
    if (m->nu != kHexapodJoints)
      throw std::runtime_error("mujoco: expected 18 actuators, model has " + std::to_string(m->nu));
  }
  std::unique_ptr<HexapodSimulator> make_simulator() const override {
    return std::make_unique<MujocoSimulator>(setup_, model_);
  }

 private:
  std::shared_ptr<const HexapodSetup> setup_;
  std::shared_ptr<const mjModel> model_;
};

}  // namespace

std::string hexapod_mjcf(const HexapodSetup& s) {
  const HexapodConfig& c = s.config;
  const urdf_model::Robot& robot = s.robot;
  std::ostringstream x;
  const std::string friction = num(c.friction) + " 0.005 0.0001";
  x << "<mujoco model=\"" << robot.name << "\">\n"
    << "  <!-- generated by extract_qd from " << c.urdf_path() << " -->\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << num(c.time_step) << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\"/>\n"
    << "  <size njmax=\"600\" nconmax=\"150\"/>\n"
    << "  <default><geom contype=\"1\" conaffinity=\"0\" condim=\"3\" friction=\"" << friction << "\"/></default>\n"
    << "  <worldbody>\n"
    << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" contype=\"0\" conaffinity=\"1\"/>\n"
    << "    <body name=\"" << robot.links[0].name << "\" pos=\"0 0 " << num(s.spawn_height) << "\">\n"
    << "      <freejoint name=\"root\"/>\n";
  write_link(x, s, 0, 0);
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  // force = kp (ctrl - q) - kd qdot, clamped to the URDF effort: the Bullet backend's law.
  for (int t = 0; t < kHexapodJoints; ++t) {
    const urdf_model::Joint& j = robot.joints[static_cast<std::size_t>(s.joint_of_target[static_cast<std::size_t>(t)])];
    x << "    <general name=\"" << j.name << "\" joint=\"" << j.name << "\" gaintype=\"fixed\" gainprm=\""
      << num(c.position_gain) << "\" biastype=\"affine\" biasprm=\"0 " << num(-c.position_gain) << " "
      << num(-c.velocity_gain) << "\" forcelimited=\"true\" forcerange=\"" << num(-j.effort) << " " << num(j.effort)
      << "\"/>\n";
  }
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

std::shared_ptr<const HexapodBackend> make_mujoco_backend(std::shared_ptr<const HexapodSetup> setup) {
  return std::make_shared<MujocoBackend>(std::move(setup));
}

}  // namespace eqd
