cmake_minimum_required(VERSION 3.18)
project(smoothstack VERSION 0.1.0 LANGUAGES CXX)

option(SMOOTHSTACK_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(SMOOTHSTACK_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)
option(SMOOTHSTACK_INSTALL "Install the C++ library, headers and CMake package" ON)
set(SMOOTHSTACK_SANITIZE "" CACHE STRING "Sanitizers for the library and tests, e.g. address,undefined or thread")
if(SMOOTHSTACK_SANITIZE)
  add_compile_options(-fsanitize=${SMOOTHSTACK_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SMOOTHSTACK_SANITIZE})
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(smoothstack
  src/solver.cpp
  src/baselines.cpp
  src/profile.cpp
  src/task.cpp
  src/stack.cpp)
add_library(smoothstack::smoothstack ALIAS smoothstack)
target_compile_features(smoothstack PUBLIC cxx_std_17)
set_target_properties(smoothstack PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_EXTENSIONS OFF)
target_include_directories(smoothstack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(smoothstack PUBLIC Eigen3::Eigen)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(smoothstack PRIVATE -Wall -Wextra -Wpedantic)
endif()
find_package(Threads REQUIRED)
target_link_libraries(smoothstack PUBLIC Threads::Threads)

# --- install + CMake package: find_package(smoothstack) / smoothstack::smoothstack
if(SMOOTHSTACK_INSTALL)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS smoothstack EXPORT smoothstackTargets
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

if(SMOOTHSTACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(smoothstack_tests tests/test_solver.cpp tests/test_stack.cpp)
  target_link_libraries(smoothstack_tests PRIVATE smoothstack GTest::gtest GTest::gtest_main)
  gtest_discover_tests(smoothstack_tests)
  # The allocation test compiles the core again with Eigen's runtime malloc guard on, and
  # also counts every operator new of the process.
  add_executable(smoothstack_noalloc_tests tests/test_no_alloc.cpp
    src/solver.cpp src/baselines.cpp src/profile.cpp src/task.cpp src/stack.cpp)
  target_include_directories(smoothstack_noalloc_tests PRIVATE include)
  target_compile_definitions(smoothstack_noalloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(smoothstack_noalloc_tests PRIVATE -UNDEBUG)  # keep eigen_assert live
  target_compile_features(smoothstack_noalloc_tests PRIVATE cxx_std_17)
  target_link_libraries(smoothstack_noalloc_tests PRIVATE Eigen3::Eigen Threads::Threads
    GTest::gtest GTest::gtest_main)
  gtest_discover_tests(smoothstack_noalloc_tests)
  add_executable(smoothstack_regression_tests tests/test_regressions.cpp)
  target_link_libraries(smoothstack_regression_tests PRIVATE smoothstack GTest::gtest
    GTest::gtest_main)
  gtest_discover_tests(smoothstack_regression_tests)
endif()

set(SMOOTHSTACK_BENCH_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../benchmarks/cpp)
if(SMOOTHSTACK_BUILD_BENCHMARKS AND EXISTS ${SMOOTHSTACK_BENCH_DIR}/CMakeLists.txt)
  add_subdirectory(${SMOOTHSTACK_BENCH_DIR} ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
endif()
