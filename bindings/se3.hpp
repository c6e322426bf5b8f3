// Placements cross the bindings as 4 x 4 homogeneous matrices (world frame, m).
#pragma once

#include <Eigen/Core>
#include <pinocchio/spatial/se3.hpp>
#include <string>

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
