// The board observer: the calibration board's pose X_CT by PnP on its detected
// corners (IPPE for the planar start, then Levenberg-Marquardt), with every
// result checked and its covariance from the PnP Jacobian. With a camera pose in the
// context, the board is first looked for where the nominal model predicts it.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "pmcal/core/error.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/core/so3.hpp"

namespace {

using pmcal::log_so3;
using pmcal::ObserverReport;

/// Reprojection RMS above this (px) rejects a pose.
constexpr double kMaxRmsPx = 1.0;
/// Residual sd floor (px): corner bias the residuals cannot show, and finite weights at no noise.
constexpr double kSigmaFloorPx = 0.03;
/// The two IPPE solutions of a planar board are told apart when their sums of
/// squared residuals differ by this many residual variances (chi-square units).
constexpr double kAmbiguityChi2 = 16.0;
/// Residuals beyond this many robust sd drop their corner from the pose fit.
constexpr double kOutlierSd = 3.5;
/// Least fraction of the board's inner-corner area that the corners found must span.
constexpr double kMinCoverage = 0.3;

Eigen::Matrix3d rotation(const cv::Vec3d& rvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = R(i, j);
  return out;
}

class BoardObserver final : public pmcal::Observer {
 public:
  std::string name() const override { return "board"; }
  bool needs_setup() const override { return false; }
  pmcal::ObserverMeasures measures() const override { return {.board_pose = true}; }

  ObserverReport observe(const pmcal::ObserverContext& c, const cv::Mat& grey,
                         pmcal::Sample& sample, cv::Mat* overlay) const override {
    pmcal::check_observer_image(c, grey, sample);
    ObserverReport report;
    const auto missing = [&](std::string why) {
      report.missing.push_back(std::move(why));
      return report;
    };
    // Near where the nominal model puts the board, when the camera pose is known; else,
    // or if it is not there, in the whole frame.
    std::optional<pmcal::BoardDetection> detection;
    if (c.setup && c.model != nullptr) {
      try {
        const Eigen::VectorXd X = c.model->dkm(c.xi, sample.q);
        const Eigen::Isometry3d X_CT_predicted =
            c.setup->X_CB * c.model->end_effector(c.xi, X) * c.setup->X_ET;
        detection =
            pmcal::detect_board_near(grey, c.board, c.camera, X_CT_predicted, c.time_budget_s);
      } catch (const pmcal::Error&) {
        // No nominal pose for these joint values: the whole frame is searched.
      }
    }
    if (!detection) detection = pmcal::detect_board(grey, c.board, c.time_budget_s);
    if (!detection) return missing("board not found");
    int n = static_cast<int>(detection->ids.size());
    if (n < 6) {
      const int dropped = detection->dropped_glare + detection->dropped_shadow;
      return missing(dropped == 0 ? fmt::format("board: only {} corners found", n)
                                  : fmt::format("board: only {} good corners ({} dropped: {} in "
                                                "glare, {} in deep shadow), least 6",
                                                n, dropped, detection->dropped_glare,
                                                detection->dropped_shadow));
    }

    const std::vector<Eigen::Vector3d> corners_T = c.board.corners();
    // Corners found in one corner of the board (the rest hidden by rods, say) leave its tilt
    // weakly and, through corners refined next to an occluder, wrongly determined.
    {
      std::vector<cv::Point2f> found_T, all_T;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = corners_T.at(static_cast<std::size_t>(detection->ids[i]));
        found_T.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      }
      for (const Eigen::Vector3d& p : corners_T)
        all_T.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      std::vector<cv::Point2f> hull_found, hull_all;
      cv::convexHull(found_T, hull_found);
      cv::convexHull(all_T, hull_all);
      const double covered = cv::contourArea(hull_found) / cv::contourArea(hull_all);
      if (covered < kMinCoverage)
        return missing(fmt::format(
            "board: the {} corners found span {:.0f} % of the board's corner area (least {:.0f} %)",
            n, 100 * covered, 100 * kMinCoverage));
    }
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;  // normalised, undistorted
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = corners_T.at(static_cast<std::size_t>(detection->ids[i]));
      object.emplace_back(p.x(), p.y(), p.z());
      const Eigen::Vector2d x = c.camera.normalised(detection->pixels[i]);
      image.emplace_back(x.x(), x.y());
    }
    // Pixels per normalised unit, to state residuals in pixels.
    const double f = 0.5 * (c.camera.K(0, 0) + c.camera.K(1, 1));
    const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);

    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat errors;
    int solutions = 0;
    try {
      solutions = cv::solvePnPGeneric(object, image, I, cv::noArray(), rvecs, tvecs, false,
                                      cv::SOLVEPNP_IPPE, cv::noArray(), cv::noArray(), errors);
    } catch (const cv::Exception& e) {
      return missing(fmt::format("board: PnP failed ({})", e.what()));
    }
    if (solutions < 1) return missing("board: PnP failed");
    cv::Vec3d rvec(rvecs[0]), tvec(tvecs[0]);
    try {
      cv::solvePnPRefineLM(object, image, I, cv::noArray(), rvec, tvec);
    } catch (const cv::Exception& e) {
      return missing(fmt::format("board: PnP refinement failed ({})", e.what()));
    }
    if (!std::isfinite(rvec[0] + rvec[1] + rvec[2] + tvec[0] + tvec[1] + tvec[2]))
      return missing("board: PnP gave a non-finite pose");

    Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
    // Residuals, in pixels through the full camera model, and in front of the camera.
    std::vector<double> r_px(static_cast<std::size_t>(n));
    const auto residuals = [&]() {
      X_CT.linear() = rotation(rvec);
      X_CT.translation() << tvec[0], tvec[1], tvec[2];
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p_C = X_CT * corners_T[static_cast<std::size_t>(detection->ids[i])];
        const auto pixel = c.camera.project(p_C);
        if (p_C.z() <= 0 || !pixel) return false;
        r_px[static_cast<std::size_t>(i)] = (*pixel - detection->pixels[i]).norm();
      }
      return true;
    };
    if (!residuals()) return missing("board: pose behind the camera");
    // Corners the pose does not fit (a shadow edge or an occluder across their window)
    // beyond kOutlierSd robust sd of the residuals are dropped and the pose refitted.
    int outliers = 0;
    for (int pass = 0; pass < 3; ++pass) {
      std::vector<double> sorted = r_px;
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
      // The median of |r| for a 2D Gaussian residual of sd s per coordinate is 1.177 s.
      const double limit = kOutlierSd * std::max(sorted[static_cast<std::size_t>(n / 2)] / 1.177,
                                                 kSigmaFloorPx);
      std::vector<cv::Point3d> o;
      std::vector<cv::Point2d> im;
      pmcal::BoardDetection kept = *detection;
      kept.ids.clear();
      kept.pixels.clear();
      for (int i = 0; i < n; ++i) {
        if (r_px[static_cast<std::size_t>(i)] > limit) continue;
        o.push_back(object[static_cast<std::size_t>(i)]);
        im.push_back(image[static_cast<std::size_t>(i)]);
        kept.ids.push_back(detection->ids[i]);
        kept.pixels.push_back(detection->pixels[i]);
      }
      const int dropped = n - static_cast<int>(o.size());
      if (dropped == 0 || static_cast<int>(o.size()) < std::max(6, n - n / 4)) break;
      outliers += dropped;
      object = std::move(o);
      image = std::move(im);
      *detection = std::move(kept);
      n = static_cast<int>(object.size());
      r_px.resize(static_cast<std::size_t>(n));
      try {
        cv::solvePnPRefineLM(object, image, I, cv::noArray(), rvec, tvec);
      } catch (const cv::Exception& e) {
        return missing(fmt::format("board: PnP refinement failed ({})", e.what()));
      }
      if (!residuals()) return missing("board: pose behind the camera");
    }
    if (detection->dropped_glare + detection->dropped_shadow + outliers > 0)
      report.missing.push_back(fmt::format(
          "board: {} corners dropped ({} in glare, {} in deep shadow, {} off the pose fit)",
          detection->dropped_glare + detection->dropped_shadow + outliers,
          detection->dropped_glare, detection->dropped_shadow, outliers));
    double ss_px = 0.0;
    for (const double r : r_px) ss_px += r * r;
    const double rms_px = std::sqrt(ss_px / n);
    if (!std::isfinite(rms_px) || rms_px > kMaxRmsPx)
      return missing(
          fmt::format("board: reprojection RMS {:.3g} px above {} px", rms_px, kMaxRmsPx));

    // Residual variance per coordinate (normalised units) and the planar ambiguity (IPPE).
    const int dof = 2 * n - 6;
    const double s2 = std::max(ss_px / dof, kSigmaFloorPx * kSigmaFloorPx) / (f * f);
    if (solutions >= 2) {
      const double e0 = errors.at<double>(0), e1 = errors.at<double>(1);
      const double chi2 = 2.0 * n * (e1 * e1 - e0 * e0) / s2;  // OpenCV: RMS per coordinate
      if (chi2 < kAmbiguityChi2)
        return missing(fmt::format("board: ambiguous pose (chi2 gap {:.3g})", chi2));
    }

    // Covariance of (rvec, tvec) from the PnP Jacobian, then in the twist (dp, dw).
    std::vector<cv::Point2d> projected;
    cv::Mat jacobian;
    cv::projectPoints(object, rvec, tvec, I, cv::noArray(), projected, jacobian);
    Eigen::MatrixXd J(2 * n, 6);
    for (int i = 0; i < 2 * n; ++i)
      for (int j = 0; j < 6; ++j) J(i, j) = jacobian.at<double>(i, j);
    const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(JtJ, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (svd.singularValues()(5) <= 1e-12 * svd.singularValues()(0))
      return missing("board: pose not determined by the corners found");
    const Eigen::Matrix<double, 6, 6> cov_rt = s2 * JtJ.inverse();
    // dw = G dr: numerical derivative of log(exp(r + dr) exp(r)^T).
    Eigen::Matrix3d G;
    const double h = 1e-7;
    for (int k = 0; k < 3; ++k) {
      cv::Vec3d r = rvec;
      r[k] += h;
      G.col(k) = log_so3(rotation(r) * X_CT.linear().transpose()) / h;
    }
    Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Zero();  // (dr, dt) -> (dp, dw)
    T.block<3, 3>(0, 3).setIdentity();
    T.block<3, 3>(3, 0) = G;
    const Eigen::Matrix<double, 6, 6> cov = T * cov_rt * T.transpose();

    pmcal::BoardObservation board;
    board.X_CT = X_CT;
    board.sigma = cov.diagonal().cwiseMax(0.0).cwiseSqrt().cwiseMax(1e-12);
    board.covariance = cov;
    sample.board = board;

    if (overlay != nullptr) draw(*overlay, c, *detection, X_CT);
    return report;
  }

 private:
  static void draw(cv::Mat& overlay, const pmcal::ObserverContext& c,
                   const pmcal::BoardDetection& d, const Eigen::Isometry3d& X_CT) {
    for (const auto& p : d.pixels)
      cv::circle(overlay, cv::Point2d(p.x(), p.y()), 3, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    const double length = 3.0 * c.board.square;
    const auto origin = c.camera.project(X_CT.translation());
    if (!origin) return;
    const cv::Scalar colours[3] = {cv::Scalar(0, 0, 255), cv::Scalar(0, 255, 0),
                                   cv::Scalar(255, 0, 0)};
    for (int k = 0; k < 3; ++k) {
      const auto tip = c.camera.project(X_CT * Eigen::Vector3d(length * Eigen::Vector3d::Unit(k)));
      if (tip)
        cv::line(overlay, cv::Point2d(origin->x(), origin->y()), cv::Point2d(tip->x(), tip->y()),
                 colours[k], 2, cv::LINE_AA);
    }
  }
};

}  // namespace

PMCAL_OBSERVER_PLUGIN(BoardObserver, "board", "1.0.0",
                      "Calibration board pose by PnP on its corners, with its covariance")
