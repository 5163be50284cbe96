#include "dem/io/options_files.hpp"

#include <climits>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace dem::io {

namespace {

struct Include {
  std::string canonical;  ///< realpath of the file
  std::string shown;      ///< as it was written
};

/// Depth-first through the -options_file tokens of `path`; `chain` holds the files being read.
/// Returns the message of the first loop found, which names the line that closes it.
std::string follow(const std::string& path, std::vector<Include>& chain) {
  char resolved[PATH_MAX];
  if (!realpath(path.c_str(), resolved)) return "";  // missing: PETSc reports it
  std::ifstream in(resolved);
  if (!in) return "";
  chain.push_back({resolved, path});
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line.substr(0, line.find('#')));
    std::string word, next;
    while (words >> word) {
      if (word != "-options_file" || !(words >> next)) continue;
      char target[PATH_MAX];
      const bool exists = realpath(next.c_str(), target) != nullptr;
      for (std::size_t k = 0; exists && k < chain.size(); ++k)
        if (chain[k].canonical == target) {
          std::string loop;
          for (std::size_t j = k; j < chain.size(); ++j) loop += "'" + chain[j].shown + "' -> ";
          return "options file '" + next + "' includes itself: " + loop + "'" + next + "' (line " + std::to_string(number) +
                 " of '" + path + "')";
        }
      const std::string found = follow(next, chain);
      if (!found.empty()) return found;
    }
  }
  chain.pop_back();
  return "";
}

}  // namespace

std::string options_file_cycle(int argc, const char* const* argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) != "-options_file") continue;
    std::vector<Include> chain;
    const std::string loop = follow(argv[i + 1], chain);
    if (!loop.empty()) return loop;
  }
  return "";
}

}  // namespace dem::io
