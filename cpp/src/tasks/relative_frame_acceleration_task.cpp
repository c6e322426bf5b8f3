#include "smoothstack/tasks/relative_frame_acceleration_task.hpp"

#include <pinocchio/spatial/explog.hpp>
#include <pinocchio/spatial/motion.hpp>

#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {
pinocchio::FrameIndex distinctFrame(const InverseDynamics& d, const std::string& a,
                                    const std::string& b) {
  const pinocchio::FrameIndex ia = d.robot().frameId(a);
  if (ia == d.robot().frameId(b)) {
    throw InvalidInput("a RelativeFrameAccelerationTask needs two different frames");
  }
  return ia;
}
}  // namespace

RelativeFrameAccelerationTask::RelativeFrameAccelerationTask(
    std::string name, std::shared_ptr<InverseDynamics> dynamics, const std::string& frame,
    const std::string& reference_frame, const FrameAccelerationTarget& target, const AxisMask& mask)
    : DynamicsTask(std::move(name), dynamics, maskRows(mask, 6).size()),
      frame_(distinctFrame(*dynamics, frame, reference_frame)),
      reference_(dynamics->robot().frameId(reference_frame)),
      mask_(mask),
      rows_(maskRows(mask, 6)),
      ja_(MatrixXd::Zero(6, dynamics->nv())),
      jb_(MatrixXd::Zero(6, dynamics->nv())),
      jrel_(MatrixXd::Zero(6, dynamics->nv())) {
  setTarget(target);
}

void RelativeFrameAccelerationTask::setTarget(const FrameAccelerationTarget& target) {
  validateFrameAccelerationTarget(target);
  target_ = target;
}

void RelativeFrameAccelerationTask::computeRows(MatrixXd& J, VectorXd& ref) {
  InverseDynamics& d = mutableDynamics();
  d.frameJacobianAndDrift(frame_, ja_, da_);
  d.frameJacobianAndDrift(reference_, jb_, db_);
  const pinocchio::SE3 rel = d.framePlacement(reference_).actInv(d.framePlacement(frame_));
  const Eigen::Matrix<double, 6, 6> ad = rel.inverse().toActionMatrix();  // Ad(T_AB)
  jrel_ = ja_;
  jrel_.noalias() -= ad * jb_;
  // Into fixed-size members (noalias): a product of dynamic matrices would allocate.
  nu_a_.noalias() = ja_ * d.v();
  nu_b_.noalias() = jb_ * d.v();
  const pinocchio::Motion nu_a(nu_a_);
  const pinocchio::Motion nu_b_in_a(Eigen::Matrix<double, 6, 1>(ad * nu_b_));
  const Eigen::Matrix<double, 6, 1> nu_rel = nu_a.toVector() - nu_b_in_a.toVector();
  const Eigen::Matrix<double, 6, 1> drift = da_ - ad * db_ + nu_a.cross(nu_b_in_a).toVector();
  const Eigen::Matrix<double, 6, 1> e = pinocchio::log6(target_.placement.actInv(rel)).toVector();
  const Eigen::Matrix<double, 6, 1> b6 =
      target_.acceleration - target_.kp * e - target_.kd * (nu_rel - target_.velocity) - drift;
  const Index nv = d.nv();
  for (Index i = 0; i < rows_.size(); ++i) {
    J.row(i).head(nv) = jrel_.row(rows_[i]);
    J.row(i).tail(J.cols() - nv).setZero();
    ref[i] = b6[rows_[i]];
  }
}

}  // namespace smoothstack
