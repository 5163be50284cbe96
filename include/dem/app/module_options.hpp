#pragma once
/*
 * Reading a run's options: the engine's own sections (io/options.hpp) and each module's section,
 * read by the module's own file. Every option read is recorded in one OptionTable, so -help, the
 * unknown-option check and docs/options.md come from the same code whether or not a scene builds
 * the module (the options are read before any module exists).
 */
#include "dem/io/option_readers.hpp"
#include "dem/io/options.hpp"

namespace dem {

/// Read every option of a run (collective): the engine's sections, then the modules'. Checks
/// values and names the option in errors.
PetscErrorCode read_run_options(MPI_Comm comm, io::RunOptions& opt);
/// The same, recording every option read (with the default `opt` held before) in `table`.
PetscErrorCode read_run_options(MPI_Comm comm, io::RunOptions& opt, io::OptionTable& table);

/// The options every sleeper body has, read once for the box test's sleeper (-sleeper_*) and for
/// each sleeper of a track (-track_sleeper_*), so that the two families cannot drift apart. The
/// families differ only in their prefix, their defaults (the structs') and what mass 0 means.
struct SleeperBody {
  const char* prefix;          ///< "-sleeper_" or "-track_sleeper_"
  const char* zero_mass;       ///< what mass 0 makes the sleeper, in error messages: "infinite", "fixed"
  const char* zero_mass_note;  ///< and how it moves then
  Vec3& size;
  double& mass;
  std::string& free;
  Vec3& force;
};

/// Read (and check) one sleeper body's options under its prefix (modules/sleeper_options.cpp).
PetscErrorCode sleeper_body_options(const io::Reader& in, const SleeperBody& s);
PetscErrorCode check_sleeper_body(MPI_Comm comm, const SleeperBody& s);

// The modules' option sections, one file each beside its module (src/app/modules/<x>_options.cpp,
// as a PETSc object's XSetFromOptions): read_run_options reads the engine's own sections
// (io::read_engine_options) and then these, in the order -help and docs/options.md list them. A
// reader fills its module's struct of io::RunOptions and checks its values; one given the whole
// io::RunOptions also checks what its options need of the sections read before it.
/// -contact_*: the law of the PairContacts and WallContacts modules (modules/contact_options.cpp); k_n and
/// k_s come back divided by -contact_pebbles_per_stone_contact.
PetscErrorCode read_contact_options(MPI_Comm comm, io::OptionTable& table, phys::ContactLaw& c, double& pebbles_per_stone_contact);
/// -sleeper_*: the box test's sleeper (app/walls.cpp) and the SleeperReport module's bins (modules/sleeper_options.cpp).
PetscErrorCode read_sleeper_options(MPI_Comm comm, io::OptionTable& table, io::SleeperOptions& s);
/// -train_*: the LoadCase module (modules/train_options.cpp).
PetscErrorCode read_train_options(MPI_Comm comm, io::OptionTable& table, io::TrainOptions& train);
/// -track_*: a track section (app/track.hpp), checked against the box, the sleeper and the train (modules/track_options.cpp).
PetscErrorCode read_track_options(MPI_Comm comm, io::OptionTable& table, io::RunOptions& o);
/// -bond_*, -glue_*: the GlueBonds module, checked against the train for `-bond_create cycles` (modules/glue_options.cpp).
PetscErrorCode read_glue_options(MPI_Comm comm, io::OptionTable& table, io::RunOptions& o);
/// -fix_*, -move_*, -load_*: the BodyGroups module (modules/body_group_options.cpp), read at the end of read_options.
PetscErrorCode read_body_group_options(MPI_Comm comm, io::OptionTable& table, io::BodyGroupOptions& g);

}  // namespace dem
