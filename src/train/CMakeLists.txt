# Training loops and the models' training-side glue.
# Images and plots (PNG) are their own small library: the map exports draw
# with them too, below roctomap_train.
add_library(roctomap_image ${CMAKE_CURRENT_SOURCE_DIR}/image.cpp ${CMAKE_CURRENT_SOURCE_DIR}/plot.cpp)
target_include_directories(roctomap_image PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_image PUBLIC roctomap_nn roctomap_options PNG::PNG)

file(GLOB ROCTOMAP_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM ROCTOMAP_TRAIN_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/image.cpp ${CMAKE_CURRENT_SOURCE_DIR}/plot.cpp)
add_library(roctomap_train ${ROCTOMAP_TRAIN_SOURCES})
target_include_directories(roctomap_train PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_train PUBLIC roctomap_mapping roctomap_image roctomap_data roctomap_nn spdlog::spdlog
                      nlohmann_json::nlohmann_json PNG::PNG
                      PRIVATE hdf5::hdf5 ${HDF5_C_LIBRARIES})
target_include_directories(roctomap_train PRIVATE ${HDF5_INCLUDE_DIRS})
