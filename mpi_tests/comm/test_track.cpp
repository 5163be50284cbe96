// The track section (docs/track.md): its profile (faces, regions, cross-section and bed volume
// against closed forms), the spherical ballast of the scene generator (inside the bed, no overlap,
// reproducible), the walls with the travelling train load's delays, and a loaded, partly glued
// track that is bitwise identical on 1, P and P/2 ranks with its bonds only where the glue is.
#include <gtest/gtest.h>

#include "dem/app/track.hpp"
#include "dem/shapes/track_profile.hpp"
#include "../test_util.hpp"

#include <cmath>
#include <map>

using namespace dem;
using dem::shapes::TrackProfile;

namespace {

using test::load_state;
using test::save_state;
using test::world_rank;
using test::world_size;
using test::first_ranks;

std::string track_opts(const TrackProfile& p) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "-box_lo 0,0,0 -box_hi %.17g,%.17g,0.2 -track_sleepers %d -track_spacing %.17g -track_sleeper_size %.17g,%.17g,%.17g "
                "-track_sleeper_bottom %.17g -track_crest_halfwidth %.17g -track_crest_height %.17g -track_slope %.17g",
                p.length(), 2.0 * p.toe_halfwidth(), p.sleepers, p.spacing, p.sleeper_size.x(), p.sleeper_size.y(), p.sleeper_size.z(),
                p.sleeper_bottom, p.crest_halfwidth, p.crest_height, p.slope);
  return buf;
}

}  // namespace

TEST(TrackProfile, FacesRegionsAndVolumesMatchTheClosedForms) {
  const TrackProfile p = test::small_track_profile();
  EXPECT_DOUBLE_EQ(p.toe_halfwidth(), 0.3 + 1.5 * 0.12);
  // The crest edges and the toe lie on the faces; the axis at mid-height is inside by its
  // distance to the nearer face.
  for (double side : {-1.0, 1.0}) {
    EXPECT_NEAR(p.inside_distance(Vec3(0.1, p.centre_y + side * p.crest_halfwidth, p.crest_height)), 0.0, 1e-15);
    EXPECT_NEAR(p.inside_distance(Vec3(0.1, p.centre_y + side * p.toe_halfwidth(), 0.0)), 0.0, 1e-15);
    EXPECT_LT(p.inside_distance(Vec3(0.1, p.centre_y + side * (p.toe_halfwidth() + 0.01), 0.01)), 0.0);
  }
  EXPECT_NEAR(p.inside_distance(Vec3(0.1, p.centre_y, 0.05)), 0.05, 1e-15);
  // A point 0.1 m inwards of the low slope at z = 0.06: distance 0.1 / sqrt(1 + s^2).
  const double yb = p.centre_y - p.half_width_at(0.06) + 0.1;
  EXPECT_NEAR(p.inside_distance(Vec3(0.1, yb, 0.06)), 0.1 / std::sqrt(1.0 + 1.5 * 1.5), 1e-14);
  // Regions: under sleeper 0 (x in [0.05, 0.25]), between the sleepers (crib), and the shoulder.
  EXPECT_EQ(p.region_of(Vec3(0.15, p.centre_y, 0.03)), shapes::kTrackUnderSleeper);
  EXPECT_EQ(p.region_of(Vec3(0.45, p.centre_y + 0.1, 0.03)), shapes::kTrackUnderSleeper);
  EXPECT_EQ(p.region_of(Vec3(0.30, p.centre_y, 0.03)), shapes::kTrackCrib);
  EXPECT_EQ(p.region_of(Vec3(0.15, p.centre_y, 0.13)), shapes::kTrackCrib);
  EXPECT_EQ(p.region_of(Vec3(0.15, p.centre_y + 0.21, 0.03)), shapes::kTrackShoulder);
  EXPECT_EQ(p.sleeper_at(0.049), -1);
  EXPECT_EQ(p.sleeper_at(0.051), 0);
  EXPECT_EQ(p.sleeper_at(0.549), 1);
  EXPECT_EQ(p.sleeper_at(0.551), -1);
  // Trapezoid: (toe + crest) x height; the bed volume removes the sleepers' parts below the top.
  EXPECT_NEAR(p.cross_section_area(0.12), (2 * 0.48 + 2 * 0.3) / 2 * 0.12, 1e-15);
  // Midpoint rule on the width 2 (c + s (H - z)) up to z = 0.09.
  double area = 0.0;
  for (int k = 0; k < 1000; ++k) area += 2.0 * p.half_width_at((k + 0.5) * 0.09 / 1000) * 0.09 / 1000;
  EXPECT_NEAR(p.cross_section_area(0.09), area, 1e-14);
  EXPECT_NEAR(p.bed_volume(0.09), 0.6 * area - 2 * 0.2 * 0.4 * 0.03, 1e-14);
  EXPECT_NEAR(p.bed_volume(0.2), 0.6 * p.cross_section_area(0.2) - 2 * 0.2 * 0.4 * 0.06, 1e-14);
}

TEST(TrackProfile, GeneratedSpheresFillTheBedWithoutOverlapAndAreReproducible) {
  const TrackProfile p = test::small_track_profile();
  shapes::TrackSphereOptions o;
  o.r_min = 0.008;
  o.r_max = 0.01;
  o.gap = 0.5e-3;
  o.fill_top = p.crest_height;
  const auto s = shapes::track_spheres(p, o);
  ASSERT_GT(s.size(), 1000u);
  double solid = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& a = s[i];
    ASSERT_GE(p.inside_distance(a.centre), a.radius + o.gap) << "sphere " << i;
    ASSERT_LE(a.centre.z() + a.radius, o.fill_top + 1e-15);
    ASSERT_GE(a.radius, o.r_min);
    ASSERT_LE(a.radius, o.r_max);
    for (int k = 0; k < p.sleepers; ++k) {
      const Vec3 c = p.sleeper_centre(k), h = 0.5 * p.sleeper_size;
      const bool above_or_in = std::abs(a.centre.x() - c.x()) < h.x() && std::abs(a.centre.y() - c.y()) < h.y() && a.centre.z() > c.z() - h.z();
      ASSERT_FALSE(above_or_in) << "sphere " << i << " starts in or on sleeper " << k;
    }
    for (std::size_t j = i + 1; j < s.size(); ++j)
      ASSERT_GE((a.centre - s[j].centre).norm(), a.radius + s[j].radius + o.gap * (1 - 1e-12)) << i << " and " << j;
    solid += 4.0 / 3.0 * M_PI * std::pow(a.radius, 3);
  }
  // FCC at 2 r_max + gap with r uniform in [0.8, 1] r_max: about 0.5 in the bulk, less at the faces.
  EXPECT_GT(solid / p.bed_volume(o.fill_top), 0.3);
  const auto again = shapes::track_spheres(p, o);
  ASSERT_EQ(again.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(again[i].centre, s[i].centre);
  o.seed = 2;
  const auto other = shapes::track_spheres(p, o);
  EXPECT_NE(other[0].centre, s[0].centre);
}

TEST(TrackWalls, SleepersSeeOneTravellingTrainLoad) {
  io::RunOptions o;
  const TrackProfile p = test::small_track_profile();
  o.box.lo = Vec3::Zero();
  o.box.hi = Vec3(p.length(), 2.0 * p.toe_halfwidth(), 0.2);
  o.track.sleepers = 2;
  o.track.spacing = 0.3;
  o.track.sleeper_size = p.sleeper_size;
  o.track.sleeper_bottom = p.sleeper_bottom;
  o.track.crest_halfwidth = p.crest_halfwidth;
  o.track.crest_height = p.crest_height;
  o.track.sleeper_mass = 10.0;
  o.train.enable = PETSC_TRUE;
  o.train.load.speed = 50.0;
  o.train.load.ramp = 0.01;
  o.train.load.hold = 0.01;
  const auto walls = make_walls(o);
  ASSERT_EQ(walls.size(), 3u + 2u + 2u);
  EXPECT_EQ(walls[0].name, "track_floor");
  EXPECT_EQ(walls[3].name, "track_end_lo");
  EXPECT_EQ(walls[5].name, "sleeper_0");
  EXPECT_TRUE(is_track_sleeper(walls[6]));
  EXPECT_FALSE(is_track_sleeper(walls[0]));
  EXPECT_EQ(walls[6].x, p.sleeper_centre(1));
  const TrainLoading train = make_train_loading(o, walls);
  EXPECT_DOUBLE_EQ(train.delay[6], 0.3 / 50.0);
  EXPECT_FALSE(train.loaded[0]) << "the floor carries no train";
  const auto force = [&](std::size_t k, double t) { return train.applied_force(walls, k, t); };
  // The ramp is common; in the cycles sleeper 1 sees what sleeper 0 saw one delay earlier.
  EXPECT_EQ(force(5, 0.005), force(6, 0.005));
  const double T = o.train.load.period();
  for (double t : {0.02 + 0.3 * T, 0.02 + 0.77 * T, 0.02 + 1.5 * T})
    EXPECT_NEAR(force(6, t + 0.006).z(), force(5, t).z(), 1e-9 * std::abs(force(5, t).z()));
  // Until the load reaches sleeper 1 it holds f(0).
  EXPECT_DOUBLE_EQ(force(6, 0.02 + 0.003).z(), -o.train.load.cycle_force(0.0));
  o.track.end_walls = PETSC_FALSE;
  EXPECT_EQ(make_walls(o).size(), 3u + 2u);
}

TEST(Track, LoadedGluedTrackIsBitwiseIdenticalOnAnyRankCountAndGluesOnlyItsRegion) {
  const int P = world_size();
  const std::string base = test::tmp_dir("track_np" + std::to_string(P));
  const std::string file = base + "_spheres.txt";
  const TrackProfile p = test::small_track_profile();
  shapes::TrackSphereOptions so;
  so.r_min = 0.012;
  so.r_max = 0.015;
  so.fill_top = p.crest_height;
  std::vector<std::vector<double>> rows;
  for (const auto& s : shapes::track_spheres(p, so)) rows.push_back({s.centre.x(), s.centre.y(), s.centre.z(), s.radius});
  test::write_particles(PETSC_COMM_WORLD, file, rows);
  // Strong gravity and a fast train so that 1500 steps press the sleepers into the bed, pass the
  // load over both and load the bonds; glue only in the shoulders. The soft glue lets a bond
  // stretch to a gap of 0.0061 m (3 D, unbroken): the skin makes the halo 0.040 m wide, so that
  // both ends stay in reach on any partition (with the default 0.032 m a 4-rank partition split
  // such a pair and the run stopped, as it must for a bond beyond the halo).
  const std::string skin = " -neighbor_skin 0.01";
  const std::string opts = track_opts(p) + " -input_file " + file + skin +
                           " -time_gravity 0,0,-200 -contact_kn 2e5 -contact_ks 1.4e5 -contact_damping_ratio 0.1 -track_sleeper_mass 2 "
                           "-train_load -train_axle_load 200 -train_fconst 20 -train_speed 400 -train_ramp 0.002 -train_hold 0.001 "
                           "-bond_model revised -bond_modulus 1e6 -glue_critical_size 0.002 -track_glue_regions shoulder "
                           "-time_steps 1500 -output_snapshots false -checkpoint_at_end false -output_series_every 500";
  const std::vector<int> sizes = test::rank_counts();
  for (int n : sizes) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      auto sim = test::make_sim(c, opts + " -output_dir " + base + "_p" + std::to_string(n));
      ASSERT_TRUE(sim);
      BondCensus census;
      long long broken = -1;
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_GT(census.entries, 50) << "the shoulders must be glued";
      // Every bond lies in a shoulder: both ends' midpoint off the sleepers' length.
      const auto& S = sim->bodies();
      int outside = 0;
      for (std::size_t k = 0; k < sim->bonds().pairs.size(); ++k) {
        const Vec3 m = 0.5 * (S.x[sim->bonds().pairs.a[k]] + S.x[sim->bonds().pairs.b[k]]);
        outside += p.region_of(m) != shapes::kTrackShoulder;
      }
      EXPECT_EQ(sim->bonds().walls.size(), 0u) << "sleeper bonds lie under or beside the sleeper, never in the shoulder";
      EXPECT_EQ(outside, 0);
      ASSERT_EQ(sim->run(), 0);
      EXPECT_FALSE(sim->warned_stretched_bond()) << "the 0.040 m halo keeps every bond of this scene in reach";
      EnergyReport r;
      ASSERT_EQ(sim->energy_report(r), 0);
      EXPECT_LT(r.relative_residual, 1e-2);
      EXPECT_TRUE(sim->cycles_started());
      const auto st = test::state_with_walls(*sim);
      if (world_rank() == 0) {
        // Both sleepers were pushed into the bed and carry ballast.
        const auto& walls = sim->walls();
        for (int k = 0; k < 2; ++k) {
          EXPECT_GT(walls[5 + k].force.z(), 1.0) << "sleeper " << k;
          EXPECT_LT(walls[5 + k].x.z(), p.sleeper_centre(k).z()) << "sleeper " << k;
        }
        save_state(st, base + "_p" + std::to_string(n) + ".bin");
      }
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  {
    // With the default skin (a 0.032 m halo) the same run stretches a bond beyond the halo's room:
    // the run warns, on 1 rank as on any (the widest gap is global), before a partition can tear it.
    MPI_Comm c = first_ranks(1);
    if (c != MPI_COMM_NULL) {
      std::string narrow = opts;
      narrow.erase(narrow.find(skin), skin.size());
      auto sim = test::make_sim(c, narrow + " -output_dir " + base + "_narrow");
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0);
      EXPECT_TRUE(sim->warned_stretched_bond());
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  if (world_rank() == 0) {
    const auto ref = load_state(base + "_p1.bin");
    ASSERT_EQ(ref.size(), 16u * rows.size() + 9u * 7u);
    for (int n : sizes) {
      long long first = -1;
      EXPECT_EQ(test::bit_differences(ref, load_state(base + "_p" + std::to_string(n) + ".bin"), &first), 0)
          << n << " ranks: first difference at " << first;
    }
  }
}
