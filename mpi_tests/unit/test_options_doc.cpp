// docs/options.md against the code: its generated tables must be what the code reads now (no
// option read but undocumented, documented but not read, or with another default, unit, meaning
// or range), and every option named in the docs, the input files and the scripts must exist.
// Regenerate the tables with `build/ballast_dem -options_markdown docs/options.md`.
#include "dem/io/option_table.hpp"
#include "dem/app/module_options.hpp"
#include "dem/io/options.hpp"
#include "../test_util.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using dem::io::OptionEntry;
using dem::io::OptionTable;

const fs::path kSource = DEM_SOURCE_DIR;
const char* const kRegenerate = "regenerate with: build/ballast_dem -options_markdown docs/options.md";

/// The table the binary writes: every option read, with the defaults of fresh structs.
OptionTable code_table() {
  dem::test::set_options("");
  OptionTable table;
  std::string markdown_file;
  dem::io::RunOptions o;
  EXPECT_EQ(dem::io::read_markdown_request(PETSC_COMM_WORLD, table, markdown_file), 0);
  EXPECT_EQ(dem::read_run_options(PETSC_COMM_WORLD, o, table), 0);
  return table;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream all;
  all << in.rdbuf();
  return all.str();
}

std::string bullets(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += "\n  " + l;
  return out;
}

TEST(OptionsDoc, GeneratedTablesMatchTheCode) {
  const OptionTable table = code_table();
  ASSERT_GT(table.entries().size(), 100u);
  const std::string doc = read_text(kSource / "docs/options.md");
  ASSERT_FALSE(doc.empty()) << "cannot read docs/options.md";

  std::map<std::string, OptionEntry> documented;
  std::map<std::string, std::string> documented_in;
  std::vector<std::string> twice, not_read, undocumented, differ;
  for (const dem::io::DocumentedOption& d : dem::io::documented_options(doc)) {
    if (documented.count(d.entry.name)) twice.push_back(d.entry.name);
    documented[d.entry.name] = d.entry;
    documented_in[d.entry.name] = d.section;
    if (!table.find(d.entry.name)) not_read.push_back(d.entry.name + " (in the " + d.section + " table)");
  }
  for (const OptionEntry& e : table.entries()) {
    const auto it = documented.find(e.name);
    if (it == documented.end()) {
      undocumented.push_back(e.name + " (section " + e.section() + ")");
      continue;
    }
    const OptionEntry& d = it->second;
    auto compare = [&](const char* what, const std::string& in_doc, const std::string& in_code) {
      if (in_doc != in_code) differ.push_back(e.name + " " + what + ": docs '" + in_doc + "', code '" + in_code + "'");
    };
    compare("section", documented_in[e.name], e.section());
    compare("default", d.default_value, e.default_value);
    compare("unit", d.unit, e.unit);
    compare("meaning", d.help, e.help);
    compare("valid range", d.range, e.range);
  }
  EXPECT_TRUE(undocumented.empty()) << "read by the code but not in docs/options.md:" << bullets(undocumented) << "\n" << kRegenerate;
  EXPECT_TRUE(not_read.empty()) << "in docs/options.md but read by no code:" << bullets(not_read) << "\n" << kRegenerate;
  EXPECT_TRUE(differ.empty()) << "docs/options.md differs from the code:" << bullets(differ) << "\n" << kRegenerate;
  EXPECT_TRUE(twice.empty()) << "documented twice:" << bullets(twice);

  // Whatever the rows hold, the generated text must be byte for byte what the binary writes
  // (order of the rows, header, markers).
  std::vector<std::string> missing, stale;
  const std::string regenerated = dem::io::splice_generated_blocks(doc, table, missing, stale);
  EXPECT_TRUE(missing.empty()) << "sections without markers in docs/options.md:" << bullets(missing);
  EXPECT_TRUE(stale.empty()) << "generated blocks of sections no option has:" << bullets(stale);
  EXPECT_TRUE(regenerated == doc) << "docs/options.md's generated blocks are not what the code writes; " << kRegenerate;
}

/// Single-dash names that are PETSc's (docs/options.md, "PETSc options we rely on"), or a
/// misspelling the docs show on purpose.
const std::set<std::string> kPetscOptions = {"-help", "-info", "-log_view", "-options_file", "-options_left"};
const std::set<std::string> kMisspelledOnPurpose = {"-log_veiw"};

bool name_char(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; }

/// The option-like names in `text`: "-name" not glued to a word or a dash before it, nor to a dash
/// after it (compiler flags such as -ffp-contract), with an underscore (every option of ours has
/// one, the scripts' and tools' own short flags -n, -t have none) or one of PETSc's. A trailing '*'
/// (as in `-track_*`) makes it a prefix, returned with the '*'.
std::vector<std::string> option_names_in(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t k = 0; k + 1 < text.size(); ++k) {
    if (text[k] != '-' || !(text[k + 1] >= 'a' && text[k + 1] <= 'z')) continue;
    if (k > 0 && (name_char(text[k - 1]) || (text[k - 1] >= 'A' && text[k - 1] <= 'Z') || text[k - 1] == '-')) continue;
    std::size_t e = k + 1;
    while (e < text.size() && name_char(text[e])) ++e;
    if (e < text.size() && (text[e] == '-' || (text[e] >= 'A' && text[e] <= 'Z'))) continue;
    std::string name = text.substr(k, e - k);
    if (name.find('_') == std::string::npos && !kPetscOptions.count(name)) continue;
    if (e < text.size() && text[e] == '*') name += '*';
    out.push_back(name);
    k = e - 1;
  }
  return out;
}

/// What of a Markdown file names options: code spans and fenced code blocks.
std::vector<std::string> markdown_code(const std::string& doc) {
  std::vector<std::string> lines, code;
  std::istringstream in(doc);
  std::string line;
  bool fenced = false;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      fenced = !fenced;
      continue;
    }
    if (fenced) {
      code.push_back(line);
      continue;
    }
    std::size_t open = line.find('`');
    while (open != std::string::npos) {
      const std::size_t close = line.find('`', open + 1);
      if (close == std::string::npos) break;
      code.push_back(line.substr(open + 1, close - open - 1));
      open = line.find('`', close + 1);
    }
  }
  return code;
}

TEST(OptionsDoc, EveryOptionNamedInDocsInputsAndScriptsIsRead) {
  const OptionTable table = code_table();
  auto known = [&](const std::string& name) {
    if (kPetscOptions.count(name) || kMisspelledOnPurpose.count(name)) return true;
    if (name.back() != '*') return table.find(name) != nullptr;
    const std::string prefix = name.substr(0, name.size() - 1);
    for (const OptionEntry& e : table.entries())
      if (e.name.rfind(prefix, 0) == 0) return true;
    return false;
  };
  std::vector<fs::path> markdown = {kSource / "README.md"}, plain;
  for (const auto& f : fs::directory_iterator(kSource / "docs"))
    if (f.path().extension() == ".md") markdown.push_back(f.path());
  for (const auto& f : fs::recursive_directory_iterator(kSource / "inputs"))
    if (f.path().extension() == ".opts") plain.push_back(f.path());
  for (const auto& f : fs::directory_iterator(kSource / "scripts"))
    if (f.path().extension() == ".sh") plain.push_back(f.path());

  std::vector<std::string> unknown;
  std::size_t names_seen = 0;
  auto scan = [&](const fs::path& file, const std::vector<std::string>& pieces) {
    for (const std::string& piece : pieces)
      for (const std::string& name : option_names_in(piece)) {
        ++names_seen;
        if (!known(name)) unknown.push_back(fs::relative(file, kSource).string() + ": " + name + "  in: " + piece.substr(0, 100));
      }
  };
  for (const fs::path& f : markdown) scan(f, markdown_code(read_text(f)));
  for (const fs::path& f : plain) {
    std::vector<std::string> lines;
    std::istringstream in(read_text(f));
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    scan(f, lines);
  }
  EXPECT_GT(names_seen, 200u) << "the scan found almost no option names: is DEM_SOURCE_DIR right? " << kSource;
  EXPECT_TRUE(unknown.empty()) << "option names that ballast_dem does not read (misspelled, renamed or removed?):" << bullets(unknown);
}

TEST(OptionsDoc, NameScanFindsOptionsButNotOtherFlags) {
  using V = std::vector<std::string>;
  EXPECT_EQ(option_names_in("mpirun -np 2 build/ballast_dem -options_file a.opts -time_steps 5"), (V{"-options_file", "-time_steps"}));
  EXPECT_EQ(option_names_in("-box_lo/-box_hi, the `-track_*` options, -help"), (V{"-box_lo", "-box_hi", "-track_*", "-help"}));
  EXPECT_EQ(option_names_in("--sleeper-size 1 -ffp-contract=off -n 4 x-y_z cmp-equal -Wall_x"), V{});
}

TEST(OptionsDoc, SplicingReportsMissingAndStaleSections) {
  OptionTable table;
  table.add(OptionEntry{{"-a_x", "m", "one | two", ""}, "1"});
  const std::string doc = "intro\n" + dem::io::generated_begin_marker("a_") + "\nold\n" + dem::io::generated_end_marker("a_") + "\n" +
                          dem::io::generated_begin_marker("b_") + "\n" + dem::io::generated_end_marker("b_") + "\nend\n";
  std::vector<std::string> missing, stale;
  const std::string out = dem::io::splice_generated_blocks(doc, table, missing, stale);
  EXPECT_EQ(out, "intro\n" + table.markdown_block("a_") + dem::io::generated_begin_marker("b_") + "\n" + dem::io::generated_end_marker("b_") +
                     "\nend\n");
  EXPECT_TRUE(missing.empty());
  EXPECT_EQ(stale, std::vector<std::string>{"b_"});
  const std::vector<dem::io::DocumentedOption> rows = dem::io::documented_options(out);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].section, "a_");
  EXPECT_EQ(rows[0].entry.help, "one | two");  // the escaped '|' stays in its cell
  EXPECT_EQ(rows[0].entry.range, "");          // "—": not checked
}

}  // namespace
