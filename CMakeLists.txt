# gjmctl's one compiled module, gjmctl._native (the held-torque plant's RK4 loop
# and the per-period dynamics), built by scikit-build-core (pyproject.toml). It
# is optional: without it gjmctl runs the same computations in Python.
cmake_minimum_required(VERSION 3.18)
project(gjmctl_native LANGUAGES CXX)

find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)

# The pin wheel of the build environment ships Pinocchio's CMake package, and
# those of Eigen, Boost and coal it depends on, in its cmeel prefix
# (<site-packages>/cmeel.prefix); cmeel names that prefix.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX_PATH OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET COMMAND_ERROR_IS_FATAL ANY)
string(REPLACE ":" ";" CMEEL_PREFIX_PATH "${CMEEL_PREFIX_PATH}")
list(APPEND CMAKE_PREFIX_PATH ${CMEEL_PREFIX_PATH})
find_package(pinocchio REQUIRED CONFIG)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import pybind11; print(pybind11.get_cmake_dir())"
  OUTPUT_VARIABLE pybind11_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(pybind11 REQUIRED CONFIG)

# Two translation units, one a core (CMake's unity build merges the files of
# each group into one): every file that includes Pinocchio's headers in one,
# and the rest (Eigen only: the bindings, which see no Pinocchio header, see
# native/model_arrays.hpp, the laws and periods, the decompositions) in the
# other. Most of a unit's compile is Pinocchio's and Eigen's templates, which a
# unit instantiates once for all its files; native/decompositions.cpp moves the
# SVD and eigen solver to the second unit so that the two take about as long.
# No link-time optimization and -O2: the arithmetic that matters is in
# libpinocchio, and both would only lengthen the build.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
set(PINOCCHIO_SOURCES native/model.cpp native/plant_rk4.cpp native/period_dynamics.cpp
                      native/servo_period.cpp native/coop.cpp)
set(EIGEN_SOURCES native/decompositions.cpp native/task_law.cpp native/control_period.cpp
                  native/coop_period.cpp native/module.cpp native/servo_period_bindings.cpp
                  native/coop_bindings.cpp)
pybind11_add_module(_native ${PINOCCHIO_SOURCES} ${EIGEN_SOURCES})
set_target_properties(_native PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(${PINOCCHIO_SOURCES} PROPERTIES UNITY_GROUP pinocchio)
set_source_files_properties(${EIGEN_SOURCES} PROPERTIES UNITY_GROUP eigen)
target_compile_features(_native PRIVATE cxx_std_17)
# libpinocchio_default holds the aba/integrate instantiations the module calls
# (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION comes with the target), so the
# module instantiates none of Pinocchio's algorithms itself.
target_link_libraries(_native PRIVATE pinocchio::pinocchio_default)
# The deprecation warnings come from inside Pinocchio's headers.
target_compile_options(_native PRIVATE -O2 -Wno-deprecated-declarations)
# Installed, the module sits in <site-packages>/gjmctl, the pin wheel's
# libraries in <site-packages>/cmeel.prefix/lib (`import pinocchio`, done by
# gjmctl.plant first, has loaded them already).
if(APPLE)
  set_target_properties(_native PROPERTIES INSTALL_RPATH "@loader_path/../cmeel.prefix/lib")
else()
  set_target_properties(_native PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
endif()

install(TARGETS _native LIBRARY DESTINATION gjmctl)
