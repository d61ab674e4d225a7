find_package(benchmark REQUIRED)
# No -march=native here: KDL is a prebuilt library with 16-byte Eigen alignment (PITFALLS.md).
add_executable(itasc_bench bench_main.cpp bench_kinematics.cpp bench_cycle.cpp bench_scaling.cpp bench_bounds.cpp peer_stack.cpp)
target_link_libraries(itasc_bench PRIVATE itasc::itasc orocos-kdl PkgConfig::BFL benchmark::benchmark itasc_warnings)
target_include_directories(itasc_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/tests/unit)
target_compile_definitions(itasc_bench PRIVATE ITASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           $<$<BOOL:${ITASC_EIGEN_NO_MALLOC}>:EIGEN_RUNTIME_NO_MALLOC>)
