// The swap of Section III from C++: q̇ goes from [1 1 2] to [2 1 2] without a jump.
#include <smoothstack/stack.hpp>

#include <cmath>
#include <iostream>
#include <memory>

int main() {
  using namespace smoothstack;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd J1(2, 3), J2(2, 3);
  J1 << I.row(0), I.row(1);  // e1: x = 1, y = 1
  J2 << I.row(0), I.row(2);  // e2: x = 2, z = 2
  auto e1 = std::make_shared<LinearTask>("e1", J1, Eigen::Vector2d(1, 1));
  auto e2 = std::make_shared<LinearTask>("e2", J2, Eigen::Vector2d(2, 2));

  StackOptions options;
  options.duration = 0.3;  // [s]
  Stack stack(3, options);
  stack.push(e1);
  stack.push(e2);
  const double dt = 0.002;
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(3);
  double largest_change = 0.0;
  for (int k = 0; k < 600; ++k) {
    if (k == 300) stack.swap("e1", "e2");  // could come from another thread
    const Eigen::VectorXd& qdot = stack.step(dt);
    largest_change = std::max(largest_change, (qdot - previous).lpNorm<Eigen::Infinity>());
    previous = qdot;
  }
  std::cout << "final qdot: " << previous.transpose() << "\n"
            << "largest per-step change: " << largest_change << "\n";
  for (const Event& e : stack.events()) {
    std::cout << e.time << " s  " << toString(e.kind) << " " << e.task << " " << e.other << "\n";
  }
  const bool ok = (previous - Eigen::Vector3d(2, 1, 2)).norm() < 1e-9 &&
                  largest_change <= 0.02 + 1e-12;  // 2 * max alpha' * dt / T
  return ok ? 0 : 1;
}
