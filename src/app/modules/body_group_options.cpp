// -fix_*, -move_*, -load_*: bodies held fixed, moved at a prescribed velocity, or loaded
// (app/modules/body_groups.hpp; docs/options.md, "Fixed, moved and loaded bodies").
#include "dem/app/module_options.hpp"

#include <fstream>
#include <sstream>

namespace dem {

using namespace io;  // the option readers and the option structs

namespace {

/// "1,4,10-20" -> inclusive ranges; every value >= `least`, lo <= hi (`what`: "body id" or "tag").
PetscErrorCode parse_range_list(MPI_Comm comm, const std::string& option, const std::string& text, long long least, const char* what,
                                std::vector<std::array<long long, 2>>& out) {
  PetscFunctionBeginUser;
  out.clear();
  std::size_t at = 0;
  while (at <= text.size() && !text.empty()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    long long lo = 0, hi = 0;
    char tail = 0;
    int got = std::sscanf(item.c_str(), "%lld-%lld%c", &lo, &hi, &tail);
    if (got == 1) {
      got = std::sscanf(item.c_str(), "%lld%c", &lo, &tail) == 1 ? 2 : 0;
      hi = lo;
    }
    PetscCheck(got == 2 && lo >= least && lo <= hi, comm, PETSC_ERR_USER_INPUT,
               "Option %s %s: '%s' is not a %s or a range lo-hi of them (each >= %lld, lo <= hi)", option.c_str(), text.c_str(),
               item.c_str(), what, least);
    out.push_back({lo, hi});
    at = comma + 1;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode selection_options(const Reader& in, const std::string& group, const std::string& meaning, BodySelection& sel) {
  PetscFunctionBeginUser;
  std::string ids;
  PetscCall(string_option(in, {"-" + group + "_ids", "", "bodies " + meaning + ", by global id: a comma list of ids and ranges lo-hi "
                               "(`1,4,10-20`)", "ids > 0, lo ≤ hi"}, ids));
  PetscCall(parse_range_list(in.comm, "-" + group + "_ids", ids, 1, "body id", sel.ids));
  std::string tags;
  PetscCall(string_option(in, {"-" + group + "_tags", "", "and the bodies whose tag (the last column of the particle or stone file, "
                               "`docs/options.md`, \"Tags\") is in this comma list of tags and ranges lo-hi", "tags ≥ 0, lo ≤ hi; the "
                               "bodies have tags"}, tags));
  PetscCall(parse_range_list(in.comm, "-" + group + "_tags", tags, 0, "tag", sel.tags));
  PetscReal r[6] = {0, 0, 0, 0, 0, 0};
  PetscBool set = PETSC_FALSE;
  PetscCall(real_list_option(in, {"-" + group + "_region", "m", "and the bodies whose centre lies in the box xlo,ylo,zlo,xhi,yhi,zhi "
                                  "when the run (or a restart) starts", "hi > lo on every axis"}, "(none)", r, 6, &set));
  if (set) {
    for (int d = 0; d < 3; ++d)
      PetscCheck(r[d] < r[d + 3], in.comm, PETSC_ERR_USER_INPUT, "Option -%s_region: hi must exceed lo on every axis (axis %d: %g >= %g)",
                 group.c_str(), d, r[d], r[d + 3]);
    sel.region_set = true;
    sel.region_lo = Vec3(r[0], r[1], r[2]);
    sel.region_hi = Vec3(r[3], r[4], r[5]);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The rows of a -load_table file: "t fx fy fz [tx ty tz]", '#' comments, times increasing.
PetscErrorCode read_load_table(MPI_Comm comm, const std::string& path, std::vector<std::array<double, 7>>& rows) {
  PetscFunctionBeginUser;
  std::ifstream f(path);
  PetscCheck(f.good(), comm, PETSC_ERR_FILE_OPEN, "Option -load_table '%s': cannot read the file", path.c_str());
  std::string line;
  int number = 0;
  while (std::getline(f, line)) {
    ++number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<double> v;
    std::string w;
    while (words >> w) {
      char* end = nullptr;
      const double x = std::strtod(w.c_str(), &end);
      PetscCheck(*end == 0 && std::isfinite(x), comm, PETSC_ERR_USER_INPUT, "Option -load_table '%s', line %d: '%s' is not a finite number",
                 path.c_str(), number, w.c_str());
      v.push_back(x);
    }
    if (v.empty()) continue;
    PetscCheck(v.size() == 4 || v.size() == 7, comm, PETSC_ERR_USER_INPUT,
               "Option -load_table '%s', line %d: %d values; a row is t fx fy fz or t fx fy fz tx ty tz", path.c_str(), number, (int)v.size());
    PetscCheck(rows.empty() || v[0] > rows.back()[0], comm, PETSC_ERR_USER_INPUT,
               "Option -load_table '%s', line %d: time %g does not follow %g (times must increase)", path.c_str(), number, v[0],
               rows.back()[0]);
    std::array<double, 7> row{};
    for (std::size_t k = 0; k < v.size(); ++k) row[k] = v[k];
    rows.push_back(row);
  }
  PetscCheck(!rows.empty(), comm, PETSC_ERR_USER_INPUT, "Option -load_table '%s': no rows", path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace

PetscErrorCode read_body_group_options(MPI_Comm comm, OptionTable& table, BodyGroupOptions& g) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Fixed, moved and loaded bodies", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(selection_options(in, "fix", "held fixed (no translation, no rotation, whatever the forces)", g.fix));
  PetscCall(selection_options(in, "move", "moved at `-move_velocity` and `-move_spin` whatever the forces", g.move));
  PetscCall(vec3_option(in, {"-move_velocity", "m/s", "velocity of the moved bodies", ""}, g.move_velocity));
  PetscCall(vec3_option(in, {"-move_spin", "rad/s", "spin of the moved bodies (spheres; a moved stone keeps its orientation)", ""},
                        g.move_spin));
  PetscCall(selection_options(in, "load", "given `-load_force` and `-load_torque` on top of their contact forces", g.load));
  PetscCall(vec3_option(in, {"-load_force", "N", "force added to each loaded body (its work is booked in `body_work`)", ""}, g.load_force));
  PetscCall(vec3_option(in, {"-load_torque", "N·m", "torque added to each loaded body", ""}, g.load_torque));
  PetscCall(string_option(in, {"-load_table", "", "file of rows `t fx fy fz [tx ty tz]` (s, N, N·m): the force and torque on each loaded "
                               "body, linear in time between rows and the end rows' values outside; replaces `-load_force`, `-load_torque`",
                               "a readable file, times increasing *(setup)*"}, g.load_table_file));
  PetscOptionsEnd();
  if (!g.load_table_file.empty()) PetscCall(read_load_table(comm, g.load_table_file, g.load_table));
  DEM_CHECK_COLLECTIVE(g.load_table.empty() || (g.load_force.squaredNorm() == 0.0 && g.load_torque.squaredNorm() == 0.0), comm,
                       "Option -load_table %s replaces -load_force and -load_torque: give one or the other", g.load_table_file.c_str());
  const bool loading = g.load_force.squaredNorm() > 0.0 || g.load_torque.squaredNorm() > 0.0 || !g.load_table.empty();
  DEM_CHECK_COLLECTIVE(!loading || !g.load.empty(), comm,
                       "Option -load_force/-load_torque/-load_table given without -load_ids, -load_tags or -load_region: which bodies?");
  const bool moving = g.move_velocity.squaredNorm() > 0.0 || g.move_spin.squaredNorm() > 0.0;
  DEM_CHECK_COLLECTIVE(!moving || !g.move.empty(), comm, "Option -move_velocity/-move_spin given without -move_ids, -move_tags or -move_region: which bodies?");
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
