#include "pmcal/vision/observe.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/camera_pose.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/image_file.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/core/so3.hpp"

namespace fs = std::filesystem;

namespace pmcal {

namespace {

/// Images on which the first observers run before the camera is located.
constexpr int kLocatingImages = 12;

/// Runs body(k) for k in [0, n) on `threads` threads; rethrows the first exception.
template <typename Body>
void parallel_for(int n, int threads, const Body& body) {
  const int count = std::max(
      1,
      std::min(n, threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency())));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex mutex;
  const auto work = [&] {
    for (int k = next++; k < n; k = next++) {
      try {
        throw_if_interrupted();  // SIGINT/SIGTERM: no further image
        body(k);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < count; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// How well the predicted limb lines of every rod sit on image edges: the mean of
/// the smoothed gradient magnitude at points along them (out of view counts 0).
double limb_score(const MechanismModel& model, const Eigen::VectorXd& xi, const CameraModel& camera,
                  const Setup& setup, const std::vector<Eigen::VectorXd>& poses,
                  const std::vector<cv::Mat>& gradients) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const cv::Mat& g = gradients[k];
    for (const Rod& rod : model.legs(xi, poses[k])) {
      const Eigen::Vector3d A = setup.X_CB * rod.A, B = setup.X_CB * rod.B;
      const Eigen::Vector3d u = (B - A).normalized();
      const Eigen::Vector3d p0 = A - A.dot(u) * u;
      if (p0.norm() <= 2 * rod.radius) continue;
      const Eigen::Vector3d e1 = p0.normalized(), e2 = u.cross(e1);
      const double a = rod.radius / p0.norm(), b = std::sqrt(1 - a * a);
      for (const Eigen::Vector3d h :
           {Eigen::Vector3d(a * e1 - b * e2), Eigen::Vector3d(a * e1 + b * e2)}) {
        for (int i = 0; i < 16; ++i) {
          ++count;
          const Eigen::Vector3d P = A + (0.15 + 0.7 * i / 15.0) * (B - A) - rod.radius * h;
          if (P.z() < 0.05) continue;
          const auto px = camera.project(P);
          if (!px || px->x() < 0 || px->y() < 0 || px->x() > g.cols - 1 || px->y() > g.rows - 1)
            continue;
          sum += g.at<float>(static_cast<int>(std::lround(px->y())),
                             static_cast<int>(std::lround(px->x())));
        }
      }
    }
  }
  return count > 0 ? sum / count : 0.0;
}

/// The camera located along the rotation axis that every board pose shares (an I4
/// turns about z_B only; see resolve_shared_axis): where the predicted limbs of
/// every rod meet image edges, on a few images spread over the set.
Setup locate_along_shared_axis(const MechanismModel& model, const Eigen::VectorXd& xi,
                               const CameraModel& camera, const Setup& setup,
                               const std::vector<const Sample*>& with_boards,
                               const std::vector<const cv::Mat*>& images) {
  if (!shared_axis_shift(model, xi, setup, with_boards)) return setup;
  const auto count = static_cast<int>(with_boards.size());
  std::vector<Eigen::VectorXd> used_poses;
  std::vector<cv::Mat> gradients;
  const int used = std::min(count, 6);
  for (int i = 0; i < used; ++i) {
    const auto k = static_cast<std::size_t>(i * count / used);
    cv::Mat blurred, gx, gy, magnitude;
    cv::GaussianBlur(*images[k], blurred, cv::Size(0, 0), 2.5);
    cv::Sobel(blurred, gx, CV_32F, 1, 0);
    cv::Sobel(blurred, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, magnitude);
    gradients.push_back(magnitude);
    used_poses.push_back(model.dkm(xi, with_boards[k]->q));
  }
  return resolve_shared_axis(model, xi, setup, with_boards, [&](const Setup& candidate) {
    return limb_score(model, xi, camera, candidate, used_poses, gradients);
  });
}

std::string image_label(const Sample& s, const std::string& line) {
  return line.rfind("rod", 0) == 0 ? fmt::format("image {}, {}", s.image, line)
                                   : fmt::format("image {}: {}", s.image, line);
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string diagnostics_row(const Sample& s, const std::string& observer, const ObjectStatus& o) {
  return fmt::format("{},{},{},{},{},{},{}", csv_field(s.image), observer, csv_field(o.object),
                     o.measured ? "measured" : "refused", csv_field(o.evidence),
                     csv_field(o.reason), std::isfinite(o.chi2) ? fmt::format("{:.4g}", o.chi2) : "");
}

}  // namespace

ObserveSummary observe_images(const PluginLoader& loader, const MechanismModel& model,
                              const Eigen::VectorXd& nominal, const CameraModel& camera,
                              const BoardSpec& board, const fs::path& image_dir,
                              std::vector<Sample>& samples, const ObserveOptions& options) {
  std::vector<std::shared_ptr<const Observer>> first, second;
  bool runs_board = false;  // some observer measures board poses
  for (const auto& name : options.observers) {
    auto observer = load_observer(loader, name);
    runs_board = runs_board || observer->measures().board_pose;
    (observer->needs_setup() ? second : first).push_back(std::move(observer));
  }

  // Every image is read and checked before any work.
  const int n = static_cast<int>(samples.size());
  std::vector<cv::Mat> images(samples.size());
  parallel_for(n, options.threads, [&](int k) {
    const fs::path file = image_dir / samples[k].image;
    PMCAL_THROW_UNLESS(fs::is_regular_file(file), InputError, "image '{}': file {} not found",
                       samples[k].image, file.string());
    const cv::Mat grey = read_grey_image(file);
    PMCAL_THROW_UNLESS(grey.cols == camera.width && grey.rows == camera.height, InputError,
                       "image '{}': {} is {} x {} pixels, the camera's are {} x {}",
                       samples[k].image, file.string(), grey.cols, grey.rows, camera.width,
                       camera.height);
    images[k] = grey;
  });
  if (options.overlay_dir) fs::create_directories(*options.overlay_dir);
  std::vector<cv::Mat> overlays(samples.size());
  if (options.overlay_dir)
    for (int k = 0; k < n; ++k) cv::cvtColor(images[k], overlays[k], cv::COLOR_GRAY2BGR);

  ObserverContext context;
  context.model = &model;
  context.xi = nominal;
  context.camera = camera;
  context.board = board;
  context.time_budget_s = options.time_budget_s;
  std::vector<std::vector<std::string>> missing(samples.size());
  std::vector<std::vector<std::string>> diagnostics(samples.size());  // the last run's rows
  // Runs `observers` on the images `which` (all when it is empty).
  const auto run = [&](const std::vector<std::shared_ptr<const Observer>>& observers,
                       const std::vector<int>& which = {}) {
    const int count = which.empty() ? n : static_cast<int>(which.size());
    parallel_for(count, options.threads, [&](int i) {
      const int k = which.empty() ? i : which[static_cast<std::size_t>(i)];
      for (const auto& observer : observers) {
        const ObserverMeasures measures = observer->measures();
        if (measures.board_pose) samples[k].board.reset();
        if (measures.rod_lines) samples[k].rods.clear();
        std::erase_if(diagnostics[k], [&](const std::string& row) {
          return row.rfind(csv_field(samples[k].image) + "," + observer->name() + ",", 0) == 0;
        });
        const ObserverReport report = observer->observe(
            context, images[k], samples[k], options.overlay_dir ? &overlays[k] : nullptr);
        for (const auto& line : report.missing) missing[k].push_back(image_label(samples[k], line));
        for (const ObjectStatus& o : report.objects)
          diagnostics[k].push_back(diagnostics_row(samples[k], observer->name(), o));
      }
    });
  };
  // The first observers on a few images spread over the set, the camera located from
  // their boards, then on the rest with that camera pose: the board observer looks for
  // each board where the nominal model puts it, a few times faster than in the whole frame.
  {
    std::vector<int> locating, rest;
    const int used = std::min(n, kLocatingImages);
    for (int i = 0, next = 0; i < n; ++i) {
      const bool pick = next < used && i == next * n / used;
      (pick ? locating : rest).push_back(i);
      next += pick;
    }
    run(first, locating);
    std::vector<const Sample*> with_boards;
    for (int k : locating)
      if (samples[k].board) with_boards.push_back(&samples[k]);
    if (runs_board && !rest.empty() && with_boards.size() >= 3) {
      try {
        context.setup = refine_setup(model, nominal, initial_setup(model, nominal, with_boards),
                                     with_boards);
      } catch (const Error&) {
        context.setup.reset();  // the rest searched in the whole frame
      }
    }
    if (!rest.empty()) run(first, rest);
    context.setup.reset();
  }

  ObserveSummary summary;
  if (!second.empty()) {
    std::vector<const Sample*> with_boards;
    std::vector<const cv::Mat*> board_images;
    for (int k = 0; k < n; ++k)
      if (samples[k].board) {
        with_boards.push_back(&samples[k]);
        board_images.push_back(&images[k]);
      }
    std::optional<Setup> setup;
    try {
      setup = initial_setup(model, nominal, with_boards);
      setup = refine_setup(model, nominal, *setup, with_boards);
      setup = locate_along_shared_axis(model, nominal, camera, *setup, with_boards, board_images);
    } catch (const Error& e) {
      summary.missing.push_back(fmt::format(
          "camera not located from {} board poses{} ({}): no {} observation", with_boards.size(),
          runs_board ? "" : " (no board observer ran)", e.what(), second.front()->name()));
    }
    if (setup) {
      context.setup = setup;
      run(second);
    }
  }

  for (int k = 0; k < n; ++k) {
    summary.images += 1;
    summary.boards += samples[k].board.has_value();
    summary.rods += static_cast<int>(samples[k].rods.size());
    summary.missing.insert(summary.missing.end(), missing[k].begin(), missing[k].end());
  }
  if (options.diagnostics_file) {
    std::string csv = "image,observer,object,status,evidence,reason,chi2\n";
    for (const auto& rows : diagnostics)
      for (const auto& row : rows) csv += row + "\n";
    write_file_atomically(*options.diagnostics_file, csv);
  }
  if (options.overlay_dir) {
    for (int k = 0; k < n; ++k) {
      std::string name = samples[k].image;
      std::replace(name.begin(), name.end(), '/', '_');
      std::vector<uchar> png;
      cv::imencode(".png", overlays[k], png);
      write_file_atomically(
          *options.overlay_dir / (fs::path(name).replace_extension(".png")),
          std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    }
  }
  return summary;
}

}  // namespace pmcal
