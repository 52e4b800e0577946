// Hexapod on Bullet 3 (Debian's libbullet-dev, which has no URDF importer): the validated URDF
// description becomes a btMultiBody (Featherstone) in a btMultiBodyDynamicsWorld with a ground
// plane. Joints are driven by PD torques limited by the URDF effort limits, computed before every
// physics step; URDF joint limits become btMultiBodyJointLimitConstraints.
//
// Bullet caches contact manifolds and warm-start impulses between steps, so a world reused across
// rollouts would make a rollout depend on the previous one. Each worker owns its collision
// shapes and builds a fresh world per rollout (a few tens of microseconds, see docs/hexapod.md):
// a rollout is then a pure function of its genes, bit for bit, on any worker.
#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {
namespace {

using urdf_model::Pose;
using urdf_model::Shape;

btVector3 bt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
btQuaternion bt(const Eigen::Quaterniond& q) {
  return btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w()));
}
btTransform bt(const Pose& p) { return btTransform(bt(p.rotation), bt(p.position)); }
Pose from_bt(const btTransform& t) {
  Pose p;
  const btVector3& o = t.getOrigin();
  const btQuaternion q = t.getRotation();
  p.position = Eigen::Vector3d(o.x(), o.y(), o.z());
  p.rotation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  return p;
}

// The Bullet body frame of a link is its principal centre-of-mass frame: the URDF inertial frame
// rotated so the inertia is diagonal (Bullet assumes diagonal link inertias).
struct MassFrame {
  Pose com;  // in the link frame
  btVector3 inertia;
};
MassFrame principal_frame(const urdf_model::Link& link) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(link.inertia);
  Eigen::Matrix3d axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  MassFrame f;
  f.com = link.inertial;
  f.com.rotation = (link.inertial.rotation * Eigen::Quaterniond(axes)).normalized();
  f.inertia = bt(eig.eigenvalues());
  return f;
}

constexpr int kRobotGroup = btBroadphaseProxy::DefaultFilter;  // robot parts touch the ground only
constexpr int kGroundGroup = btBroadphaseProxy::StaticFilter;

class BulletBackend;

// One world: members in construction order, so the world goes first on destruction (its
// destructor still uses the broadphase and dispatcher), then the bodies, then the machinery.
struct World {
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<btRigidBody> ground;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  World() : world(std::make_unique<btMultiBodyDynamicsWorld>(&dispatcher, &broadphase, &solver, &configuration)) {}
  ~World() {
    if (!world) return;
    for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (body) world->removeMultiBody(body.get());
    if (ground) world->removeRigidBody(ground.get());
    world.reset();
  }
};

class BulletSimulator final : public HexapodSimulator {
 public:
  explicit BulletSimulator(std::shared_ptr<const HexapodSetup> setup)
      : HexapodSimulator(setup->config), setup_(setup), ground_shape_(btVector3(0, 0, 1), 0) {
    const urdf_model::Robot& robot = setup_->robot;
    for (const urdf_model::Link& link : robot.links) {
      frames_.push_back(principal_frame(link));
      if (link.collisions.empty()) {
        compounds_.push_back(nullptr);
        continue;
      }
      auto compound = std::make_unique<btCompoundShape>(false, static_cast<int>(link.collisions.size()));
      for (const Shape& s : link.collisions) {
        std::unique_ptr<btCollisionShape> shape;
        if (s.type == Shape::Type::kBox) {
          shape = std::make_unique<btBoxShape>(bt(0.5 * s.box_size));
        } else if (s.type == Shape::Type::kCylinder) {
          shape = std::make_unique<btCylinderShapeZ>(
              btVector3(btScalar(s.radius), btScalar(s.radius), btScalar(0.5 * s.length)));
        } else {
          shape = std::make_unique<btSphereShape>(btScalar(s.radius));
        }
        if (s.type != Shape::Type::kSphere) shape->setMargin(btScalar(0.001));  // default 4 cm is larger than our parts
        compound->addChildShape(bt(frames_.back().com.inverse() * s.origin), shape.get());
        shapes_.push_back(std::move(shape));
      }
      compounds_.push_back(std::move(compound));
    }
    for (std::size_t t = 0; t < kHexapodJoints; ++t) {
      const urdf_model::Joint& j = robot.joints[static_cast<std::size_t>(setup_->joint_of_target[t])];
      effort_[t] = j.effort;
    }
  }

  bool reset(const HexapodPhysics& physics, std::string& error) override {
    try {
      world_ = std::make_unique<World>();  // a fresh world per rollout: no cached contacts or impulses
      build(*world_, std::vector<double>(setup_->robot.joints.size(), 0.0), nullptr, physics);
      gains_ = physics.motor_gains;
    } catch (const std::exception& e) {
      world_.reset();
      error = std::string("bullet: ") + e.what();
      return false;
    }
    return true;
  }

  bool step(const double* targets, HexapodBaseState& state, std::string& error) override {
    if (!world_) {
      error = "bullet: step before reset";
      return false;
    }
    try {
      const HexapodConfig& c = setup_->config;
      const btScalar dt = btScalar(c.time_step);
      btMultiBody& mb = *world_->body;
      for (std::uint64_t s = 0; s < c.substeps(); ++s) {
        for (int t = 0; t < kHexapodJoints; ++t) {
          const int link = setup_->joint_of_target[static_cast<std::size_t>(t)];
          const double q = mb.getJointPos(link);
          const double qd = mb.getJointVel(link);
          const double tau = c.position_gain * (targets[t] - q) - c.velocity_gain * qd;
          const double effort = effort_[static_cast<std::size_t>(t)];
          double applied = std::clamp(tau, -effort, effort);
          if (!gains_.empty()) applied *= gains_[static_cast<std::size_t>(t)];  // the motor's strength error
          mb.addJointTorque(link, btScalar(applied));
        }
        world_->world->stepSimulation(dt, 0, dt);
      }
      const Pose base = from_bt(mb.getBaseWorldTransform()) * frames_[0].com.inverse();
      const btVector3 v = mb.getBaseVel();  // of the base COM: close enough for the sanity bounds
      state.x = base.position.x();
      state.y = base.position.y();
      state.z = base.position.z();
      state.qw = base.rotation.w();
      state.qx = base.rotation.x();
      state.qy = base.rotation.y();
      state.qz = base.rotation.z();
      state.vx = v.x();
      state.vy = v.y();
      state.vz = v.z();
    } catch (const std::exception& e) {
      error = std::string("bullet: ") + e.what();
      return false;
    }
    return true;
  }

  std::vector<Pose> kinematics(const Pose& root, const std::vector<double>& q) override {
    World w;
    build(w, q, &root);
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    w.body->forwardKinematics(world_to_local, local_origin);
    std::vector<Pose> poses;
    for (std::size_t l = 0; l < setup_->robot.links.size(); ++l) {
      const btQuaternion& r = world_to_local[static_cast<int>(l)];
      const btTransform com(btQuaternion(-r.x(), -r.y(), -r.z(), r.w()), local_origin[static_cast<int>(l)]);
      poses.push_back(from_bt(com) * frames_[l].com.inverse());
    }
    return poses;
  }

 private:
  void build(World& w, const std::vector<double>& q, const Pose* root_pose = nullptr,
             const HexapodPhysics& physics = HexapodPhysics()) const {
    const urdf_model::Robot& robot = setup_->robot;
    const HexapodConfig& c = setup_->config;
    const int links = static_cast<int>(robot.joints.size());  // multibody link i is robot link i + 1
    // A link's mass factor scales its mass and inertia alike (a uniform density change: the
    // centre of mass and principal axes stay).
    const auto scale = [&](int link) {
      return physics.link_mass_scales.empty() ? 1.0 : physics.link_mass_scales[static_cast<std::size_t>(link)];
    };
    w.world->setGravity(btVector3(0, 0, btScalar(-9.81)));
    w.body = std::make_unique<btMultiBody>(links, btScalar(robot.links[0].mass * scale(0)),
                                           frames_[0].inertia * btScalar(scale(0)), false, false);
    btMultiBody& mb = *w.body;
    for (int j = 0; j < links; ++j) {
      const urdf_model::Joint& joint = robot.joints[static_cast<std::size_t>(j)];
      const MassFrame& parent = frames_[static_cast<std::size_t>(joint.parent)];
      const MassFrame& child = frames_[static_cast<std::size_t>(joint.child)];
      const Pose in_parent = parent.com.inverse() * joint.origin;  // joint frame in the parent COM frame
      const Pose in_child = child.com.inverse();                   // joint frame in the child COM frame
      const btQuaternion parent_to_this = bt(in_child.rotation) * bt(in_parent.rotation).inverse();
      const btScalar mass = btScalar(robot.links[static_cast<std::size_t>(joint.child)].mass * scale(joint.child));
      const btVector3 inertia = child.inertia * btScalar(scale(joint.child));
      if (joint.type == urdf_model::Joint::Type::kRevolute) {
        mb.setupRevolute(j, mass, inertia, joint.parent - 1, parent_to_this, bt(in_child.rotation * joint.axis),
                         bt(in_parent.position), bt(-in_child.position), true);
      } else {
        mb.setupFixed(j, mass, inertia, joint.parent - 1, parent_to_this, bt(in_parent.position),
                      bt(-in_child.position));
      }
    }
    mb.finalizeMultiDof();
    mb.setLinearDamping(0);  // Bullet's default 0.04 has no counterpart in MuJoCo
    mb.setAngularDamping(0);
    mb.setHasSelfCollision(false);
    mb.setUseGyroTerm(true);
    Pose root;
    root.position = Eigen::Vector3d(0, 0, setup_->spawn_height);
    if (root_pose) root = *root_pose;
    mb.setBaseWorldTransform(bt(root * frames_[0].com));
    for (int j = 0; j < links; ++j) {
      if (robot.joints[static_cast<std::size_t>(j)].type == urdf_model::Joint::Type::kRevolute) {
        mb.setJointPos(j, btScalar(q[static_cast<std::size_t>(j)]));
        mb.setJointVel(j, 0);
      }
    }
    w.world->addMultiBody(w.body.get());
    for (int l = 0; l <= links; ++l) {
      btCompoundShape* shape = compounds_[static_cast<std::size_t>(l)].get();
      if (!shape) continue;
      auto collider = std::make_unique<btMultiBodyLinkCollider>(&mb, l - 1);
      collider->setCollisionShape(shape);
      collider->setFriction(btScalar(c.friction * physics.friction_scale));
      collider->setRestitution(0);
      w.world->addCollisionObject(collider.get(), kRobotGroup, kGroundGroup);
      if (l == 0)
        mb.setBaseCollider(collider.get());
      else
        mb.getLink(l - 1).m_collider = collider.get();
      w.colliders.push_back(std::move(collider));
    }
    for (int j = 0; j < links; ++j) {
      const urdf_model::Joint& joint = robot.joints[static_cast<std::size_t>(j)];
      if (joint.type != urdf_model::Joint::Type::kRevolute) continue;
      w.limits.push_back(
          std::make_unique<btMultiBodyJointLimitConstraint>(&mb, j, btScalar(joint.lower), btScalar(joint.upper)));
      w.world->addMultiBodyConstraint(w.limits.back().get());
    }
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    mb.forwardKinematics(world_to_local, local_origin);
    mb.updateCollisionObjectWorldTransforms(world_to_local, local_origin);
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, const_cast<btStaticPlaneShape*>(&ground_shape_));
    info.m_friction = 1;  // Bullet multiplies the two coefficients: the robot's carries `friction`
    info.m_restitution = 0;
    w.ground = std::make_unique<btRigidBody>(info);
    w.world->addRigidBody(w.ground.get(), kGroundGroup, kRobotGroup);
  }

  std::shared_ptr<const HexapodSetup> setup_;
  btStaticPlaneShape ground_shape_;
  std::vector<MassFrame> frames_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btCompoundShape>> compounds_;
  std::array<double, kHexapodJoints> effort_{};
  std::vector<double> gains_;     // this rollout's motor gains (empty: nominal)
  std::unique_ptr<World> world_;  // the current rollout's; last, so it goes before the shapes it uses
};

class BulletBackend final : public HexapodBackend {
 public:
  explicit BulletBackend(std::shared_ptr<const HexapodSetup> setup) : setup_(std::move(setup)) {
    // The headers and the library must agree on btScalar (Debian ships float and float64 builds
    // of Bullet; mixing them corrupts memory silently). The library computes this size itself.
    btMultiBody probe(0, 1, btVector3(1, 1, 1), false, false);
    if (probe.calculateSerializeBufferSize() != static_cast<int>(sizeof(btMultiBodyData)))
      throw std::runtime_error("Bullet library and headers disagree on precision (BT_USE_DOUBLE_PRECISION): " +
                               std::to_string(probe.calculateSerializeBufferSize()) + " vs " +
                               std::to_string(sizeof(btMultiBodyData)) + " bytes");
  }
  std::unique_ptr<HexapodSimulator> make_simulator() const override {
    return std::make_unique<BulletSimulator>(setup_);
  }

 private:
  std::shared_ptr<const HexapodSetup> setup_;
};

}  // namespace

std::shared_ptr<const HexapodBackend> make_bullet_backend(std::shared_ptr<const HexapodSetup> setup) {
  return std::make_shared<BulletBackend>(std::move(setup));
}

}  // namespace eqd
