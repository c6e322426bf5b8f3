# C++ micro-benchmarks of the core (std::chrono, no framework). Built when
# SMOOTHSTACK_BUILD_BENCHMARKS is ON; run by benchmarks/run.py.
add_executable(smoothstack_bench_core bench_core.cpp)
target_link_libraries(smoothstack_bench_core PRIVATE smoothstack::core)
target_compile_features(smoothstack_bench_core PRIVATE cxx_std_17)
# callgrind.h (valgrind's client requests) scopes the instruction counts to the measured
# loop; it is optional.
if(EXISTS /usr/include/valgrind/callgrind.h)
  target_compile_definitions(smoothstack_bench_core PRIVATE SMOOTHSTACK_HAVE_CALLGRIND=1)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(smoothstack_bench_core PRIVATE -Wall -Wextra)
endif()
