// The output writer (nav/output/table_writer.h): shortest round-trip numbers that read back
// bit-identically, exact seconds, CSV rows of the definition's width, TUM lines.
#include "nav/output/table_writer.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "common/output_check.h"
#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav::output {
namespace {

double FromBits(std::uint64_t bits) {
  double value = 0.0;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

// Random bit patterns (every exponent, subnormals included) and the special values.
std::vector<double> HardDoubles(std::size_t count, std::uint64_t seed) {
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> values = {0.0,
                                -0.0,
                                kInf,
                                -kInf,
                                std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::denorm_min(),
                                -std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::min(),
                                std::nextafter(std::numeric_limits<double>::min(), 0.0),
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::lowest(),
                                0.1,
                                1e23,
                                5e-324,
                                1710601500.4,
                                -123456.78901234567};
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::uint64_t> subnormal(1, (std::uint64_t{1} << 52) - 1);
  while (values.size() < count) {
    values.push_back(FromBits(rng()));
    values.push_back(FromBits(subnormal(rng) | (rng() & (std::uint64_t{1} << 63))));
  }
  return values;
}

void ExpectSameDouble(double read, double written, const std::string& text) {
  if (std::isnan(written)) {
    EXPECT_TRUE(std::isnan(read)) << text;
  } else {
    EXPECT_EQ(Bits(read), Bits(written)) << text << " read back as " << read;
  }
}

TEST(OutputNumbers, EveryDoubleReadsBackBitIdentically) {
  for (const double value : HardDoubles(20000, 7)) {
    char buffer[kMaxNumberChars];
    char* end = FormatNumber(buffer, value);
    const std::string text(buffer, end);
    double read = 0.0;
    const auto [ptr, ec] = std::from_chars(buffer, end, read);
    ASSERT_TRUE(ec == std::errc() && ptr == end) << text;
    ExpectSameDouble(read, value, text);
    ExpectSameDouble(std::strtod(text.c_str(), nullptr), value, text);  // what other tools use
  }
  EXPECT_EQ(NumberText(0.1), "0.1");  // the shortest form, not 0.10000000000000001
  EXPECT_EQ(NumberText(-0.0), "-0");
  EXPECT_EQ(NumberText(std::nan("")), "nan");
  EXPECT_EQ(NumberText(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(OutputNumbers, SecondsAreExactToTheNanosecond) {
  char buffer[kMaxNumberChars];
  auto text = [&](TimeNs t) { return std::string(buffer, FormatSecondsExact(buffer, t)); };
  EXPECT_EQ(text(1'678'937'272'738'054'301LL), "1678937272.738054301");
  EXPECT_EQ(text(1'678'937'272'700'000'000LL), "1678937272.7");
  EXPECT_EQ(text(1'678'937'272'000'000'000LL), "1678937272");
  EXPECT_EQ(text(-1'500'000'000LL), "-1.5");
  EXPECT_EQ(text(-5LL), "-0.000000005");
  EXPECT_EQ(text(0), "0");
}

TEST(OutputFiles, SeriesFileReadsBackBitIdenticallyThroughItsBuffer) {
  // GIVEN more values than one buffer holds (the file goes out in several writes)
  const std::string dir = testing::ScratchDir("OutputSeriesRoundTrip");
  const std::vector<double> a = HardDoubles(120000, 11), b = HardDoubles(120000, 12);
  std::vector<double> t(a.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.025 * static_cast<double>(i);
  // WHEN written as gps.csv (t_s,east_m,north_m)
  WriteSeriesCsv(dir, "gps.csv", {&t, &a, &b});
  // THEN every field reads back to the same bits
  const auto rows = testing::ReadCsvRows(dir + "/gps.csv");
  ASSERT_EQ(rows.size(), a.size() + 1);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"t_s", "east_m", "north_m"}));
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(rows[i + 1].size(), 3u);
    const std::vector<double>* columns[] = {&t, &a, &b};
    for (std::size_t c = 0; c < 3; ++c) {
      const std::string& field = rows[i + 1][c];
      double read = 0.0;
      std::from_chars(field.data(), field.data() + field.size(), read);
      ExpectSameDouble(read, (*columns[c])[i], field);
    }
  }
}

TEST(OutputFiles, RepeatedValuesAndShortColumnsWriteTheTextOfEachValue) {
  // GIVEN columns whose values repeat (held values, flags, 0 then -0, NaN runs) and a column
  // shorter than the others
  const std::string dir = testing::ScratchDir("OutputSeriesRepeats");
  const double kNan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> t, held, signed_zero;
  const std::vector<double> hard = HardDoubles(300, 5);
  for (std::size_t i = 0; i < 3000; ++i) {
    t.push_back(0.025 * static_cast<double>(i / 3));  // each time three times
    held.push_back(i % 7 == 0 ? kNan : hard[(i / 50) % hard.size()]);
    if (i < 2000) signed_zero.push_back(i % 3 == 0 ? -0.0 : 0.0);
  }
  // WHEN written as gps.csv (t_s,east_m,north_m)
  WriteSeriesCsv(dir, "gps.csv", {&t, &held, &signed_zero});
  // THEN the file is the header and, row by row, the text of each value (NaN past the short one)
  std::string expected = "t_s,east_m,north_m\n";
  for (std::size_t i = 0; i < t.size(); ++i) {
    expected += NumberText(t[i]) + "," + NumberText(held[i]) + "," +
                NumberText(i < signed_zero.size() ? signed_zero[i] : kNan) + "\n";
  }
  std::ifstream in(dir + "/gps.csv", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, expected);
  EXPECT_NE(text.find("\n0,nan,-0\n"), std::string::npos);
  EXPECT_NE(text.find(",0\n"), std::string::npos);
}

TEST(OutputFiles, RowsMustHaveTheDefinitionsWidthAndTextIsQuoted) {
  const std::string dir = testing::ScratchDir("OutputCsvRows");
  {
    CsvWriter csv(dir, "residual_rms.csv");  // family,count,rms_whitened,unit
    csv.Text("gps, \"east\"").Integer(12).Number(0.5).Text("m").EndRow();
    EXPECT_THROW(csv.Text("x").EndRow(), Error);  // 1 field of 4
    csv.Number(1).Number(2);
    EXPECT_THROW(csv.Close(), Error);  // inside a row
  }
  const auto rows = testing::ReadCsvRows(dir + "/residual_rms.csv");
  ASSERT_GE(rows.size(), 2u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"gps, \"east\"", "12", "0.5", "m"}));
  CsvWriter wide(dir, "gps.csv");
  wide.Number(1).Number(2).Number(3);
  EXPECT_THROW(wide.Number(4), Error);  // a fourth field
  EXPECT_THROW(CsvWriter(dir, "no_such_file.csv"), Error);
  EXPECT_THROW(CsvWriter(dir, "trajectory.tum"), Error);  // not a CSV
  EXPECT_THROW(CsvWriter(dir + "/absent/folder", "gps.csv"), Error);
}

TEST(OutputFiles, NameValueTablesLeaveUnknownUncertaintiesEmpty) {
  const std::string dir = testing::ScratchDir("OutputNameValue");
  NameValueWriter table(dir, "lever_arm.csv");
  table.Add("x_c", 0.3, "m", 0.01, 0.2804, 0.3196);
  table.Add("samples", 1200, "-");
  table.AddText("note", "a, b");
  table.Close();
  EXPECT_TRUE(testing::CheckOutputFile(dir + "/lever_arm.csv").empty());
  const auto values = testing::ReadNameValues(dir + "/lever_arm.csv");
  EXPECT_EQ(values.at("x_c"),
            (std::vector<std::string>{"x_c", "0.3", "m", "0.01", "0.2804", "0.3196"}));
  EXPECT_EQ(values.at("samples"), (std::vector<std::string>{"samples", "1200", "-", "", "", ""}));
  EXPECT_EQ(values.at("note").at(1), "a, b");
  EXPECT_THROW(NameValueWriter(dir, "gps.csv"), Error);  // not a name/value table
}

TEST(OutputFiles, TumPosesWithYawQuaternionsAndExactTimes) {
  const std::string dir = testing::ScratchDir("OutputTum");
  const TimeNs t0 = 1'678'937'272'000'000'000LL;
  const double kNaN = std::nan("");
  WriteTum(dir, "trajectory.tum", t0, {0.0, 0.5, 1.000000001}, {1.0, kNaN, 3.0}, {2.0, 0.0, -4.0},
           {M_PI / 2, 0.0, kNaN});
  std::ifstream in(dir + "/trajectory.tum");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("# t x y z qx qy qz qw (TUM; local ENU of the first GPS fix", 0), 0u)
      << line;
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 2u);  // the NaN position is left out
  std::istringstream first(rows[0]);
  std::string stamp;
  double x, y, z, qx, qy, qz, qw;
  first >> stamp >> x >> y >> z >> qx >> qy >> qz >> qw;
  EXPECT_EQ(stamp, "1678937272");
  EXPECT_EQ(x, 1.0);
  EXPECT_EQ(y, 2.0);
  EXPECT_EQ(z, 0.0);
  EXPECT_EQ(qz, std::sin(M_PI / 4));
  EXPECT_EQ(qw, std::cos(M_PI / 4));
  EXPECT_EQ(rows[1], "1678937273.000000001 3 -4 0 0 0 0 1");  // NaN yaw written as 0
  EXPECT_TRUE(testing::CheckOutputFile(dir + "/trajectory.tum").empty());
  EXPECT_THROW(WriteTum(dir + "/no/such/dir", "trajectory.tum", t0, {0.0}, {0.0}, {0.0}, {0.0}),
               Error);
}

}  // namespace
}  // namespace nav::output
