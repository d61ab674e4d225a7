# The viewer's tests (itasc view, viewer/), included from tests/CMakeLists.txt. Label `viewer`;
# those in a browser also `browser`. Where the viewer is off (no npm/node, registry unreachable,
# sanitizer builds) or chromium is missing, they are reported as skipped (exit 77), never passed.
set(_vt ${PROJECT_BINARY_DIR}/viewer-test)
set(_fig3 ${PROJECT_SOURCE_DIR}/examples/fig3_plane_barrel_paper_ekf.yaml)

# Bad input and --log-rate (short runs): with the viewer on or off.
set(_off "")
if(NOT ITASC_VIEWER_ENABLED)
  set(_off --viewer-off)
endif()
add_test(NAME viewer.inputs COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/check_view_inputs.py
         $<TARGET_FILE:itasc_cli> ${_fig3} ${_vt}/inputs ${_off})
set_tests_properties(viewer.inputs PROPERTIES LABELS viewer)

set(_viewer_tests viewer.node_unit viewer.size_fig3 viewer.browser_fig3 viewer.browser_no_truth)
if(NOT ITASC_VIEWER_ENABLED)
  foreach(t ${_viewer_tests})
    add_test(NAME ${t} COMMAND ${SYSTEM_PYTHON} -c
             "import sys; print('SKIPPED: the viewer is off: ${ITASC_VIEWER_OFF_REASON}'); sys.exit(77)")
    set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77 LABELS "viewer;browser")
  endforeach()
  return()
endif()

# The 16 s fig3 run and its view.html, shared by the tests below.
add_test(NAME viewer.run_fig3 COMMAND itasc_cli run ${_fig3} --out ${_vt}/fig3 --quiet --view)
set_tests_properties(viewer.run_fig3 PROPERTIES FIXTURES_SETUP viewer_fig3 LABELS viewer)
add_test(NAME viewer.no_truth_fig3 COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/strip_truth.py ${_vt}/fig3 ${_vt}/fig3_no_truth)
set_tests_properties(viewer.no_truth_fig3 PROPERTIES FIXTURES_REQUIRED viewer_fig3 FIXTURES_SETUP viewer_no_truth_data LABELS viewer)
add_test(NAME viewer.view_no_truth COMMAND itasc_cli view ${_vt}/fig3_no_truth)
set_tests_properties(viewer.view_no_truth PROPERTIES FIXTURES_REQUIRED viewer_no_truth_data FIXTURES_SETUP viewer_no_truth LABELS viewer)

add_test(NAME viewer.node_unit COMMAND ${CMAKE_COMMAND} -E env ITASC_VIEW_DIR=${_vt}/fig3
         ${ITASC_NODE_EXECUTABLE} --test ${ITASC_VIEWER_DIR}/test/data.test.mjs)
add_test(NAME viewer.size_fig3 COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/check_size.py ${_vt}/fig3/view.html 5)
add_test(NAME viewer.browser_fig3 COMMAND ${ITASC_NODE_EXECUTABLE} ${ITASC_VIEWER_DIR}/test/browser.mjs
         ${_vt}/fig3 ${_vt}/screenshots)
add_test(NAME viewer.browser_no_truth COMMAND ${ITASC_NODE_EXECUTABLE} ${ITASC_VIEWER_DIR}/test/browser.mjs
         ${_vt}/fig3_no_truth ${_vt}/screenshots_no_truth --no-truth)
set_tests_properties(viewer.node_unit viewer.size_fig3 PROPERTIES FIXTURES_REQUIRED viewer_fig3 LABELS viewer)
set_tests_properties(viewer.browser_fig3 PROPERTIES FIXTURES_REQUIRED viewer_fig3 LABELS "viewer;browser"
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK browser RUN_SERIAL TRUE)
set_tests_properties(viewer.browser_no_truth PROPERTIES FIXTURES_REQUIRED viewer_no_truth LABELS "viewer;browser"
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK browser RUN_SERIAL TRUE)
