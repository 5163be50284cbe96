#pragma once
/*
 * Options files before PETSc reads them. PETSc opens each `-options_file` when it meets it, also
 * inside another options file, and a file that includes itself (directly, or through others)
 * recurses until the stack overflows (signal 11). The chains are therefore followed here first,
 * from the command line, before PetscInitialize.
 */
#include <string>

namespace dem::io {

/// Empty if no options file reached from the command line includes itself; otherwise a message
/// naming the loop ("a.opts -> b.opts -> a.opts") and the line that closes it. Files that cannot be
/// opened are left to PETSc, which names them.
std::string options_file_cycle(int argc, const char* const* argv);

}  // namespace dem::io
