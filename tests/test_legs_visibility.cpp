// Visibility and occlusion prediction on hand-built configurations whose answer is
// known by construction: rods crossing in front of each other, a board in front, rods
// beside each other, end-on and behind the camera.
#include <cmath>

#include "pmcal/observers/legs/visibility.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

PredictedRod rod(const Eigen::Vector3d& A, const Eigen::Vector3d& B, double r) {
  PredictedRod p;
  p.A = A;
  p.B = B;
  p.L = (B - A).norm();
  p.u = (B - A) / p.L;
  p.r = r;
  return p;
}

/// 640 x 480, f = 800 px, no distortion; the board far away, out of the way.
SceneView scene_of(std::vector<PredictedRod> rods) {
  SceneView s;
  s.camera.width = 640;
  s.camera.height = 480;
  s.camera.K << 800, 0, 319.5, 0, 800, 239.5, 0, 0, 1;
  s.f = 800;
  s.rods = std::move(rods);
  s.X_CT.translation() = Eigen::Vector3d(100, 100, 100);
  s.board_min = Eigen::Vector2d(0, 0);
  s.board_max = Eigen::Vector2d(0.1, 0.1);
  return s;
}

}  // namespace

TEST_CASE("ray to segment distance: perpendicular, clamped to an end, parallel") {
  double t = 0.0;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  // The segment along x at (., 0.3, 2), crossing the ray's plane: distance 0.3 at range 2.
  CHECK(ray_segment_distance(z, Eigen::Vector3d(-1, 0.3, 2), Eigen::Vector3d::UnitX(), 2.0, t) ==
        Approx(0.3));
  CHECK(t == Approx(2.0));
  // Only x in [0.5, 1.5] of it: the nearest point is its end (0.5, 0.3, 2).
  CHECK(ray_segment_distance(z, Eigen::Vector3d(0.5, 0.3, 2), Eigen::Vector3d::UnitX(), 1.0, t) ==
        Approx(std::hypot(0.5, 0.3)));
  CHECK(t == Approx(2.0));
  // Parallel to the ray, 0.2 off, from range 1 to 3: distance 0.2, at its first end.
  CHECK(ray_segment_distance(z, Eigen::Vector3d(0.2, 0, 1), z, 2.0, t) == Approx(0.2));
  CHECK(t == Approx(1.0));
}

TEST_CASE("rod view: behind the camera, end on, too short, searchable") {
  double t0 = 0, t1 = 0;
  CHECK(rod_view(rod({0, 0, -1}, {0.5, 0, -0.5}, 0.01), t0, t1) == RodView::kBehindCamera);
  // Its axis through C (pointing at the camera): end on.
  CHECK(rod_view(rod({0, 0, 1}, {0, 0, 2}, 0.01), t0, t1) == RodView::kEndOn);
  // 5 cm long, 1 cm radius: 3 r = 3 cm at each end leaves nothing.
  CHECK(rod_view(rod({0, 0, 2}, {0.05, 0, 2}, 0.01), t0, t1) == RodView::kTooShort);
  CHECK(rod_view(rod({-0.5, 0, 2}, {0.5, 0, 2}, 0.01), t0, t1) == RodView::kSearchable);
  CHECK(t0 == Approx(0.08));  // kEndMargin of 1 m, more than 3 r
  CHECK(t1 == Approx(0.92));
}

TEST_CASE("clearance: the gap to a rod beside the ray, parallel or not") {
  // Ray toward (0, 0, 2); a rod along y at x = 0.03 (r = 0.01) at depth 2: its surface
  // 0.02 m from the ray at range 2, 8 px at f = 800. A parallel rod (along y) counts in
  // `all` only; a rod along x (not parallel to rod 0, along y) in both.
  const Eigen::Vector3d v = Eigen::Vector3d::UnitZ();
  SceneView s = scene_of({rod({0, -0.5, 2}, {0, 0.5, 2}, 0.01), rod({0.03, -0.5, 2}, {0.03, 0.5, 2}, 0.01)});
  Clearance c = clearance(s, 0, v);
  CHECK(c.all == Approx(8.0).epsilon(1e-9));
  CHECK(c.non_parallel == 2 * kSearchPx);
  s.rods[1] = rod({-0.5, 0.0125, 2}, {0.5, 0.0125, 2}, 0.01);  // along x, surface 2.5 mm off
  c = clearance(s, 0, v);
  CHECK(c.all == Approx(1.0).epsilon(1e-9));
  CHECK(c.non_parallel == Approx(1.0).epsilon(1e-9));
  // Far away: capped.
  s.rods[1] = rod({-0.5, 1, 2}, {0.5, 1, 2}, 0.01);
  c = clearance(s, 0, v);
  CHECK(c.all == 2 * kSearchPx);
}

TEST_CASE("stations: a rod crossing in front hides the limb where it crosses, nowhere else") {
  // Rod 0 along x at depth 2; rod 1 along y at depth 1.5 crossing it at x = 0.1 (in front).
  // Rod 0's half-width is 4 px, rod 1's 5.3 px: the stations within about 1.5 px plus
  // rod 1's half-width of its centre line are hidden (at depth 2, 1 px = 2.5 mm).
  SceneView s = scene_of({rod({-0.4, 0, 2}, {0.4, 0, 2}, 0.01),
                          rod({0.075, -0.4, 1.5}, {0.075, 0.4, 1.5}, 0.01)});
  // Rod 1 at x = 0.075 and depth 1.5 is seen along the ray of x = 0.1 at depth 2.
  const PredictedRod& r0 = s.rods[0];
  Eigen::Vector3d h_j = Eigen::Vector3d(0, -1, 0);  // approximately: limb at y = +r
  for (double x = -0.3; x <= 0.3001; x += 0.005) {
    const Eigen::Vector3d axis = r0.A + (x + 0.4) * r0.u;
    const Station st = predict_station(s, 0, axis, h_j);
    REQUIRE(st.in_view);
    // Rod 1's image: columns 800 * 0.075 / 1.5 = 40 px right of the centre, +- 5.3 px;
    // the station's column 800 x / 2.
    const double gap_px = std::abs(800 * x / 2 - 40.0) - 800 * 0.01 / 1.5;
    INFO("x = " << x << ", gap " << gap_px << " px, clear " << st.clear.non_parallel);
    if (gap_px < kMinClearPx - 0.1) CHECK(st.hidden);
    if (gap_px > kMinClearPx + 0.1) CHECK_FALSE(st.hidden);
    if (gap_px > 0.1 && gap_px < 2 * kSearchPx - 0.1)
      CHECK(st.clear.non_parallel == Approx(gap_px).epsilon(0.02).margin(0.05));
  }
}

TEST_CASE("stations: the board hides the rod behind it, with the search window's margin") {
  // The board's 0.2 x 0.2 m (T: x, y in [0, 0.2]) at depth 1, in front of a rod at depth 2.
  SceneView s = scene_of({rod({-0.4, 0, 2}, {0.4, 0, 2}, 0.01)});
  s.X_CT = Eigen::Isometry3d::Identity();
  s.X_CT.translation() = Eigen::Vector3d(0.0, -0.1, 1.0);  // T spans x in [0, 0.2] at depth 1
  s.board_min = Eigen::Vector2d(0, 0);
  s.board_max = Eigen::Vector2d(0.2, 0.2);
  const Eigen::Vector3d v_in = Eigen::Vector3d(0.1, 0, 1).normalized();
  const Eigen::Vector3d v_out = Eigen::Vector3d(-0.1, 0, 1).normalized();
  CHECK(board_hides(s, v_in, 2.0 * std::sqrt(1.01), 0.0));
  CHECK_FALSE(board_hides(s, v_out, 2.0 * std::sqrt(1.01), 0.0));
  // Just left of the board's edge (x = -0.004 at depth 1), within a margin of 0.01 m at
  // the point's range 2 (0.005 m at the board's): hidden; without it, not.
  const Eigen::Vector3d v_edge = Eigen::Vector3d(-0.004, 0, 1).normalized();
  CHECK(board_hides(s, v_edge, 2.0, 0.01));
  CHECK_FALSE(board_hides(s, v_edge, 2.0, 0.0));
  // Stations: hidden over the board's columns and the window beyond, visible elsewhere.
  const Eigen::Vector3d h_j = Eigen::Vector3d(0, -1, 0);
  int hidden = 0, seen = 0;
  for (double x = -0.3; x <= 0.3001; x += 0.01) {
    const Station st = predict_station(s, 0, Eigen::Vector3d(x, 0, 2), h_j);
    REQUIRE(st.in_view);
    // The board covers x in [0, 0.4] at depth 2, widened by (kSearchPx + 1) px = 17.5 mm.
    const bool behind = x > -0.0175 + 1e-3 && x < 0.4175 - 1e-3;
    const bool clear = x < -0.0175 - 1e-3 || x > 0.4175 + 1e-3;
    if (behind) CHECK(st.hidden);
    if (clear) CHECK_FALSE(st.hidden);
    (st.hidden ? hidden : seen) += 1;
  }
  CHECK(hidden == 32);  // x = -0.01 to 0.3
  CHECK(seen == 29);
}

TEST_CASE("stations: out of the frame or behind the camera are not in view") {
  SceneView s = scene_of({rod({-5, 0, 2}, {5, 0, 2}, 0.01)});
  const Eigen::Vector3d h_j = Eigen::Vector3d(0, -1, 0);
  CHECK(predict_station(s, 0, Eigen::Vector3d(0, 0, 2), h_j).in_view);
  CHECK_FALSE(predict_station(s, 0, Eigen::Vector3d(3, 0, 2), h_j).in_view);  // 1200 px right
  CHECK_FALSE(predict_station(s, 0, Eigen::Vector3d(0, 0, -2), h_j).in_view);
}
