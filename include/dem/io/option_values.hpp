#pragma once
/*
 * The text of an option's value checked before PETSc parses it (issue 20): a value PETSc cannot
 * read ends the run with an MPI abort and PETSc's own code, and PETSc's list readers take the first
 * values of a longer list silently. Refused here, collectively, naming the option and the value.
 */
#include <petscsys.h>

#include <string>

namespace dem::io {

enum class ValueKind { Int, Real, Bool };

/// Whether `word` is a whole value of `kind` as PETSc reads it.
bool parses_as(const std::string& word, ValueKind kind);

/// Refuse a value of option `name` that is not of `kind`, or a list of other than `count` values
/// (count 0: a single value; an empty bool is a flag: true). Collective (the options are the same
/// on every rank).
PetscErrorCode check_value_text(MPI_Comm comm, const std::string& name, ValueKind kind, int count = 0);

}  // namespace dem::io
