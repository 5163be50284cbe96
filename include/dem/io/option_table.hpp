#pragma once
/*
 * The table of every option ballast_dem reads, filled by the code that reads them
 * (src/io/options.cpp): each read helper records the option's name, the default the struct held
 * before reading, its unit, meaning and valid range. -help shows the same text (the help string of
 * each option carries unit and range), and `ballast_dem -options_markdown FILE` writes the table as
 * the Markdown blocks between the "generated" markers of docs/options.md, so the reference cannot
 * drift from the code (mpi_tests/unit/test_options_doc.cpp fails when it does).
 */
#include <mpi.h>
#include <petscsys.h>

#include <string>
#include <vector>

namespace dem::io {

/// What the code says about one option where it reads it, in the order of the Markdown columns
/// (the default comes from the struct): {name, unit, meaning, valid range}.
struct OptionDoc {
  std::string name;   ///< "-contact_kn"
  std::string unit;   ///< "N/m"; empty: none
  std::string help;   ///< what it means (plain text with `code` spans; shown by -help as well)
  std::string range;  ///< what the code accepts; empty: not checked

  /// The module the option belongs to: its name's prefix up to the first '_' ("contact_").
  std::string section() const;
  /// The help string PETSc prints with -help: meaning, [unit], range.
  std::string petsc_help() const;
};

/// One option as recorded while reading.
struct OptionEntry : OptionDoc {
  std::string default_value;  ///< Markdown text of the value the struct held before reading
};

class OptionTable {
 public:
  /// Record an option as it is read. Later records of the same name are ignored: PETSc may run an
  /// options block more than once, and by then the struct holds the value read, not the default.
  void add(OptionEntry entry);
  const std::vector<OptionEntry>& entries() const { return entries_; }
  const OptionEntry* find(const std::string& name) const;
  /// Sections in the order their first option was read.
  std::vector<std::string> sections() const;
  /// One section's table with its markers (the text docs/options.md holds for it).
  std::string markdown_block(const std::string& section) const;
  /// Every section's block, separated by blank lines.
  std::string markdown() const;

 private:
  std::vector<OptionEntry> entries_;
};

/// The marker lines around a section's generated table.
std::string generated_begin_marker(const std::string& section);
std::string generated_end_marker(const std::string& section);

/// Markdown table cells of one row: the separators are the '|' not escaped as "\|".
std::vector<std::string> markdown_cells(const std::string& row);
/// A cell's text as written in the table: '|' escaped, so that a cell never splits.
std::string markdown_cell(const std::string& text);

/// An option row found between generated markers of a document.
struct DocumentedOption {
  std::string section;
  OptionEntry entry;  ///< its cells, unescaped; default_value as written
};
/// The rows of every generated block of `doc` (the header rows left out).
std::vector<DocumentedOption> documented_options(const std::string& doc);
/// The sections that have a generated block in `doc`, in order.
std::vector<std::string> documented_sections(const std::string& doc);

/// `doc` with the text between each section's markers replaced by the table's block. Sections of
/// the table without markers in `doc` go to `missing`, blocks of `doc` whose section has no option
/// in the table to `stale` (both are left as they are).
std::string splice_generated_blocks(const std::string& doc, const OptionTable& table, std::vector<std::string>& missing,
                                    std::vector<std::string>& stale);

/// -options_markdown FILE (collective; rank 0 writes): a FILE with generated blocks gets them
/// replaced (its prose stays, as for docs/options.md); a new FILE gets the blocks alone. An
/// existing FILE without blocks, or with blocks missing or stale, is an error naming them.
PetscErrorCode write_options_markdown(MPI_Comm comm, const OptionTable& table, const std::string& path);

}  // namespace dem::io
