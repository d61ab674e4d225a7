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

add_subdirectory(src)
add_subdirectory(apps/itasc)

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
