#include "dem/io/option_values.hpp"

#include "dem/util/error.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace dem::io {

namespace {
/// The option's text as given (PETSc parses it next); `given` false when it is absent.
PetscErrorCode raw_value(const std::string& name, std::string& raw, PetscBool& given) {
  PetscFunctionBeginUser;
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, name.c_str(), buf, sizeof buf, &given));
  raw = buf;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Whether `word` is a whole value of `kind` as PETSc reads it (a PETSc parse error would end the
/// run with an MPI abort and a code of its own, not with a message naming the option).
}  // namespace

bool parses_as(const std::string& word, ValueKind kind) {
  if (word.empty()) return false;
  const char* p = word.c_str();
  char* end = nullptr;
  switch (kind) {
    case ValueKind::Int: (void)std::strtoll(p, &end, 10); return *end == '\0';
    case ValueKind::Real: (void)std::strtod(p, &end); return *end == '\0';
    case ValueKind::Bool: {
      std::string w;
      for (char c : word) w += (char)std::tolower((unsigned char)c);
      for (const char* t : {"true", "false", "yes", "no", "on", "off", "1", "0"})
        if (w == t) return true;
      return false;
    }
  }
  return false;
}

/// Refuse, collectively and naming the option and value, a value PETSc would not parse, or a list
/// of other than `count` values (count 0: a single value; an empty bool is a flag: true).
PetscErrorCode check_value_text(MPI_Comm comm, const std::string& name, ValueKind kind, int count) {
  PetscFunctionBeginUser;
  std::string raw;
  PetscBool given = PETSC_FALSE;
  PetscCall(raw_value(name, raw, given));
  if (!given || (kind == ValueKind::Bool && raw.empty())) PetscFunctionReturn(PETSC_SUCCESS);
  const char* what = kind == ValueKind::Int ? "an integer" : kind == ValueKind::Real ? "a number" : "true or false";
  if (count == 0) {
    DEM_CHECK_COLLECTIVE(parses_as(raw, kind), comm, "Option %s: '%s' is not %s", name.c_str(), raw.c_str(), what);
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  int n = 0;
  std::size_t at = 0;
  while (at <= raw.size()) {
    const std::size_t comma = std::min(raw.find(',', at), raw.size());
    const std::string word = raw.substr(at, comma - at);
    ++n;
    DEM_CHECK_COLLECTIVE(parses_as(word, kind), comm, "Option %s %s: value %d, '%s', is not %s", name.c_str(), raw.c_str(), n,
                         word.c_str(), what);
    at = comma + 1;
  }
  DEM_CHECK_COLLECTIVE(n == count, comm, "Option %s %s: needs %d comma-separated values, got %d", name.c_str(), raw.c_str(), count, n);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
