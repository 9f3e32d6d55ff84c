# The roctomap command: a thin CLI over the libraries.
file(GLOB ROCTOMAP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(roctomap ${ROCTOMAP_CLI_SOURCES})
target_link_libraries(roctomap PRIVATE roctomap_pipeline roctomap_train roctomap_mapping roctomap_data roctomap_nn roctomap_sim CLI11::CLI11 spdlog::spdlog)
set_target_properties(roctomap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# The shipped KITTI sample, the main job's default pretraining data.
target_compile_definitions(roctomap PRIVATE ROCTOMAP_KITTI_SAMPLE_DIR="${PROJECT_SOURCE_DIR}/data/kitti_object_sample/training")
