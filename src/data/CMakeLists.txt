# Readers of the field's data formats, the lidar simulator's output layout,
# and conversions between sensors.
file(GLOB ROCTOMAP_DATA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_data ${ROCTOMAP_DATA_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/types.hpp)
set_target_properties(roctomap_data PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(roctomap_data PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_data PUBLIC roctomap_nn Eigen3::Eigen roctomap_options yaml-cpp
                      PRIVATE ${PCL_LIBRARIES})
target_include_directories(roctomap_data PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(roctomap_data PRIVATE ${PCL_DEFINITIONS})
add_subdirectory(rosbag)
