#include "smoothstack/tasks/joint_task.hpp"

#include <algorithm>

#include <pinocchio/algorithm/joint-configuration.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
Index velocityRows(const Robot& robot, const std::vector<pinocchio::JointIndex>& ids) {
  Index n = 0;
  for (const auto j : ids) n += robot.model().joints[j].nv();
  return n;
}
}  // namespace

JointSpaceTask::JointSpaceTask(std::string name, std::shared_ptr<Robot> robot,
                               const std::vector<pinocchio::JointIndex>& joint_ids, double gain)
    : RobotTask(std::move(name), robot, velocityRows(*robot, joint_ids), gain) {
  const auto& model = robot_->model();
  std::vector<int> qc, vr;
  for (const auto j : joint_ids) {
    const auto& jm = model.joints[j];
    joint_names_.push_back(model.names[j]);
    for (int k = 0; k < jm.nq(); ++k) qc.push_back(jm.idx_q() + k);
    for (int k = 0; k < jm.nv(); ++k) vr.push_back(jm.idx_v() + k);
    if (!(jm.nq() == jm.nv() || (jm.nq() == 2 && jm.nv() == 1))) identity_ = false;
  }
  q_cols_ = Eigen::Map<Eigen::VectorXi>(qc.data(), static_cast<Index>(qc.size()));
  v_rows_ = Eigen::Map<Eigen::VectorXi>(vr.data(), static_cast<Index>(vr.size()));
  q_target_ = robot_->q0();
  dq_.setZero(robot_->nv());
  if (!identity_) jfull_.setZero(robot_->nv(), robot_->nv());
}

void JointSpaceTask::setTargetConfiguration(const Eigen::Ref<const VectorXd>& q) {
  robot_->validateConfiguration(q, ("target of task '" + name() + "'").c_str());
  VectorXd t = q;
  pinocchio::normalize(robot_->model(), t);
  q_target_ = std::move(t);
}

void JointSpaceTask::setJointValues(const Eigen::Ref<const VectorXd>& values) {
  if (values.size() != q_cols_.size()) {
    throw InvalidInput("task '" + name() + "': target must have " + std::to_string(q_cols_.size()) +
                       " entries, got " + std::to_string(values.size()));
  }
  VectorXd t = q_target_;
  t(q_cols_) = values;
  setTargetConfiguration(t);
}

void JointSpaceTask::setTargetFromCurrent() {
  const VectorXd& q = robot_->isUpdated() ? robot_->q() : robot_->q0();
  setJointValues(q(q_cols_));
}

void JointSpaceTask::computeError(Eigen::Ref<VectorXd> error) {
  pinocchio::difference(robot_->model(), q_target_, robot_->q(), dq_);
  for (Index i = 0; i < v_rows_.size(); ++i) error[i] = dq_[v_rows_[i]];
}

void JointSpaceTask::computeJacobian(Eigen::Ref<MatrixXd> J) {
  if (identity_) {
    J.setZero();
    for (Index i = 0; i < v_rows_.size(); ++i) J(i, v_rows_[i]) = 1.0;
    return;
  }
  pinocchio::dDifference(robot_->model(), q_target_, robot_->q(), jfull_, pinocchio::ARG1);
  for (Index i = 0; i < v_rows_.size(); ++i) J.row(i) = jfull_.row(v_rows_[i]);
}

namespace {
std::vector<pinocchio::JointIndex> namedJoints(const Robot& robot,
                                               const std::vector<std::string>& names) {
  if (names.empty()) throw InvalidInput("a JointTask needs at least one joint");
  std::vector<pinocchio::JointIndex> ids;
  for (const auto& n : names) {
    const auto id = robot.jointId(n);
    if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
      throw InvalidInput("duplicate joint '" + n + "' in a JointTask");
    }
    if (robot.model().joints[id].nv() == 0) {
      throw InvalidInput("joint '" + n + "' has no velocity (e.g. a mimic joint)");
    }
    ids.push_back(id);
  }
  return ids;
}
}  // namespace

JointTask::JointTask(std::string name, std::shared_ptr<Robot> robot,
                     const std::vector<std::string>& joints, std::optional<VectorXd> values,
                     double gain)
    : JointSpaceTask(std::move(name), robot, namedJoints(*robot, joints), gain) {
  if (values) setJointValues(*values);
}

}  // namespace smoothstack
