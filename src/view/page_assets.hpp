#pragma once
// The map page's sources, embedded at build time (embed_files.cmake) from
// src/view/page/ and third_party/three/ (three.js 0.170.0, MIT).
#include <string_view>

namespace roctomap::view::assets {

extern const std::string_view kViewerHtml;       // the page with its @ROCTOMAP_...@ markers
extern const std::string_view kViewerCss;
extern const std::string_view kViewerJs;         // the app (an ES module)
extern const std::string_view kThreeJs;          // build/three.module.min.js
extern const std::string_view kOrbitControlsJs;  // examples/jsm/controls/OrbitControls.js
extern const std::string_view kThreeLicense;

}  // namespace roctomap::view::assets
