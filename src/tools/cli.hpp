#pragma once
// Command-line helpers of the serial tools (ballast_bed, ballast_track): lengths in metres or with
// the suffix mm, the one error format "<tool>: <option>: bad value '<v>' (<expected>)", exit 2, and
// a report written under a temporary name so that a crash never leaves half of it.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace dem::cli {

/// Writes text to path via path.tmp and a rename; false (with errno set) if any step fails.
inline bool write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return false;
  const bool written = std::fputs(text.c_str(), f) >= 0;
  return std::fclose(f) == 0 && written && std::rename(tmp.c_str(), path.c_str()) == 0;
}

/// A tool's Markdown report: each line printed as it comes and kept, then written to a file.
class Report {
 public:
  void add(const char* line) {
    text_ += line;
    std::fputs(line, stdout);
    std::fflush(stdout);
  }
  /// Writes the report to `path` (nothing if empty); the exit code (1 with a message naming the
  /// file if it cannot be written).
  int finish(const char* tool, const std::string& path) const {
    if (path.empty() || write_text_file(path, text_)) return 0;
    std::fprintf(stderr, "%s: cannot write '%s'\n", tool, path.c_str());
    return 1;
  }

 private:
  std::string text_;
};

[[noreturn]] inline void bad_value(const char* tool, const char* name, const std::string& v, const char* expected) {
  std::fprintf(stderr, "%s: %s: bad value '%s' (%s)\n", tool, name, v.c_str(), expected);
  std::exit(2);
}

/// A length in metres, or in millimetres with the suffix "mm" (a trailing "m" is accepted).
inline bool parse_length(const std::string& text, double& x) {
  std::string t = text;
  double unit = 1.0;
  if (t.size() > 2 && t.compare(t.size() - 2, 2, "mm") == 0) {
    unit = 1e-3;
    t.resize(t.size() - 2);
  } else if (t.size() > 1 && t.back() == 'm') {
    t.resize(t.size() - 1);
  }
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end) * unit;
  return !t.empty() && end == t.c_str() + t.size() && std::isfinite(x);
}

/// The comma-separated fields of s (an empty field stays, so "1,,2" has three).
inline std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = s.find(',', b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

}  // namespace dem::cli
