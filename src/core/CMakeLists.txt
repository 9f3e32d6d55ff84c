# The bottom of the stack: the project's classes, images, drawing and plots (cairo, PNG),
# atomic files, the HDF5 helpers and the one hash. Used by every other library.
file(GLOB ROCTOMAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_core ${ROCTOMAP_CORE_SOURCES})
target_include_directories(roctomap_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(roctomap_core SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(roctomap_core PUBLIC roctomap_options hdf5::hdf5 ${HDF5_C_LIBRARIES})
# cairo stays behind core's own headers (image.hpp, canvas.hpp, plot.hpp).
target_link_libraries(roctomap_core PRIVATE PkgConfig::CAIRO)
