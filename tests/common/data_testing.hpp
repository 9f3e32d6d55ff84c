#pragma once
// Helpers shared by the data and mapping tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

#include "data/types.hpp"

namespace roctomap::testing {

// The real KITTI samples beside the repository (absent in a user's clone).
inline const std::string kKittiTraining = std::string(ROCTOMAP_SHARED_DATA_DIR) + "/kitti_object/training";

#define SKIP_WITHOUT_KITTI()                                    \
  if (!std::filesystem::is_directory(roctomap::testing::kKittiTraining)) \
  GTEST_SKIP() << "shared KITTI samples not found at " << roctomap::testing::kKittiTraining

// `fn` throws a DataError whose message names `file` and contains `problem`.
inline void expect_data_error(const std::function<void()>& fn, const std::string& file,
                              const std::string& problem) {
  try {
    fn();
    ADD_FAILURE() << "no DataError (expected '" << problem << "')";
  } catch (const data::DataError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << "message does not name " << file << ": " << msg;
    EXPECT_NE(msg.find(problem), std::string::npos) << "message does not say '" << problem << "': " << msg;
  }
}

}  // namespace roctomap::testing
