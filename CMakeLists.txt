cmake_minimum_required(VERSION 3.18)
# The version has one source, pyproject.toml's (clutchctl --version): clutchd --version,
# clutch-plant --version, the C API's SOVERSION and the installed CMake package take it from here.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _clutchctl_version REGEX "^version = \"[0-9.]+\"$")
string(REGEX REPLACE "^version = \"([0-9.]+)\"$" "\\1" _clutchctl_version "${_clutchctl_version}")
if(NOT _clutchctl_version MATCHES "^[0-9]+(\\.[0-9]+)*$")
  message(FATAL_ERROR "no 'version = \"X.Y.Z\"' line in pyproject.toml (found '${_clutchctl_version}')")
endif()
project(clutchctl VERSION ${_clutchctl_version} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Eigen: the cmeel-eigen wheel of the current Python (a build requirement of the wheel and an
# install of `make`), else a system Eigen (Debian's libeigen3-dev).
find_package(Python COMPONENTS Interpreter QUIET)
if(Python_EXECUTABLE)
  # sys.path, not purelib: pip's isolated build environment is on the path, not in the venv.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import os, sys; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
    OUTPUT_VARIABLE _cmeel OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  list(APPEND CMAKE_PREFIX_PATH ${_cmeel})
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# toml++, CLI11, nlohmann-json (found, or toml++ from third_party/).
include(cmake/ThirdParty.cmake)

# Strict warnings on our own code.
set(CLUTCHCTL_WARNINGS -Wall -Wextra -Wconversion -Wshadow -Wno-sign-conversion)

# One ctest program from tests/cpp/<dir>/<name>.cpp, linked to the given libraries; tests/cpp
# is on its include path (check.hpp, node_helpers.hpp) and CLUTCHCTL_SOURCE_DIR names the tree.
# With CLUTCHCTL_TEST_SHARDS_<name> set to N, the program is N ctest tests, <name>.1 .. <name>.N
# (`<name> --shard K/N`, check.hpp: each case in exactly one), so that `ctest -j` runs its cases
# side by side; CLUTCHCTL_TEST_COST_<name> (a list, one per shard) orders them first.
function(clutchctl_cpp_tests dir libs)
  foreach(t ${ARGN})
    add_executable(${t} ${PROJECT_SOURCE_DIR}/tests/cpp/${dir}/${t}.cpp)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
    target_link_libraries(${t} PRIVATE ${libs})
    target_compile_definitions(${t} PRIVATE CLUTCHCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(${t} PRIVATE ${CLUTCHCTL_WARNINGS})
    if(CLUTCHCTL_TEST_SHARDS_${t})
      set(_n ${CLUTCHCTL_TEST_SHARDS_${t}})
      foreach(k RANGE 1 ${_n})
        add_test(NAME ${t}.${k} COMMAND ${t} --shard ${k}/${_n})
        if(CLUTCHCTL_TEST_COST_${t})
          math(EXPR _i "${k} - 1")
          list(GET CLUTCHCTL_TEST_COST_${t} ${_i} _cost)
          set_tests_properties(${t}.${k} PROPERTIES COST ${_cost})
        endif()
      endforeach()
    else()
      add_test(NAME ${t} COMMAND ${t})
    endif()
  endforeach()
endfunction()

add_library(clutchctl_core STATIC
  cpp/controller/controller.cpp
  cpp/controller/robust.cpp
  cpp/controller/robust/params.cpp
  cpp/controller/robust/valve_air.cpp
  cpp/controller/robust/load_estimator.cpp
  cpp/controller/baselines.cpp
  cpp/plant/plant.cpp
  cpp/plant/truck.cpp
  cpp/sim/closed_loop.cpp
  cpp/sim/open_loop.cpp
  cpp/sim/table_metrics.cpp)
# Installed as clutchctl::core (cmake/ClutchctlInstall.cmake), its headers under include/clutchctl.
add_library(clutchctl::core ALIAS clutchctl_core)
set_target_properties(clutchctl_core PROPERTIES EXPORT_NAME core)
target_include_directories(clutchctl_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp>
                                                 $<INSTALL_INTERFACE:include/clutchctl>)
target_compile_features(clutchctl_core PUBLIC cxx_std_17)
target_link_libraries(clutchctl_core PUBLIC Eigen3::Eigen)
target_compile_options(clutchctl_core PRIVATE ${CLUTCHCTL_WARNINGS})

if(SKBUILD)
  # The wheel: only the extension module.
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(cpp/can)
  add_subdirectory(cpp/node)
  pybind11_add_module(_core MODULE cpp/bindings/module.cpp cpp/bindings/laws.cpp cpp/bindings/can.cpp
                      cpp/bindings/nodes.cpp cpp/bindings/plant_options.cpp cpp/bindings/xcp.cpp)
  target_link_libraries(_core PRIVATE clutchctl_core clutchctl_can clutchctl_nodes)
  install(TARGETS _core DESTINATION clutchctl)
  # The DBC ships in the package from its one source (clutchctl.dbc_path() finds it).
  install(FILES can/clutchctl.dbc DESTINATION clutchctl)

  # The FMU library (`clutchctl fmu export`, docs/FMU.md), installed beside the extension so
  # that exporting an FMU needs no compiler.
  add_subdirectory(cpp/fmu)
  install(TARGETS clutchctl_fmu LIBRARY DESTINATION clutchctl)
else()
  # Install rules without a component of their own (the daemons) belong to the runtime.
  set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)
  include(GNUInstallDirs)
  include(CTest)
  if(BUILD_TESTING)
    add_subdirectory(tests/cpp)
  endif()
  # Parts that join the tree as they land: CAN codec, node logic, deploy runtime, benchmarks.
  # The benchmarks are measured by hand on the host (docs/PERFORMANCE.md) and run under the
  # sanitizers (make sanitize); the ECU build leaves them out (make ecu: nothing runs them there).
  option(CLUTCHCTL_BENCHMARKS "Build the programs of benchmarks/" ON)
  foreach(part cpp/can cpp/node cpp/runtime benchmarks)
    if(part STREQUAL "benchmarks" AND NOT CLUTCHCTL_BENCHMARKS)
      continue()
    endif()
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
      add_subdirectory(${part})
    endif()
  endforeach()
  # The C API of the controller tick, and `cmake --install` with the exported CMake package
  # (clutchctl::core, clutchctl::capi; `make consumer-check` builds a project against it).
  add_subdirectory(cpp/capi)
  include(cmake/ClutchctlInstall.cmake)
  # The FMU library in the plain tree too (build/cpp/cpp/fmu/clutchctl_fmu.so) with its C test;
  # the fuzz tree leaves it out.
  option(CLUTCHCTL_FMU "Build the FMI 2.0 library of cpp/fmu" ON)
  if(CLUTCHCTL_FMU AND NOT CLUTCHCTL_FUZZ)
    add_subdirectory(cpp/fmu)
  endif()
  # libFuzzer targets (clang; `make fuzz`, `make fuzz-smoke` set it in build/fuzz).
  option(CLUTCHCTL_FUZZ "Build the libFuzzer targets of fuzz/" OFF)
  if(CLUTCHCTL_FUZZ)
    add_subdirectory(fuzz)
  endif()
endif()
