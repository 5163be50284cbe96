// The progress table's formatting (app/progress_table.hpp): columns chosen by bit, aligned under
// their header, '-' for what is not known, h:mm:ss ETAs, and the option's names in table order.
#include "dem/app/progress_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}

}  // namespace

TEST(ProgressTable, HmsFormat) {
  EXPECT_EQ(dem::format_hms(0.0), "0:00:00");
  EXPECT_EQ(dem::format_hms(59.6), "0:01:00");
  EXPECT_EQ(dem::format_hms(3725.0), "1:02:05");
  EXPECT_EQ(dem::format_hms(90000.0), "25:00:00");  // hours go past a day
  EXPECT_EQ(dem::format_hms(-1.0), "-");
  EXPECT_EQ(dem::format_hms(std::numeric_limits<double>::infinity()), "-");
}

TEST(ProgressTable, ColumnsAlignUnderTheirHeader) {
  using namespace dem;
  const unsigned cols = (1u << kColStep) | (1u << kColTime) | (1u << kColRate) | (1u << kColEta) | (1u << kColBonds);
  const ProgressTable t(cols);
  const std::string head = t.header();
  EXPECT_EQ(words(head), (std::vector<std::string>{"step", "time_s", "steps/s", "ETA", "bonds"}));
  std::array<double, kColCount> v;
  v.fill(std::nan(""));
  v[kColStep] = 1516743;
  v[kColTime] = 2.40141681;
  v[kColRate] = 1432.46;
  v[kColEta] = 3725.0;
  const std::string row = t.row(v, false);
  EXPECT_EQ(words(row), (std::vector<std::string>{"1516743", "2.40142e+00", "1432.5", "1:02:05", "-"}));
  EXPECT_EQ(row.size(), head.size()) << "a row is as wide as the header:\n" << head << "\n" << row;
  // Each value ends where its header ends (right-aligned columns).
  for (const char* name : {"step", "time_s", "steps/s", "ETA", "bonds"}) {
    const std::size_t end = head.find(name) + std::string(name).size();
    EXPECT_NE(row[end - 1], ' ') << name;
    EXPECT_TRUE(end == row.size() || row[end] == ' ') << name;
  }
  EXPECT_EQ(words(t.row(v, true))[3], "<1:02:05") << "an upper bound (the run may stop at rest)";
}

TEST(ProgressTable, OptionNamesInTableOrder) {
  using namespace dem;
  const auto& n = progress_column_names();
  EXPECT_STREQ(n[kColStep], "step");
  EXPECT_STREQ(n[kColEta], "eta");
  EXPECT_STREQ(n[kColSettlement], "settlement");
  EXPECT_STREQ(n[kColBonds], "bonds");
  EXPECT_EQ(ProgressTable(0).header(), "");
}
