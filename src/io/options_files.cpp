#include "dem/io/options_files.hpp"

#include <cctype>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <strings.h>
#include <sys/stat.h>
#include <vector>

namespace dem::io {

namespace {

/// A line's tokens as PETSc reads them: '#' starts a comment, tabs and CRs are blanks.
std::vector<std::string> option_file_tokens(const std::string& line) {
  std::string text = line.substr(0, line.find('#'));
  for (char& c : text)
    if (c == '\t' || c == '\r') c = ' ';
  std::istringstream words(text);
  std::vector<std::string> tokens;
  for (std::string word; words >> word;) tokens.push_back(word);
  return tokens;
}

/// PetscOptionsValidKey: '-' or '--', a letter, and not a number such as -inf.
bool valid_key(const std::string& key) {
  if (key.size() < 2 || key[0] != '-') return false;
  const std::size_t first = key[1] == '-' ? 2 : 1;
  if (first >= key.size() || !std::isalpha((unsigned char)key[first])) return false;
  char* end = nullptr;
  const char* start = key.c_str() + (first - 1);
  std::strtod(start, &end);
  return end == start || *end == '_' || std::isalnum((unsigned char)*end);
}

struct Include {
  std::string canonical;  ///< realpath of the file
  std::string shown;      ///< as it was written
};

/// Depth-first through the -options_file tokens of `path`; `chain` holds the files being read.
/// Returns the message of the first loop found, which names the line that closes it.
std::string follow(const std::string& path, std::vector<Include>& chain) {
  char resolved[PATH_MAX];
  const std::string from = chain.empty() ? "" : " (named in '" + chain.back().shown + "')";
  if (!realpath(path.c_str(), resolved)) return "cannot open '" + path + "'" + from + ": no such file";
  struct stat info = {};
  if (stat(resolved, &info) != 0 || !S_ISREG(info.st_mode)) return "'" + path + "'" + from + " is not a regular file";
  std::ifstream in(resolved);
  if (!in) return "cannot open '" + path + "'" + from + ": not readable";
  chain.push_back({resolved, path});
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = "'" + path + "' line " + std::to_string(number) + ": ";
    // PETSc reads a line as a C string: a NUL would silently join it with the next one.
    for (const char c : line)
      if ((unsigned char)c < 0x20 && c != '\t' && c != '\r') {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02x", (unsigned)(unsigned char)c);
        return where + "a control byte " + code + " (binary data in an options file?)";
      }
    const std::vector<std::string> tokens = option_file_tokens(line);
    if (tokens.empty()) continue;
    // PETSc's rules (PetscOptionsInsertFilePetsc): an option and at most one value, or 'alias' and
    // two options; it stops inside PetscInitialize otherwise, with exit code 62 and a trace back.
    const bool alias = strcasecmp(tokens[0].c_str(), "alias") == 0;
    if (!alias && !valid_key(tokens[0]))
      return where + "a line must start with an option name (-name), found '" + tokens[0] + "'";
    if (alias && (tokens.size() < 3 || !valid_key(tokens[1]) || !valid_key(tokens[2])))
      return where + "'alias' needs two option names";
    if (!alias && tokens.size() >= 2 && valid_key(tokens[1]))
      return where + "two options on one line ('" + tokens[0] + "' and '" + tokens[1] + "'): one per line";
    if (tokens.size() > (alias ? 3u : 2u))
      return where + "'" + tokens[alias ? 3 : 2] + "' after the value of " + tokens[alias ? 1 : 0] +
             " (one option and one value per line; a list is written without spaces, a,b,c)";
    if (tokens[0] != "-options_file" || tokens.size() < 2) continue;
    const std::string& next = tokens[1];
    {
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

std::string options_file_problem(int argc, const char* const* argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) != "-options_file") continue;
    std::vector<Include> chain;
    const std::string loop = follow(argv[i + 1], chain);
    if (!loop.empty()) return loop;
  }
  return "";
}

}  // namespace dem::io
