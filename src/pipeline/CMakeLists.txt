# The pipelines built on all the libraries: `roctomap infer` (days mapped in
# order, with the exports) and `roctomap experiment` (the paper's experiment
# end to end, resumable stage by stage).
file(GLOB ROCTOMAP_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_pipeline ${ROCTOMAP_PIPELINE_SOURCES})
target_include_directories(roctomap_pipeline PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_pipeline PUBLIC roctomap_train roctomap_sim roctomap_odometry roctomap_view roctomap_mapping roctomap_data roctomap_nn
                      spdlog::spdlog nlohmann_json::nlohmann_json)
# The bag importer when the ROS libraries were found (src/data/rosbag).
if(TARGET roctomap_rosbag)
  target_link_libraries(roctomap_pipeline PUBLIC roctomap_rosbag)
  target_compile_definitions(roctomap_pipeline PRIVATE ROCTOMAP_HAVE_ROSBAG=1)
endif()
