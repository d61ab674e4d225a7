# The Python module `itasc` (pybind11): the package python/itasc (pure Python: __init__.py, the
# Log, the type stub) with the extension itasc._core, assembled in build/python/itasc so that
# `PYTHONPATH=build/python python3 -c "import itasc"` works from the build tree.
set(ITASC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/itasc)
pybind11_add_module(itasc_python MODULE NO_EXTRAS src/module.cpp src/controller.cpp src/simulator.cpp)
set_target_properties(itasc_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${ITASC_PYTHON_DIR})
target_link_libraries(itasc_python PRIVATE itasc::itasc itasc_warnings)
foreach(f __init__.py __init__.pyi _log.py py.typed)
  configure_file(itasc/${f} ${ITASC_PYTHON_DIR}/${f} COPYONLY)
endforeach()

# Installed where the interpreter finds it: on Debian, <prefix>/lib/pythonX.Y/dist-packages (in
# sys.path for the prefix /usr/local); elsewhere <prefix>/lib/pythonX.Y/site-packages. Another
# prefix: PYTHONPATH=<prefix>/<ITASC_PYTHON_INSTALL_DIR>.
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(int('dist-packages' in sysconfig.get_path('purelib')))"
                OUTPUT_VARIABLE _itasc_debian_python OUTPUT_STRIP_TRAILING_WHITESPACE)
if(_itasc_debian_python STREQUAL "1")
  set(_itasc_pydir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
else()
  set(_itasc_pydir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
endif()
set(ITASC_PYTHON_INSTALL_DIR ${_itasc_pydir} CACHE STRING "Where `cmake --install` puts the Python package itasc (relative to the prefix)")
install(TARGETS itasc_python LIBRARY DESTINATION ${ITASC_PYTHON_INSTALL_DIR}/itasc)
install(FILES itasc/__init__.py itasc/__init__.pyi itasc/_log.py itasc/py.typed DESTINATION ${ITASC_PYTHON_INSTALL_DIR}/itasc)

if(ITASC_BUILD_TESTS)
  # A C++ reference for the kinematics tests: the library's FK and Jacobian, called directly.
  add_executable(itasc_kinematics_reference ${PROJECT_SOURCE_DIR}/tests/python/kinematics_reference.cpp)
  target_link_libraries(itasc_kinematics_reference PRIVATE itasc::itasc itasc_warnings)
  # pytest with the module's interpreter, one CTest test per file; label `python` (the sanitizer
  # build does not build the module, and .ci/run's sanitizer stage leaves the label out).
  set(_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "ITASC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
      "ITASC_CLI=$<TARGET_FILE:itasc_cli>" "ITASC_KINEMATICS_REFERENCE=$<TARGET_FILE:itasc_kinematics_reference>")
  file(GLOB _itasc_pytests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(f ${_itasc_pytests})
    get_filename_component(name ${f} NAME_WE)
    add_test(NAME python.${name} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${f})
    set_tests_properties(python.${name} PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT "${_env}"
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endforeach()
  # The examples run as tests too.
  set(_out ${PROJECT_BINARY_DIR}/examples/python)
  file(MAKE_DIRECTORY ${_out})
  add_test(NAME python.example.fig3
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/fig3.py --out ${_out}/fig3_estimates.png)
  set_tests_properties(python.example.fig3 PROPERTIES LABELS python ENVIRONMENT "${_env}"
                       PASS_REGULAR_EXPRESSION "fig3.py: 16001 cycles, figure in")
  add_test(NAME python.example.control_loop
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/control_loop.py --duration 4)
  set_tests_properties(python.example.control_loop PROPERTIES LABELS python ENVIRONMENT "${_env}"
                       PASS_REGULAR_EXPRESSION "control_loop.py: 4001 cycles.*held 0 cycles")
endif()
