// The torque-level formulation (docs/architecture.md, "Torque level"): the rigid-contact inverse
// dynamics of a Robot as affine levels over x = (v_dot, f), for the strict hierarchy of a
// HierarchicalSolver.
//
//   level 0  [M_u  -J_c,u^T] x = -h_u          (the unactuated, floating-base rows)
//            [J_c   0      ] x = -Jdot_c v     (rigid contacts: no contact acceleration)
//   tasks    [J     0      ] x = xddot* - Jdot v
//   last     [0     I      ] x = f_ref         (force regularisation), then the minimum norm
//   torque   tau = [M_a  -J_c,a^T] x + h_a  =  T x + t
//
// M v_dot + h = S^T tau + J_c^T f with h = C(q, v) v + g(q) (Pinocchio's nonlinear effects).
// Units: v_dot in the tangent space (m/s^2, rad/s^2; a free flyer's in its LOCAL frame), f in
// N (and N.m for a 6D contact), tau in N or N.m.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/se3.hpp>

#include "smoothstack/robot.hpp"

namespace smoothstack {

/// How a contact holds its frame.
enum class ContactType {
  /// The frame's placement is fixed: 6 rows, its LOCAL spatial acceleration is zero; the
  /// force is the wrench [force; moment] (N, N.m) in the frame's LOCAL axes, at its origin.
  Frame6D,
  /// The frame's origin is fixed: 3 rows, its classical linear acceleration in the world axes
  /// (LOCAL_WORLD_ALIGNED) is zero; the force (N) is in the world axes, at the origin.
  Point3D,
};
/// "frame_6d", "point_3d": the names in files and Python.
const char* toString(ContactType type) noexcept;
/// The type of that name; throws InvalidInput for another.
ContactType contactTypeFromString(const std::string& name);

/// One rigid contact of an InverseDynamics: its columns f[offset, offset + size) of x's force.
struct Contact {
  std::string name;
  pinocchio::FrameIndex frame = 0;
  ContactType type = ContactType::Frame6D;
  Index offset = 0;          ///< first entry in f (x[nv + offset])
  Index size = 6;            ///< 6 or 3
  VectorXd force_reference;  ///< f_ref of the regularisation level (size entries), default 0
};

/// The target of a frame acceleration task: the frame's LOCAL spatial acceleration a driven to
///   a* = a_ref - kp e - kd (nu - nu_ref),  e = log6(T*^-1 T) = [linear (m); angular (rad)],
/// nu = J_LOCAL v the frame's twist [m/s; rad/s] in its LOCAL axes, a_ref [m/s^2; rad/s^2].
/// The rows are exact (J_LOCAL v_dot + Jdot v = a); the PD acts on (e, nu), which is the
/// derivative of e to first order in e (the decoupled PD of TSID's SE3 task).
struct FrameAccelerationTarget {
  pinocchio::SE3 placement = pinocchio::SE3::Identity();                       ///< T* in the world
  Eigen::Matrix<double, 6, 1> velocity = Eigen::Matrix<double, 6, 1>::Zero();  ///< nu_ref
  Eigen::Matrix<double, 6, 1> acceleration = Eigen::Matrix<double, 6, 1>::Zero();  ///< a_ref
  double kp = 0.0;                                                                 ///< 1/s^2, >= 0
  double kd = 0.0;                                                                 ///< 1/s, >= 0
};

/// Throws InvalidInput unless the placement is in SO(3) x R^3 (1e-6), every entry finite and
/// kp, kd finite and >= 0. Does not allocate.
void validateFrameAccelerationTarget(const FrameAccelerationTarget& target);

/// The rigid-contact inverse dynamics of a robot at (q, v), computed once per step with its own
/// pinocchio::Data (the Robot's kinematics are not touched). Sizes change only at a structural
/// change (addContact, removeContact), which allocates; compute() and the row queries do not.
/// Not thread-safe.
class InverseDynamics {
 public:
  /// Throws InvalidInput on a null robot.
  explicit InverseDynamics(std::shared_ptr<const Robot> robot);

  // --- contacts (structural changes: they allocate) -------------------------------------
  /// Adds a contact on a frame; its force columns follow the existing ones. Throws UnknownName
  /// (frame), DuplicateTask (a contact of that name exists) or InvalidInput (empty name),
  /// nothing changed. Invalidates the last compute().
  void addContact(const std::string& name, const std::string& frame, ContactType type);
  /// Removes a contact; the later contacts' columns move up. Throws UnknownTask if absent.
  void removeContact(const std::string& name);
  const std::vector<Contact>& contacts() const { return contacts_; }
  /// Throws UnknownTask if absent.
  const Contact& contact(const std::string& name) const;
  /// Counts the structural changes (addContact, removeContact): the tasks made on this
  /// dynamics compare it with the value they were made at.
  std::uint64_t structureRevision() const { return structure_revision_; }
  /// f_ref of a contact (its size entries, finite). Throws UnknownTask, InvalidInput.
  void setForceReference(const std::string& name, const Eigen::Ref<const VectorXd>& f);

  // --- sizes ------------------------------------------------------------------------------
  Index nv() const { return nv_; }
  Index nf() const { return nf_; }                 ///< contact force entries
  Index nx() const { return nv_ + nf_; }           ///< variables x = (v_dot, f)
  Index nu() const { return unactuated_.size(); }  ///< unactuated rows (6 for a free flyer)
  Index na() const { return actuated_.size(); }    ///< actuated rows = tau entries
  Index levelZeroRows() const { return nu() + nf_; }
  /// Indices in v of the unactuated (floating-base) and actuated coordinates.
  const Eigen::VectorXi& unactuatedIndices() const { return unactuated_; }
  const Eigen::VectorXi& actuatedIndices() const { return actuated_; }
  const Robot& robot() const { return *robot_; }

  // --- once per step ----------------------------------------------------------------------
  /// Computes M, h, the contact Jacobians and drifts, level 0 and the torque map at (q, v).
  /// q validated as Robot::update's (and normalised), v finite with nv entries. Throws
  /// InvalidInput before any change (NumericalError, and no result, if the model produced a
  /// non-finite value). Does not allocate.
  void compute(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& v);
  bool isComputed() const { return computed_; }

  /// Results of the last compute() (throw NotUpdated before one).
  const MatrixXd& massMatrix() const;        ///< M (nv x nv), symmetric
  const VectorXd& nonlinearEffects() const;  ///< h = C v + g (nv)
  const MatrixXd& contactJacobian() const;   ///< J_c (nf x nv), the contacts' rows stacked
  const VectorXd& contactDrift() const;      ///< Jdot_c v (nf)
  const MatrixXd& levelZeroMatrix() const;   ///< A0 (levelZeroRows() x nx)
  const VectorXd& levelZeroVector() const;   ///< b0
  const MatrixXd& torqueMatrix() const;      ///< T (na x nx)
  const VectorXd& torqueOffset() const;      ///< t = h_a (na)
  const VectorXd& q() const;                 ///< the configuration of the last compute (nq)
  const VectorXd& v() const;                 ///< its velocity (nv)
  /// tau = T x + t into tau (na). Throws InvalidInput on sizes or a non-finite x.
  void torque(const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> tau) const;
  /// The model's effort limits on the actuated coordinates (N or N.m, na entries).
  const VectorXd& effortLimits() const { return effort_limits_; }
  /// max_i (|tau_i| - limit_i): <= 0 when tau is within the limits. Throws InvalidInput on size.
  double effortExcess(const Eigen::Ref<const VectorXd>& tau) const;

  // --- task rows (after compute) ---------------------------------------------------------
  /// The rows of a frame acceleration task: A = [J_LOCAL 0] (6 x nx), b = a* - Jdot v (6).
  /// Throws NotUpdated, InvalidInput (frame id, shapes, target) before writing.
  void frameTaskRows(pinocchio::FrameIndex frame, const FrameAccelerationTarget& target,
                     Eigen::Ref<MatrixXd> A, Eigen::Ref<VectorXd> b);
  /// A frame's Jacobian J_LOCAL (6 x nv) and drift Jdot v (its LOCAL spatial acceleration at
  /// v_dot = 0) at the last compute(). Throws NotUpdated, InvalidInput.
  /// A frame's placement in the world at the last compute(). Throws NotUpdated, InvalidInput.
  const pinocchio::SE3& framePlacement(pinocchio::FrameIndex frame) const;
  void frameJacobianAndDrift(pinocchio::FrameIndex frame, Eigen::Ref<MatrixXd> J,
                             Eigen::Ref<Eigen::Matrix<double, 6, 1>> drift);
  /// The centre of mass at the last compute(), in the world: its Jacobian J_com (3 x nv),
  /// position c (m), velocity c_dot = J_com v (m/s) and drift Jdot_com v (m/s^2, its
  /// acceleration at v_dot = 0). Computed on the first call after a compute() (on this
  /// dynamics' own Data), then reused. Throws NotUpdated, InvalidInput (shape of J).
  void comJacobianAndDrift(Eigen::Ref<MatrixXd> J, Eigen::Ref<Eigen::Vector3d> drift);
  const Eigen::Vector3d& comPosition();
  const Eigen::Vector3d& comVelocity();
  /// The force regularisation: A = [0 I] (nf x nx), b = the contacts' f_ref stacked (nf).
  /// Throws InvalidInput on shapes.
  void forceRegularisationRows(Eigen::Ref<MatrixXd> A, Eigen::Ref<VectorXd> b) const;

 private:
  void resizeForContacts();
  void requireComputed(const char* what) const;
  Index findContact(const std::string& name) const;  // -1: absent
  void ensureCom();

  std::shared_ptr<const Robot> robot_;
  const pinocchio::Model& model_;
  pinocchio::Data data_;
  Index nv_ = 0;
  Index nf_ = 0;
  std::vector<Contact> contacts_;
  Eigen::VectorXi unactuated_, actuated_;
  VectorXd effort_limits_;
  VectorXd q_, v_, zero_;
  MatrixXd M_, Jc_, A0_, T_, jframe_;
  VectorXd h_, drift_, b0_, t_;
  bool computed_ = false;
  std::uint64_t structure_revision_ = 0;
  // The centre of mass of the last compute(), filled in on first request.
  bool com_valid_ = false;
  MatrixXd jcom_;
  Eigen::Vector3d com_ = Eigen::Vector3d::Zero(), vcom_ = Eigen::Vector3d::Zero(),
                  acom_ = Eigen::Vector3d::Zero();
};

}  // namespace smoothstack
