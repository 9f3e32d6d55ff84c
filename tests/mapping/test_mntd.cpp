// The MNTD rule of the Nap-LSTM (Sec. III-D, Fig. 2) and its text form.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "mapping/mntd.hpp"

namespace roctomap::mapping {
namespace {

TEST(Mntd, ParsesEveryUnit) {
  EXPECT_EQ(Mntd::parse("100f").unit, Mntd::Unit::kFrames);
  EXPECT_EQ(Mntd::parse("100f").value, 100.0);
  EXPECT_EQ(Mntd::parse("0f").value, 0.0);
  EXPECT_EQ(Mntd::parse("30s").unit, Mntd::Unit::kSeconds);
  EXPECT_EQ(Mntd::parse("30s").value, 30.0);
  EXPECT_EQ(Mntd::parse("0.5s").value, 0.5);
  EXPECT_EQ(Mntd::parse("5m").value, 300.0);
  EXPECT_EQ(Mntd::parse("2h").value, 7200.0);
  EXPECT_EQ(Mntd::parse("1d").value, 86400.0);
  EXPECT_EQ(Mntd::parse("1.5d").value, 129600.0);
  EXPECT_EQ(Mntd::parse("inf").unit, Mntd::Unit::kInfinite);
}

TEST(Mntd, StrRoundTrips) {
  for (const char* text : {"100f", "0f", "30s", "0.5s", "0s", "5m", "2h", "1d", "3d", "inf", "90s", "1.25s"}) {
    const Mntd m = Mntd::parse(text);
    EXPECT_EQ(m.str(), text);
    const Mntd back = Mntd::parse(m.str());
    EXPECT_EQ(back.unit, m.unit) << text;
    EXPECT_EQ(back.value, m.value) << text;
  }
  // Written in the largest whole unit.
  EXPECT_EQ(Mntd::seconds(86400).str(), "1d");
  EXPECT_EQ(Mntd::seconds(3600 * 36).str(), "36h");
  EXPECT_EQ(Mntd::seconds(120).str(), "2m");
  EXPECT_EQ(Mntd::seconds(61).str(), "61s");
  EXPECT_EQ(Mntd::frames(7).str(), "7f");
  EXPECT_EQ(Mntd::infinite().str(), "inf");
  const Mntd odd = Mntd::seconds(0.1 + 0.2);
  EXPECT_EQ(Mntd::parse(odd.str()).value, odd.value);
}

TEST(Mntd, BadTextThrowsNamingIt) {
  for (const char* text : {"", "f", "s", "10", "10x", "-1s", "-3f", "1.5f", "nan", "nans", "infs", "abc", "1 s",
                           " 1s", "1ss", "Inf", "1e999s"}) {
    try {
      Mntd::parse(text);
      ADD_FAILURE() << "'" << text << "' parsed";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + std::string(text) + "'"), std::string::npos) << e.what();
    }
  }
}

// Fig. 2: observed at t1 and next at t4, the cell napped through two frames.
TEST(Mntd, FramesBoundary) {
  const int64_t f0 = 10;
  const Mntd m = Mntd::frames(2);
  EXPECT_TRUE(m.keeps(f0, 0, f0 + 1, 0));   // consecutive: napped 0
  EXPECT_TRUE(m.keeps(f0, 0, f0 + 2, 0));   // just before: napped 1
  EXPECT_TRUE(m.keeps(f0, 0, f0 + 3, 0));   // exactly at: napped 2
  EXPECT_FALSE(m.keeps(f0, 0, f0 + 4, 0));  // just after: napped 3
  // Times play no part.
  EXPECT_TRUE(m.keeps(f0, 0, f0 + 3, 1e9));
  // MNTD 0 frames: the ordinary LSTM, kept only from the previous frame.
  EXPECT_TRUE(Mntd::frames(0).keeps(f0, 0, f0 + 1, 0));
  EXPECT_FALSE(Mntd::frames(0).keeps(f0, 0, f0 + 2, 0));
}

TEST(Mntd, SecondsBoundary) {
  const Mntd m = Mntd::parse("30s");
  const double t0 = 32400.0 + 12.25;  // 09:00:12.25
  EXPECT_TRUE(m.keeps(0, t0, 1000, t0 + 29.999));
  EXPECT_TRUE(m.keeps(0, t0, 1000, t0 + 30.0));
  EXPECT_FALSE(m.keeps(0, t0, 1000, t0 + 30.001));
  // Frames play no part.
  EXPECT_TRUE(m.keeps(0, t0, 1000000, t0 + 1));
  // An inexact sum still counts as exactly at the boundary.
  const double t1 = 86400.0 + 32400.1;
  EXPECT_TRUE(m.keeps(0, t1, 1, t1 + 30.0));
}

// Days start 86400 s apart (the simulator's day offsets): one day's MNTD keeps a
// cell seen at the same time of day the next day, not a moment later.
TEST(Mntd, AcrossADayBoundary) {
  const Mntd day = Mntd::parse("1d");
  const double day1 = 0 * 86400.0 + 9 * 3600.0, day2 = 1 * 86400.0 + 9 * 3600.0, day3 = 2 * 86400.0 + 9 * 3600.0;
  const double t0 = day1 + 1234.5;
  EXPECT_TRUE(day.keeps(100, t0, 5000, day2 + 1234.4));
  EXPECT_TRUE(day.keeps(100, t0, 5000, day2 + 1234.5));
  EXPECT_FALSE(day.keeps(100, t0, 5000, day2 + 1234.6));
  EXPECT_FALSE(day.keeps(100, t0, 9000, day3));
  // Frames counted over the whole run keep working across days.
  const Mntd frames = Mntd::frames(100);
  EXPECT_TRUE(frames.keeps(950, day1 + 5000, 1051, day2));
  EXPECT_FALSE(frames.keeps(950, day1 + 5000, 1052, day2));
  // Two hours do not bridge the night.
  EXPECT_FALSE(Mntd::parse("2h").keeps(0, day1 + 8 * 3600.0, 1, day2));
}

TEST(Mntd, InfiniteAlwaysKeeps) {
  const Mntd m = Mntd::infinite();
  EXPECT_TRUE(m.keeps(0, 0, 1, 0));
  EXPECT_TRUE(m.keeps(0, 0, std::numeric_limits<int64_t>::max() / 2, 1e12));
  EXPECT_TRUE(Mntd::parse("inf").keeps(0, 0, 1000000, 14 * 86400.0));
}

}  // namespace
}  // namespace roctomap::mapping
