// Columns no level touches (docs/architecture.md, "Columns no level touches"). On a humanoid a
// frame task's Jacobian is zero outside the frame's supporting chain: in the paper's TALOS stack
// the legs' columns are zero in every level. Such a variable appears in no level's objective, so
// the hierarchy leaves it free down to the minimum-norm level, which sets it to 0 (the norm is
// separable); damping charges it nothing either, and a bound on it is met by the active set fixing
// it (a fixed variable is a level that touches its column). Its direction e_c is in every null
// space and orthogonal to every level's row space.
//
// So the cascade works in the coordinates of the columns touched so far, in the order the
// levels first touch them. A level touching a new column c adds e_c to the null space left
// by the levels above (one more coordinate, on which the kept Householder reflectors act as
// the identity), which is exact at any point of a pass: nothing needs to be known in
// advance, and the pattern may change from one pass to the next. The Jacobians are gathered
// into these coordinates, every contribution is scattered back to qdot (kept in full
// coordinates, so callers read and blend it as before).
#pragma once

#include <Eigen/Core>

namespace smoothstack {

/// The columns touched so far by the levels of one pass, and their compact coordinates.
class ColumnMap {
 public:
  /// Sizes the map for nv variables (allocates) and empties it.
  void resize(Eigen::Index nv);
  /// No column touched (the start of a pass).
  void clear();
  /// Every column, in order: for a metric W, which couples the columns.
  void setAll();
  /// Number of columns mapped (the compact dimension).
  Eigen::Index size() const { return n_; }
  Eigen::Index nv() const { return static_cast<Eigen::Index>(pos_.size()); }
  /// True while compact coordinate i is column i for every i < size().
  bool identity() const { return identity_; }
  /// Full index of compact coordinate i.
  int column(Eigen::Index i) const { return cols_(i); }

  /// Maps the columns of J (nv columns) with a nonzero entry that are not mapped yet,
  /// appended in increasing order; returns how many were added. Does not allocate.
  Eigen::Index extend(const Eigen::Ref<const Eigen::MatrixXd>& J);
  /// out.leftCols(size()) = the mapped columns of J, in compact order.
  void gather(const Eigen::Ref<const Eigen::MatrixXd>& J, Eigen::Ref<Eigen::MatrixXd> out) const;
  /// x(column(i)) += w v(i) for i < size().
  void scatterAdd(const Eigen::Ref<const Eigen::VectorXd>& v, double w,
                  Eigen::Ref<Eigen::VectorXd> x) const;
  /// X.row(column(i)) += w V.row(i) for i < size().
  void scatterAddRows(const Eigen::Ref<const Eigen::MatrixXd>& V, double w,
                      Eigen::Ref<Eigen::MatrixXd> X) const;
  /// Copies another map of the same nv (no allocation).
  void copyFrom(const ColumnMap& other);

 private:
  Eigen::Index n_ = 0;
  bool identity_ = true;
  Eigen::VectorXi cols_;  // compact coordinate -> column
  Eigen::VectorXi pos_;   // column -> compact coordinate, -1 if not mapped
};

}  // namespace smoothstack
