// The hand-written convex hull (shapes/convex_hull.hpp) against Qhull (Debian libqhull-dev, the
// reentrant libqhull_r) as the oracle (issue 20 item 7): on random point clouds of 5 to 400 points
// in a cube, a ball and a flat box, on clouds with coplanar and repeated points and on the corners
// of a cube with points on its faces, both find the same hull vertices (input indices) and the same
// volume and area (relative 1e-12). Why the hull stays hand-written: docs/stones.md, "Convex hull".
#include "dem/shapes/convex_hull.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <vector>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

using namespace dem;
using namespace dem::shapes;

namespace {

struct QhullResult {
  std::set<int> vertices;
  double volume = 0.0, area = 0.0;
};

/// Qhull's hull of `points` ("Qt": triangulated output; default precision handling merges
/// coplanar facets, so points on a face are not vertices).
QhullResult qhull_of(const std::vector<Vec3>& points) {
  std::vector<coordT> coords;
  for (const Vec3& p : points) coords.insert(coords.end(), {p[0], p[1], p[2]});
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  char flags[] = "qhull Qt";
  QhullResult r;
  const int exitcode = qh_new_qhull(qh, 3, (int)points.size(), coords.data(), False, flags, nullptr, stderr);
  EXPECT_EQ(exitcode, 0) << "qhull failed";
  if (exitcode == 0) {
    vertexT* vertex;
    FORALLvertices r.vertices.insert(qh_pointid(qh, vertex->point));
    qh_getarea(qh, qh->facet_list);
    r.volume = qh->totvol;
    r.area = qh->totarea;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  return r;
}

struct OurResult {
  std::set<int> vertices;
  double volume = 0.0, area = 0.0;
};

OurResult ours_of(const std::vector<Vec3>& points) {
  TriangleMesh hull;
  std::string why;
  std::vector<int> used;
  OurResult r;
  EXPECT_TRUE(convex_hull(points, hull, why, &used)) << why;
  r.vertices.insert(used.begin(), used.end());
  for (const auto& t : hull.triangles) {
    const Vec3 &a = hull.vertices[t[0]], &b = hull.vertices[t[1]], &c = hull.vertices[t[2]];
    r.volume += a.dot(b.cross(c)) / 6.0;
    r.area += 0.5 * (b - a).cross(c - a).norm();
  }
  return r;
}

void expect_same_hull(const std::vector<Vec3>& points, const char* what) {
  const QhullResult q = qhull_of(points);
  const OurResult o = ours_of(points);
  EXPECT_EQ(o.vertices, q.vertices) << what << ": " << o.vertices.size() << " vertices here, " << q.vertices.size()
                                    << " by Qhull";
  EXPECT_NEAR(o.volume, q.volume, 1e-12 * q.volume) << what;
  EXPECT_NEAR(o.area, q.area, 1e-12 * q.area) << what;
}

}  // namespace

TEST(ConvexHullAgainstQhull, RandomClouds) {
  std::mt19937_64 rng(20261223);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  int clouds = 0;
  for (int n : {5, 8, 12, 20, 50, 100, 400})
    for (int rep = 0; rep < 30; ++rep) {
      std::vector<Vec3> cube, ball, flat;
      for (int k = 0; k < n; ++k) {
        cube.emplace_back(u(rng), u(rng), u(rng));
        Vec3 d(g(rng), g(rng), g(rng));
        ball.push_back(0.05 * d.normalized() * std::cbrt(0.5 + 0.5 * u(rng)));  // stone-sized: 5 cm
        flat.emplace_back(0.06 * u(rng), 0.04 * u(rng), 0.004 * u(rng));        // a flat stone's proportions
      }
      char what[64];
      std::snprintf(what, sizeof what, "n = %d, repetition %d", n, rep);
      expect_same_hull(cube, what);
      expect_same_hull(ball, what);
      expect_same_hull(flat, what);
      clouds += 3;
    }
  EXPECT_EQ(clouds, 7 * 30 * 3);
}

TEST(ConvexHullAgainstQhull, CoplanarAndRepeatedPoints) {
  // The 8 corners of a box, the centre of every face and the midpoint of every edge, an inner
  // point and a corner given twice: the hull's vertices are the 8 corners (the first copy).
  std::vector<Vec3> pts;
  for (int k = 0; k < 8; ++k) pts.emplace_back(k & 1 ? 0.06 : 0.0, k & 2 ? 0.04 : 0.0, k & 4 ? 0.03 : 0.0);
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {0.0, 1.0}) {
      Vec3 c(0.03, 0.02, 0.015);
      c[axis] = side * Vec3(0.06, 0.04, 0.03)[axis];
      pts.push_back(c);
    }
  pts.emplace_back(0.03, 0.0, 0.0);
  pts.emplace_back(0.0, 0.02, 0.03);
  pts.emplace_back(0.03, 0.02, 0.015);
  pts.push_back(pts[5]);
  expect_same_hull(pts, "box with face, edge, inner and repeated points");
  const OurResult o = ours_of(pts);
  EXPECT_EQ(o.vertices, (std::set<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_NEAR(o.volume, 0.06 * 0.04 * 0.03, 1e-15);
}
