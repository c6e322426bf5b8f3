#include "smoothstack/compaction.hpp"

namespace smoothstack {

using Eigen::Index;

void ColumnMap::resize(Index nv) {
  cols_.resize(nv);
  pos_.setConstant(nv, -1);
  n_ = 0;
  identity_ = true;
}

void ColumnMap::clear() {
  for (Index i = 0; i < n_; ++i) pos_(cols_(i)) = -1;
  n_ = 0;
  identity_ = true;
}

void ColumnMap::setAll() {
  const Index nv = this->nv();
  for (Index c = 0; c < nv; ++c) {
    cols_(c) = static_cast<int>(c);
    pos_(c) = static_cast<int>(c);
  }
  n_ = nv;
  identity_ = true;
}

Index ColumnMap::extend(const Eigen::Ref<const Eigen::MatrixXd>& J) {
  const Index nv = this->nv();
  if (n_ == nv) return 0;
  const Index n0 = n_;
  for (Index c = 0; c < nv; ++c) {
    if (pos_(c) >= 0) continue;
    // Exact zeros only: a column with any nonzero entry is the level's, however small.
    bool touched = false;
    for (Index i = 0; i < J.rows() && !touched; ++i) touched = J(i, c) != 0.0;
    if (touched) {
      if (c != n_) identity_ = false;
      cols_(n_) = static_cast<int>(c);
      pos_(c) = static_cast<int>(n_);
      ++n_;
    }
  }
  return n_ - n0;
}

void ColumnMap::gather(const Eigen::Ref<const Eigen::MatrixXd>& J,
                       Eigen::Ref<Eigen::MatrixXd> out) const {
  for (Index i = 0; i < n_; ++i) out.col(i) = J.col(cols_(i));
}

void ColumnMap::scatterAdd(const Eigen::Ref<const Eigen::VectorXd>& v, double w,
                           Eigen::Ref<Eigen::VectorXd> x) const {
  if (identity_) {
    x.head(n_).noalias() += w * v.head(n_);
    return;
  }
  for (Index i = 0; i < n_; ++i) x(cols_(i)) += w * v(i);
}

void ColumnMap::scatterAddRows(const Eigen::Ref<const Eigen::MatrixXd>& V, double w,
                               Eigen::Ref<Eigen::MatrixXd> X) const {
  if (identity_) {
    X.topRows(n_).noalias() += w * V.topRows(n_);
    return;
  }
  for (Index i = 0; i < n_; ++i) X.row(cols_(i)).noalias() += w * V.row(i);
}

void ColumnMap::copyFrom(const ColumnMap& other) {
  clear();
  n_ = other.n_;
  identity_ = other.identity_;
  for (Index i = 0; i < n_; ++i) {
    cols_(i) = other.cols_(i);
    pos_(cols_(i)) = static_cast<int>(i);
  }
}

}  // namespace smoothstack
