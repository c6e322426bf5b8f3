// Shared declarations of the nanobind module smoothstack._core (one init_<area> per file).
#pragma once

#include <nanobind/nanobind.h>

namespace nb = nanobind;

void init_errors(nb::module_& m);
void init_solver(nb::module_& m);
void init_tasks(nb::module_& m);
void init_stack(nb::module_& m);
void init_robot(nb::module_& m);
void init_robot_tasks(nb::module_& m);
