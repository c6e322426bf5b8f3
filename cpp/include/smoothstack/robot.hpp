// A robot model on Pinocchio, updated once per control step for every task that reads it.
//
// Conventions (Pinocchio's): q has nq entries, a free-flyer root stores [x y z qx qy qz qw];
// velocities live in the tangent space (nv), a free flyer's linear then angular velocity in
// its LOCAL frame; m, rad, m/s, rad/s, N, N.m.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "smoothstack/kinematics.hpp"
#include "smoothstack/limits.hpp"

namespace smoothstack {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Where a robot comes from: a URDF (a path, or the XML text itself), an optional SRDF (its
/// reference configurations, e.g. TALOS's half_sitting, and its motors' rotor parameters), an
/// optional free-flyer root.
struct RobotDescription {
  std::string urdf;         ///< path to a .urdf file, or the XML (a string starting with '<')
  std::string srdf;         ///< path or XML; empty: none
  bool free_flyer = false;  ///< add a free-flyer root joint (a floating base)
  /// Reference configuration used as q0 when the SRDF has it; otherwise the neutral
  /// configuration if the name is "half_sitting" (the default) or empty, an error else.
  std::string reference = "half_sitting";
  /// Joints removed from the model, locked at their value in q0 (pinocchio::buildReducedModel).
  std::vector<std::string> locked_joints;
  std::string name;  ///< empty: the URDF's robot name
  /// Read the SRDF's rotor parameters (its <rotor_params> element, if it has one: each
  /// joint's rotor inertia I_r [kg.m^2] as "mass" and gear ratio n) and set the joint's
  /// armature to I_r n^2, the motor's inertia seen at the joint (as example-robot-data's
  /// loaders do; joints the model lacks are skipped). false: no armature from the SRDF.
  bool rotor_parameters = true;
  /// The armature [kg.m^2, or kg for a prismatic joint] of each actuated velocity coordinate
  /// (Robot::vIndices() order, after locking), or one entry for all of them, finite and >= 0;
  /// it replaces the SRDF's. Unset: the SRDF's (or none). The free-flyer root has none.
  std::optional<VectorXd> armature;
};

/// Pinocchio's model and data with the queries the tasks need. update(q) computes, once per
/// step, the joint placements, the joint Jacobians (WORLD) and the frame placements; the
/// centre of mass and its Jacobian are computed on first request after an update only.
/// Not thread-safe: one thread updates and reads it (the one that calls Stack::step).
class Robot : public Kinematics {
 public:
  /// Builds the model. Throws InvalidInput (file not found or not parsed, bad rotor
  /// parameters or armature), UnknownName (an unknown reference configuration or locked joint).
  explicit Robot(const RobotDescription& description);
  /// A robot on a model built by the caller (its armature kept; InvalidInput unless it has nv
  /// finite entries >= 0); q0 as for RobotDescription::reference.
  explicit Robot(pinocchio::Model model, const std::string& reference = "half_sitting",
                 const std::string& name = "");

  // --- Kinematics ----------------------------------------------------------------------
  Index nq() const override { return model_.nq; }
  Index nv() const override { return model_.nv; }
  /// Validates q (size, finite, unit quaternions within quaternionTolerance(); they are
  /// renormalised), then computes the kinematics. A q bit-identical to the last one is skipped.
  /// Throws InvalidInput, the robot unchanged. Does not allocate.
  bool update(const Eigen::Ref<const VectorXd>& q) override;
  /// Back to the kinematics before the last update (see Kinematics::revert). No allocation.
  void revert() override;

  // --- description -------------------------------------------------------------------
  const pinocchio::Model& model() const { return model_; }
  const pinocchio::Data& data() const { return *data_; }
  const std::string& name() const { return name_; }
  bool freeFlyer() const { return free_flyer_; }
  const VectorXd& q0() const { return q0_; }
  void setQ0(const Eigen::Ref<const VectorXd>& q0);  ///< validated like update()'s q
  const std::map<std::string, VectorXd>& configurations() const { return configurations_; }
  double quaternionTolerance() const { return quaternion_tolerance_; }
  void setQuaternionTolerance(double tolerance);
  /// The armature of every velocity coordinate (nv; model().armature), which the mass matrix
  /// of pinocchio::crba, hence InverseDynamics', has on its diagonal.
  const VectorXd& armature() const { return model_.armature; }

  /// Actuated joints: every joint with a velocity but the universe and a free-flyer root.
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  const std::vector<pinocchio::JointIndex>& jointIds() const { return joint_ids_; }
  /// Indices in q (resp. v) of the actuated joints' coordinates (velocities), model order.
  const Eigen::VectorXi& qIndices() const { return q_indices_; }
  const Eigen::VectorXi& vIndices() const { return v_indices_; }
  VectorXd lowerLimits() const;     ///< over q[qIndices()] (m or rad)
  VectorXd upperLimits() const;     ///< over q[qIndices()]
  VectorXd velocityLimits() const;  ///< over v[vIndices()] (m/s or rad/s)
  VectorXd effortLimits() const;    ///< over v[vIndices()] (N or N.m)
  /// The limits per velocity coordinate that a Stack enforces by default: position limits on
  /// the coordinates of one-dimensional joints (revolute, prismatic; not continuous ones),
  /// velocity limits where the model has them (> 0 and < 1e10), none on a free flyer.
  const JointLimits* jointLimits() const override { return &limits_; }
  /// The bounds on qdot at q for a period dt (velocityBounds). Throws InvalidInput on bad q,
  /// dt <= 0 or bad options.
  void velocityBounds(const Eigen::Ref<const VectorXd>& q, double dt, const LimitOptions& options,
                      Eigen::Ref<VectorXd> lower, Eigen::Ref<VectorXd> upper) const;

  /// Throws UnknownName (with the closest names) for an unknown joint or the universe.
  pinocchio::JointIndex jointId(const std::string& name) const;
  /// Throws UnknownName for an unknown frame.
  pinocchio::FrameIndex frameId(const std::string& name) const;
  /// Throws InvalidInput for an id out of range.
  void checkFrameId(Index id) const;
  const std::string& frameName(pinocchio::FrameIndex id) const;

  // --- configurations ----------------------------------------------------------------
  /// Throws InvalidInput unless q has nq finite entries and unit quaternions (tolerance).
  void validateConfiguration(const Eigen::Ref<const VectorXd>& q, const char* what = "q") const;
  /// q (+) v dt; q validated, v finite (nv). Normalised result.
  VectorXd integrate(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& v,
                     double dt = 1.0) const;
  /// The same into a preallocated out (nq), without allocating: for a control loop. out may
  /// be q itself (the first such call allocates a workspace, the next ones do not).
  void integrateInto(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& v,
                     double dt, Eigen::Ref<VectorXd> out) const;
  /// The tangent vector v with integrate(q0, v, 1) = q1.
  VectorXd difference(const Eigen::Ref<const VectorXd>& q0,
                      const Eigen::Ref<const VectorXd>& q1) const;
  VectorXd neutral() const;

  // --- kinematic queries (after update) -------------------------------------------------
  bool isUpdated() const { return updated_; }
  const VectorXd* configuration() const override { return updated_ ? &q_ : nullptr; }
  /// Counts the kinematic recomputations: changes whenever data() changes.
  std::uint64_t revision() const { return revision_; }
  /// The configuration of the last update (normalised). Throws NotUpdated before one.
  const VectorXd& q() const;
  /// Throws NotUpdated before the first update; `what` names the query.
  void requireUpdated(const char* what) const;
  const pinocchio::SE3& framePlacement(pinocchio::FrameIndex id) const;
  /// The 6 x nv frame Jacobian [linear; angular] in `rf` into J (zeroed first).
  void frameJacobian(pinocchio::FrameIndex id, pinocchio::ReferenceFrame rf,
                     Eigen::Ref<MatrixXd> J) const;
  /// Centre of mass in the world (m) and its 3 x nv Jacobian, computed once per update.
  const Eigen::Vector3d& com() const;
  const pinocchio::Data::Matrix3x& comJacobian() const;

 private:
  void initialise(const std::string& reference);
  void ensureCom() const;
  void compute();

  pinocchio::Model model_;
  std::unique_ptr<pinocchio::Data> data_;  // the CoM is filled in lazily, from const queries
  std::string name_;
  bool free_flyer_ = false;
  double quaternion_tolerance_ = 1e-6;
  // The coordinates that must have a unit norm (a free flyer's or spherical joint's
  // quaternion, a planar or unbounded joint's cos/sin): (first index in q, size). Checked
  // directly, as pinocchio::isNormalized does, without its visitor over every joint;
  // unit_norm_fallback_ when a joint of another kind has nq != nv (then Pinocchio's check).
  std::vector<std::pair<Index, Index>> unit_norm_;
  bool unit_norm_fallback_ = false;
  std::map<std::string, VectorXd> configurations_;
  VectorXd q0_;
  std::vector<pinocchio::JointIndex> joint_ids_;
  std::vector<std::string> joint_names_;
  JointLimits limits_;
  Eigen::VectorXi q_indices_;
  Eigen::VectorXi v_indices_;
  mutable VectorXd vdt_;    // integrateInto's workspace
  mutable VectorXd qnext_;  // integrateInto's result when out is q itself
  VectorXd q_;              // normalised configuration of the last update
  VectorXd last_input_;     // the q given to it, for the bit-identical skip
  VectorXd prev_input_;     // the one before, for revert()
  bool updated_ = false;
  bool prev_updated_ = false;
  bool can_revert_ = false;
  mutable bool com_valid_ = false;
  std::uint64_t revision_ = 0;
};

/// The message of an UnknownName error, with the closest candidates (edit distance, then
/// substrings), e.g. "unknown frame 'tool' (closest matches: 'tool0', 'tool1')".
std::string closeMatchesMessage(const std::string& kind, const std::string& name,
                                const std::vector<std::string>& candidates);

}  // namespace smoothstack
