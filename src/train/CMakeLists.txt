# Training loops and the models' training-side glue.
file(GLOB ROCTOMAP_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_train ${ROCTOMAP_TRAIN_SOURCES})
target_include_directories(roctomap_train PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_train PUBLIC roctomap_mapping roctomap_core roctomap_data roctomap_nn spdlog::spdlog
                      nlohmann_json::nlohmann_json
                      PRIVATE hdf5::hdf5 ${HDF5_C_LIBRARIES})
target_include_directories(roctomap_train PRIVATE ${HDF5_INCLUDE_DIRS})
