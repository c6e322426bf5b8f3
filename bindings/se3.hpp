// Placements cross the bindings as 4 x 4 homogeneous matrices (world frame, m).
#pragma once

#include <Eigen/Core>
#include <pinocchio/spatial/se3.hpp>
#include <string>

#include "arguments.hpp"
#include "smoothstack/errors.hpp"
#include "smoothstack/tasks/frame_task.hpp"

/// The rigid transform of a homogeneous matrix; InvalidInput (naming `what`) unless finite,
/// last row [0 0 0 1] and a rotation in SO(3).
inline pinocchio::SE3 toSE3(const Eigen::Matrix4d& M, const std::string& what) {
  if (!M.allFinite()) throw smoothstack::InvalidInput(what + " must be finite (got NaN or Inf)");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw smoothstack::InvalidInput(what +
                                    ": the last row of a homogeneous matrix is [0, 0, 0, 1]");
  }
  pinocchio::SE3 T(Eigen::Matrix3d(M.topLeftCorner<3, 3>()),
                   Eigen::Vector3d(M.topRightCorner<3, 1>()));
  smoothstack::validatePlacement(T, what);
  return T;
}

inline Eigen::Matrix4d homogeneous(const pinocchio::SE3& T) { return T.toHomogeneousMatrix(); }

/// A placement argument: a pinocchio.SE3 (its homogeneous matrix) or a 4 x 4 array (world, m);
/// InvalidInput naming `what` otherwise.
inline pinocchio::SE3 placementArgument(nb::handle h, const std::string& what = "placement") {
  nb::object matrix = nb::borrow(h);
  if (nb::hasattr(h, "homogeneous")) matrix = h.attr("homogeneous");
  const Eigen::MatrixXd M = arg::matrix(matrix, what);
  if (M.rows() != 4 || M.cols() != 4) {
    throw smoothstack::InvalidInput(
        what + " must be a 4 x 4 homogeneous matrix or a pinocchio.SE3, " + "got shape (" +
        std::to_string(M.rows()) + ", " + std::to_string(M.cols()) + ")");
  }
  return toSE3(Eigen::Matrix4d(M), what);
}
