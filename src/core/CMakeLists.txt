# The bottom of the stack: the project's classes, images and plots (PNG),
# atomic files, the HDF5 helpers and the one hash. Used by every other library.
file(GLOB ROCTOMAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_core ${ROCTOMAP_CORE_SOURCES})
target_include_directories(roctomap_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(roctomap_core SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(roctomap_core PUBLIC roctomap_options PNG::PNG hdf5::hdf5 ${HDF5_C_LIBRARIES})
