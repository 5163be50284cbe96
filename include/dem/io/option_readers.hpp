#pragma once
// The typed option readers behind every option section: each reads one PETSc option inside an
// options block, checks the text before PETSc parses it (option_values.hpp), records the option
// with its default, unit, meaning and range in the OptionTable (-help, docs/options.md) and names
// the option and value in its errors. Used by the engine's sections (options.cpp) and by each
// module's own section (src/app/modules/*_options.cpp, app/module_options.hpp).
#include "dem/io/options.hpp"
#include "dem/io/option_values.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace dem::io {

/// What a read helper needs: PETSc's options block (its macros expect the name
/// PetscOptionsObject), the communicator for errors, and the table that records every option read.
struct Reader {
  PetscOptionItems* items;
  MPI_Comm comm;
  OptionTable& table;
};

/// A real as docs/options.md shows it: the shortest text that reads back to the same double;
/// integers below 1e6 without exponent, others as "5e7".
inline std::string format_real(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  if (v == std::floor(v) && std::abs(v) < 1e6) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  const std::size_t e = s.find('e');
  if (e != std::string::npos) s = s.substr(0, e) + "e" + std::to_string(std::atoi(s.c_str() + e + 1));
  return s;
}

template <class T>
inline std::string format_list(const T* values, int n) {
  std::string out;
  for (int k = 0; k < n; ++k) out += (k ? "," : "") + format_real((double)values[k]);
  return out;
}

/// A text default in backticks; an empty one as "(none)".
inline std::string format_text(const std::string& s) { return s.empty() ? "(none)" : "`" + s + "`"; }

inline std::string format_names(const std::vector<const char*>& names) {
  std::string out;
  for (const char* n : names) out += std::string(out.empty() ? "" : ", ") + "`" + n + "`";
  return out;
}

/// Record `doc` with the default the struct holds before reading; returns PETSc's help string.
inline std::string record(const Reader& in, const OptionDoc& doc, std::string default_value) {
  in.table.add(OptionEntry{doc, std::move(default_value)});
  return doc.petsc_help();
}

/// The range the helper itself checks (a list of names, a count of values), followed by what the
/// call site adds.
inline OptionDoc with_range_prefix(OptionDoc doc, const std::string& checked) {
  doc.range = checked + (doc.range.empty() ? "" : "; " + doc.range);
  return doc;
}

inline PetscErrorCode read_string(PetscOptionItems* PetscOptionsObject, const std::string& name, const std::string& help, std::string& s,
                           PetscBool& set) {
  PetscFunctionBeginUser;
  char buf[PETSC_MAX_PATH_LEN];
  PetscCall(PetscOptionsString(name.c_str(), help.c_str(), nullptr, s.c_str(), buf, sizeof buf, &set));
  if (set) s = buf;
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline PetscErrorCode string_option(const Reader& in, const OptionDoc& doc, std::string& s) {
  PetscFunctionBeginUser;
  PetscBool set = PETSC_FALSE;
  PetscCall(read_string(in.items, doc.name, record(in, doc, format_text(s)), s, set));
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline PetscErrorCode bool_option(const Reader& in, OptionDoc doc, PetscBool& b) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  if (doc.range.empty()) doc.range = "bool";
  const std::string help = record(in, doc, b ? "true" : "false");
  PetscCall(check_value_text(in.comm, doc.name, ValueKind::Bool));
  PetscCall(PetscOptionsBool(doc.name.c_str(), help.c_str(), nullptr, b, &b, nullptr));
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class Int>
inline PetscErrorCode int_option(const Reader& in, const OptionDoc& doc, Int& v) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  PetscInt n = (PetscInt)v;
  const std::string help = record(in, doc, std::to_string((long long)v));
  PetscCall(check_value_text(in.comm, doc.name, ValueKind::Int));
  PetscCall(PetscOptionsInt(doc.name.c_str(), help.c_str(), nullptr, n, &n, nullptr));
  v = (Int)n;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A real as given, inf and nan included (the call site checks it); `set` tells whether it was.
inline PetscErrorCode any_real_option(const Reader& in, const OptionDoc& doc, const std::string& default_value, double& v,
                               PetscBool* set = nullptr) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  const std::string help = record(in, doc, default_value);
  PetscCall(check_value_text(in.comm, doc.name, ValueKind::Real));
  PetscCall(PetscOptionsReal(doc.name.c_str(), help.c_str(), nullptr, v, &v, set));
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline PetscErrorCode real_option(const Reader& in, const OptionDoc& doc, double& v) {
  PetscFunctionBeginUser;
  PetscCall(any_real_option(in, doc, format_real(v), v));
  PetscCheck(std::isfinite(v), in.comm, PETSC_ERR_USER_INPUT, "Option %s must be a finite number, got %g", doc.name.c_str(), v);
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Exactly `count` comma-separated reals; any other count is an error naming the option.
inline PetscErrorCode real_list_option(const Reader& in, const OptionDoc& doc, const std::string& default_value, PetscReal* values,
                                PetscInt count, PetscBool* set = nullptr) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  PetscInt n = count;
  PetscBool given = PETSC_FALSE;
  // PETSc's -help shows only a list's first value between <>: the whole default goes in the text.
  const std::string help = record(in, with_range_prefix(doc, std::to_string(count) + " values"), default_value) + "; default: " + default_value;
  PetscCall(check_value_text(in.comm, doc.name, ValueKind::Real, (int)count));
  PetscCall(PetscOptionsRealArray(doc.name.c_str(), help.c_str(), nullptr, values, &n, &given));
  PetscCheck(!given || n == count, in.comm, PETSC_ERR_USER_INPUT, "Option %s needs %d comma-separated values, got %d", doc.name.c_str(),
             (int)count, (int)n);
  for (PetscInt k = 0; given && k < count; ++k)
    PetscCheck(std::isfinite(values[k]), in.comm, PETSC_ERR_USER_INPUT, "Option %s: value %d is not a finite number (inf or nan)",
               doc.name.c_str(), (int)k + 1);
  if (set) *set = given;
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline PetscErrorCode vec3_option(const Reader& in, const OptionDoc& doc, Vec3& v) {
  PetscFunctionBeginUser;
  PetscReal a[3] = {v.x(), v.y(), v.z()};
  PetscCall(real_list_option(in, doc, format_list(a, 3), a, 3));
  v = Vec3(a[0], a[1], a[2]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Exactly N comma-separated integers.
template <class Int, std::size_t N>
inline PetscErrorCode int_list_option(const Reader& in, const OptionDoc& doc, std::array<Int, N>& v) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  PetscInt a[N], n = (PetscInt)N;
  for (std::size_t k = 0; k < N; ++k) a[k] = (PetscInt)v[k];
  PetscBool given = PETSC_FALSE;
  const std::string help =
      record(in, with_range_prefix(doc, std::to_string(N) + " integers"), format_list(a, (int)N)) + "; default: " + format_list(a, (int)N);
  PetscCall(check_value_text(in.comm, doc.name, ValueKind::Int, (int)N));
  PetscCall(PetscOptionsIntArray(doc.name.c_str(), help.c_str(), nullptr, a, &n, &given));
  PetscCheck(!given || n == (PetscInt)N, in.comm, PETSC_ERR_USER_INPUT, "Option %s needs %d comma-separated values, got %d",
             doc.name.c_str(), (int)N, (int)n);
  for (std::size_t k = 0; k < N; ++k) v[k] = (Int)a[k];
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class E>
inline PetscErrorCode enum_option(const Reader& in, const OptionDoc& doc, const std::vector<const char*>& names, E& value) {
  PetscFunctionBeginUser;
  PetscOptionItems* PetscOptionsObject = in.items;
  PetscInt idx = (PetscInt)value;
  PetscBool set = PETSC_FALSE;
  const std::string help = record(in, with_range_prefix(doc, format_names(names)), format_text(names[(int)value]));
  PetscCall(PetscOptionsEList(doc.name.c_str(), help.c_str(), nullptr, names.data(), (PetscInt)names.size(), names[(int)value], &idx, &set));
  if (set) value = (E)idx;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A comma-separated list of names, each one bit of `names`; "all" sets every bit. Errors name the
/// option, the word and the known names.
inline PetscErrorCode bits_option(const Reader& in, const OptionDoc& doc, const std::vector<const char*>& names, unsigned& bits) {
  PetscFunctionBeginUser;
  const unsigned every = (1u << names.size()) - 1u;
  std::string shown;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (bits & (1u << k)) shown += std::string(shown.empty() ? "" : ",") + names[k];
  if ((bits & every) == every) shown = "all";
  const std::string help = record(in, with_range_prefix(doc, "comma list of " + format_names(names) + ", or `all`"), format_text(shown));
  std::string list = shown;  // what -help prints as the default; parsed only if given
  PetscBool set = PETSC_FALSE;
  PetscCall(read_string(in.items, doc.name, help, list, set));
  if (!set || list.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::string known;
  for (const char* n : names) known += std::string(known.empty() ? "" : ", ") + n;
  unsigned out = 0;
  std::size_t at = 0;
  while (at <= list.size()) {
    const std::size_t comma = std::min(list.find(',', at), list.size());
    const std::string word = list.substr(at, comma - at);
    bool found = word == "all";
    if (found) out = every;
    for (std::size_t k = 0; k < names.size() && !found; ++k)
      if (word == names[k]) { out |= 1u << k; found = true; }
    PetscCheck(found, in.comm, PETSC_ERR_USER_INPUT, "Option %s %s: unknown entry '%s' (known: %s, all)", doc.name.c_str(), list.c_str(),
               word.c_str(), known.c_str());
    at = comma + 1;
  }
  bits = out;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
