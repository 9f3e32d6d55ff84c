# The engine: tensors, tape, ops, modules, optimizers, weight files.
file(GLOB ROCTOMAP_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/models/*.cpp)
add_library(roctomap_nn ${ROCTOMAP_NN_SOURCES})
target_include_directories(roctomap_nn PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_nn PUBLIC roctomap_core Eigen3::Eigen OpenMP::OpenMP_CXX roctomap_options
                      PRIVATE hdf5::hdf5 ${HDF5_C_LIBRARIES})
target_include_directories(roctomap_nn PRIVATE ${HDF5_INCLUDE_DIRS})
# Adam's update takes a square root per parameter: without errno (it is never
# set there, v >= 0) the loop vectorises (vsqrtps); with it GCC keeps a scalar
# square root per element, a fifth of a fusion training epoch. The same bits.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/optim.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
