# Lidar odometry in the manner of KISS-ICP: voxel-hash local map, adaptive
# correspondence threshold, robust point-to-point ICP on SE(3), deskew, and
# the drift / trajectory-error metrics. Reads no files.
file(GLOB ROCTOMAP_ODOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_odometry ${ROCTOMAP_ODOMETRY_SOURCES})
target_include_directories(roctomap_odometry PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_odometry PUBLIC Eigen3::Eigen roctomap_options PRIVATE OpenMP::OpenMP_CXX)
