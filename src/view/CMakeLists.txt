# The HTML map page (roctomap view, report.html): the cells encoded as binary
# arrays, the page template and three.js, embedded at build time.
set(ROCTOMAP_VIEW_ASSET_NAMES kViewerHtml kViewerCss kViewerJs kThreeJs kOrbitControlsJs kThreeLicense)
set(ROCTOMAP_VIEW_ASSET_FILES
    ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.html
    ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.css
    ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.js
    ${PROJECT_SOURCE_DIR}/third_party/three/three.module.min.js
    ${PROJECT_SOURCE_DIR}/third_party/three/OrbitControls.js
    ${PROJECT_SOURCE_DIR}/third_party/three/LICENSE)
string(REPLACE ";" "|" ROCTOMAP_VIEW_ASSET_NAMES_ARG "${ROCTOMAP_VIEW_ASSET_NAMES}")
string(REPLACE ";" "|" ROCTOMAP_VIEW_ASSET_FILES_ARG "${ROCTOMAP_VIEW_ASSET_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp
          -DNAMES=${ROCTOMAP_VIEW_ASSET_NAMES_ARG} -DFILES=${ROCTOMAP_VIEW_ASSET_FILES_ARG}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  DEPENDS ${ROCTOMAP_VIEW_ASSET_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding the map page's sources and three.js" VERBATIM)
file(GLOB ROCTOMAP_VIEW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(roctomap_view ${ROCTOMAP_VIEW_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp)
target_include_directories(roctomap_view PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(roctomap_view PUBLIC roctomap_core Eigen3::Eigen roctomap_options
                      PRIVATE nlohmann_json::nlohmann_json)
