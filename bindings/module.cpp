#include "bindings.hpp"

NB_MODULE(_core, m) {
  m.doc() = "smoothstack C++ core: hierarchical solver and continuous task scheduling";
  init_errors(m);
  init_solver(m);
  init_tasks(m);
  init_stack(m);
}
