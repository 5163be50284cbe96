#include "dem/io/xdmf.hpp"

#include "dem/io/hdf5_util.hpp"

#include "dem/io/options.hpp"

#include <cstdio>
#include <sys/stat.h>
#include <utility>

namespace dem::io {

namespace {

std::string snapshot_name(long long step) {
  char name[64];
  std::snprintf(name, sizeof name, "snap_%09lld.h5", step);
  return name;
}

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

/// Writes the XML of one snapshot's grids; `file` is the snapshot's name inside the folder.
class GridWriter {
 public:
  GridWriter(std::FILE* f, std::string file, double time) : f_(f), file_(std::move(file)), time_(time) {}

  void begin(const char* name, const char* topology, long long cells, int nodes_per_cell, const char* connectivity) {
    std::fprintf(f_, "    <Grid Name=\"%s\" GridType=\"Uniform\">\n     <Time Value=\"%.17g\"/>\n", name, time_);
    std::fprintf(f_, "     <Topology TopologyType=\"%s\" NumberOfElements=\"%lld\" NodesPerElement=\"%d\">", topology, cells,
                 nodes_per_cell);
    item(cells, nodes_per_cell, "Int", 8, connectivity);
    std::fprintf(f_, "</Topology>\n");
  }
  void geometry(long long points, const char* dataset) {
    std::fprintf(f_, "     <Geometry GeometryType=\"XYZ\">");
    item(points, 3, "Float", 8, dataset);
    std::fprintf(f_, "</Geometry>\n");
  }
  /// An attribute of the points ("Node") or the cells ("Cell"); cols 1 = scalar, 3 = vector, 4 = quaternion.
  void attribute(const char* name, const char* center, long long rows, int cols, const char* type, int precision,
                 const char* dataset) {
    const char* kind = cols == 1 ? "Scalar" : cols == 3 ? "Vector" : "Matrix";
    std::fprintf(f_, "     <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"%s\">", name, kind, center);
    item(rows, cols, type, precision, dataset);
    std::fprintf(f_, "</Attribute>\n");
  }
  void end() { std::fprintf(f_, "    </Grid>\n"); }

 private:
  void item(long long rows, int cols, const char* type, int precision, const char* dataset) {
    char dims[64];
    if (cols == 1) std::snprintf(dims, sizeof dims, "%lld", rows);
    else std::snprintf(dims, sizeof dims, "%lld %d", rows, cols);
    std::fprintf(f_, "<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:%s</DataItem>", dims, type,
                 precision, file_.c_str(), dataset);
  }
  std::FILE* f_;
  std::string file_;
  double time_;
};

enum class GridKind { Bodies, Pebbles, Contacts, Bonds, Walls };
constexpr GridKind kGridKinds[] = {GridKind::Bodies, GridKind::Pebbles, GridKind::Contacts, GridKind::Bonds, GridKind::Walls};
const char* grid_name(GridKind k) {
  static const char* names[] = {"bodies", "pebbles", "contacts", "bonds", "walls"};
  return names[(int)k];
}

/// Whether snapshot `e` holds a grid of kind `k`.
bool has_grid(const SnapshotEntry& e, GridKind k) {
  switch (k) {
    case GridKind::Bodies: return e.bodies > 0;
    case GridKind::Pebbles: return e.clumps && e.pebbles > 0;
    case GridKind::Contacts: return e.contacts > 0;
    case GridKind::Bonds: return e.bonds > 0;
    case GridKind::Walls: return e.wall_triangles > 0;
  }
  return false;
}

/// One attribute of a grid: its dataset is /<grid>/<name> of the snapshot file.
struct AttributeSpec {
  const char* name;
  int cols;             ///< 1 scalar, 3 vector
  bool integer;         ///< Int (8 or 4 bytes) or Float (8 bytes)
  int precision;
  unsigned field_group; ///< 0: always; else written with this -output_contact_fields group
};

// What each grid carries (the datasets write_snapshot_file writes, docs/output.md).
constexpr AttributeSpec kBodyAttributes[] = {{"velocity", 3, false, 8, 0}, {"spin", 3, false, 8, 0}, {"radius", 1, false, 8, 0},
                                              {"id", 1, true, 8, 0},        {"rank", 1, true, 4, 0}};
constexpr AttributeSpec kPebbleAttributes[] = {{"velocity", 3, false, 8, 0}, {"radius", 1, false, 8, 0}, {"body", 1, true, 8, 0}};
constexpr AttributeSpec kContactAttributes[] = {
    {"lo", 1, true, 8, 0},                          {"hi", 1, true, 8, 0},
    {"normal", 3, false, 8, kFieldsGeometry},       {"normal_force", 1, false, 8, kFieldsForce},
    {"shear_force", 3, false, 8, kFieldsForce},     {"strain_energy", 1, false, 8, kFieldsEnergy},
    {"slip_energy", 1, false, 8, kFieldsEnergy},    {"dashpot_energy", 1, false, 8, kFieldsEnergy}};
constexpr AttributeSpec kBondAttributes[] = {
    {"lo", 1, true, 8, 0},                          {"hi", 1, true, 8, 0},
    {"type", 1, true, 4, kFieldsGeometry},          {"sub", 1, true, 4, kFieldsGeometry},
    {"area", 1, false, 8, kFieldsGeometry},         {"normal_force", 1, false, 8, kFieldsForce},
    {"shear_force", 3, false, 8, kFieldsForce},     {"bending_moment", 3, false, 8, kFieldsForce},
    {"strain_energy", 1, false, 8, kFieldsEnergy},  {"dashpot_energy", 1, false, 8, kFieldsEnergy}};
constexpr AttributeSpec kWallAttributes[] = {{"mesh_wall", 1, true, 4, 0}, {"mesh_force", 3, false, 8, 0}};

/// The grid of kind `k` of snapshot `e` (has_grid), as one step of its temporal collection.
void write_grid(std::FILE* f, const SnapshotEntry& e, GridKind k) {
  GridWriter g(f, snapshot_name(e.step), e.time);
  const std::string group = grid_name(k);
  auto attributes = [&](const char* center, long long rows, const auto& specs) {
    for (const AttributeSpec& a : specs) {
      if (a.field_group && !(e.fields & a.field_group)) continue;
      // The walls' mesh_wall / mesh_force show as "wall" / "force".
      const std::string name = k == GridKind::Walls ? std::string(a.name).substr(5) : a.name;
      g.attribute(name.c_str(), center, rows, a.cols, a.integer ? "Int" : "Float", a.precision, ("/" + group + "/" + a.name).c_str());
    }
  };
  switch (k) {
    case GridKind::Bodies:
      g.begin("bodies", "Polyvertex", e.bodies, 1, "/bodies/vertex");
      g.geometry(e.bodies, "/bodies/position");
      attributes("Node", e.bodies, kBodyAttributes);
      if (e.clumps) g.attribute("shape", "Node", e.bodies, 1, "Int", 8, "/bodies/shape");
      break;
    case GridKind::Pebbles:
      g.begin("pebbles", "Polyvertex", e.pebbles, 1, "/pebbles/vertex");
      g.geometry(e.pebbles, "/pebbles/position");
      attributes("Node", e.pebbles, kPebbleAttributes);
      break;
    case GridKind::Contacts:
    case GridKind::Bonds: {
      // One line cell per record, from its two ends (2 points each).
      const long long n = k == GridKind::Contacts ? e.contacts : e.bonds;
      g.begin(group.c_str(), "Polyline", n, 2, ("/" + group + "/line").c_str());
      g.geometry(2 * n, ("/" + group + "/ends").c_str());
      if (k == GridKind::Contacts) attributes("Cell", n, kContactAttributes);
      else attributes("Cell", n, kBondAttributes);
      break;
    }
    case GridKind::Walls:
      g.begin("walls", "Triangle", e.wall_triangles, 3, "/walls/mesh_triangles");
      g.geometry(e.wall_points, "/walls/mesh_points");
      attributes("Cell", e.wall_triangles, kWallAttributes);
      break;
  }
  g.end();
}

}  // namespace

SnapshotIndex::SnapshotIndex(MPI_Comm comm, std::string dir, bool resume, long long resume_step)
    : comm_(comm), dir_(std::move(dir)), resume_(resume), resume_step_(resume_step) {
  MPI_Comm_rank(comm_, &rank_);
}

void SnapshotIndex::load() {
  loaded_ = true;
  if (!resume_) return;
  std::FILE* f = std::fopen((dir_ + "/snapshots.index").c_str(), "r");
  if (!f) return;
  char line[512];
  while (std::fgets(line, sizeof line, f)) {
    SnapshotEntry e;
    int clumps = 0;
    if (std::sscanf(line, "%lld %lg %lld %lld %lld %lld %lld %lld %u %d", &e.step, &e.time, &e.bodies, &e.pebbles, &e.contacts,
                    &e.bonds, &e.wall_points, &e.wall_triangles, &e.fields, &clumps) != 10)
      continue;  // the header, or a line this version does not know
    e.clumps = clumps != 0;
    if (e.step <= resume_step_ && file_exists(dir_ + "/" + snapshot_name(e.step))) entries_.push_back(e);
  }
  std::fclose(f);
}

PetscErrorCode SnapshotIndex::add(const SnapshotEntry& e) {
  PetscFunctionBeginUser;
  PetscCall(on_root(comm_, "write snapshots.index and snapshots.xmf", [&]() -> PetscErrorCode {
    PetscFunctionBeginUser;
    if (!loaded_) load();
    while (!entries_.empty() && entries_.back().step >= e.step) entries_.pop_back();
    entries_.push_back(e);
    PetscCall(write_index());
    PetscCall(write_xmf());
    PetscFunctionReturn(PETSC_SUCCESS);
  }));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SnapshotIndex::write_index() const {
  PetscFunctionBeginUser;
  const std::string path = dir_ + "/snapshots.index", tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot write '%s'", tmp.c_str());
  std::fprintf(f, "# step time bodies pebbles contacts bonds wall_points wall_triangles fields clumps\n");
  for (const SnapshotEntry& e : entries_)
    std::fprintf(f, "%lld %.17g %lld %lld %lld %lld %lld %lld %u %d\n", e.step, e.time, e.bodies, e.pebbles, e.contacts, e.bonds,
                 e.wall_points, e.wall_triangles, e.fields, e.clumps ? 1 : 0);
  const bool ok = std::fflush(f) == 0;
  std::fclose(f);
  PetscCheck(ok && std::rename(tmp.c_str(), path.c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot write '%s'",
             path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SnapshotIndex::write_xmf() const {
  PetscFunctionBeginUser;
  const std::string path = dir_ + "/snapshots.xmf", tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot write '%s'", tmp.c_str());
  std::fprintf(f, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n");
  // One temporal collection per kind of grid inside a spatial one: ParaView's XDMF 3 reader
  // (Xdmf3ReaderT) then gives a multiblock whose blocks are named bodies, pebbles, ... at every time.
  std::fprintf(f, "  <Grid Name=\"scene\" GridType=\"Collection\" CollectionType=\"Spatial\">\n");
  for (GridKind k : kGridKinds) {
    bool any = false;
    for (const SnapshotEntry& e : entries_) any = any || has_grid(e, k);
    if (!any) continue;
    std::fprintf(f, "   <Grid Name=\"%s\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", grid_name(k));
    for (const SnapshotEntry& e : entries_)
      if (has_grid(e, k)) write_grid(f, e, k);
    std::fprintf(f, "   </Grid>\n");
  }
  std::fprintf(f, "  </Grid>\n </Domain>\n</Xdmf>\n");
  const bool ok = std::fflush(f) == 0;
  std::fclose(f);
  PetscCheck(ok && std::rename(tmp.c_str(), path.c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot write '%s'",
             path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
