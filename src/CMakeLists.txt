add_library(itasc
  kinematics/primitive_chain.cpp
  kinematics/inverse6.cpp
  kinematics/robot.cpp
  kinematics/urdf_loader.cpp
  task/trajectory.cpp
  task/virtual_kinematic_chain.cpp
  task/task.cpp
  task/loop_closure.cpp
  task/laser_closure.cpp
  solver/velocity_solver.cpp
  solver/symmetric_eigen.cpp
  estimation/extended_kalman_filter.cpp
  task/measurement_model.cpp
  runtime/loop_set.cpp
  runtime/estimation_stage.cpp
  runtime/task_rows.cpp
  runtime/safety_filter.cpp
  runtime/controller.cpp
  runtime/startup_batch.cpp
  io/task_file.cpp
  sim/laser.cpp
  sim/simulator.cpp
  io/run_log.cpp
  io/task_describe.cpp
  io/batch.cpp
)
add_library(itasc::itasc ALIAS itasc)
target_include_directories(itasc PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(itasc PUBLIC cxx_std_20)
target_link_libraries(itasc PUBLIC Eigen3::Eigen PRIVATE yaml-cpp PkgConfig::URDFDOM $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:itasc_warnings>)
if(ITASC_EIGEN_NO_MALLOC)
  target_compile_definitions(itasc PUBLIC EIGEN_RUNTIME_NO_MALLOC)
endif()
