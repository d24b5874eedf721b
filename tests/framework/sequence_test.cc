// Loading logs: columns by name, EuRoC headers, parts at time jumps, and an
// error naming the file, line and column for every kind of bad input.
#include "framework/sequence.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

class SequenceTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("seq"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& text) {
    const std::string path = dir_ + "/log.csv";
    std::ofstream(path) << text;
    return path;
  }
  std::string ErrorOf(const std::string& text, const LoadOptions& o = {}) {
    try {
      LoadSequence(Write(text), o);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  std::string dir_;
};

TEST_F(SequenceTest, FindsColumnsByNameInAnyOrder) {
  const Sequence s = LoadSequence(
      Write("gz,gy,gx,extra,t,az,ay,ax\n3,2,1,9,0.00,6,5,4\n3,2,1,9,0.01,6,5,4\r\n"), {});
  ASSERT_EQ(s.size(), 2);
  EXPECT_EQ(s.acc[0], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(s.gyro[1], Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(s.has_magnetometer());
  EXPECT_EQ(s.parts.size(), 1u);
}

TEST_F(SequenceTest, ReadsEuRoCHeaderWithNanosecondsAndUnitsAreApplied) {
  const Sequence s = LoadSequence(
      Write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
            "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n"
            "1403636579758555392,0.1,0.2,0.3,9.0,0.1,0.2\n"
            "1403636579763555584,0.1,0.2,0.3,9.0,0.1,0.2\n"),
      {});
  ASSERT_EQ(s.size(), 2);
  EXPECT_NEAR(s.t[1] - s.t[0], 0.005, 1e-6);
  EXPECT_EQ(s.gyro[0], Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(s.acc[0], Eigen::Vector3d(9.0, 0.1, 0.2));

  LoadOptions deg;
  deg.units.gyro_to_radps = M_PI / 180.0;
  deg.units.acc_to_mps2 = 9.80665;
  const Sequence d = LoadSequence(Write("t,ax,ay,az,gx,gy,gz\n0,1,0,0,180,0,0\n"), deg);
  EXPECT_NEAR(d.gyro[0].x(), M_PI, 1e-15);
  EXPECT_NEAR(d.acc[0].x(), 9.80665, 1e-15);
}

TEST_F(SequenceTest, SplitsPartsAtTimeJumps) {
  std::string text = "t,ax,ay,az,gx,gy,gz\n";
  for (int k = 0; k < 10; ++k) text += std::to_string(0.01 * k) + ",0,0,9.8,0,0,0\n";
  for (int k = 0; k < 10; ++k) text += std::to_string(5.0 + 0.01 * k) + ",0,0,9.8,0,0,0\n";
  const Sequence s = LoadSequence(Write(text), {});
  ASSERT_EQ(s.parts.size(), 2u);
  EXPECT_EQ(s.parts[0].end, 10);
  EXPECT_EQ(s.parts[1].begin, 10);
  EXPECT_NEAR(s.MedianPeriod(), 0.01, 1e-9);
}

TEST_F(SequenceTest, BadInputErrorsNameFileLineAndColumn) {
  const std::string h = "t,ax,ay,az,gx,gy,gz\n";
  EXPECT_NE(ErrorOf("").find(":1: the file is empty"), std::string::npos);
  EXPECT_NE(ErrorOf(h).find(":2: the file has a header but no samples"), std::string::npos);
  const std::string missing = ErrorOf("t,ax,ay,az,gx,gy\n0,0,0,0,0,0\n");
  EXPECT_NE(missing.find("log.csv:1: missing column(s) gz"), std::string::npos) << missing;
  const std::string dup = ErrorOf("t,ax,ay,az,gx,gy,gz,ax\n");
  EXPECT_NE(dup.find(":1:8: duplicated column 'ax' (first at column 2)"), std::string::npos) << dup;
  const std::string text = ErrorOf(h + "0,0,0,9.8,0,0,0\n0.01,0,abc,9.8,0,0,0\n");
  EXPECT_NE(text.find("log.csv:3:3: column 'ay': expected a number, got 'abc'"), std::string::npos)
      << text;
  const std::string nan = ErrorOf(h + "0,0,0,nan,0,0,0\n");
  EXPECT_NE(nan.find(":2:4: column 'az': value 'nan' is not finite"), std::string::npos) << nan;
  const std::string inf = ErrorOf(h + "0,0,0,inf,0,0,0\n");
  EXPECT_NE(inf.find("is not finite"), std::string::npos) << inf;
  const std::string back = ErrorOf(h + "0.02,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n");
  EXPECT_NE(back.find(":3:1: timestamp 0.01 is earlier than the previous one"), std::string::npos)
      << back;
  const std::string same = ErrorOf(h + "0.02,0,0,9.8,0,0,0\n0.02,0,0,9.8,0,0,0\n");
  EXPECT_NE(same.find("repeats the previous one"), std::string::npos) << same;
  const std::string short_line = ErrorOf(h + "0.02,0,0\n");
  EXPECT_NE(short_line.find(":2: expected 7 comma-separated fields"), std::string::npos)
      << short_line;
  EXPECT_THROW(LoadSequence(dir_ + "/absent.csv", {}), Error);
}

TEST_F(SequenceTest, ByteOrderMarkCrlfAndBlankLinesAreAcceptedExtraFieldsAreNot) {
  const std::string h = "t,ax,ay,az,gx,gy,gz";
  const Sequence s = LoadSequence(
      Write("\xEF\xBB\xBF" + h + "\r\n0,0,0,9.8,0,0,0\r\n\r\n0.01,0,0,9.8,0,0,0\r\n\n"), {});
  EXPECT_EQ(s.size(), 2);
  const std::string extra = ErrorOf(h + "\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0,1\n");
  EXPECT_NE(extra.find("log.csv:3:8: expected 7 comma-separated fields as in the header, got 8"),
            std::string::npos)
      << extra;
  const std::string blank_first = ErrorOf("\n" + h + "\n0,0,0,9.8,0,0,0\n");
  EXPECT_NE(blank_first.find("log.csv:1: the first line is blank"), std::string::npos)
      << blank_first;
  const std::string folder = [&] {
    try {
      LoadSequence(dir_, {});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(folder.find("is a folder; expected a CSV log file"), std::string::npos) << folder;
}

TEST_F(SequenceTest, SaveAndLoadRoundTripsExactly) {
  Sequence s;
  s.t = {0.0, 0.01};
  s.acc = {Eigen::Vector3d(0.1, 1.0 / 3.0, 9.8), Eigen::Vector3d(-1e-7, 2, 3)};
  s.gyro = {Eigen::Vector3d(0.5, -0.25, M_PI), Eigen::Vector3d(0, 0, 0)};
  s.parts = {{0, 2}};
  const std::string path = dir_ + "/out.csv";
  SaveSequence(s, path);
  const Sequence r = LoadSequence(path, {});
  EXPECT_EQ(r.acc[0], s.acc[0]);
  EXPECT_EQ(r.gyro[0], s.gyro[0]);
}

// Found by fuzz/sequence_fuzzer: a finite number that the unit conversion
// makes infinite (1e308 g) was loaded as an infinite sample.
TEST_F(SequenceTest, ValueThatIsInfiniteInSiUnitsIsAnError) {
  LoadOptions in_g;
  in_g.units.acc_to_mps2 = 9.80665;
  const std::string text = "t,ax,ay,az,gx,gy,gz\n0,0,0,1,0,0,0\n0.01,0,1e308,1,0,0,0\n";
  const std::string e = ErrorOf(text, in_g);
  EXPECT_NE(e.find("log.csv:3:3: column 'ay': value '1e308' is not finite in SI units"),
            std::string::npos)
      << e;
  EXPECT_EQ(ErrorOf(text), "");  // the same value in m/s^2 is finite
}

}  // namespace
}  // namespace pemcal
