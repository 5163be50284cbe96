#pragma once
// ballast_partition --checkpoint: the engine's partition of a scene read from a checkpoint (the
// glued stone box after its bonding), per part count, and a strong-scaling projection from
// measured per-item costs (docs/scaling.md, "The stone box at 2-256 ranks").
#include "dem/parallel/halo.hpp"

#include <string>
#include <vector>

namespace dem::tools {

/// Per-item costs of one step on one rank [ns] (docs/scaling.md states where each was measured)
/// and the communication model: a message costs `latency_us` plus its bytes at `bandwidth_gbs`.
struct StepCostModel {
  double stone = 0.0;         ///< one owned stone: kick, drift, free rotation, its pebble rows
  double ghost = 0.0;         ///< one ghost stone: its pebble rows rebuilt after the forward
  double contact = 0.0;       ///< one active pebble contact (pair or wall) evaluated on a rank
  double bond = 0.0;          ///< one ballast-ballast pebble bond evaluated on a rank
  double wall_bond = 0.0;     ///< one ballast-sleeper (sub-)bond
  double latency_us = 0.0;    ///< per message
  double bandwidth_gbs = 0.0; ///< per rank, GB/s
  double forward_bytes = 0.0; ///< bytes per ghost and step (the kForward + kForwardClump fields)
};

/// The parts other than `self` that a body's ghost destinations name, each once (a part's
/// self-images are no traffic). Both studies count ghosts and peers with it.
std::vector<int> other_parts(const std::vector<par::Destination>& dest, int self);

/// How the study partitions: the block grid (the checkpoint's, or one of `span` blocks per halo
/// width over the same domain) and the METIS constraints (as the engine: the ballast-sleeper
/// bonds apart where that pays, par::engine_partition; or the total alone, as before 2026-12-24).
struct StudyPartition {
  int span = 0;                     ///< 0: the checkpoint's grid
  bool single_constraint = false;   ///< the cost model's total alone
};

/// Writes the table to stdout and, if `out` is not empty, to `out` (via a temporary name).
/// Returns the process exit code.
int study_checkpoint(const std::string& path, const std::vector<double>& parts, double skin, const StepCostModel& cost,
                     const StudyPartition& how, const std::string& out);

}  // namespace dem::tools
