#include "smoothstack/tasks/posture_acceleration_task.hpp"

#include <algorithm>
#include <cmath>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
// The velocity indices of the joints (every actuated one if none is named).
Eigen::VectorXi jointRows(const std::shared_ptr<InverseDynamics>& dynamics,
                          const std::vector<std::string>& joints) {
  const Robot& robot = checkedDynamics(dynamics).robot();
  if (joints.empty()) {
    if (robot.vIndices().size() == 0) {
      throw InvalidInput("robot '" + robot.name() + "' has no actuated joint");
    }
    return robot.vIndices();
  }
  std::vector<pinocchio::JointIndex> ids;
  std::vector<int> rows;
  for (const auto& n : joints) {
    const auto id = robot.jointId(n);  // throws UnknownName
    if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
      throw InvalidInput("duplicate joint '" + n + "' in a PostureAccelerationTask");
    }
    const auto& jm = robot.model().joints[id];
    if (jm.nv() == 0) throw InvalidInput("joint '" + n + "' has no velocity");
    ids.push_back(id);
    for (int k = 0; k < jm.nv(); ++k) rows.push_back(jm.idx_v() + k);
  }
  return Eigen::Map<Eigen::VectorXi>(rows.data(), static_cast<Index>(rows.size()));
}
}  // namespace

PostureAccelerationTask::PostureAccelerationTask(std::string name,
                                                 std::shared_ptr<InverseDynamics> dynamics,
                                                 std::optional<VectorXd> target, double kp,
                                                 double kd, const std::vector<std::string>& joints)
    : DynamicsTask(std::move(name), dynamics, jointRows(dynamics, joints).size()),
      v_rows_(jointRows(dynamics, joints)),
      target_(dynamics->robot().q0()),
      dq_(VectorXd::Zero(dynamics->nv())) {
  setGains(kp, kd);
  if (target) setTarget(*target);
  MatrixXd& J = jacobianStorage();  // constant: a selection of v_dot's entries
  for (Index i = 0; i < v_rows_.size(); ++i) J(i, v_rows_[i]) = 1.0;
}

void PostureAccelerationTask::setTarget(const Eigen::Ref<const VectorXd>& q) {
  const Robot& robot = dynamics().robot();
  robot.validateConfiguration(q, ("target of task '" + name() + "'").c_str());
  VectorXd t = q;
  pinocchio::normalize(robot.model(), t);
  target_ = std::move(t);
}

void PostureAccelerationTask::setGains(double kp, double kd) {
  if (!std::isfinite(kp) || !std::isfinite(kd) || kp < 0.0 || kd < 0.0) {
    throw InvalidInput("task '" + name() + "': kp and kd must be finite and >= 0");
  }
  kp_ = kp;
  kd_ = kd;
}

void PostureAccelerationTask::computeRows(MatrixXd& /*J*/, VectorXd& ref) {
  const InverseDynamics& d = dynamics();
  pinocchio::difference(d.robot().model(), target_, d.q(), dq_);
  const VectorXd& v = d.v();
  for (Index i = 0; i < v_rows_.size(); ++i) {
    const Index j = v_rows_[i];
    ref[i] = -kp_ * dq_[j] - kd_ * v[j];
  }
}

}  // namespace smoothstack
