#include "smoothstack/tasks/com_acceleration_task.hpp"

#include <cmath>
#include <pinocchio/algorithm/center-of-mass.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

ComAccelerationTask::ComAccelerationTask(std::string name,
                                         std::shared_ptr<InverseDynamics> dynamics,
                                         std::optional<Eigen::Vector3d> position, double kp,
                                         double kd, const AxisMask& mask)
    : DynamicsTask(std::move(name), dynamics, maskRows(mask, 3).size()),
      mask_(mask),
      rows_(maskRows(mask, 3)),
      jcom_(MatrixXd::Zero(3, dynamics->nv())) {
  setGains(kp, kd);
  if (position) {
    setTarget(*position);
  } else if (dynamics->isComputed()) {
    setTarget(dynamics->comPosition());
  } else {
    pinocchio::Data data(dynamics->robot().model());  // scratch: nobody's state is touched
    setTarget(pinocchio::centerOfMass(dynamics->robot().model(), data, dynamics->robot().q0()));
  }
}

void ComAccelerationTask::setTarget(const Eigen::Vector3d& position,
                                    const Eigen::Vector3d& velocity,
                                    const Eigen::Vector3d& acceleration) {
  if (!position.allFinite() || !velocity.allFinite() || !acceleration.allFinite()) {
    throw InvalidInput("task '" + name() + "': target must be finite (got NaN or Inf)");
  }
  position_ = position;
  velocity_ = velocity;
  acceleration_ = acceleration;
}

void ComAccelerationTask::setGains(double kp, double kd) {
  if (!std::isfinite(kp) || !std::isfinite(kd) || kp < 0.0 || kd < 0.0) {
    throw InvalidInput("task '" + name() + "': kp and kd must be finite and >= 0");
  }
  kp_ = kp;
  kd_ = kd;
}

void ComAccelerationTask::computeRows(MatrixXd& J, VectorXd& ref) {
  InverseDynamics& d = mutableDynamics();
  Eigen::Vector3d drift;
  d.comJacobianAndDrift(jcom_, drift);
  const Eigen::Vector3d& c = d.comPosition();
  const Eigen::Vector3d& cdot = d.comVelocity();
  for (Index i = 0; i < rows_.size(); ++i) {
    const Index k = rows_[i];
    J.row(i).head(nv()) = jcom_.row(k);
    ref[i] =
        acceleration_[k] - kp_ * (c[k] - position_[k]) - kd_ * (cdot[k] - velocity_[k]) - drift[k];
  }
}

}  // namespace smoothstack
