#pragma once
/*
 * Options files before PETSc reads them. PETSc opens each `-options_file` when it meets it, also
 * inside another options file, inside PetscInitialize: a file that includes itself (directly, or
 * through others) recurses until the stack overflows (signal 11), and a missing file or a line that
 * does not start with an option name stops it with exit code 62 and a trace back. The chains are
 * therefore followed here first, from the command line, before PetscInitialize.
 */
#include <string>

namespace dem::io {

/// Empty if every options file reached from the command line opens, has lines that start with an
/// option name, and includes no file that includes it again; otherwise the first problem: the
/// file and line, or the loop ("a.opts -> b.opts -> a.opts") and the line that closes it.
std::string options_file_problem(int argc, const char* const* argv);

}  // namespace dem::io
