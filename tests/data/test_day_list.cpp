#include "data/day_list.hpp"

#include <gtest/gtest.h>

using roctomap::data::parse_day_list;

namespace {
const std::vector<std::string> kDays{"01", "02", "03", "04", "05", "06", "07", "08", "09", "10"};
}

TEST(DayList, RangesListsAndAll) {
  EXPECT_EQ(parse_day_list("02-04", kDays), (std::vector<std::string>{"02", "03", "04"}));
  EXPECT_EQ(parse_day_list("8-10", kDays), (std::vector<std::string>{"08", "09", "10"}));
  EXPECT_EQ(parse_day_list("01,03-04,10", kDays), (std::vector<std::string>{"01", "03", "04", "10"}));
  EXPECT_EQ(parse_day_list("all", kDays), kDays);
  EXPECT_EQ(parse_day_list("05", kDays), (std::vector<std::string>{"05"}));
}

TEST(DayList, RefusesBadSpecs) {
  for (const char* bad : {"", "x", "03-", "-03", "05-02", "11", "01,,02", "1.5", "01-99"}) {
    EXPECT_THROW(parse_day_list(bad, kDays), std::invalid_argument) << bad;
  }
  try {
    parse_day_list("05-02", kDays);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("05-02"), std::string::npos);
  }
}
