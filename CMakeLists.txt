cmake_minimum_required(VERSION 3.22)
project(hjarl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# HJARL_NATIVE=ON tunes for the build machine (benchmarks); OFF gives a portable x86-64-v2 binary.
option(HJARL_NATIVE "Compile with -march=native" ON)
option(HJARL_BUILD_TESTS "Build the test suite" ON)
option(HJARL_BUILD_BENCHMARKS "Build the benchmarks" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_library(hjarl_options INTERFACE)
target_compile_options(hjarl_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter
  $<$<CONFIG:Release>:-O3> -fno-math-errno
  # The solver's Hamiltonian loop reads 2N derivative rows: for N = 5 GCC's default limit of 10 run-time
  # alias checks makes it give up vectorising that loop (1.3x on the quadrotor).
  $<$<CXX_COMPILER_ID:GNU>:--param=vect-max-version-for-alias-checks=64>)
if(HJARL_NATIVE)
  target_compile_options(hjarl_options INTERFACE -march=native)
endif()

find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenSSL REQUIRED)
# Debian's per-module OpenCV -dev packages ship no CMake config (only libopencv-dev, which pulls in all of
# OpenCV, does): find the three modules hjarl uses directly.
find_path(OpenCV_INCLUDE_DIRS opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs)
  find_library(OpenCV_${module}_LIBRARY opencv_${module} REQUIRED)
  list(APPEND OpenCV_LIBS ${OpenCV_${module}_LIBRARY})
endforeach()

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(solver_service)
add_subdirectory(rollout_workers)
add_subdirectory(learner)
add_subdirectory(robot_bridge)
add_subdirectory(deploy)

if(HJARL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HJARL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
