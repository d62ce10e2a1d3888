// The legs observer on rods whose sides darken and which carry a highlight stripe (a metal
// rod lit from above), drawn here pixel by pixel from the true cylinders: the limbs seen
// sit inside the true ones, which tilts each rod's own limb convergence (eq. 7) in depth;
// the I4's parallelogram rods give the direction from their vanishing point instead.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <set>

#include "i4_kernel.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const i4::I4Model kModel;

/// Grey level across a lit metal rod at s in [-1, 1] (its limbs at -1 and 1): dark sides,
/// a bright highlight stripe off centre.
double shade(double s) {
  return 35.0 + 120.0 * std::sqrt(std::max(0.0, 1.0 - s * s)) +
         70.0 * std::exp(-std::pow((s - 0.35) / 0.12, 2));
}

/// `image` with the rods of `truth` painted over it (3 x 3 samples per pixel), nearest
/// rod first, and a dark clutter line 9 px beside rod 0.
cv::Mat paint_rods(const cv::Mat& image, const CameraModel& camera,
                   const std::vector<RodTruth>& truth) {
  cv::Mat out = image.clone();
  const Eigen::Matrix3d K_inv = camera.K.inverse();
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      double sum = 0.0;
      for (int sy = 0; sy < 3; ++sy)
        for (int sx = 0; sx < 3; ++sx) {
          const Eigen::Vector3d v =
              (K_inv * Eigen::Vector3d(x + (sx - 1) / 3.0, y + (sy - 1) / 3.0, 1.0)).normalized();
          double grey = out.at<uchar>(y, x), depth = 1e9;
          for (const RodTruth& t : truth) {
            // Closest approach of the ray t_v v to the axis A + s u.
            const Eigen::Vector3d& A = t.A_C;
            const double L = (t.B_C - A).norm(), b = v.dot(t.u_C), c = 1.0 - b * b;
            if (c < 1e-9) continue;
            const double s = (v.dot(A) * b - t.u_C.dot(A)) / c, tv = v.dot(A + s * t.u_C);
            if (s < 0.0 || s > L || tv <= 0.0) continue;
            const Eigen::Vector3d d = tv * v - (A + s * t.u_C);
            if (d.norm() >= t.radius || tv >= depth) continue;
            // Across coordinate, signed by the side of the axis the ray passes.
            const Eigen::Vector3d across = t.u_C.cross(A).normalized();
            depth = tv;
            grey = shade(d.dot(across) / t.radius);
          }
          sum += grey;
        }
      out.at<uchar>(y, x) = static_cast<uchar>(std::clamp(sum / 9.0, 0.0, 255.0));
    }
  return out;
}

}  // namespace

TEST_CASE("legs observer: darkened rod sides; parallel rods give the depth tilt from their vanishing point") {
  const SceneFile file = default_scene("i4");
  Scene s;
  s.model = &kModel;
  s.xi = kModel.nominal().values();
  s.q = kModel.ikm(s.xi, (Eigen::VectorXd(4) << 0.75, 0.0, -0.6, 0.0).finished());
  s.setup.X_CB = file.X_BC.inverse();
  s.setup.X_ET = file.X_ET;
  s.camera = file.camera;
  s.board = file.board;
  RenderOptions o;
  o.supersampling = 2;
  o.draw_board = false;
  const Rendering r = render(s, o);
  cv::Mat image = paint_rods(r.image, s.camera, r.rods);
  cv::Mat noise(image.size(), CV_32F);
  cv::randn(noise, 0.0, 1.0);
  image.convertTo(image, CV_32F);
  image += noise;
  image.convertTo(image, CV_8U);

  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  const auto legs = load_observer(loader, "legs");
  ObserverContext c;
  c.model = &kModel;
  c.xi = s.xi;
  c.camera = s.camera;
  c.board = s.board;
  c.setup = s.setup;
  Sample sample;
  sample.image = "shaded";
  sample.q = s.q;
  const ObserverReport report = legs->observe(c, image, sample, nullptr);
  INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
  // Every rod has a row saying what became of it.
  std::set<std::string> objects;
  for (const ObjectStatus& st : report.objects) objects.insert(st.object);
  CHECK(objects.size() == r.rods.size());

  int visible = 0, from_vanishing_point = 0;
  for (const RodTruth& t : r.rods) visible += t.visible_fraction > 0.5;
  for (const ObjectStatus& st : report.objects)
    from_vanishing_point += st.measured && st.evidence.rfind("vanishing_point", 0) == 0;
  CHECK(static_cast<int>(sample.rods.size()) >= visible - 2);
  CHECK(from_vanishing_point >= 4);
  for (const RodObservation& obs : sample.rods) {
    const RodTruth& t = r.rods.at(static_cast<std::size_t>(obs.rod));
    const double angle = std::acos(std::min(1.0, obs.u_C.dot(t.u_C)));
    INFO("rod " << obs.rod << ": angle " << angle << " sigma_u " << obs.sigma_u);
    CHECK(angle < 4.0 * obs.sigma_u);
    CHECK(angle < 0.03);
  }
}
