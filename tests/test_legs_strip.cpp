// The strip and the limbs refined by the profile fit on a rod drawn with OpenCV's
// primitives (a flat bar, area-sampled and blurred: the model with no shading), from the
// edge search's lines to the axis; and the observer's refusal of a context without the
// camera pose.
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "pmcal/core/error.hpp"
#include "pmcal/observers/legs/axis.hpp"
#include "pmcal/observers/legs/legs_observer.hpp"
#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal/observers/legs/strip.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

/// The quadrilateral drawn 16 times larger and area-averaged down, then blurred.
cv::Mat draw_polygon(cv::Size size, const std::vector<cv::Point2d>& corners, double inside,
                     double outside, double blur_px) {
  constexpr int kScale = 16;
  cv::Mat big(size.height * kScale, size.width * kScale, CV_8U, cv::Scalar(outside));
  // Vertices to 1/256 of a large pixel (8 fractional bits); the large pixel (i, j) covers
  // [i / 16 - 0.5, (i + 1) / 16 - 0.5) of the image, its centre at ((i + 0.5) / 16 - 0.5).
  constexpr int kShift = 8;
  std::vector<cv::Point> pts;
  for (const cv::Point2d& c : corners)
    pts.emplace_back(static_cast<int>(std::lround(((c.x + 0.5) * kScale - 0.5) * (1 << kShift))),
                     static_cast<int>(std::lround(((c.y + 0.5) * kScale - 0.5) * (1 << kShift))));
  cv::fillConvexPoly(big, pts, cv::Scalar(inside), cv::LINE_8, kShift);
  cv::Mat small;
  cv::resize(big, small, size, 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(0, 0), blur_px);
  return small;
}

}  // namespace

TEST_CASE("strip and profile fit: a drawn rod's limbs and axis, the bias floor on top") {
  SceneView s;
  s.camera.width = 640;
  s.camera.height = 480;
  s.camera.K << 800, 0, 319.5, 0, 800, 239.5, 0, 0, 1;
  s.f = 800;
  PredictedRod rod;
  rod.A = Eigen::Vector3d(-0.25, -0.1, 2.0);
  rod.B = Eigen::Vector3d(0.25, 0.12, 2.1);
  rod.L = (rod.B - rod.A).norm();
  rod.u = (rod.B - rod.A) / rod.L;
  rod.r = 0.008;  // 3.2 px half-width, as the built-in scene's rods
  s.rods = {rod};
  s.X_CT.translation() = Eigen::Vector3d(100, 100, 100);  // the board out of the way
  Eigen::Vector3d h[2];
  limb_planes(rod.A, rod.u, rod.r, h[0], h[1]);
  // The limb points at both ends, moved half a large pixel (1/32 px) toward the other limb:
  // the fill takes in the pixels on the boundary. (Measured: without this, each limb
  // comes out 0.06 px outward; with it, 0.03 px.)
  const double kInward = 1.0 / 32;
  std::vector<cv::Point2d> corners;
  for (const int j : {0, 1})
    for (const double t : {j == 0 ? -0.2 : 1.2, j == 0 ? 1.2 : -0.2}) {
      const Eigen::Vector3d axis = rod.A + t * rod.L * rod.u;
      const Eigen::Vector2d x = *s.camera.project(axis - rod.r * h[j]);
      const Eigen::Vector2d other = *s.camera.project(axis - rod.r * h[1 - j]);
      const Eigen::Vector2d c = x + (other - x).normalized() * kInward;
      corners.emplace_back(c.x(), c.y());
    }
  const cv::Mat img = draw_polygon({640, 480}, corners, 170, 70, 0.6);
  double t0 = 0, t1 = 0;
  REQUIRE(rod_view(rod, t0, t1) == RodView::kSearchable);
  const int samples = 60;
  const LimbSearch ls = search_limbs(s, 0, img, h, t0, t1, samples);
  LineFit fits[2];
  for (int j = 0; j < 2; ++j) {
    const double nn = h[j].head<2>().norm();
    const auto fit = fit_line(ls.edges[j], h[j].head<2>() / nn, -h[j].z() / nn, 7.0 / 800, 800);
    REQUIRE(fit);
    fits[j] = *fit;
  }
  const double spacing_px = 4.0;
  int chunks = 0;
  std::vector<StripPixel> strip = collect_strip(s, 0, img, h, t0, t1, ls, fits, spacing_px, chunks);
  CHECK(chunks == (samples + kStationsPerChunk - 1) / kStationsPerChunk);
  // Every pixel within the limbs and kStripMarginPx beyond them (+ half a pixel's diagonal).
  for (const StripPixel& p : strip)
    CHECK(std::abs(p.s) <= 3.2 + kStripMarginPx + 0.75);
  Eigen::Matrix4d cov = Eigen::Matrix4d::Identity();
  double sigma = 0.8;
  REQUIRE(refine_limbs(strip, chunks, samples, spacing_px, 800, fits, cov, sigma));
  // The limbs on the drawn ones to about the drawing's resolution (1/16 px), the blur near
  // the Gaussian's 0.6 px and the area sampling's together (0.67 px).
  for (int j = 0; j < 2; ++j) {
    const double nn = h[j].head<2>().norm();
    CHECK(std::abs(h[j].dot(fits[j].centre.homogeneous()) / nn) * 800 < 0.05);
  }
  CHECK(sigma == Approx(0.67).margin(0.1));
  // The bias floor: at least b^2 / 2 on each offset (b = 0.02 px at this blur).
  CHECK(cov(0, 0) * 800 * 800 >= 0.5 * kProfileBiasPx * kProfileBiasPx);
  CHECK(cov(2, 2) * 800 * 800 >= 0.5 * kProfileBiasPx * kProfileBiasPx);
  // And the axis back: a 6.4 px wide rod, so 0.06 px on the width is 1 % of the range.
  const AxisEstimate axis = assemble_axis(fits[0], fits[1], h, rod.r, rod.u, cov, 800);
  const Eigen::Vector3d nearest = rod.A - rod.A.dot(rod.u) * rod.u;
  CHECK(axis.p.norm() == Approx(nearest.norm()).epsilon(0.01));
  CHECK(std::acos(std::min(1.0, axis.u.dot(rod.u))) < 0.02);
}

TEST_CASE("observe_legs: a context without the mechanism or the camera pose is an InputError") {
  pmcal::ObserverContext c;
  c.camera.width = 64;
  c.camera.height = 48;
  const cv::Mat grey(48, 64, CV_8U, cv::Scalar(0));
  pmcal::Sample sample;
  sample.image = "0001.png";
  CHECK_THROWS_AS(observe_legs(c, grey, sample, nullptr), pmcal::InputError);
  // An image of another size: also an InputError, naming the image.
  const cv::Mat small(10, 10, CV_8U, cv::Scalar(0));
  CHECK_THROWS_WITH(observe_legs(c, small, sample, nullptr), Catch::Contains("0001.png"));
}
