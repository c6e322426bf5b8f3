// The references of reference.hpp (compiled in smoothstack_test_support: -O1, no sanitizers).
#include "reference.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace smoothstack::tests {

MatrixXd gaussian(std::mt19937& gen, Index rows, Index cols) {
  std::normal_distribution<double> n;
  return MatrixXd::NullaryExpr(rows, cols, [&] { return n(gen); });
}

VectorXd reference(const Problem& p, Index nv, double damping, double fade) {
  VectorXd q = VectorXd::Zero(nv);
  MatrixXd Z = MatrixXd::Identity(nv, nv);
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    // An empty level asks nothing (Eigen's SVD needs rows); an empty basis leaves nothing.
    if (p.J[i].rows() == 0 || Z.cols() == 0) continue;
    const MatrixXd A = p.J[i] * Z;
    Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double tol = 1e-10 * p.J[i].norm();
    const VectorXd& s = svd.singularValues();
    Index k = 0;
    while (k < s.size() && s(k) > tol) ++k;
    const VectorXd b = p.ref[i] - p.J[i] * q;
    for (Index j = 0; j < k; ++j) {
      q +=
          Z * svd.matrixV().col(j) * (s(j) / (s(j) * s(j) + damping) * svd.matrixU().col(j).dot(b));
    }
    MatrixXd next(nv, Z.cols());
    Index c = 0;
    for (Index j = 0; j < Z.cols(); ++j) {
      double w = 1.0;
      if (j < k) {
        const double f = damping > 0.0 && fade > 0.0 ? 1.0 - s(j) * s(j) / (fade * damping) : 0.0;
        w = f > 0.0 ? f * f : 0.0;
      }
      if (w > 0.0) next.col(c++) = w * (Z * svd.matrixV().col(j));
    }
    Z = next.leftCols(c);
  }
  if (fade > 0.0 && Z.cols() > 0) q -= Z * (Z.transpose() * q);
  return q;
}

namespace {

// The enumeration solves thousands of tiny hierarchies per problem: on matrices of a fixed
// capacity (no heap) when the problem fits, since every allocation goes through the
// sanitizers' allocator in the suites that link this file.
template <class Mat>
Mat pinv(const Mat& A, double tol) {
  Eigen::JacobiSVD<Mat> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  auto s = svd.singularValues().eval();
  for (Index i = 0; i < s.size(); ++i) s(i) = s(i) > tol ? 1.0 / s(i) : 0.0;
  return svd.matrixV() * s.asDiagonal() * svd.matrixU().transpose();
}

template <class Mat, class Vec>
struct Levels {
  std::vector<Mat> J;
  std::vector<Vec> ref;
  Vec lower, upper;
};

// The equality hierarchy with x[fixed] = values, minimum norm over the free variables.
template <class Mat, class Vec>
Vec fixedHierarchy(const Levels<Mat, Vec>& p, const std::vector<int>& state) {
  const Index n = p.lower.size();
  Vec x = Vec::Zero(n);
  Mat P = Mat::Identity(n, n);
  for (Index j = 0; j < n; ++j) {
    if (state[j] == 0) continue;
    x(j) = state[j] == 1 ? p.lower(j) : p.upper(j);
    P(j, j) = 0.0;
  }
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    const Mat A = p.J[i] * P;
    const Mat Ap = pinv<Mat>(A, 1e-10 * p.J[i].norm());
    x += Ap * (p.ref[i] - p.J[i] * x);
    P -= Ap * A;
  }
  return x;
}

// Lexicographic order of (level residuals..., ||x||), with a relative tolerance.
template <class Mat, class Vec>
bool better(const Levels<Mat, Vec>& p, const Vec& a, const Vec& b) {
  for (std::size_t i = 0; i < p.J.size(); ++i) {
    const double ra = (p.J[i] * a - p.ref[i]).norm();
    const double rb = (p.J[i] * b - p.ref[i]).norm();
    // Tight: a nearly flat level must still rank its candidates (round-off is ~1e-15).
    const double tol = 1e-11 * (1.0 + p.ref[i].norm() + p.J[i].norm() * (a.norm() + b.norm()));
    if (ra < rb - tol) return true;
    if (ra > rb + tol) return false;
  }
  return a.norm() < b.norm() - 1e-8 * (1.0 + a.norm());
}

template <class Mat, class Vec>
VectorXd enumerate(const BoxProblem& problem) {
  Levels<Mat, Vec> p;
  for (std::size_t i = 0; i < problem.J.size(); ++i) {
    p.J.push_back(problem.J[i]);
    p.ref.push_back(problem.ref[i]);
  }
  p.lower = problem.lower;
  p.upper = problem.upper;
  const Index n = p.lower.size();
  std::vector<int> state(n, 0);
  Vec best;
  bool found = false;
  for (;;) {
    bool valid = true;
    for (Index j = 0; j < n; ++j) {
      if ((state[j] == 1 && !std::isfinite(p.lower(j))) ||
          (state[j] == 2 && !std::isfinite(p.upper(j))))
        valid = false;
    }
    if (valid) {
      const Vec x = fixedHierarchy(p, state);
      bool feasible = true;
      for (Index j = 0; j < n; ++j) {
        const double tol = 1e-9 * (1.0 + std::abs(x(j)));
        if (x(j) < p.lower(j) - tol || x(j) > p.upper(j) + tol) feasible = false;
      }
      if (feasible && (!found || better(p, x, best))) {
        best = x;
        found = true;
      }
    }
    Index j = 0;
    while (j < n && state[j] == 2) state[j++] = 0;
    if (j == n) break;
    ++state[j];
  }
  return found ? VectorXd(best) : VectorXd();
}

}  // namespace

VectorXd enumerationReference(const BoxProblem& p) {
  constexpr int kCap = 8;
  bool small = p.lower.size() <= kCap;
  for (const MatrixXd& J : p.J) small = small && J.rows() <= kCap;
  if (small) {
    using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kCap, kCap>;
    using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kCap, 1>;
    return enumerate<Mat, Vec>(p);
  }
  return enumerate<MatrixXd, VectorXd>(p);
}

}  // namespace smoothstack::tests
