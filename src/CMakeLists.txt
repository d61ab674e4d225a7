add_library(itasc
  kinematics/primitive_chain.cpp
  kinematics/inverse6.cpp
  kinematics/robot.cpp
  kinematics/urdf_document.cpp
  kinematics/urdf_loader.cpp
  task/trajectory.cpp
  task/virtual_kinematic_chain.cpp
  task/task.cpp
  task/loop_closure.cpp
  task/laser_closure.cpp
  task/ray_cast.cpp
  task/feature_kinds.cpp
  solver/velocity_solver.cpp
  solver/velocity_solver_bounds.cpp
  solver/velocity_solver_active_set.cpp
  solver/velocity_solver_box.cpp
  solver/velocity_solver_box_face.cpp
  solver/symmetric_eigen.cpp
  estimation/extended_kalman_filter.cpp
  estimation/unscented_kalman_filter.cpp
  estimation/make_estimator.cpp
  estimation/particle_filter.cpp
  estimation/multi_hypothesis_start.cpp
  estimation/hand_over_estimator.cpp
  estimation/sliding_window_smoother.cpp
  task/measurement_model.cpp
  runtime/loop_set.cpp
  runtime/estimation_stage.cpp
  runtime/task_rows.cpp
  runtime/feature_health.cpp
  runtime/safety_filter.cpp
  runtime/controller.cpp
  runtime/startup_batch.cpp
  io/task_file.cpp
  io/task_file_model.cpp
  io/task_file_options.cpp
  sim/simulator.cpp
  io/run_log.cpp
  io/view_log.cpp
  io/task_describe.cpp
  io/batch.cpp
  io/study.cpp
)
# Feature kinds, one file each (task/feature_kind.hpp): a new file is picked up by itself.
file(GLOB ITASC_FEATURE_KINDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/task/features/*.cpp)
target_sources(itasc PRIVATE ${ITASC_FEATURE_KINDS})
add_library(itasc::itasc ALIAS itasc)
target_include_directories(itasc PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(itasc PUBLIC cxx_std_20)
target_link_libraries(itasc PUBLIC Eigen3::Eigen PRIVATE yaml-cpp PkgConfig::URDFDOM $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:itasc_warnings>)
# EIGEN_RUNTIME_NO_MALLOC is for our tests (they forbid allocation around a cycle): the library
# and the test and benchmark programs are compiled with it, but it is not part of the public
# interface (an installed consumer or the Python module does not get it).
if(ITASC_EIGEN_NO_MALLOC)
  target_compile_definitions(itasc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
endif()
