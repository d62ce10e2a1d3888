// The edge search on small synthetic images drawn with OpenCV's primitives: a bar's
// edges found where it was drawn, refusals on flat, faint and cut-off profiles, and the
// search along both predicted limbs of a rod drawn as a filled polygon.
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "pmcal/observers/legs/edge_search.hpp"
#include "pmcal/observers/legs/line_fit.hpp"
#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

/// A filled polygon of grey level `value`.
struct Shape {
  std::vector<cv::Point2d> corners;
  double value;
};

/// A grey image with filled polygons (in order), drawn 16 times larger and area-averaged
/// down: the polygons' edges are where they were drawn to 1/16 px, the pixel centres at
/// integers.
cv::Mat draw_shapes(cv::Size size, const std::vector<Shape>& shapes, double outside,
                    double blur_px) {
  constexpr int kScale = 16;
  cv::Mat big(size.height * kScale, size.width * kScale, CV_8U, cv::Scalar(outside));
  for (const Shape& shape : shapes) {
    std::vector<cv::Point> pts;
    for (const cv::Point2d& c : shape.corners)
      pts.emplace_back(static_cast<int>(std::lround((c.x + 0.5) * kScale)),
                       static_cast<int>(std::lround((c.y + 0.5) * kScale)));
    cv::fillConvexPoly(big, pts, cv::Scalar(shape.value));
  }
  cv::Mat small;
  cv::resize(big, small, size, 0, 0, cv::INTER_AREA);
  if (blur_px > 0) cv::GaussianBlur(small, small, cv::Size(0, 0), blur_px);
  return small;
}

cv::Mat draw_polygon(cv::Size size, const std::vector<cv::Point2d>& corners, double inside,
                     double outside, double blur_px) {
  return draw_shapes(size, {{corners, inside}}, outside, blur_px);
}

}  // namespace

TEST_CASE("grey_at: bilinear between pixel centres") {
  cv::Mat img(4, 4, CV_8U, cv::Scalar(0));
  img.at<uchar>(1, 1) = 100;
  img.at<uchar>(1, 2) = 200;
  CHECK(grey_at(img, 1.0, 1.0) == Approx(100));
  CHECK(grey_at(img, 1.5, 1.0) == Approx(150));
  CHECK(grey_at(img, 1.25, 1.5) == Approx(0.5 * (0.75 * 100 + 0.25 * 200)));
}

TEST_CASE("find_edge: a bar's edges where they were drawn, with the contrast's sign") {
  // A bright vertical bar from x = 20.3 to x = 29.8 (pixel centres at integers), blurred.
  for (const double blur : {0.0, 0.7, 1.2}) {
    const cv::Mat img = draw_polygon({50, 20}, {{20.3, -1}, {29.8, -1}, {29.8, 21}, {20.3, 21}},
                                     200, 60, blur);
    INFO("blur " << blur);
    // From inside the bar toward its right edge: inward 4, outward 6.
    auto hit = find_edge(img, {26.0, 10.0}, {1.0, 0.0}, 4, 6);
    REQUIRE(hit);
    CHECK(hit->pixel.x() == Approx(29.8).margin(0.1));
    CHECK(hit->pixel.y() == Approx(10.0));
    CHECK(hit->brighter_inside);
    // Its left edge, the normal pointing left (out of the bar).
    hit = find_edge(img, {23.0, 10.0}, {-1.0, 0.0}, 4, 6);
    REQUIRE(hit);
    CHECK(hit->pixel.x() == Approx(20.3).margin(0.1));
    CHECK(hit->brighter_inside);
    // A dark bar on a bright background: the same edges, the other sign.
    const cv::Mat dark = draw_polygon({50, 20}, {{20.3, -1}, {29.8, -1}, {29.8, 21}, {20.3, 21}},
                                      40, 180, blur);
    hit = find_edge(dark, {26.0, 10.0}, {1.0, 0.0}, 4, 6);
    REQUIRE(hit);
    CHECK(hit->pixel.x() == Approx(29.8).margin(0.1));
    CHECK_FALSE(hit->brighter_inside);
  }
}

TEST_CASE("find_edge: refuses a flat profile, a faint edge and an edge at the window's end") {
  const cv::Mat flat(20, 50, CV_8U, cv::Scalar(128));
  CHECK_FALSE(find_edge(flat, {25.0, 10.0}, {1.0, 0.0}, 4, 6));
  // A step of 6 grey levels blurred over ~3 px: gradients under kMinContrast.
  const cv::Mat faint =
      draw_polygon({50, 20}, {{-1, -1}, {25.5, -1}, {25.5, 21}, {-1, 21}}, 106, 100, 1.5);
  CHECK_FALSE(find_edge(faint, {22.0, 10.0}, {1.0, 0.0}, 4, 6));
  // The step just beyond the searched segment's outer end: no peak inside it.
  const cv::Mat step =
      draw_polygon({50, 20}, {{-1, -1}, {28.5, -1}, {28.5, 21}, {-1, 21}}, 200, 50, 0.0);
  CHECK_FALSE(find_edge(step, {22.0, 10.0}, {1.0, 0.0}, 4, 6));
  // Reaching it with two samples beyond the peak (the parabola's): found.
  const auto hit = find_edge(step, {22.0, 10.0}, {1.0, 0.0}, 4, 10);
  REQUIRE(hit);
  CHECK(hit->pixel.x() == Approx(28.5).margin(0.1));
}

namespace {

/// A rod 2 m in front along a tilted direction (pinhole, f = 800, 640 x 480), its limb
/// planes, and the quadrilateral between its limb lines in the image, corners 0-1 on limb
/// 0 and 2-3 on limb 1.
struct TiltedRod {
  SceneView s;
  PredictedRod rod;
  Eigen::Vector3d h[2];
  std::vector<cv::Point2d> corners;
  TiltedRod() {
    s.camera.width = 640;
    s.camera.height = 480;
    s.camera.K << 800, 0, 319.5, 0, 800, 239.5, 0, 0, 1;
    s.f = 800;
    rod.A = Eigen::Vector3d(-0.25, -0.1, 2.0);
    rod.B = Eigen::Vector3d(0.25, 0.12, 2.1);
    rod.L = (rod.B - rod.A).norm();
    rod.u = (rod.B - rod.A) / rod.L;
    rod.r = 0.015;
    s.rods = {rod};
    s.X_CT.translation() = Eigen::Vector3d(100, 100, 100);  // the board out of the way
    limb_planes(rod.A, rod.u, rod.r, h[0], h[1]);
    // Each limb's image line through the limb points beyond both ends.
    for (const int j : {0, 1})
      for (const double t : {j == 0 ? -0.2 : 1.2, j == 0 ? 1.2 : -0.2}) {
        const Eigen::Vector3d P = rod.A + t * rod.L * rod.u - rod.r * h[j];
        const Eigen::Vector2d x = *s.camera.project(P);
        corners.emplace_back(x.x(), x.y());
      }
  }
  /// Distance (px) of normalised point x from limb j's image line.
  double off_limb(int j, const Eigen::Vector2d& x) const {
    return std::abs(h[j].dot(x.homogeneous()) / h[j].head<2>().norm()) * s.f;
  }
};

}  // namespace

TEST_CASE("search_limbs: the edges of a rod drawn as a polygon lie on its limb lines") {
  const TiltedRod t;
  const PredictedRod& rod = t.rod;
  const Eigen::Vector3d* h = t.h;
  const cv::Mat img = draw_polygon({640, 480}, t.corners, 190, 70, 0.6);
  double t0 = 0, t1 = 0;
  REQUIRE(rod_view(rod, t0, t1) == RodView::kSearchable);
  const int samples = 40;
  const LimbSearch ls = search_limbs(t.s, 0, img, h, t0, t1, samples);
  CHECK(ls.total == 2 * samples);
  CHECK(ls.unhidden == 2 * samples);
  CHECK(ls.beside_only_parallel);
  CHECK(ls.brighter_inside == 2 * samples);
  for (int j = 0; j < 2; ++j) {
    REQUIRE(ls.edges[j].size() == static_cast<std::size_t>(samples));
    // Every edge on limb j's plane: h_j . (x, 1) = 0, to 0.1 px (1/16 px drawing, blur).
    for (const Eigen::Vector2d& x : ls.edges[j]) CHECK(t.off_limb(j, x) < 0.1);
    // And the robust line through them is the limb line, to the drawing's resolution
    // (1/16 px; the polygon's boundary samples are filled, pushing it out by up to 1/32).
    const double nn = h[j].head<2>().norm();
    const auto line = fit_line(ls.edges[j], h[j].head<2>() / nn, -h[j].z() / nn, 7.0 / 800, 800);
    REQUIRE(line);
    CHECK(t.off_limb(j, line->centre) < 0.07);
    CHECK(std::abs(line->n.dot(h[j].head<2>() / nn)) == Approx(1.0).margin(1e-6));
  }
}

TEST_CASE("search_limbs: a brighter clutter strip beside a limb is not taken for it") {
  // The rod of the test above, and a strip of 255 on the background from 3 to 9 px
  // outside limb 0, parallel to it: its edges are stronger than the rod's and in the
  // search window. The strongest edge across the limb (find_edge, the former choice) is
  // the strip's; the pairing with limb 1 at the rod's width keeps the rod's own.
  const TiltedRod t;
  const cv::Point2d a = t.corners[0], b = t.corners[1], centre = 0.5 * (t.corners[0] + t.corners[2]);
  cv::Point2d n(-(b - a).y, (b - a).x);
  n /= std::hypot(n.x, n.y);
  if (n.dot(a - centre) < 0) n = -n;
  const Shape strip{{a + 3 * n, b + 3 * n, b + 9 * n, a + 9 * n}, 255};
  const cv::Mat img = draw_shapes({640, 480}, {{t.corners, 190}, strip}, 70, 0.6);
  double t0 = 0, t1 = 0;
  REQUIRE(rod_view(t.rod, t0, t1) == RodView::kSearchable);
  const int samples = 40;
  // The former choice at every station: the strip's inner edge, 3 px out.
  int taken = 0;
  for (int i = 0; i < samples; ++i) {
    const Station st = predict_station(t.s, 0, station_on_axis(t.rod, t0, t1, i, samples), t.h[0]);
    REQUIRE(st.in_view);
    const Eigen::Vector2d normal = (st.pixel - st.centre).normalized();
    const auto hit = find_edge(img, st.pixel, normal, 6, 6);
    REQUIRE(hit);
    const Eigen::Vector2d x = t.s.camera.normalised(hit->pixel);
    taken += t.off_limb(0, x) > 2.5;
  }
  CHECK(taken == samples);
  const LimbSearch ls = search_limbs(t.s, 0, img, t.h, t0, t1, samples);
  for (int j = 0; j < 2; ++j) {
    INFO("limb " << j);
    CHECK(ls.edges[j].size() == static_cast<std::size_t>(samples));
    // On the limb, to 0.2 px: the strip's blurred edge 3 px away pulls the rod's a little.
    for (const Eigen::Vector2d& x : ls.edges[j]) CHECK(t.off_limb(j, x) < 0.2);
  }
}
