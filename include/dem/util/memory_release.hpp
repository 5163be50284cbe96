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
 *
 * The threshold is fixed rather than glibc's dynamic one: blocks of 8 MB and more (a big scene's
 * lists and histories, whose page faults are small beside the work that fills them) are mapped and
 * returned on free; smaller ones stay in the heap and are reused by the next rebuild. With the
 * dynamic threshold the stone box's rebuilds mapped their few-MB lists afresh each time: 127
 * rebuilds on 2 ranks took 1.11-1.17 s instead of 0.96 s. S2's peak is 98 MB with it, 103 MB with
 * this one.
 */
#include <malloc.h>

namespace dem {

/// Blocks of 8 MB and more are mapped and unmapped on free; the heap's top is trimmed above 16 MB.
inline void release_freed_memory_to_the_system() {
  constexpr int kGlibcDefaultMmapMax = 65536;
  mallopt(M_MMAP_MAX, kGlibcDefaultMmapMax);
  mallopt(M_MMAP_THRESHOLD, 8 << 20);
  mallopt(M_TRIM_THRESHOLD, 16 << 20);
}

}  // namespace dem
