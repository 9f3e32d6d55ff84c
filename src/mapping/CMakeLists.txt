# Objectness detection (Sec. III-B): ground removal and adaptive clustering
# of the non-ground points (PCL serves the reference clustering only); the
# per-day ground-truth maps on OctoMap's cell keys.
file(GLOB ROCTOMAP_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_mapping ${ROCTOMAP_MAPPING_SOURCES})
target_include_directories(roctomap_mapping PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_mapping PUBLIC roctomap_data roctomap_core roctomap_nn Eigen3::Eigen roctomap_options nlohmann_json::nlohmann_json
                      PRIVATE ${PCL_LIBRARIES} hdf5::hdf5 ${HDF5_C_LIBRARIES})
target_include_directories(roctomap_mapping PRIVATE ${PCL_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_include_directories(roctomap_mapping SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(roctomap_mapping PUBLIC ${OCTOMAP_LIBRARIES})
target_compile_definitions(roctomap_mapping PRIVATE ${PCL_DEFINITIONS})
