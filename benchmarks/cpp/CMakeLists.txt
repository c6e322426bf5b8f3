# C++ micro-benchmarks (std::chrono, no framework). Built when SMOOTHSTACK_BUILD_BENCHMARKS
# is ON; run by benchmarks/run.py.
set(SMOOTHSTACK_BENCHMARKS smoothstack_bench_core)
add_executable(smoothstack_bench_core bench_core.cpp)
target_link_libraries(smoothstack_bench_core PRIVATE smoothstack::core)
# The robot cycle on Pinocchio, when smoothstack::robot is built.
if(TARGET smoothstack::robot)
  add_executable(smoothstack_bench_robot bench_robot.cpp)
  target_link_libraries(smoothstack_bench_robot PRIVATE smoothstack::robot)
  list(APPEND SMOOTHSTACK_BENCHMARKS smoothstack_bench_robot)
  # The torque-level cycle (InverseDynamics + the strict solve) on TALOS.
  add_executable(smoothstack_bench_dynamics bench_dynamics.cpp)
  target_link_libraries(smoothstack_bench_dynamics PRIVATE smoothstack::robot)
  list(APPEND SMOOTHSTACK_BENCHMARKS smoothstack_bench_dynamics)
  # Collision distances and damper rows on TALOS's self-collision set.
  add_executable(smoothstack_bench_collision bench_collision.cpp)
  target_link_libraries(smoothstack_bench_collision PRIVATE smoothstack::robot)
  list(APPEND SMOOTHSTACK_BENCHMARKS smoothstack_bench_collision)
  # Per-step time by number of transitions under way, joint limits on and off (issue 21).
  add_executable(smoothstack_bench_transitions bench_transitions.cpp)
  target_link_libraries(smoothstack_bench_transitions PRIVATE smoothstack::robot)
  list(APPEND SMOOTHSTACK_BENCHMARKS smoothstack_bench_transitions)
endif()
foreach(target ${SMOOTHSTACK_BENCHMARKS})
  target_compile_features(${target} PRIVATE cxx_std_17)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra)
  endif()
endforeach()
# callgrind.h (valgrind's client requests) scopes the instruction counts to the measured
# loop; it is optional.
if(EXISTS /usr/include/valgrind/callgrind.h)
  foreach(target ${SMOOTHSTACK_BENCHMARKS})
    target_compile_definitions(${target} PRIVATE SMOOTHSTACK_HAVE_CALLGRIND=1)
  endforeach()
endif()
