# C++ users of smoothstack: find_package(smoothstack), then smoothstack::core (Eigen only) or
# smoothstack::robot (the robot and its tasks on Pinocchio).
cmake_minimum_required(VERSION 3.18)
project(smoothstack_cpp_example LANGUAGES CXX)
find_package(smoothstack 0.1 REQUIRED)
add_executable(swap_example swap_example.cpp)
target_link_libraries(swap_example PRIVATE smoothstack::core)
if(TARGET smoothstack::robot)
  add_executable(paper_schedule paper_schedule.cpp)
  target_link_libraries(paper_schedule PRIVATE smoothstack::robot)
endif()
