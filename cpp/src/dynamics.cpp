#include "smoothstack/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/spatial/explog.hpp>

#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/frame_task.hpp"

namespace smoothstack {

namespace {
const Robot& checked(const std::shared_ptr<const Robot>& robot) {
  if (!robot) throw InvalidInput("InverseDynamics: the robot is null");
  return *robot;
}

void checkShape(Index rows, Index cols, Index want_rows, Index want_cols, const char* what) {
  if (rows != want_rows || cols != want_cols) {
    throw InvalidInput(std::string(what) + " must be " + std::to_string(want_rows) + " x " +
                       std::to_string(want_cols) + ", got " + std::to_string(rows) + " x " +
                       std::to_string(cols));
  }
}
}  // namespace

const char* toString(ContactType type) noexcept {
  return type == ContactType::Frame6D ? "frame_6d" : "point_3d";
}

ContactType contactTypeFromString(const std::string& name) {
  if (name == "frame_6d") return ContactType::Frame6D;
  if (name == "point_3d") return ContactType::Point3D;
  throw InvalidInput("unknown contact type '" + name + "' (expected frame_6d or point_3d)");
}

void validateFrameAccelerationTarget(const FrameAccelerationTarget& target) {
  static const std::string what = "frame acceleration target";  // built once: no allocation
  validatePlacement(target.placement, what);
  if (!target.velocity.allFinite() || !target.acceleration.allFinite()) {
    throw InvalidInput("frame acceleration target: velocity and acceleration must be finite");
  }
  if (!(target.kp >= 0.0) || !(target.kd >= 0.0) || !std::isfinite(target.kp) ||
      !std::isfinite(target.kd)) {
    throw InvalidInput("frame acceleration target: kp and kd must be finite and >= 0");
  }
}

InverseDynamics::InverseDynamics(std::shared_ptr<const Robot> robot)
    : robot_(std::move(robot)), model_(checked(robot_).model()), data_(model_), nv_(model_.nv) {
  actuated_ = robot_->vIndices();
  std::vector<bool> is_actuated(static_cast<std::size_t>(nv_), false);
  for (Index i = 0; i < actuated_.size(); ++i) is_actuated[actuated_[i]] = true;
  unactuated_.resize(nv_ - actuated_.size());
  Index k = 0;
  for (Index i = 0; i < nv_; ++i) {
    if (!is_actuated[static_cast<std::size_t>(i)]) unactuated_[k++] = static_cast<int>(i);
  }
  effort_limits_ = robot_->effortLimits();
  q_ = robot_->q0();
  v_ = VectorXd::Zero(nv_);
  zero_ = VectorXd::Zero(nv_);
  M_ = MatrixXd::Zero(nv_, nv_);
  h_ = VectorXd::Zero(nv_);
  jframe_ = MatrixXd::Zero(6, nv_);
  jcom_ = MatrixXd::Zero(3, nv_);
  resizeForContacts();
}

// --- contacts -----------------------------------------------------------------------------

Index InverseDynamics::findContact(const std::string& name) const {
  for (std::size_t i = 0; i < contacts_.size(); ++i) {
    if (contacts_[i].name == name) return static_cast<Index>(i);
  }
  return -1;
}

void InverseDynamics::addContact(const std::string& name, const std::string& frame,
                                 ContactType type) {
  if (name.empty()) throw InvalidInput("a contact needs a name");
  if (findContact(name) >= 0) throw DuplicateTask("contact '" + name + "' already exists");
  Contact c;
  c.name = name;
  c.frame = robot_->frameId(frame);  // throws UnknownName
  c.type = type;
  c.size = type == ContactType::Frame6D ? 6 : 3;
  c.offset = nf_;
  c.force_reference = VectorXd::Zero(c.size);
  contacts_.push_back(std::move(c));
  nf_ += contacts_.back().size;
  resizeForContacts();
}

void InverseDynamics::removeContact(const std::string& name) {
  const Index i = findContact(name);
  if (i < 0) throw UnknownTask("no contact '" + name + "'");
  contacts_.erase(contacts_.begin() + i);
  nf_ = 0;
  for (Contact& c : contacts_) {
    c.offset = nf_;
    nf_ += c.size;
  }
  resizeForContacts();
}

const Contact& InverseDynamics::contact(const std::string& name) const {
  const Index i = findContact(name);
  if (i < 0) throw UnknownTask("no contact '" + name + "'");
  return contacts_[static_cast<std::size_t>(i)];
}

void InverseDynamics::setForceReference(const std::string& name,
                                        const Eigen::Ref<const VectorXd>& f) {
  const Index i = findContact(name);
  if (i < 0) throw UnknownTask("no contact '" + name + "'");
  Contact& c = contacts_[static_cast<std::size_t>(i)];
  if (f.size() != c.size) {
    throw InvalidInput("contact '" + name + "': force reference must have " +
                       std::to_string(c.size) + " entries, got " + std::to_string(f.size()));
  }
  if (!f.allFinite()) throw InvalidInput("contact '" + name + "': force reference not finite");
  c.force_reference = f;
}

void InverseDynamics::resizeForContacts() {
  Jc_ = MatrixXd::Zero(nf_, nv_);
  drift_ = VectorXd::Zero(nf_);
  A0_ = MatrixXd::Zero(nu() + nf_, nx());
  b0_ = VectorXd::Zero(nu() + nf_);
  T_ = MatrixXd::Zero(na(), nx());
  t_ = VectorXd::Zero(na());
  computed_ = false;  // the matrices no longer hold a step's values
  com_valid_ = false;
  ++structure_revision_;
}

// --- once per step ----------------------------------------------------------------------

void InverseDynamics::compute(const Eigen::Ref<const VectorXd>& q,
                              const Eigen::Ref<const VectorXd>& v) {
  robot_->validateConfiguration(q);
  if (v.size() != nv_) {
    throw InvalidInput("v must have " + std::to_string(nv_) + " entries, got " +
                       std::to_string(v.size()));
  }
  if (!v.allFinite()) throw InvalidInput("v must be finite (got NaN or Inf)");
  q_ = q;
  if (model_.nq != model_.nv) pinocchio::normalize(model_, q_);
  v_ = v;
  com_valid_ = false;

  // Pinocchio's algorithms are precompiled for Eigen::Ref<const VectorXd> arguments: passed
  // as such, none of them is compiled again here (a VectorXd would instantiate it anew).
  using ConstRef = Eigen::Ref<const VectorXd>;
  pinocchio::crba(model_, data_, ConstRef(q_), pinocchio::Convention::WORLD);
  M_.triangularView<Eigen::Upper>() = data_.M.triangularView<Eigen::Upper>();
  M_.triangularView<Eigen::StrictlyLower>() =
      data_.M.transpose().triangularView<Eigen::StrictlyLower>();
  h_ = pinocchio::nonLinearEffects(model_, data_, ConstRef(q_), ConstRef(v_));
  // Last, so that data_ holds the placements, velocities and the drift (a = 0) the frame
  // queries read: second-order kinematics with v_dot = 0, then the joint Jacobians.
  pinocchio::forwardKinematics(model_, data_, ConstRef(q_), ConstRef(v_), ConstRef(zero_));
  pinocchio::computeJointJacobians(model_, data_);
  pinocchio::updateFramePlacements(model_, data_);

  for (const Contact& c : contacts_) {
    jframe_.setZero();
    if (c.type == ContactType::Frame6D) {
      pinocchio::getFrameJacobian(model_, data_, c.frame, pinocchio::LOCAL, jframe_);
      Jc_.middleRows(c.offset, 6) = jframe_;
      drift_.segment<6>(c.offset) =
          pinocchio::getFrameAcceleration(model_, data_, c.frame, pinocchio::LOCAL).toVector();
    } else {
      pinocchio::getFrameJacobian(model_, data_, c.frame, pinocchio::LOCAL_WORLD_ALIGNED, jframe_);
      Jc_.middleRows(c.offset, 3) = jframe_.topRows<3>();
      drift_.segment<3>(c.offset) = pinocchio::getFrameClassicalAcceleration(
                                        model_, data_, c.frame, pinocchio::LOCAL_WORLD_ALIGNED)
                                        .linear();
    }
  }

  // Level 0: the unactuated rows of the dynamics, then the contacts.
  const Index nu_rows = nu();
  for (Index r = 0; r < nu_rows; ++r) {
    const Index i = unactuated_[r];
    A0_.row(r).head(nv_) = M_.row(i);
    A0_.row(r).tail(nf_) = -Jc_.col(i).transpose();
    b0_[r] = -h_[i];
  }
  A0_.bottomLeftCorner(nf_, nv_) = Jc_;
  A0_.bottomRightCorner(nf_, nf_).setZero();
  b0_.tail(nf_) = -drift_;
  // The torque map over the actuated rows.
  for (Index r = 0; r < na(); ++r) {
    const Index i = actuated_[r];
    T_.row(r).head(nv_) = M_.row(i);
    T_.row(r).tail(nf_) = -Jc_.col(i).transpose();
    t_[r] = h_[i];
  }
  if (!M_.allFinite() || !h_.allFinite() || !Jc_.allFinite() || !drift_.allFinite()) {
    computed_ = false;
    throw NumericalError("InverseDynamics::compute: non-finite dynamics");
  }
  computed_ = true;
}

void InverseDynamics::requireComputed(const char* what) const {
  if (!computed_) {
    throw NotUpdated(std::string("InverseDynamics::") + what +
                     ": call compute(q, v) first (and after a contact change)");
  }
}

const MatrixXd& InverseDynamics::massMatrix() const {
  requireComputed("massMatrix");
  return M_;
}
const VectorXd& InverseDynamics::nonlinearEffects() const {
  requireComputed("nonlinearEffects");
  return h_;
}
const MatrixXd& InverseDynamics::contactJacobian() const {
  requireComputed("contactJacobian");
  return Jc_;
}
const VectorXd& InverseDynamics::contactDrift() const {
  requireComputed("contactDrift");
  return drift_;
}
const MatrixXd& InverseDynamics::levelZeroMatrix() const {
  requireComputed("levelZeroMatrix");
  return A0_;
}
const VectorXd& InverseDynamics::levelZeroVector() const {
  requireComputed("levelZeroVector");
  return b0_;
}
const MatrixXd& InverseDynamics::torqueMatrix() const {
  requireComputed("torqueMatrix");
  return T_;
}
const VectorXd& InverseDynamics::torqueOffset() const {
  requireComputed("torqueOffset");
  return t_;
}

const VectorXd& InverseDynamics::q() const {
  requireComputed("q");
  return q_;
}
const VectorXd& InverseDynamics::v() const {
  requireComputed("v");
  return v_;
}

void InverseDynamics::torque(const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> tau) const {
  requireComputed("torque");
  checkShape(x.size(), 1, nx(), 1, "x");
  checkShape(tau.size(), 1, na(), 1, "tau");
  if (!x.allFinite()) throw InvalidInput("x must be finite (got NaN or Inf)");
  tau.noalias() = T_ * x;
  tau += t_;
}

double InverseDynamics::effortExcess(const Eigen::Ref<const VectorXd>& tau) const {
  checkShape(tau.size(), 1, na(), 1, "tau");
  if (!tau.allFinite()) throw InvalidInput("tau must be finite (got NaN or Inf)");
  double excess = -std::numeric_limits<double>::infinity();
  for (Index i = 0; i < tau.size(); ++i) {
    excess = std::max(excess, std::abs(tau[i]) - effort_limits_[i]);
  }
  return excess;
}

// --- task rows -----------------------------------------------------------------------------

const pinocchio::SE3& InverseDynamics::framePlacement(pinocchio::FrameIndex frame) const {
  requireComputed("framePlacement");
  robot_->checkFrameId(static_cast<Index>(frame));
  return data_.oMf[frame];
}

void InverseDynamics::frameJacobianAndDrift(pinocchio::FrameIndex frame, Eigen::Ref<MatrixXd> J,
                                            Eigen::Ref<Eigen::Matrix<double, 6, 1>> drift) {
  requireComputed("frameJacobianAndDrift");
  robot_->checkFrameId(static_cast<Index>(frame));
  checkShape(J.rows(), J.cols(), 6, nv_, "J");
  J.setZero();
  pinocchio::getFrameJacobian(model_, data_, frame, pinocchio::LOCAL, J);
  drift = pinocchio::getFrameAcceleration(model_, data_, frame, pinocchio::LOCAL).toVector();
}

void InverseDynamics::frameTaskRows(pinocchio::FrameIndex frame,
                                    const FrameAccelerationTarget& target, Eigen::Ref<MatrixXd> A,
                                    Eigen::Ref<VectorXd> b) {
  requireComputed("frameTaskRows");
  robot_->checkFrameId(static_cast<Index>(frame));
  checkShape(A.rows(), A.cols(), 6, nx(), "A");
  checkShape(b.size(), 1, 6, 1, "b");
  validateFrameAccelerationTarget(target);
  jframe_.setZero();
  pinocchio::getFrameJacobian(model_, data_, frame, pinocchio::LOCAL, jframe_);
  const Eigen::Matrix<double, 6, 1> drift =
      pinocchio::getFrameAcceleration(model_, data_, frame, pinocchio::LOCAL).toVector();
  const Eigen::Matrix<double, 6, 1> e =
      pinocchio::log6(target.placement.actInv(data_.oMf[frame])).toVector();
  const Eigen::Matrix<double, 6, 1> nu =
      pinocchio::getFrameVelocity(model_, data_, frame, pinocchio::LOCAL).toVector();
  A.leftCols(nv_) = jframe_;
  A.rightCols(nf_).setZero();
  b = target.acceleration - target.kp * e - target.kd * (nu - target.velocity) - drift;
}

void InverseDynamics::ensureCom() {
  requireComputed("centre of mass");
  if (com_valid_) return;
  // data_ holds the kinematics of compute() at (q, v, v_dot = 0): the CoM's acceleration
  // there is the drift. jacobianCenterOfMass then recomputes the joint Jacobians from the same
  // placements (the same values) and Jcom.
  pinocchio::centerOfMass(model_, data_, pinocchio::ACCELERATION, false);
  com_ = data_.com[0];
  vcom_ = data_.vcom[0];
  acom_ = data_.acom[0];
  jcom_ = pinocchio::jacobianCenterOfMass(model_, data_, false);
  com_valid_ = true;
}

void InverseDynamics::comJacobianAndDrift(Eigen::Ref<MatrixXd> J,
                                          Eigen::Ref<Eigen::Vector3d> drift) {
  requireComputed("comJacobianAndDrift");
  checkShape(J.rows(), J.cols(), 3, nv_, "J");
  ensureCom();
  J = jcom_;
  drift = acom_;
}

const Eigen::Vector3d& InverseDynamics::comPosition() {
  ensureCom();
  return com_;
}

const Eigen::Vector3d& InverseDynamics::comVelocity() {
  ensureCom();
  return vcom_;
}

void InverseDynamics::forceRegularisationRows(Eigen::Ref<MatrixXd> A,
                                              Eigen::Ref<VectorXd> b) const {
  checkShape(A.rows(), A.cols(), nf_, nx(), "A");
  checkShape(b.size(), 1, nf_, 1, "b");
  A.setZero();
  A.rightCols(nf_).setIdentity();
  for (const Contact& c : contacts_) b.segment(c.offset, c.size) = c.force_reference;
}

}  // namespace smoothstack
