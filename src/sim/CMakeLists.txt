# The lidar simulator: a parking lot over many days seen by an HDL-32E, written
# as SemanticKITTI sequences.
file(GLOB ROCTOMAP_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_sim ${ROCTOMAP_SIM_SOURCES})
target_include_directories(roctomap_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_sim PUBLIC roctomap_data roctomap_core OpenMP::OpenMP_CXX)
