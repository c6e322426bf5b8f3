cmake_minimum_required(VERSION 3.18)
project(smoothstack VERSION 0.1.0 LANGUAGES CXX)

option(SMOOTHSTACK_BUILD_TESTS "Build the GoogleTest suites" OFF)
option(SMOOTHSTACK_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)
option(SMOOTHSTACK_INSTALL "Install the C++ library, headers and CMake package" ON)
set(SMOOTHSTACK_SANITIZE "" CACHE STRING "Sanitizers for the library and tests, e.g. address,undefined or thread")
# The no-allocation and regression tests replace malloc, as the sanitizers' runtimes do: by
# default they come with the suites in a build without sanitizers. make test builds them alone
# in the Release build, and the suites once, under ASan and UBSan.
if(SMOOTHSTACK_BUILD_TESTS AND NOT SMOOTHSTACK_SANITIZE)
  set(SMOOTHSTACK_MALLOC_TESTS_DEFAULT ON)
else()
  set(SMOOTHSTACK_MALLOC_TESTS_DEFAULT OFF)
endif()
option(SMOOTHSTACK_BUILD_MALLOC_TESTS
  "Build the tests that replace malloc: no-allocation, regressions (not with sanitizers)"
  ${SMOOTHSTACK_MALLOC_TESTS_DEFAULT})
if(SMOOTHSTACK_SANITIZE)
  # -g1: the line tables that the reports' stack traces need, without the rest of -g's debug
  # information (a tenth of the sanitized build's compile time).
  add_compile_options(-fsanitize=${SMOOTHSTACK_SANITIZE} -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${SMOOTHSTACK_SANITIZE})
  if(SMOOTHSTACK_SANITIZE MATCHES "address")
    # Under ASan, Eigen switches from malloc to its own aligned allocator, whose blocks the
    # uninstrumented Pinocchio libraries cannot free (and the reverse): keep Eigen's ABI.
    add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  if(SMOOTHSTACK_SANITIZE MATCHES "undefined")
    # The first UBSan report ends the program, as UBSAN_OPTIONS=halt_on_error=1 does at run
    # time (make test-sanitize sets both): every check stays, and without the code that lets a
    # program go on after a report the sanitized objects are half the size and compile about
    # a fifth to a third faster (cascade.cpp 49 -> 39 s, robot.cpp 68 -> 44 s).
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

# Unity build of the robot library and of the test programs: their sources compiled as
# batches, so that Pinocchio's, Eigen's and GoogleTest's headers are parsed and their
# templates instantiated once per batch instead of once per file (the test programs under
# ASan/UBSan: 392 -> 190 CPU-s). A name local to one of a target's source files (anonymous
# namespace, static, a using-declaration at file scope) must therefore be unique among them
# or mean the same thing in each. OFF: all file by file.
option(SMOOTHSTACK_UNITY_BUILD "Compile the libraries' and tests' sources as a few batches" ON)
function(smoothstack_unity target batch)
  if(SMOOTHSTACK_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${batch})
  endif()
endfunction()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

set(SMOOTHSTACK_CORE_SOURCES src/cascade.cpp src/cascade_multipliers.cpp src/bounded_level.cpp
  src/solver.cpp src/inequality_cascade.cpp src/compaction.cpp src/limits.cpp src/baselines.cpp src/profile.cpp src/task.cpp
  src/stack/stack.cpp src/stack/step.cpp src/stack/schedule.cpp src/stack/blend.cpp
  src/stack/evaluate.cpp src/stack/evaluate_bounded.cpp src/stack/evaluate_inequality.cpp
  src/stack/compatibility.cpp
  src/stack/names.cpp)
set(SMOOTHSTACK_ROBOT_SOURCES src/robot.cpp src/tasks/robot_task.cpp src/tasks/frame_task.cpp
  src/tasks/relative_frame_task.cpp src/tasks/joint_task.cpp src/tasks/posture_task.cpp
  src/tasks/com_task.cpp src/dynamics.cpp src/tasks/dynamics_task.cpp
  src/tasks/floating_base_task.cpp src/tasks/contact_task.cpp src/tasks/zero_force_task.cpp
  src/tasks/frame_acceleration_task.cpp src/tasks/relative_frame_acceleration_task.cpp
  src/tasks/com_acceleration_task.cpp
  src/tasks/posture_acceleration_task.cpp src/tasks/force_regularisation_task.cpp
  src/control_cycle.cpp src/collision.cpp src/tasks/collision_task.cpp
  src/tasks/frame_position_bound_task.cpp src/tasks/com_polygon_task.cpp)

function(smoothstack_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
endfunction()

# smoothstack::core -- the solver and the scheduler: Eigen only.
add_library(smoothstack_core ${SMOOTHSTACK_CORE_SOURCES})
add_library(smoothstack::core ALIAS smoothstack_core)
set_target_properties(smoothstack_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_EXTENSIONS OFF
  EXPORT_NAME core OUTPUT_NAME smoothstack_core)
target_compile_features(smoothstack_core PUBLIC cxx_std_17)
target_include_directories(smoothstack_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(smoothstack_core PUBLIC Eigen3::Eigen Threads::Threads)
smoothstack_warnings(smoothstack_core)
if(SMOOTHSTACK_SANITIZE MATCHES "address")
  # Eigen at -O0 under ASan runs two hundred times slower than optimised: the solver at -O1
  # halves the sanitized suites' run time (its compile time grows by less than that).
  target_compile_options(smoothstack_core PRIVATE -O1)
endif()
# The core (Eigen only, quick to compile) stays file by file: batched, the solver's cascade
# ran slower in the TALOS cycle (bench_robot, same run: solve 6.0 -> 6.6 us median).

# smoothstack::robot -- the robot and its tasks on Pinocchio's C++ library (from the
# libpinocchio wheel through cmeel, or any Pinocchio 3.8+ install).
option(SMOOTHSTACK_BUILD_ROBOT "Build smoothstack::robot (needs Pinocchio)" ON)
if(SMOOTHSTACK_BUILD_ROBOT)
  find_package(pinocchio 3.8 REQUIRED)
  add_library(smoothstack_robot ${SMOOTHSTACK_ROBOT_SOURCES})
  add_library(smoothstack::robot ALIAS smoothstack_robot)
  set_target_properties(smoothstack_robot PROPERTIES POSITION_INDEPENDENT_CODE ON
    CXX_EXTENSIONS OFF EXPORT_NAME robot OUTPUT_NAME smoothstack_robot)
  target_link_libraries(smoothstack_robot PUBLIC smoothstack_core pinocchio::pinocchio_default
    pinocchio::pinocchio_parsers pinocchio::pinocchio_collision)
  smoothstack_warnings(smoothstack_robot)
  smoothstack_unity(smoothstack_robot 9)
endif()

# --- install + CMake package: find_package(smoothstack) / smoothstack::smoothstack
if(SMOOTHSTACK_INSTALL)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(SMOOTHSTACK_INSTALLED_TARGETS smoothstack_core)
if(SMOOTHSTACK_BUILD_ROBOT)
  list(APPEND SMOOTHSTACK_INSTALLED_TARGETS smoothstack_robot)
endif()
install(TARGETS ${SMOOTHSTACK_INSTALLED_TARGETS} EXPORT smoothstackTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/smoothstack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT smoothstackTargets NAMESPACE smoothstack::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smoothstack)
configure_package_config_file(cmake/smoothstackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/smoothstackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smoothstack)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/smoothstackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/smoothstackConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/smoothstackConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smoothstack)
endif()

if(SMOOTHSTACK_BUILD_TESTS OR SMOOTHSTACK_BUILD_MALLOC_TESTS)
  enable_testing()
  set(SMOOTHSTACK_ROBOTS_DIR "" CACHE PATH
    "example-robot-data's robots/ folder, for the robot tests")
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

if(SMOOTHSTACK_BUILD_TESTS)
  # The robot tests first: Ninja starts the ready compilations in the order of definition,
  # so their large batches start early and the core tests' shorter ones fill the end (the
  # sanitized build ended with one core idle for 50 s when they came last).

  # The tests' independent references (reference.hpp), compiled once, optimised and never
  # instrumented: the enumeration of every bound assignment at -O0 under ASan was half of the
  # sanitized core suite's run time.
  add_library(smoothstack_test_support STATIC tests/reference.cpp)
  target_include_directories(smoothstack_test_support PUBLIC
    ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(smoothstack_test_support PUBLIC Eigen3::Eigen)
  target_compile_features(smoothstack_test_support PUBLIC cxx_std_17)
  target_compile_options(smoothstack_test_support PRIVATE -O1 -g0)
  if(SMOOTHSTACK_SANITIZE)
    target_compile_options(smoothstack_test_support PRIVATE -fno-sanitize=all)
  endif()
  if(SMOOTHSTACK_BUILD_ROBOT)
    # Pinocchio's algorithms as the robot tests' reference (tests/pinocchio_reference.hpp):
    # compiled once, optimised and never instrumented, so that no test file instantiates
    # Pinocchio's templates under the sanitizers (the ASan build of the robot tests took
    # 10 CPU-minutes, 7 of them in three files calling Pinocchio directly).
    add_library(smoothstack_test_reference STATIC tests/pinocchio_reference.cpp
      tests/pinocchio_reference_contact.cpp tests/pinocchio_reference_urdf.cpp)
    target_link_libraries(smoothstack_test_reference PUBLIC pinocchio::pinocchio_default
      pinocchio::pinocchio_parsers)
    target_compile_features(smoothstack_test_reference PUBLIC cxx_std_17)
    target_compile_options(smoothstack_test_reference PRIVATE -O1 -g0)
    if(SMOOTHSTACK_SANITIZE)
      target_compile_options(smoothstack_test_reference PRIVATE -fno-sanitize=all)
    endif()
    # The robot tests read example-robot-data's URDFs (TALOS, UR5, Solo-12).
    add_executable(smoothstack_robot_tests tests/test_robot.cpp tests/test_robot_tasks.cpp
      tests/test_robot_limits.cpp tests/test_dynamics.cpp tests/test_dynamics_tasks.cpp
      tests/test_dynamics_contact_change.cpp tests/test_dynamics_relative.cpp
      tests/test_robot_armature.cpp tests/test_collision.cpp)
    target_link_libraries(smoothstack_robot_tests PRIVATE smoothstack::robot
      smoothstack_test_reference smoothstack_test_support GTest::gtest GTest::gtest_main)
    smoothstack_unity(smoothstack_robot_tests 5)
    target_compile_definitions(smoothstack_robot_tests PRIVATE
      SMOOTHSTACK_ROBOTS_DIR="${SMOOTHSTACK_ROBOTS_DIR}")
    gtest_discover_tests(smoothstack_robot_tests)
  endif()
  add_executable(smoothstack_tests tests/test_solver.cpp tests/test_stack.cpp tests/test_limits.cpp
    tests/test_compaction.cpp
    tests/test_stack_limits.cpp tests/test_stack_replace.cpp tests/test_inequality.cpp
    tests/test_stack_inequality.cpp)
  target_link_libraries(smoothstack_tests PRIVATE smoothstack::core smoothstack_test_support
    GTest::gtest GTest::gtest_main)
  smoothstack_unity(smoothstack_tests 4)
  gtest_discover_tests(smoothstack_tests)
  # The thread test, a program of its own: make test-sanitize builds it (and the core) alone
  # under ThreadSanitizer.
  add_executable(smoothstack_thread_tests tests/test_threads.cpp)
  target_link_libraries(smoothstack_thread_tests PRIVATE smoothstack::core GTest::gtest
    GTest::gtest_main)
  gtest_discover_tests(smoothstack_thread_tests)
endif()

if(SMOOTHSTACK_BUILD_MALLOC_TESTS)
  if(SMOOTHSTACK_SANITIZE)
    message(FATAL_ERROR "SMOOTHSTACK_BUILD_MALLOC_TESTS replaces malloc: not with SMOOTHSTACK_SANITIZE")
  endif()
  # The allocation test: the libraries as they are built (the Release ones, which the Python
  # package links), a count of every malloc of the process around their calls.
  set(NOALLOC_SOURCES tests/test_no_alloc.cpp tests/no_alloc.cpp)
  set(NOALLOC_LIBRARIES smoothstack::core)
  if(SMOOTHSTACK_BUILD_ROBOT)
    list(APPEND NOALLOC_SOURCES tests/test_no_alloc_robot.cpp tests/test_no_alloc_dynamics.cpp
      tests/test_no_alloc_collision.cpp)
    set(NOALLOC_LIBRARIES smoothstack::robot)
  endif()
  add_executable(smoothstack_noalloc_tests ${NOALLOC_SOURCES})
  # The counting allocator stays a file of its own (it replaces malloc and operator new).
  set_source_files_properties(tests/no_alloc.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  smoothstack_unity(smoothstack_noalloc_tests 4)
  # -rdynamic: the failure message names the function that allocated (dladdr).
  set_target_properties(smoothstack_noalloc_tests PROPERTIES ENABLE_EXPORTS ON)
  target_link_libraries(smoothstack_noalloc_tests PRIVATE ${NOALLOC_LIBRARIES} ${CMAKE_DL_LIBS}
    GTest::gtest GTest::gtest_main)
  if(SMOOTHSTACK_BUILD_ROBOT)
    target_compile_definitions(smoothstack_noalloc_tests PRIVATE
      SMOOTHSTACK_ROBOTS_DIR="${SMOOTHSTACK_ROBOTS_DIR}")
  endif()
  gtest_discover_tests(smoothstack_noalloc_tests)
  # Regressions found in review (some count allocations with the same counter).
  add_executable(smoothstack_regression_tests tests/test_regressions.cpp tests/no_alloc.cpp)
  set_target_properties(smoothstack_regression_tests PROPERTIES ENABLE_EXPORTS ON)
  target_link_libraries(smoothstack_regression_tests PRIVATE smoothstack::core ${CMAKE_DL_LIBS}
    GTest::gtest GTest::gtest_main)
  gtest_discover_tests(smoothstack_regression_tests)
endif()

set(SMOOTHSTACK_BENCH_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../benchmarks/cpp)
if(SMOOTHSTACK_BUILD_BENCHMARKS AND EXISTS ${SMOOTHSTACK_BENCH_DIR}/CMakeLists.txt)
  add_subdirectory(${SMOOTHSTACK_BENCH_DIR} ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
endif()
