# Engine benchmarks: bench_engine runs one workload per invocation and prints
# one JSON line; bench/run.sh drives it next to the PyTorch reference
# (bench/torch_bench.py). See bench/README.md.
add_executable(bench_engine ${CMAKE_CURRENT_SOURCE_DIR}/bench_engine.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fusion_epoch_row.cpp)
target_link_libraries(bench_engine PRIVATE roctomap_nn roctomap_train)
set_target_properties(bench_engine PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Mapping benchmarks: bench_mapping runs one mapping workload per invocation
# against plain OctoMap in the same process and prints one JSON line.
add_executable(bench_mapping ${CMAKE_CURRENT_SOURCE_DIR}/bench_mapping.cpp)
target_link_libraries(bench_mapping PRIVATE roctomap_mapping roctomap_odometry roctomap_sim OpenMP::OpenMP_CXX)
set_target_properties(bench_mapping PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Odometry accuracy: drift on the KITTI raw drive, ATE and day alignment on
# simulated days with their poses withheld (bench/README.md).
add_executable(bench_odometry ${CMAKE_CURRENT_SOURCE_DIR}/bench_odometry.cpp)
target_link_libraries(bench_odometry PRIVATE roctomap_pipeline roctomap_odometry roctomap_data)
set_target_properties(bench_odometry PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The map page's benchmark (bench/view_page.py): bench_view_cells writes a map
# of N cells that `roctomap view` turns into a page for headless Chromium.
add_executable(bench_view_cells ${CMAKE_CURRENT_SOURCE_DIR}/bench_view_cells.cpp)
target_link_libraries(bench_view_cells PRIVATE roctomap_mapping)
set_target_properties(bench_view_cells PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The 16-bit cell states' rounding error on a real map's fp32 states
# (docs/DESIGN.md, "16-bit cell states").
add_executable(state_precision_error ${CMAKE_CURRENT_SOURCE_DIR}/state_precision_error.cpp)
target_link_libraries(state_precision_error PRIVATE roctomap_mapping)
set_target_properties(state_precision_error PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
