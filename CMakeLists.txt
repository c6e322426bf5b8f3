# Python extension smoothstack._core (built by scikit-build-core). The C++ core in cpp/ is
# a CMake project of its own, usable without Python.
cmake_minimum_required(VERSION 3.18)
project(smoothstack_python LANGUAGES CXX)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)

# Eigen comes from the cmeel-eigen wheel: `python -m cmeel cmake` prints its prefix.
execute_process(COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE CMEEL_RESULT ERROR_QUIET)
if(CMEEL_RESULT EQUAL 0 AND CMEEL_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
endif()

execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

# Found here so that its imported targets (and coal's) are visible to the extension too.
find_package(pinocchio 3.8 REQUIRED)

# The C++ libraries: compiled here from cpp/ (pip install, the wheel), or, when
# SMOOTHSTACK_CORE_PREFIX names an installed smoothstack CMake package built with the same
# compiler and build type, linked from it (make install does so with the C++ suite's
# Release build, so that `make test` compiles the core once for both).
set(SMOOTHSTACK_CORE_PREFIX "" CACHE PATH "An installed smoothstack C++ package to link")
if(SMOOTHSTACK_CORE_PREFIX)
  find_package(smoothstack CONFIG REQUIRED COMPONENTS robot
    PATHS "${SMOOTHSTACK_CORE_PREFIX}" NO_DEFAULT_PATH)
  message(STATUS "smoothstack: linking the C++ libraries of ${SMOOTHSTACK_CORE_PREFIX}")
else()
  set(SMOOTHSTACK_INSTALL OFF CACHE BOOL "" FORCE)  # the wheel ships the extension only
  add_subdirectory(cpp)
endif()

nanobind_add_module(_core NB_STATIC NOMINSIZE
  bindings/module.cpp
  bindings/arguments.cpp
  bindings/init_errors.cpp
  bindings/init_limits.cpp
  bindings/init_solver.cpp
  bindings/init_tasks.cpp
  bindings/init_stack.cpp
  bindings/init_robot.cpp
  bindings/init_robot_tasks.cpp
  bindings/init_dynamics.cpp
  bindings/init_collision.cpp bindings/init_inequality_tasks.cpp)
target_link_libraries(_core PRIVATE smoothstack::core smoothstack::robot)
# The bindings compile as two unity batches, like the libraries (cpp/CMakeLists.txt): a name
# local to one bindings/*.cpp must be unique among them.
option(SMOOTHSTACK_UNITY_BUILD "Compile the libraries' and the bindings' sources as batches" ON)
if(SMOOTHSTACK_UNITY_BUILD)
  set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
endif()
# Pinocchio's shared libraries come from the libpinocchio wheel, installed beside this package:
# site-packages/smoothstack/_core*.so -> site-packages/cmeel.prefix/lib. Nothing is vendored.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH OFF)
install(TARGETS _core LIBRARY DESTINATION smoothstack)
