# A C++ user of smoothstack: find_package(smoothstack) and link smoothstack::smoothstack.
cmake_minimum_required(VERSION 3.18)
project(smoothstack_cpp_example LANGUAGES CXX)
find_package(smoothstack 0.1 REQUIRED)
add_executable(swap_example swap_example.cpp)
target_link_libraries(swap_example PRIVATE smoothstack::smoothstack)
