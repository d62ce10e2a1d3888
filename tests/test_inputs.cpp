// Inputs checked where they enter: CSV text (byte-order mark, CRLF, bounds, a linear
// duplicate check), dataset rows against the kinematics, image files cut short.
#include <filesystem>
#include <string>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "i4_kernel.hpp"
#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/vision/camera_calibration.hpp"
#include "pmcal/vision/image_file.hpp"
#include "pmcal/vision/renderer.hpp"
#include "cli_helpers.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using pmcal::CsvLimits;
using pmcal::CsvTable;
using pmcal::InputError;

namespace {

const pmcal::i4::I4Model kModel;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("pmcal_test_inputs_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string header_of(std::size_t columns) {
  std::string text;
  for (std::size_t i = 0; i < columns; ++i) text += (i ? ",c" : "c") + std::to_string(i);
  return text + "\n";
}

}  // namespace

TEST_CASE("A byte-order mark and CRLF line ends read as the plain file does", "[inputs]") {
  const std::string plain = "# poses\nX,Y\n0.5,-0.25\n\n1e-3,2\n";
  std::string crlf = "\xEF\xBB\xBF";
  for (const char c : plain) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const CsvTable a = CsvTable::parse(plain, "plain"), b = CsvTable::parse(crlf, "crlf");
  REQUIRE(b.header() == a.header());
  REQUIRE(b.rows() == 2);
  for (std::size_t r = 0; r < 2; ++r) {
    CHECK(b.line(r) == a.line(r));
    for (std::size_t c = 0; c < 2; ++c) CHECK(b.number(r, c) == a.number(r, c));
  }
  CHECK(b.number(1, 0) == 1e-3);
}

TEST_CASE("CSV bounds are refused with the file and line, up to the bound accepted",
          "[inputs]") {
  const CsvTable wide = CsvTable::parse(header_of(CsvLimits::kMaxColumns), "wide.csv");
  CHECK(wide.header().size() == CsvLimits::kMaxColumns);
  CHECK(wide.column("c999") == 999);
  CHECK_THROWS_WITH(CsvTable::parse("# x\n" + header_of(CsvLimits::kMaxColumns + 1), "w.csv"),
                    Contains("w.csv:2: 1001 fields"));
  // A name repeated far apart: both columns named (the check is a hash set, not pairs).
  std::string dup = header_of(CsvLimits::kMaxColumns);
  dup.replace(dup.rfind("c999"), 4, "c3");
  CHECK_THROWS_WITH(CsvTable::parse(dup, "d.csv"), Contains("'c3' twice (columns 4 and 1000)"));
  const std::string cell(CsvLimits::kMaxCellBytes + 1, '7');
  CHECK_THROWS_WITH(CsvTable::parse("a,b\n1," + cell + "\n", "c.csv"),
                    Contains("c.csv:2: field 2 is 4097 bytes long"));
  CHECK(CsvTable::parse("a\n" + std::string(CsvLimits::kMaxCellBytes, '7') + "\n", "ok").rows() == 1);
  std::string lines = "a\n";
  for (std::size_t i = 1; i < CsvLimits::kMaxLines; ++i) lines += "#\n";
  CHECK(CsvTable::parse(lines, "many").rows() == 0);
  CHECK_THROWS_WITH(CsvTable::parse(lines + "1", "many.csv"),
                    Contains("many.csv: 1000001 lines"));
}

TEST_CASE("A cell that is not a finite double names the row, line and column", "[inputs]") {
  const CsvTable t = CsvTable::parse("a,b\n1,2\n1e999,nan\n0x10,\n", "t.csv");
  CHECK(t.number(0, 1) == 2.0);
  CHECK_THROWS_WITH(t.number(1, 0), Contains("t.csv: row 2 (line 3): column 'a' is out of the range"));
  CHECK_THROWS_WITH(t.number(1, 1), Contains("row 2 (line 3): column 'b' is not a finite number"));
  CHECK_THROWS_WITH(t.number(2, 0), Contains("row 3 (line 4): column 'a' is not a number: '0x10'"));
  CHECK_THROWS_WITH(t.number(2, 1), Contains("column 'b' is not a number: ''"));
  CHECK_THROWS_WITH(CsvTable::parse("a,b\r1,2\r", "mac.csv"), Contains("mac.csv:1: a carriage return"));
  CHECK_THROWS_WITH(CsvTable::parse(std::string("a\n1\0\n", 5), "bin.csv"), Contains("bin.csv:2: a NUL byte"));
}

namespace {

/// A dataset of the I4 at known poses of its workspace: joints by the IKM.
pmcal::Dataset dataset_at(const Eigen::VectorXd& xi, const std::vector<Eigen::Vector4d>& poses) {
  pmcal::Dataset data;
  data.joints_file = "joints.csv";
  for (std::size_t k = 0; k < poses.size(); ++k) {
    pmcal::Sample s;
    s.image = std::to_string(k) + ".png";
    s.set = "identification";
    s.q = kModel.ikm(xi, poses[k]);
    for (int rod = 0; rod < 8; ++rod) s.rods.push_back(pmcal::RodObservation{rod});
    data.samples.push_back(s);
    data.joint_lines.push_back(static_cast<int>(k) + 2);
  }
  return data;
}

}  // namespace

TEST_CASE("Dataset rows: joints that assemble pass; a corrupt or impossible row is named",
          "[inputs]") {
  const pmcal::ParameterSet geometry = kModel.nominal();
  const Eigen::VectorXd& xi = geometry.values();
  // Corners and centre of the workspace box (the turn T at +-pi r_pinion included).
  const pmcal::PoseBox box = kModel.workspace_box();
  std::vector<Eigen::Vector4d> poses = {(box.lower + box.upper) / 2};
  for (int corner = 0; corner < 16; ++corner) {
    Eigen::Vector4d X;
    for (int j = 0; j < 4; ++j) X[j] = (corner >> j) & 1 ? box.upper[j] : box.lower[j];
    poses.push_back(X);
  }
  pmcal::Dataset data = dataset_at(xi, poses);
  CHECK_NOTHROW(pmcal::check_dataset_rows(data, kModel, geometry));

  pmcal::Dataset bad = data;
  bad.samples[3].q[0] = 1e308;
  CHECK_THROWS_WITH(pmcal::check_dataset_rows(bad, kModel, geometry),
                    Contains("joints.csv: row 4 (line 5), image '3.png'") &&
                        Contains("do not assemble"));
  // Every joint moved by 5 m: the I4 translates 5 m along x_B, exactly assembled but
  // ten box widths away (X = q + ... is linear in the q's common shift).
  bad = data;
  bad.samples[5].q.array() += 5.0;
  CHECK_THROWS_WITH(pmcal::check_dataset_rows(bad, kModel, geometry),
                    Contains("row 6 (line 7)") && Contains("far outside the workspace"));
  // Actuators 1 and 2 too far apart for legs of length L: no assembly.
  bad = data;
  bad.samples[0].q[1] = bad.samples[0].q[0] + 3 * xi[pmcal::i4::I4Kernel::L];
  CHECK_THROWS_WITH(pmcal::check_dataset_rows(bad, kModel, geometry),
                    Contains("row 1 (line 2)") && Contains("do not assemble"));
  bad = data;
  bad.samples[2].rods[7].rod = 8;
  bad.rod_rows[{"2.png", 8}] = "leg_lines.csv: row 24 (line 25)";
  CHECK_THROWS_WITH(pmcal::check_dataset_rows(bad, kModel, geometry),
                    Contains("leg_lines.csv: row 24 (line 25): rod 8 of image '2.png'") &&
                        Contains("8 rods"));
}

TEST_CASE("An image cut short anywhere is an InputError naming it; whole, it reads back",
          "[inputs]") {
  const fs::path dir = fresh_dir("images");
  cv::Mat grey(60, 80, CV_8U);
  cv::randu(grey, 0, 255);
  for (const std::string ext : {".png", ".jpg"}) {
    const fs::path whole = dir / ("whole" + ext);
    REQUIRE(cv::imwrite(whole.string(), grey));
    const cv::Mat back = pmcal::read_grey_image(whole);
    REQUIRE(back.size() == grey.size());
    if (ext == ".png") CHECK(cv::norm(back, grey, cv::NORM_INF) == 0);
    const std::string bytes = pmcal::read_text_file(whole);
    for (const double fraction : {0.0, 0.1, 0.5, 0.9}) {
      const fs::path cut = dir / ("cut" + ext);
      const auto size = std::max<std::size_t>(1, static_cast<std::size_t>(fraction * bytes.size()));
      pmcal::write_file_atomically(cut, bytes.substr(0, size));
      CHECK_THROWS_AS(pmcal::read_grey_image(cut), InputError);
      CHECK_THROWS_WITH(pmcal::read_grey_image(cut), Contains(cut.string()));
    }
    pmcal::write_file_atomically(dir / ("one_short" + ext), bytes.substr(0, bytes.size() - 1));
    CHECK_THROWS_WITH(pmcal::read_grey_image(dir / ("one_short" + ext)), Contains("truncated"));
  }
  // Data some cameras append after a JPEG's end marker does not make it truncated.
  const std::string jpeg = pmcal::read_text_file(dir / "whole.jpg");
  pmcal::write_file_atomically(dir / "appended.jpg", jpeg + std::string(100, '\x5a'));
  CHECK(cv::norm(pmcal::read_grey_image(dir / "appended.jpg"),
                 pmcal::read_grey_image(dir / "whole.jpg"), cv::NORM_INF) == 0);
  fs::remove_all(dir);
}

namespace {

/// A simulated I4 session with direct observations and noise, as `pmcal simulate` writes it.
fs::path simulated_dataset(const fs::path& dir) {
  pmcal::testing::write_file(dir, "session.yaml",
                             "mechanism: i4\n"
                             "truth:\n  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}\n"
                             "pose_sets: {base_rotation: 10, base_translation: 10, identification: 30,\n"
                             "            validation: 6, line: 0, locked: 0}\n"
                             "measurement: direct\n"
                             "noise: {board_position: 0.0005, board_angle: 0.001, leg_direction: 0.001,\n"
                             "        leg_moment: 0.001}\n"
                             "seed: 3\n");
  const auto run = pmcal::testing::run_pmcal_in(dir, fmt::format("simulate '{}' -o '{}'",
                                                                 (dir / "session.yaml").string(),
                                                                 (dir / "clean").string()));
  REQUIRE(run.exit_code == 0);
  return dir / "clean";
}

/// `clean` with joint `joint` (all joints if -1) of `rows` shifted by `shift`: finite,
/// inside the strokes, assembled, but not where the board and the legs were seen.
fs::path shifted_copy(const fs::path& clean, const fs::path& to, const std::vector<std::size_t>& rows,
                      double shift, int joint = -1) {
  pmcal::Dataset data = pmcal::read_dataset(clean, 4);
  for (const std::size_t r : rows) {
    if (joint < 0) data.samples[r].q.array() += shift;
    else data.samples[r].q[joint] += shift;
  }
  pmcal::ParameterSet nominal = kModel.nominal();
  nominal.load_yaml(clean / "geometry.yaml");
  pmcal::write_dataset(data, to, nominal);
  return to;
}

/// The calibrated L of a result's geometry file.
double calibrated_L(const fs::path& geometry_file) {
  pmcal::ParameterSet geometry = kModel.nominal();
  geometry.load_yaml(geometry_file);
  return geometry.value("L");
}

}  // namespace

TEST_CASE("A gross outlier row, finite and inside the strokes, is named after the fit",
          "[inputs]") {
  const fs::path dir = pmcal::testing::scratch_dir("inputs_outliers");
  const fs::path clean = simulated_dataset(dir);
  const auto clean_run = pmcal::testing::run_pmcal_in(
      dir, fmt::format("calibrate '{}' -o '{}'", clean.string(), (dir / "clean.yaml").string()));
  REQUIRE(clean_run.exit_code == 0);
  CHECK_THAT(clean_run.out, !Contains("gross outlier"));
  // Row 4 is base_rotation, row 30 identification (simulate writes the sets in order).
  const fs::path bad = shifted_copy(clean, dir / "bad", {3, 29}, 0.03);
  const auto run = pmcal::testing::run_pmcal_in(
      dir, fmt::format("calibrate '{}' -o '{}'", bad.string(), (dir / "bad.yaml").string()));
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("joints.csv: row 4 (line 5)") && Contains("set 'base_rotation'"));
  CHECK_THAT(run.out, Contains("joints.csv: row 30 (line 31)") && Contains("gross outlier"));
  CHECK_THAT(pmcal::read_text_file(dir / "bad.yaml"), Contains("row 30 (line 31)"));
  fs::remove_all(dir);
}

TEST_CASE("10 % outlier rows with --robust leave L within 2x of the clean error", "[inputs]") {
  const fs::path dir = pmcal::testing::scratch_dir("inputs_robust");
  const fs::path clean = simulated_dataset(dir);
  // Rows 21, 31, 41: 3 of the 30 identification rows, q1 off by 2 cm.
  const fs::path bad = shifted_copy(clean, dir / "bad", {20, 30, 40}, 0.02, 0);
  const auto L_error = [&](const fs::path& dataset, const std::string& options) {
    const fs::path result = dir / "result.yaml";
    const auto run = pmcal::testing::run_pmcal_in(
        dir, fmt::format("calibrate '{}' {} -o '{}'", dataset.string(), options, result.string()));
    REQUIRE(run.exit_code == 0);
    return std::abs(calibrated_L(dir / "result-geometry.yaml") - 0.9949);  // the session's truth
  };
  const double clean_error = L_error(clean, "");
  const double bad_error = L_error(bad, "");
  const double robust_error = L_error(bad, "--robust cauchy:3");
  INFO("L error, mm: clean " << 1e3 * clean_error << ", outliers " << 1e3 * bad_error
                            << ", outliers with --robust " << 1e3 * robust_error);
  CHECK(bad_error > 5 * clean_error);  // the outliers do matter without the robust loss
  CHECK(robust_error <= 2 * clean_error);
  const std::string result = pmcal::read_text_file(dir / "result.yaml");
  for (const char* row : {"row 21 (line 22)", "row 31 (line 32)", "row 41 (line 42)"})
    CHECK_THAT(result, Contains(row));
  fs::remove_all(dir);
}

TEST_CASE("Camera calibration: the jackknife spread of fx agrees with its sd on good views",
          "[inputs]") {
  pmcal::CameraModel truth;
  truth.width = 1024;
  truth.height = 768;
  truth.K << 774.0, 0.0, 512.0, 0.0, 774.0, 384.0, 0.0, 0.0, 1.0;
  const pmcal::BoardSpec spec = pmcal::parse_board_spec("chessboard:9x6:0.03");
  pmcal::RenderOptions options;
  options.supersampling = 2;
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;
  const Eigen::Vector3d centre_T(0.5 * spec.corners().back().x(), 0.5 * spec.corners().back().y(), 0);
  std::vector<pmcal::CalibrationView> views;
  for (int k = 0; k < 7; ++k) {  // tilted by up to 0.25 rad about x and y, turned, shifted
    options.seed = 40 + static_cast<std::uint64_t>(k);
    Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
    X_CT.linear() = (Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.25 * std::sin(1.3 * k), Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(0.25 * std::cos(2.1 * k), Eigen::Vector3d::UnitY()))
                        .toRotationMatrix();
    X_CT.translation() = Eigen::Vector3d(0.01 * k, -0.005 * k, 0.5 + 0.01 * k) - X_CT.linear() * centre_T;
    views.push_back({std::to_string(k), pmcal::render_board(truth, spec, X_CT, options).image});
  }
  const pmcal::CameraCalibration cal = pmcal::calibrate_camera(spec, views);
  const double sd = cal.stats.intrinsics_sd[0], jack = cal.fx_jackknife_sd;
  INFO("fx " << cal.camera.K(0, 0) << " sd " << sd << " jackknife sd " << jack);
  CHECK(cal.warnings.empty());
  CHECK(jack > 0.5 * sd);
  CHECK(jack < 3 * sd);
  CHECK(std::abs(cal.camera.K(0, 0) - 774.0) < 3 * jack);
}
