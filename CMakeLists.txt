cmake_minimum_required(VERSION 3.25)
project(itasc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Constraint-based robot task specification with estimation of geometric uncertainty")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ITASC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ITASC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ITASC_BUILD_EXAMPLES "Register the example task files as tests" ON)
option(ITASC_WERROR "Treat warnings as errors" OFF)
option(ITASC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ITASC_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(ITASC_EIGEN_NO_MALLOC "Compile with EIGEN_RUNTIME_NO_MALLOC so tests can forbid Eigen allocation" ON)

# The Python module `itasc` (python/, pybind11): on when pybind11 is found, off in the sanitizer
# and fuzzing builds (an instrumented extension cannot load into a plain python3). The
# interpreter is Debian's /usr/bin/python3 when it exists (NumPy, pytest and PyKDL are Debian
# packages; a pyenv python3 earlier on PATH has none of them); -DPython_EXECUTABLE=... overrides.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the itasc module and its tests")
endif()
set(_itasc_python_default OFF)
if(NOT ITASC_SANITIZE AND NOT ITASC_BUILD_FUZZERS)
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(_itasc_python_default ON)
    endif()
  endif()
endif()
option(ITASC_BUILD_PYTHON "Build the Python module itasc into build/python (pybind11)" ${_itasc_python_default})

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_library(itasc_warnings INTERFACE)
target_compile_options(itasc_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${ITASC_WERROR}>:-Werror>)
# Functions start on a cache line and loops on 32 bytes, so that the speed of unchanged code
# does not move with where the linker happens to place it: with GCC's defaults the EKF's
# correctSized<5>, the same instructions in two builds, took 119 or 171 ns per cycle by its
# address alone (BM_itasc_Cycle 1.94 or 2.00 us).
include(CheckCXXCompilerFlag)
foreach(_flag -falign-functions=64 -falign-loops=32)
  string(MAKE_C_IDENTIFIER "ITASC_HAS${_flag}" _var)
  check_cxx_compiler_flag(${_flag} ${_var})
  if(${_var})
    add_compile_options(${_flag})
  endif()
endforeach()
if(ITASC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ITASC_BUILD_FUZZERS)
  # The library itself is instrumented for coverage and checked by the sanitizers.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom tinyxml console_bridge)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# The browser replay's bundle (viewer/CMakeLists.txt): on where npm and node are found, unless
# the npm registry is unreachable and the packages are not installed in this build tree yet.
# Off by default in sanitizer and fuzzer builds (the bundle is JavaScript: nothing to check there).
find_program(ITASC_NPM_EXECUTABLE npm)
find_program(ITASC_NODE_EXECUTABLE node)
set(ITASC_VIEWER_DIR ${PROJECT_BINARY_DIR}/viewer)
set(ITASC_VIEWER_OFF_REASON "")
set(_npm_node_found OFF)
if(ITASC_NPM_EXECUTABLE AND ITASC_NODE_EXECUTABLE AND EXISTS "${ITASC_NPM_EXECUTABLE}" AND EXISTS "${ITASC_NODE_EXECUTABLE}")
  set(_npm_node_found ON)
endif()
if(NOT _npm_node_found)
  set(ITASC_VIEWER_OFF_REASON "npm or node not found (scripts/install-deps.sh installs them)")
elseif(ITASC_SANITIZE OR ITASC_BUILD_FUZZERS)
  set(ITASC_VIEWER_OFF_REASON "off by default in sanitizer and fuzzer builds")
endif()
if(ITASC_VIEWER_OFF_REASON STREQUAL "")
  option(ITASC_BUILD_VIEWER "Build the browser replay's bundle (itasc view; needs npm and the npm registry)" ON)
else()
  option(ITASC_BUILD_VIEWER "Build the browser replay's bundle (itasc view; needs npm and the npm registry)" OFF)
endif()
set(ITASC_VIEWER_ENABLED OFF)
if(ITASC_BUILD_VIEWER AND NOT _npm_node_found)
  set(ITASC_VIEWER_OFF_REASON "npm or node not found (scripts/install-deps.sh installs them)")
elseif(ITASC_BUILD_VIEWER)
  if(EXISTS ${ITASC_VIEWER_DIR}/node_modules/.itasc-npm-ci.stamp)
    set(ITASC_VIEWER_ENABLED ON)  # installed in this tree: npm ci reruns only for a new lockfile
  else()
    execute_process(COMMAND ${ITASC_NPM_EXECUTABLE} ping --fetch-timeout=15000 --fetch-retries=0
                    RESULT_VARIABLE _ping OUTPUT_QUIET ERROR_VARIABLE _ping_err TIMEOUT 40)
    if(_ping EQUAL 0)
      set(ITASC_VIEWER_ENABLED ON)
    else()
      # npm's first error line says why (before it: notices; after it: where the log is).
      string(REGEX MATCH "npm (error|ERR!)[^\n]*" _ping_err "${_ping_err}")
      set(ITASC_VIEWER_OFF_REASON "the npm registry is unreachable (npm ping exit ${_ping}: ${_ping_err})")
    endif()
  endif()
elseif(ITASC_VIEWER_OFF_REASON STREQUAL "")
  set(ITASC_VIEWER_OFF_REASON "ITASC_BUILD_VIEWER=OFF")
endif()
if(ITASC_VIEWER_ENABLED)
  execute_process(COMMAND ${ITASC_NODE_EXECUTABLE} --version OUTPUT_VARIABLE _node_version OUTPUT_STRIP_TRAILING_WHITESPACE)
  message(STATUS "itasc: viewer ON (node ${_node_version}, ${ITASC_NPM_EXECUTABLE}): the bundle lands in ${ITASC_VIEWER_DIR}")
else()
  message(STATUS "itasc: viewer OFF: ${ITASC_VIEWER_OFF_REASON}; everything else builds, and 'itasc view' says so")
endif()

add_subdirectory(src)
add_subdirectory(apps/itasc)
if(ITASC_VIEWER_ENABLED)
  add_subdirectory(viewer)
endif()

if(ITASC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

if(ITASC_BUILD_TESTS OR ITASC_BUILD_BENCHMARKS)
  find_package(orocos_kdl REQUIRED)
  pkg_check_modules(BFL REQUIRED IMPORTED_TARGET orocos-bfl)
endif()

if(ITASC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ITASC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(ITASC_BUILD_EXAMPLES AND ITASC_BUILD_TESTS)
  add_subdirectory(examples)
endif()
if(ITASC_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# --- install and package config -----------------------------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS itasc EXPORT itascTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/itasc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS itasc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY models DESTINATION ${CMAKE_INSTALL_DATADIR}/itasc)
install(FILES tools/itasc_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/itasc/tools OPTIONAL)
install(EXPORT itascTargets NAMESPACE itasc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/itasc)
configure_package_config_file(cmake/itascConfig.cmake.in ${PROJECT_BINARY_DIR}/itascConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/itasc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/itascConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/itascConfig.cmake ${PROJECT_BINARY_DIR}/itascConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/itasc)
