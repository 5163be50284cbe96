#include "dem/app/progress_table.hpp"

#include "dem/io/progress_columns.hpp"

#include <cmath>
#include <cstdio>

namespace dem {

namespace {

struct ColumnFormat {
  const char* header;
  int width;
  const char* format;  ///< printf format of the value; nullptr: formatted by its column's code
};

const std::array<ColumnFormat, kColCount>& formats() {
  static const std::array<ColumnFormat, kColCount> f = {{{"step", 11, "%.0f"},
                                                         {"time_s", 12, "%.5e"},
                                                         {"dt_s", 10, "%.3e"},
                                                         {"wall_s", 9, "%.1f"},
                                                         {"steps/s", 9, "%.1f"},
                                                         {"ETA", 10, nullptr},
                                                         {"cycle", 6, "%.0f"},
                                                         {"settl_mm", 9, "%.4f"},
                                                         {"E_kin_J", 11, "%.4e"},
                                                         {"residual", 9, "%.2e"},
                                                         {"contacts", 9, "%.0f"},
                                                         {"bonds", 8, "%.0f"}}};
  return f;
}

}  // namespace

static_assert(io::kProgressColumnNames.size() == kColCount, "one option name per progress column");

const std::array<const char*, kColCount>& progress_column_names() { return io::kProgressColumnNames; }

std::string format_hms(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "-";
  const long long s = (long long)std::llround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

std::string ProgressTable::header() const {
  std::string out;
  for (unsigned c = 0; c < kColCount; ++c) {
    if (!has((ProgressColumn)c)) continue;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%*s", formats()[c].width, formats()[c].header);
    out += out.empty() ? buf : std::string(" ") + buf;
  }
  return out;
}

std::string ProgressTable::row(const std::array<double, kColCount>& values, bool eta_is_bound) const {
  std::string out;
  for (unsigned c = 0; c < kColCount; ++c) {
    if (!has((ProgressColumn)c)) continue;
    const ColumnFormat& f = formats()[c];
    std::string text;
    if (c == kColEta) {
      text = format_hms(values[c]);
      if (eta_is_bound && text != "-") text = "<" + text;
    } else if (std::isnan(values[c])) {
      text = "-";
    } else {
      char buf[48];
      std::snprintf(buf, sizeof buf, f.format, values[c]);
      text = buf;
    }
    char cell[64];
    std::snprintf(cell, sizeof cell, "%*s", f.width, text.c_str());
    out += out.empty() ? cell : std::string(" ") + cell;
  }
  return out;
}

}  // namespace dem
