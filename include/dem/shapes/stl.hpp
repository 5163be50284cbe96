#pragma once
/*
 * STL import and export of stone surfaces (issue 4: laser-scanned stones come as STL).
 *
 * STL stores every triangle with its own three vertices, so a reader must weld the copies back into
 * shared vertices before the mesh can be checked for closure or used for mass properties. Both
 * flavours are read:
 * - binary: 80-byte header, uint32 triangle count n, then n records of 50 bytes (normal, three
 *   vertices as little-endian float32, uint16 attribute). The file size must be 84 + 50 n exactly.
 * - ASCII: "solid name", then per facet "facet normal nx ny nz", "outer loop", three
 *   "vertex x y z", "endloop", "endfacet"; "endsolid name". Keywords are case-insensitive; several
 *   solids in one file are joined.
 * The flavour is detected from the content, not the file name: a file whose size matches its
 * binary triangle count is binary (binary headers may begin with "solid" too), otherwise a file
 * that begins with "solid" is ASCII. Facet normals are ignored: orientation comes from the vertex
 * order (counter-clockwise seen from outside), which validate_mesh checks.
 *
 * Errors are returned as false plus a message that names the file and the reason, e.g.
 * "stones/a.stl: binary STL truncated: header says 12 triangles, file holds 7",
 * "stones/a.stl: line 14: expected 'vertex x y z', found 'vertx 1 0 0'",
 * "stones/a.stl: mesh is not closed: edge (3,7) has 1 triangle". Nothing throws. No MPI or PETSc.
 */
#include "dem/shapes/mesh.hpp"

#include <string>

namespace dem::shapes {

struct StlReadOptions {
  /// Vertices closer than this fraction of the bounding-box diagonal are welded into one (the first
  /// one read keeps its coordinates). Exported meshes repeat shared vertices bit for bit, so any
  /// small value works; 1e-9 also absorbs float32 round-off of a mesh written in doubles.
  double weld_tolerance = 1e-9;
  /// Run validate_mesh on the welded mesh and fail if it does not bound a solid.
  bool validate = true;
};

/// What the reader found, for reports.
struct StlReadInfo {
  bool binary = false;
  std::size_t facets_read = 0;       ///< triangles in the file
  std::size_t facets_collapsed = 0;  ///< dropped because welding merged two of their vertices
  std::string header;                ///< binary: the 80-byte header (up to its first NUL); ASCII: the solid name
};

/// Read an ASCII or binary STL file into `mesh` (vertices welded). On failure returns false and sets
/// `error` to "<path>: <reason>"; `mesh` is then unspecified.
bool read_stl(const std::string& path, TriangleMesh& mesh, std::string& error, const StlReadOptions& options = {},
              StlReadInfo* info = nullptr);

/// Write `mesh` as a binary STL (coordinates rounded to float32, facet normals from the vertex order).
/// `header` goes into the 80-byte header, truncated; it must not begin with "solid" (ASCII readers
/// would be confused), so such a header is prefixed with "binary ".
bool write_stl_binary(const std::string& path, const TriangleMesh& mesh, std::string& error,
                      const std::string& header = "ballastdem binary STL");

}  // namespace dem::shapes
