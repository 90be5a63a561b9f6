cmake_minimum_required(VERSION 3.18)
project(antplan_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_native NB_STATIC binding.cpp planner.cpp oracle.cpp)
# -ffp-contract=off: V_AP sums must round as numpy's elementwise products and additions do
target_compile_options(_native PRIVATE -O3 -ffp-contract=off)
install(TARGETS _native LIBRARY DESTINATION antplan)

nanobind_add_module(_restaurant NB_STATIC restaurant_binding.cpp restaurant.cpp)
target_compile_options(_restaurant PRIVATE -O3)
install(TARGETS _restaurant LIBRARY DESTINATION antplan)

# The SAGE estimator's inference kernel: fixed summation order, no fused multiply-add, so its
# outputs have the same bits on any x86-64 (native/sage_infer.cpp).
nanobind_add_module(_gnn NB_STATIC sage_infer.cpp)
target_compile_options(_gnn PRIVATE -O3 -ffp-contract=off -fno-fast-math)
install(TARGETS _gnn LIBRARY DESTINATION antplan)

# The SAGE training engine: no FMA contraction and no fast-math, so that every x86-64 machine
# computes the same bits (sage.hpp); -fno-math-errno only lets sqrt vectorise (same values).
nanobind_add_module(_sage NB_STATIC sage_binding.cpp sage.cpp)
target_compile_options(_sage PRIVATE -O3 -ffp-contract=off -fno-fast-math -fno-math-errno -Wno-psabi)
install(TARGETS _sage LIBRARY DESTINATION antplan)
