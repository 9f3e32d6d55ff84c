// The project's hash (core/hash.hpp): FNV-1a's published test vectors, the
// continuation property the checksums rely on, and the file fingerprint
// against the text fingerprint of the same bytes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/temp_dir_test.hpp"
#include "core/hash.hpp"

using namespace roctomap::core;

namespace {

uint64_t of(const std::string& s) { return fnv1a(s.data(), s.size()); }

}  // namespace

TEST(Hash, PublishedFnv1aVectors) {
  // The 64-bit FNV-1a test vectors of the algorithm's authors.
  EXPECT_EQ(of(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(of("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(of("foobar"), 0x85944171f73967e8ull);
}

TEST(Hash, ContinuesOverPieces) {
  // Checksums are folded dataset by dataset: hashing in pieces equals hashing the whole.
  const std::string a = "recurrent-", b = "octomap";
  EXPECT_EQ(fnv1a(b.data(), b.size(), fnv1a(a.data(), a.size())), of(a + b));
}

TEST(Hash, HexIsSixteenLowerCaseDigits) {
  EXPECT_EQ(hex16(0), "0000000000000000");
  EXPECT_EQ(hex16(0xcbf29ce484222325ull), "cbf29ce484222325");
  EXPECT_EQ(fingerprint("foobar"), "85944171f73967e8");
}

class HashFile : public roctomap::testing::TempDirTest {};

TEST_F(HashFile, FileFingerprintIsTheFingerprintOfItsBytes) {
  // Larger than the reader's 64 KiB buffer, with NUL bytes.
  std::string bytes;
  for (int i = 0; i < 200000; ++i) bytes.push_back(static_cast<char>(i * 7 % 256));
  const std::string file = path("blob.bin");
  std::ofstream(file, std::ios::binary) << bytes;
  EXPECT_EQ(file_fingerprint(file), fingerprint(bytes));
  const std::string empty = path("empty.bin");
  std::ofstream(empty, std::ios::binary).flush();
  EXPECT_EQ(file_fingerprint(empty), "cbf29ce484222325");
}

TEST_F(HashFile, MissingFileIsNamed) {
  const std::string missing = path("missing.h5");
  try {
    file_fingerprint(missing);
    FAIL() << "no error for a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
}
