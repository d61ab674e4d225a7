find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(itasc_tests
  unit/alloc_counter.cpp
  unit/test_kinematics.cpp
  unit/test_urdf_errors.cpp
  unit/test_urdf_corpus.cpp
  unit/test_loop_closure.cpp
  unit/test_laser_closure.cpp
  unit/test_velocity_solver.cpp
  unit/test_cholesky.cpp
  unit/test_solver_active_rows.cpp
  unit/test_solver_bounds.cpp
  unit/test_solver_inequalities.cpp
  unit/test_solver_active_set.cpp
  unit/test_solver_box.cpp
  unit/test_solver_dual_bound.cpp
  unit/test_solver_alglib.cpp
  unit/test_point_to_point.cpp
  unit/test_references.cpp
  unit/test_feature_health.cpp
  unit/test_derived_outputs.cpp
  unit/test_controller.cpp
  unit/test_task_file_errors.cpp
  unit/test_estimation.cpp
  unit/test_properties.cpp
  unit/test_peer_equivalence.cpp
  unit/test_uncertainty_models.cpp
  unit/test_estimator_recovery.cpp
  unit/test_unscented_kalman_filter.cpp
  unit/test_row_decimator.cpp
  unit/test_particle_filter.cpp
  unit/test_study.cpp
  unit/test_sliding_window_smoother.cpp
  ${PROJECT_SOURCE_DIR}/bench/peer_stack.cpp
)
target_link_libraries(itasc_tests PRIVATE itasc::itasc orocos-kdl PkgConfig::BFL nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main itasc_warnings)
target_include_directories(itasc_tests PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tests/unit)
target_compile_definitions(itasc_tests PRIVATE ITASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           ITASC_SANITIZED=$<BOOL:${ITASC_SANITIZE}>
                           $<$<BOOL:${ITASC_EIGEN_NO_MALLOC}>:EIGEN_RUNTIME_NO_MALLOC>)
# ALGLIB's QP solver (libalglib-dev, no CMake package): an off-line reference for the bounded
# solve, in the tests only. Without it, that test reports itself skipped.
find_path(ITASC_ALGLIB_INCLUDE_DIR libalglib/optimization.h)
find_library(ITASC_ALGLIB_LIBRARY alglib)
if(ITASC_ALGLIB_INCLUDE_DIR AND ITASC_ALGLIB_LIBRARY)
  target_link_libraries(itasc_tests PRIVATE ${ITASC_ALGLIB_LIBRARY})
  target_compile_definitions(itasc_tests PRIVATE ITASC_HAVE_ALGLIB=1)
else()
  message(STATUS "itasc: ALGLIB not found: the QP cross-check of the bounded solve is skipped (apt-get install libalglib-dev)")
  target_compile_definitions(itasc_tests PRIVATE ITASC_HAVE_ALGLIB=0)
endif()
# Monte-Carlo tests (names containing MonteCarlo) carry the label `statistical` instead: they
# run in the README's test command; the sanitizer stage of .ci/run leaves them out (-LE statistical).
gtest_discover_tests(itasc_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-*MonteCarlo*" PROPERTIES LABELS unit)
gtest_discover_tests(itasc_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "*MonteCarlo*" PROPERTIES LABELS statistical)

# The viewer's tests (itasc view, viewer/): tests/viewer/tests.cmake.
find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SYSTEM_PYTHON)
  find_program(SYSTEM_PYTHON python3 REQUIRED)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/viewer/tests.cmake)

# tools/nees_over_runs_plot.py (tests/cli/check_nees_over_runs_plot.py): its figure from two
# small sets of fig3 runs, and bad input.
add_test(NAME cli.nees_over_runs_plot
         COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_nees_over_runs_plot.py ${SYSTEM_PYTHON}
                 $<TARGET_FILE:itasc_cli> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/nees_plot_test)
set_tests_properties(cli.nees_over_runs_plot PROPERTIES LABELS cli)

# itasc study (tests/cli/check_study.py): a small study (2 estimators x 2 prior scales x 3 runs
# of 1 s), a random-geometry study on both robots, and bad input that leaves --out untouched.
foreach(what small geometry bad)
  add_test(NAME cli.study.${what}
           COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_study.py $<TARGET_FILE:itasc_cli>
                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/study_tests/${what} ${what})
  set_tests_properties(cli.study.${what} PROPERTIES LABELS cli)
endforeach()

# The CLI's messages and its run directory (tests/cli/check_cli_outputs.py): a file given to the
# other command, counts below 1, open spans at the run's end, an earlier run's outputs removed.
foreach(what wrong_file counts held_spans settings stale_outputs)
  add_test(NAME cli.outputs.${what}
           COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_cli_outputs.py $<TARGET_FILE:itasc_cli>
                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/cli_output_tests/${what} ${what})
  set_tests_properties(cli.outputs.${what} PROPERTIES LABELS cli)
endforeach()
