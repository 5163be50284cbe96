#pragma once
/*
 * Freed memory goes back to the system.
 *
 * Debian's PETSc links SuperLU_DIST, whose CombBLAS sets mallopt(M_MMAP_MAX, 0) in a static
 * initializer: from then on glibc serves every block from the brk heap, whose freed middle is
 * never returned. A rebuild's transients (history records, candidate pairs, the new lists) then
 * stayed resident for the rest of the run: S2 on 1 rank held 123 MB where its live heap peaks at
 * 75 MB and sits at 51 MB between rebuilds (docs/benchmarks.md, ninth session). Every executable
 * linked with PETSc calls this first thing in main, after the static initializers have run
 * (test_neighbor_search's RebuildMemory test fails without it).
 */
#include <malloc.h>

namespace dem {

/// glibc's default: blocks above the (dynamic) mmap threshold are mapped and unmapped on free.
inline void release_freed_memory_to_the_system() {
  constexpr int kGlibcDefaultMmapMax = 65536;
  mallopt(M_MMAP_MAX, kGlibcDefaultMmapMax);
}

}  // namespace dem
