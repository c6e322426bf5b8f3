#include "arguments.hpp"
#include "bindings.hpp"

NB_MODULE(_core, m) {
  // Tasks created in Python and held by a C++ stack (or robots held by C++ tasks) may still be
  // alive when the interpreter tears the module down; that is not a leak of the bindings
  // (tests/python/test_robot_cycle.py checks that they are freed when released).
  nb::set_leak_warnings(false);
  m.doc() = "smoothstack C++ core: hierarchical solver and continuous task scheduling";
  init_errors(m);
  arg::bind(m);
  init_limits(m);
  init_solver(m);
  init_tasks(m);
  init_stack(m);
  init_robot(m);
  init_robot_tasks(m);
  init_dynamics(m);
  init_collision(m);
  init_inequality_tasks(m);
}
