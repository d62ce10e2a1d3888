// Accuracy of the observers on rendered images of the I4's built-in scene, against
// the renderer's ground truth, over sensor noise and optical blur. Run by hand:
//
//   build/bench/bench_vision_accuracy [poses per cell, default 8] [board spec]
//   build/bench/bench_vision_accuracy presets [poses, 10] [seeds, 3] [preset...]
//
// The second form: the legs observer per realism preset (plain by default) and mechanism
// (I4, Gough-Stewart, H4), see presets_table().
//
// With a board spec (e.g. the default experiment's charuco:8x6:0.05:0.037) that board
// takes the scene's, face up on the mast above the end-effector.
//
// Columns: board corner RMS error (px), board position and rotation errors (RMS
// over poses, mm and mrad), the board pose error's chi-square over its 6 degrees of
// freedom under the observer's full covariance (mean; 1 when honest), rod direction
// error (RMS over rods and poses, mrad), rod line position error (RMS, mm), the same
// two errors in units of the observer's reported sigma_u and sigma_m (RMS; the
// position's largest component), the rod line error's chi-square over its 4 degrees of
// freedom under the full covariance (mean), the fraction of rods measured as lines, and
// the rods measured as directions only (beside a parallel rod) with their chi-square over
// 2 degrees of freedom; then
// the rod direction error per rod and per leg at noise 1 and blur 0.7 px.
//
//   build/bench/bench_vision_accuracy boards [poses per cell, default 12] [seeds, default 3]
//
// instead measures the board observer alone per mechanism (I4, Gough-Stewart, H4 built-in
// scenes) and image preset (board_accuracy below).
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "gough_kernel.hpp"
#include "h4_kernel.hpp"
#include "i4_kernel.hpp"
#include "image_effects.hpp"
#include <opencv2/imgcodecs.hpp>

#include "pmcal/vision/observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"

namespace {

/// The render options of realism preset `name` on top of the scene's.
pmcal::RenderOptions with_preset(pmcal::RenderOptions o, const std::string& name) {
  o.realism = pmcal::parse_realism(name);
  return o;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// Per realism preset and mechanism (its built-in scene, random poses in its workspace box,
/// the camera pose and nominal geometry exact): fraction of the visible rods measured,
/// rod direction error (mrad RMS and median), line position error (mm RMS), chi-square per
/// dof of the lines (4) and directions only (2) under the reported covariance (mean and
/// median), the fraction of whitened error components beyond 4, the evidence used.
int presets_table(int poses, int seeds, const std::vector<std::string>& presets) {
  const pmcal::PluginLoader loader({PMCAL_BENCH_PLUGIN_DIR}, false);
  const auto legs = pmcal::load_observer(loader, "legs");
  std::printf("%-9s %-6s %9s %7s %7s %7s %7s %7s %7s %6s  %s\n", "preset", "mech", "measured",
              "u_rms", "u_med", "p_mm", "chi2_m", "chi2_md", "dirs", ">4sd", "evidence (vp/limbs/dir/profile)");
  for (const std::string& preset : presets) {
    for (const std::string name : {std::string("i4"), std::string("gough"), std::string("h4")}) {
      const auto model = loader.load_mechanism(name);
      const pmcal::SceneFile file = pmcal::default_scene(name, loader);
      pmcal::Scene scene;
      scene.model = model.get();
      scene.xi = model->nominal().values();
      scene.setup.X_CB = file.X_BC.inverse();
      scene.setup.X_ET = file.X_ET;
      scene.camera = file.camera;
      scene.board = file.board;
      pmcal::ObserverContext context;
      context.model = model.get();
      context.xi = scene.xi;
      context.camera = scene.camera;
      context.board = scene.board;
      context.setup = scene.setup;
      const pmcal::PoseBox box = model->workspace_box();
      int visible = 0, measured = 0, lines = 0, dirs = 0, vp = 0, limbs = 0, profiled = 0, components = 0,
          beyond = 0;
      double u_ss = 0, p_ss = 0;
      std::vector<double> u_err, chi2_lines, chi2_dirs, chi2_u;
      for (int seed = 0; seed < seeds; ++seed) {
        std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(seed));
        for (int k = 0; k < poses; ++k) {
          Eigen::VectorXd X = box.lower;
          for (Eigen::Index i = 0; i < X.size(); ++i)
            X[i] = box.lower[i] + (box.upper[i] - box.lower[i]) *
                                      std::uniform_real_distribution<double>(0.2, 0.8)(rng);
          try {
            scene.q = model->ikm(scene.xi, X);
          } catch (const pmcal::Error&) {
            --k;
            continue;
          }
          pmcal::RenderOptions options = with_preset(file.render, preset);
          options.seed = 7919 * static_cast<std::uint64_t>(seed) + static_cast<std::uint64_t>(k);
          const pmcal::Rendering r = pmcal::render(scene, options);
          pmcal::Sample sample;
          sample.image = std::to_string(k);
          sample.q = scene.q;
          const pmcal::ObserverReport report = legs->observe(context, r.image, sample, nullptr);
          for (const pmcal::RodTruth& t : r.rods) visible += t.visible_fraction > 0.5;
          for (const pmcal::ObjectStatus& o : report.objects) {
            if (!o.measured) continue;
            vp += o.evidence.rfind("vanishing_point", 0) == 0;
            limbs += o.evidence.rfind("limbs", 0) == 0;
            profiled += o.evidence.find("+profile") != std::string::npos;
          }
          for (const auto& obs : sample.rods) {
            const pmcal::RodTruth& t = r.rods[static_cast<std::size_t>(obs.rod)];
            measured += t.visible_fraction > 0.5;
            const double a = std::acos(std::min(1.0, obs.u_C.dot(t.u_C)));
            u_ss += a * a;
            u_err.push_back(a);
            const Eigen::Vector3d e1 = t.u_C.unitOrthogonal(), e2 = t.u_C.cross(e1);
            const int dof = obs.m_C ? 4 : 2;
            Eigen::Matrix<double, 4, 6> E = Eigen::Matrix<double, 4, 6>::Zero();
            E.block<1, 3>(0, 0) = e1.transpose();
            E.block<1, 3>(1, 0) = e2.transpose();
            E.block<1, 3>(2, 3) = e1.transpose();
            E.block<1, 3>(3, 3) = e2.transpose();
            Eigen::Matrix<double, 6, 1> err;
            err << obs.u_C - t.u_C, Eigen::Vector3d::Zero();
            if (obs.m_C) {
              const Eigen::Vector3d dp = obs.u_C.cross(*obs.m_C) - t.u_C.cross(t.m_C);
              err.tail<3>() = dp;
              p_ss += dp.squaredNorm();
              ++lines;
            } else {
              ++dirs;
            }
            const Eigen::VectorXd e = (E * err).head(dof);
            const Eigen::MatrixXd S = (E * pmcal::rod_direction_point_covariance(obs) *
                                       E.transpose()).topLeftCorner(dof, dof);
            const Eigen::LLT<Eigen::MatrixXd> llt(S);
            const Eigen::VectorXd z = llt.matrixL().solve(e);
            (obs.m_C ? chi2_lines : chi2_dirs).push_back(z.squaredNorm() / dof);
            if (obs.m_C) chi2_u.push_back(z.head(2).squaredNorm() / 2);
            for (Eigen::Index i = 0; i < z.size(); ++i) beyond += std::abs(z[i]) > 4.0;
            components += dof;
          }
        }
      }
      const auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v) s += x;
        return v.empty() ? NAN : s / static_cast<double>(v.size());
      };
      const int n = static_cast<int>(u_err.size());
      std::printf("%-9s %-6s %4.0f%%/%-4d %7.2f %7.2f %7.2f %7.2f %7.2f %7d %5.2f%%  %d/%d/%d/%d\n",
                  preset.c_str(), name.c_str(), 100.0 * measured / std::max(1, visible), visible,
                  n ? 1e3 * std::sqrt(u_ss / n) : NAN, 1e3 * median(u_err),
                  lines ? 1e3 * std::sqrt(p_ss / lines) : NAN, mean(chi2_lines), median(chi2_lines),
                  dirs, 100.0 * beyond / std::max(1, components), vp, limbs, dirs, profiled);
      std::printf("          direction part of the lines' chi-square/2: mean %.2f median %.2f; directions only: mean %.2f median %.2f\n",
                  mean(chi2_u), median(chi2_u), mean(chi2_dirs), median(chi2_dirs));
      std::fflush(stdout);
    }
  }
  return 0;
}

/// Image presets of the board table: `plain`, `lab` and `workshop` are the renderer's
/// (render: {realism: ...}); `fx-lab` and `fx-workshop` draw a shadow edge and a glare blob
/// across the board, vignetting and JPEG over a plain rendering (tests/image_effects.hpp),
/// workshop with more blur and noise too.
const char* const kBoardPresets[] = {"plain", "lab", "workshop", "fx-lab", "fx-workshop"};

/// The board observer (camera pose known) against the renderer's truth, per mechanism and
/// preset, over `seeds`
/// seeds of `poses` random workspace poses each (central half of the workspace box): boards
/// found, position error (mm: RMS, median, max), angle error (mrad RMS), the error's
/// chi-square over 6 dof under the reported covariance (mean, median), the fraction of the
/// 6 error components beyond 4 sd, and the corners the observer dropped (per board found).
void board_accuracy(int poses, int seeds) {
  const pmcal::PluginLoader loader({PMCAL_BENCH_PLUGIN_DIR}, false);
  const auto board = pmcal::load_observer(loader, "board");
  const pmcal::i4::I4Model i4;
  const pmcal::gough::GoughModel gough;
  const pmcal::h4::H4Model h4;
  const std::pair<const char*, const pmcal::MechanismModel*> mechanisms[] = {
      {"i4", &i4}, {"gough", &gough}, {"h4", &h4}};
  std::printf("%-6s %-12s %8s %7s %7s %7s %8s %7s %7s %7s %7s\n", "mech", "preset", "found",
              "pos_rms", "pos_med", "pos_max", "rot_mrad", "chi2_mn", "chi2_md", ">4sd", "dropped");
  for (const auto& [name, model] : mechanisms) {
    const pmcal::SceneFile file = pmcal::default_scene(name, loader);
    pmcal::Scene scene;
    scene.model = model;
    scene.xi = model->nominal().values();
    scene.setup.X_CB = file.X_BC.inverse();
    scene.setup.X_ET = file.X_ET;
    scene.camera = file.camera;
    scene.board = file.board;
    pmcal::ObserverContext context;
    context.model = model;
    context.xi = scene.xi;
    context.camera = scene.camera;
    context.board = scene.board;
    // The camera pose known, 2 mm and 1 mrad off (as located from board poses): the board is
    // looked for near its prediction first, as `pmcal observe` does after its first images.
    context.setup = scene.setup;
    context.setup->X_CB.pretranslate(Eigen::Vector3d(0.002, -0.001, 0.001));
    context.setup->X_CB.prerotate(Eigen::AngleAxisd(0.001, Eigen::Vector3d::UnitX()));
    const pmcal::PoseBox box = model->workspace_box();
    for (const char* preset : kBoardPresets) {
      const std::string p = preset;
      const char* only = std::getenv("PMCAL_BENCH_ONLY");  // e.g. "i4:workshop"
      if (only != nullptr && std::string(only) != std::string(name) + ":" + p) continue;
      const bool effects = p.rfind("fx-", 0) == 0;
      const bool workshop = p == "fx-workshop";
      std::vector<double> pos, chi2;
      double rot_ss = 0;
      int found = 0, tried = 0, beyond = 0, dropped = 0;
      for (int seed = 0; seed < seeds; ++seed) {
        std::mt19937_64 rng(1000 * static_cast<std::uint64_t>(seed) + 17);
        std::uniform_real_distribution<double> uni(0.25, 0.75);
        for (int k = 0; k < poses; ++k) {
          Eigen::VectorXd X = box.lower;
          for (Eigen::Index i = 0; i < X.size(); ++i)
            X[i] = box.lower[i] + uni(rng) * (box.upper[i] - box.lower[i]);
          try {
            scene.q = model->ikm(scene.xi, X);
          } catch (const pmcal::Error&) {
            continue;
          }
          pmcal::RenderOptions options = file.render;
          options.seed = rng();
          if (workshop) options.blur_sigma_px = 1.0, options.noise_sd = 2.0;
          if (!effects) options.realism = pmcal::parse_realism(p);
          pmcal::Rendering r;
          try {
            r = pmcal::render(scene, options);
          } catch (const pmcal::Error&) {
            continue;
          }
          if (effects) {
            std::vector<cv::Point2f> px;
            for (const Eigen::Vector2d& p : r.corner_pixels)
              px.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
            r.image = pmcal::testing::apply_effects(
                r.image, pmcal::testing::random_effects(workshop, cv::boundingRect(px), rng));
          }
          ++tried;
          pmcal::Sample sample;
          sample.image = std::to_string(k);
          sample.q = scene.q;
          const pmcal::ObserverReport report = board->observe(context, r.image, sample, nullptr);
          if (!sample.board) {
            if (std::getenv("PMCAL_BENCH_WHY") != nullptr) {  // why, and the image, to look at
              for (const std::string& line : report.missing)
                std::printf("  %s %s pose %d: %s\n", name, preset, k, line.c_str());
              cv::imwrite(std::string("/tmp/board_missing_") + name + "_" + preset + "_" +
                              std::to_string(seed) + "_" + std::to_string(k) + ".png",
                          r.image);
            }
            continue;
          }
          ++found;
          for (const std::string& line : report.missing)
            if (line.find("corners dropped") != std::string::npos)
              dropped += std::atoi(line.c_str() + line.find_first_of("0123456789"));
          const Eigen::AngleAxisd e(sample.board->X_CT.linear() * r.X_CT.linear().transpose());
          Eigen::Matrix<double, 6, 1> twist;
          twist << sample.board->X_CT.translation() - r.X_CT.translation(), e.angle() * e.axis();
          const Eigen::Matrix<double, 6, 6> cov = pmcal::board_covariance(*sample.board);
          pos.push_back(1e3 * twist.head<3>().norm());
          rot_ss += e.angle() * e.angle();
          chi2.push_back(twist.dot(cov.ldlt().solve(twist)) / 6);
          for (int i = 0; i < 6; ++i) beyond += std::abs(twist[i]) > 4 * std::sqrt(cov(i, i));
        }
      }
      const auto median = [](std::vector<double> v) {
        if (v.empty()) return static_cast<double>(NAN);
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
      };
      double pos_ss = 0, chi2_sum = 0;
      for (double p : pos) pos_ss += p * p;
      for (double c : chi2) chi2_sum += c;
      const double n = std::max(1, found);
      std::printf("%-6s %-12s %4d/%-3d %7.3f %7.3f %7.3f %8.2f %7.2f %7.2f %6.2f%% %7.1f\n", name,
                  preset, found, tried, std::sqrt(pos_ss / n), median(pos),
                  pos.empty() ? NAN : *std::max_element(pos.begin(), pos.end()),
                  1e3 * std::sqrt(rot_ss / n), chi2_sum / n, median(chi2), 100.0 * beyond / (6 * n),
                  dropped / n);
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "presets") {
    const int poses = argc > 2 ? std::atoi(argv[2]) : 10;
    const int seeds = argc > 3 ? std::atoi(argv[3]) : 3;
    std::vector<std::string> presets;
    for (int i = 4; i < argc; ++i) presets.emplace_back(argv[i]);
    if (presets.empty()) presets = {"plain"};
    return presets_table(poses, seeds, presets);
  }
  if (argc > 1 && std::string(argv[1]) == "boards") {
    board_accuracy(argc > 2 ? std::atoi(argv[2]) : 12, argc > 3 ? std::atoi(argv[3]) : 3);
    return 0;
  }
  const int poses = argc > 1 ? std::atoi(argv[1]) : 8;
  const pmcal::i4::I4Model model;
  pmcal::SceneFile file = pmcal::default_scene("i4");
  if (argc > 2) {
    // Face up on the scene's 0.3 m mast, centred on it, as the default experiment puts it.
    file.board = pmcal::parse_board_spec(argv[2]);
    const Eigen::Vector2d c = file.board.top_left_T() + file.board.size() / 2;
    file.X_ET.translation() = Eigen::Vector3d(-c.x(), c.y(), 0.3);
  }
  const pmcal::PluginLoader loader({PMCAL_BENCH_PLUGIN_DIR}, false);
  const auto board = pmcal::load_observer(loader, "board");
  const auto legs = pmcal::load_observer(loader, "legs");
  pmcal::Scene scene;
  scene.model = &model;
  scene.xi = model.nominal().values();
  scene.setup.X_CB = file.X_BC.inverse();
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = file.board;
  pmcal::ObserverContext context;
  context.model = &model;
  context.xi = scene.xi;
  context.camera = scene.camera;
  context.board = scene.board;
  context.setup = scene.setup;

  std::printf("%-6s %-6s %8s %8s %8s %8s %7s %8s %8s %6s %6s %7s %8s %4s %6s\n", "noise", "blur",
              "boards", "corner", "pos_mm", "rot_mrad", "b_chi2", "u_mrad", "p_mm", "u/sd", "p/sd",
              "l_chi2", "lines", "dirs", "d_chi2");
  // Per rod, at noise 1 grey level and blur 0.7 px: direction error RMS (mrad) and count.
  std::vector<double> rod_ss(8, 0.0);
  std::vector<int> rod_n(8, 0);
  for (const double noise : {1.0, 2.0, 4.0}) {
    for (const double blur : {0.0, 0.7, 1.5}) {
      std::mt19937_64 rng(7);
      std::uniform_real_distribution<double> uni(-1.0, 1.0);
      double corner_ss = 0, pos_ss = 0, rot_ss = 0, u_ss = 0, p_ss = 0, uz_ss = 0, pz_ss = 0;
      double board_chi2 = 0, line_chi2 = 0, direction_chi2 = 0;
      int directions = 0;
      int corners = 0, boards = 0, rods = 0, rods_total = 0;
      for (int k = 0; k < poses; ++k) {
        Eigen::VectorXd X(4);
        X << 0.75 + 0.1 * uni(rng), 0.08 * uni(rng), -0.6 + 0.05 * uni(rng), 0.05 * uni(rng);
        scene.q = model.ikm(scene.xi, X);
        pmcal::RenderOptions options = file.render;
        options.noise_sd = noise;
        options.blur_sigma_px = blur;
        options.seed = 100 + static_cast<std::uint64_t>(k);
        const pmcal::Rendering r = pmcal::render(scene, options);
        pmcal::Sample sample;
        sample.image = std::to_string(k);
        sample.q = scene.q;
        if (const auto d = pmcal::detect_board(r.image, scene.board, 0.5)) {
          for (std::size_t i = 0; i < d->ids.size(); ++i, ++corners)
            corner_ss +=
                (d->pixels[i] - r.corner_pixels[static_cast<std::size_t>(d->ids[i])]).squaredNorm();
        }
        board->observe(context, r.image, sample, nullptr);
        if (sample.board) {
          ++boards;
          pos_ss += (sample.board->X_CT.translation() - r.X_CT.translation()).squaredNorm();
          const Eigen::AngleAxisd e(sample.board->X_CT.linear() * r.X_CT.linear().transpose());
          rot_ss += e.angle() * e.angle();
          Eigen::Matrix<double, 6, 1> twist;  // (dp, dw) of the measured pose from the true one
          twist << sample.board->X_CT.translation() - r.X_CT.translation(), e.angle() * e.axis();
          board_chi2 += twist.dot(pmcal::board_covariance(*sample.board).ldlt().solve(twist)) / 6;
        }
        legs->observe(context, r.image, sample, nullptr);
        rods_total += static_cast<int>(r.rods.size());
        for (const auto& obs : sample.rods) {
          const pmcal::RodTruth& t = r.rods[static_cast<std::size_t>(obs.rod)];
          const double a = std::acos(std::min(1.0, obs.u_C.dot(t.u_C)));
          u_ss += a * a;
          if (noise == 1.0 && blur == 0.7 && obs.rod >= 0 && obs.rod < 8) {
            rod_ss[static_cast<std::size_t>(obs.rod)] += a * a;
            ++rod_n[static_cast<std::size_t>(obs.rod)];
          }
          if (!obs.m_C) {  // a direction only (beside its parallel twin): chi-square on 2
            const Eigen::Vector3d e1 = t.u_C.unitOrthogonal(), e2 = t.u_C.cross(e1);
            Eigen::Matrix<double, 2, 3> E;
            E << e1.transpose(), e2.transpose();
            const Eigen::Vector2d e2d = E * (obs.u_C - t.u_C);
            const Eigen::Matrix2d S =
                E * pmcal::rod_direction_point_covariance(obs).topLeftCorner<3, 3>() * E.transpose();
            direction_chi2 += e2d.dot(S.ldlt().solve(e2d)) / 2;
            ++directions;
            continue;
          }
          const Eigen::Vector3d dp = obs.u_C.cross(*obs.m_C) - t.u_C.cross(t.m_C);
          p_ss += dp.squaredNorm();
          // Across the true line: (du.e1, du.e2, dp.e1, dp.e2).
          const Eigen::Vector3d e1 = t.u_C.unitOrthogonal(), e2 = t.u_C.cross(e1);
          Eigen::Matrix<double, 4, 6> E = Eigen::Matrix<double, 4, 6>::Zero();
          E.block<1, 3>(0, 0) = e1.transpose();
          E.block<1, 3>(1, 0) = e2.transpose();
          E.block<1, 3>(2, 3) = e1.transpose();
          E.block<1, 3>(3, 3) = e2.transpose();
          Eigen::Matrix<double, 6, 1> err;
          err << obs.u_C - t.u_C, dp;
          const Eigen::Vector4d e4 = E * err;
          const Eigen::Matrix4d S = E * pmcal::rod_direction_point_covariance(obs) * E.transpose();
          line_chi2 += e4.dot(S.ldlt().solve(e4)) / 4;
          uz_ss += std::pow(a / obs.sigma_u, 2);
          pz_ss += std::pow(dp.cwiseAbs().maxCoeff() / obs.sigma_m, 2);
          ++rods;
        }
      }
      const auto rms = [](double ss, int n) { return n > 0 ? std::sqrt(ss / n) : NAN; };
      std::printf(
          "%-6.1f %-6.1f %5d/%-2d %8.3f %8.3f %8.3f %7.2f %8.2f %8.1f %6.2f %6.2f %7.2f %7.0f%% %4d %6.2f\n",
          noise, blur, boards, poses, rms(corner_ss, corners), 1e3 * rms(pos_ss, boards),
          1e3 * rms(rot_ss, boards), board_chi2 / std::max(1, boards), 1e3 * rms(u_ss, rods),
          1e3 * rms(p_ss, rods), rms(uz_ss, rods), rms(pz_ss, rods), line_chi2 / std::max(1, rods),
          100.0 * rods / std::max(1, rods_total), directions,
          direction_chi2 / std::max(1, directions));
    }
  }
  std::printf("\nrod direction error at noise 1, blur 0.7 (mrad RMS, poses measured)\n");
  for (int leg = 0; leg < 4; ++leg) {
    const auto a = static_cast<std::size_t>(2 * leg), b = a + 1;
    const auto rms = [](double ss, int n) { return n > 0 ? 1e3 * std::sqrt(ss / n) : NAN; };
    std::printf("leg %d: rod %zu %6.2f (%d)  rod %zu %6.2f (%d)  leg %6.2f\n", leg + 1, a,
                rms(rod_ss[a], rod_n[a]), rod_n[a], b, rms(rod_ss[b], rod_n[b]), rod_n[b],
                rms(rod_ss[a] + rod_ss[b], rod_n[a] + rod_n[b]));
  }
  return 0;
}
