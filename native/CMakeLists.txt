cmake_minimum_required(VERSION 3.18...3.31)
project(rik_native LANGUAGES CXX)

# The native backend of rik_pin: the band solver, Newton and the Jacobian scores on
# Pinocchio's C++ API, as one nanobind module `_native`.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# Never -march=native: Pinocchio's wheel is built for baseline x86-64 (SSE2) and a module
# built with -march=native aborts ("free(): invalid pointer", Eigen alignment ABI); baseline
# flags also keep the floating-point results close to the Python bindings' (no FMA; the tests
# compare the two within rounding, not bit for bit).

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)

# nanobind and the cmeel prefix (pin, eigen, boost, urdfdom headers) of the running Python.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
  COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
# CMake < 3.30 knows Boost only up to its own release; cmeel ships Boost 1.90.
set(Boost_NO_WARN_NEW_VERSIONS ON)

find_package(nanobind CONFIG REQUIRED)
find_package(pinocchio 4.1.0 EXACT CONFIG REQUIRED)

# The core (no Python): one static library, linked by the module and by the C++ tests.
add_library(
  rik_core STATIC
  src/arm.cpp
  src/loop.cpp
  src/linalg.cpp
  src/newton.cpp
  src/band.cpp
  src/scores.cpp
  src/topp.cpp
  src/spline.cpp
  src/format.cpp)
target_include_directories(rik_core PUBLIC src)
target_link_libraries(rik_core PUBLIC pinocchio::pinocchio_default)
target_compile_options(rik_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
set_target_properties(rik_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
set_source_files_properties(src/spline.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The binding, one source per area.
nanobind_add_module(
  _native
  NOMINSIZE
  src/python/module.cpp
  src/python/arm.cpp
  src/python/band.cpp
  src/python/scores.cpp
  src/python/spline.cpp
  src/python/topp.cpp)
target_link_libraries(_native PRIVATE rik_core)
target_compile_options(_native PRIVATE -Wall -Wextra -Wno-unused-parameter)

# Find Pinocchio's libraries at run time: next to the module in the build tree, and in the
# wheel layout site-packages/<package>/_native*.so -> site-packages/cmeel.prefix/lib.
set_target_properties(
  _native
  PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib"
             INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
             BUILD_WITH_INSTALL_RPATH OFF)

if(DEFINED SKBUILD_PROJECT_NAME)
  install(TARGETS _native LIBRARY DESTINATION rik_pin)
endif()

# C++ unit tests of the core (native/tests, no framework): `cmake -DRIK_TESTS=ON`, then
# `ctest` (.ci/run does this); they need the same Pinocchio, from the pin wheel.
option(RIK_TESTS "Build the C++ unit tests of the core" OFF)
if(RIK_TESTS)
  enable_testing()
  add_executable(rik_tests tests/main.cpp tests/test_kinematics.cpp tests/test_band.cpp tests/test_topp.cpp
                           tests/test_spline.cpp tests/test_newton.cpp)
  target_link_libraries(rik_tests PRIVATE rik_core)
  set_target_properties(rik_tests PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib")
  add_test(NAME rik_core COMMAND rik_tests)
endif()
