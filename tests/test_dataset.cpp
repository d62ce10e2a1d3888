// Dataset directories: round trip of a synthetic I4 session, the hand-written
// example of docs/dataset.md, and every malformed-input error.
#include <filesystem>

#include <unistd.h>
#include <map>

#include "i4_kernel.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using pmcal::Dataset;
using pmcal::InputError;
using pmcal::Sample;

namespace {

const pmcal::i4::I4Model kModel;

fs::path fresh_dir(const std::string& name) {
  // Per process: ctest runs test cases in parallel.
  const fs::path dir = fs::temp_directory_path() / ("pmcal_test_dataset_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// X_CB: the camera 2 m in front of the workspace, slightly turned.
Eigen::Isometry3d camera_from_base() {
  Eigen::Isometry3d X_CB = Eigen::Isometry3d::Identity();
  X_CB.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(-1.4, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_CB.translation() = Eigen::Vector3d(-0.4, 0.3, 2.0);
  return X_CB;
}

/// One image of the I4 at pose X: encoders from the IKM, board and rod lines in C.
Sample observe(const Eigen::VectorXd& xi, const Eigen::Vector4d& X, std::string image,
               std::string set) {
  const Eigen::Isometry3d X_CB = camera_from_base();
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
  X_ET.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_ET.translation() = Eigen::Vector3d(0.01, -0.02, -0.05);
  Sample s;
  s.image = std::move(image);
  s.set = std::move(set);
  s.q = kModel.ikm(xi, X);
  s.board.emplace();  // default standard deviations
  s.board->X_CT = X_CB * kModel.end_effector(xi, X) * X_ET;
  for (const pmcal::Rod& rod : kModel.legs(xi, X)) {
    pmcal::RodObservation obs;
    obs.rod = static_cast<int>(s.rods.size());
    const Eigen::Vector3d p_CA = X_CB * rod.A;
    obs.u_C = (X_CB.linear() * (rod.B - rod.A)).normalized();
    obs.m_C = p_CA.cross(obs.u_C);
    s.rods.push_back(obs);
  }
  return s;
}

Dataset synthetic_dataset() {
  const Eigen::VectorXd xi = kModel.nominal().values();
  Dataset data;
  data.mechanism = "i4";
  data.samples.push_back(observe(xi, {0.70, 0.05, -0.60, 0.01}, "img_000.png", "identification"));
  data.samples.push_back(observe(xi, {0.85, -0.12, -0.45, -0.03}, "img_001.png", "identification"));
  data.samples.push_back(observe(xi, {0.62, 0.15, -0.72, 0.05}, "img_002.png", "validation"));
  data.samples.push_back(observe(xi, {0.90, 0.00, -0.55, 0.0}, "img_003.png", "locked_2"));
  // Variety: a sample without board, rods without moment, missing rods, custom sigmas.
  data.samples[1].board.reset();
  data.samples[2].rods[3].m_C.reset();
  data.samples[2].rods[5].m_C.reset();
  data.samples[3].rods.erase(data.samples[3].rods.begin() + 1, data.samples[3].rods.begin() + 4);
  data.samples[0].board->sigma << 1e-4, 2e-4, 3e-4, 1.0 / 3.0, 5e-3, 6e-3;
  data.samples[0].rods[2].sigma_u = 0.1 + 0.2;
  data.samples[0].rods[2].sigma_m = 7e-5;
  data.samples[0].q[1] = 0.1 + 0.2;  // no short decimal form
  return data;
}

void write(const fs::path& file, const std::string& text) { pmcal::write_file_atomically(file, text); }

/// A small valid hand-written dataset, as in docs/dataset.md.
std::map<std::string, std::string> example_files() {
  return {
      {"dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\n"},
      {"geometry.yaml", "mechanism: i4\nparameters:\n  L: 1.001\n"},
      {"joints.csv",
       "image,set,q1,q2,q3,q4\n"
       "0,identification,-0.310,-0.455,-0.318,-0.459\n"
       "1,identification,-0.250,-0.402,-0.270,-0.398\n"},
      {"board_poses.csv",
       "image,rx,ry,rz,tx,ty,tz\n"
       "0,1.2,-1.1,1.2,0.102,-0.410,2.25\n"
       "1,1.2,-1.1,1.3,0.098,-0.380,2.21\n"},
      {"leg_lines.csv",
       "image,rod,ux,uy,uz,mx,my,mz\n"
       "0,0,0.5,-0.1,0.86,,,\n"
       "0,1,0.5,-0.1,0.86,0.01,0.2,-0.0058\n"
       "1,0,0.5,-0.1,0.85,,,\n"},
  };
}

fs::path write_files(const std::string& name, const std::map<std::string, std::string>& files) {
  const fs::path dir = fresh_dir(name);
  for (const auto& [file, text] : files) write(dir / file, text);
  return dir;
}

/// Reading the example with `file` replaced by `text` fails with a message holding each of `parts`.
void fails(const std::string& file, const std::string& text, const std::vector<std::string>& parts) {
  auto files = example_files();
  files[file] = text;
  const fs::path dir = write_files("bad", files);
  INFO(file << ":\n" << text);
  try {
    pmcal::read_dataset(dir, 4);
    FAIL("no error");
  } catch (const InputError& e) {
    for (const auto& part : parts) CHECK_THAT(e.what(), Catch::Contains(part));
  }
}

}  // namespace

TEST_CASE("A dataset survives a write and read back bit for bit", "[dataset]") {
  const fs::path dir = fresh_dir("round_trip");
  const fs::path camera = dir.parent_path() / "camera_source.yaml";
  write(camera, "%YAML:1.0\n---\nimage_width: 1024\nimage_height: 768\n");
  Dataset data = synthetic_dataset();
  // Some observations carry a full covariance (a correlated one of full rank will do).
  for (std::size_t k = 0; k < data.samples.size(); k += 2) {
    Sample& s = data.samples[k];
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
    A.diagonal().array() += 3.0;
    Eigen::Matrix<double, 6, 6> C = 1e-7 * A * A.transpose() / 3.0;
    C = C.triangularView<Eigen::Upper>().toDenseMatrix().selfadjointView<Eigen::Upper>();  // exactly symmetric
    if (s.board) {
      s.board->covariance = C;
      s.board->sigma = C.diagonal().cwiseSqrt();
    }
    if (!s.rods.empty()) s.rods.front().covariance = 0.1 * C;
  }
  data.camera_file = camera;
  fs::create_directories(dir / "frames");
  data.image_dir = dir / "frames";
  data.board = "chessboard:7x5:0.03";
  pmcal::ParameterSet nominal = kModel.nominal();
  nominal.set("L", 1.0 / 3.0);
  pmcal::write_dataset(data, dir, nominal);
  fs::create_directories(dir / "truth");
  write(dir / "truth" / "joints.csv", "garbage that is never read\n");

  CHECK(pmcal::read_dataset_mechanism(dir) == "i4");
  const Dataset read = pmcal::read_dataset(dir, 4);
  CHECK(read.mechanism == "i4");
  CHECK(read.geometry_file == dir / "geometry.yaml");
  REQUIRE(read.camera_file);
  CHECK(*read.camera_file == dir / "camera.yaml");
  CHECK(pmcal::read_text_file(*read.camera_file) == pmcal::read_text_file(camera));
  CHECK(read.image_dir == dir / "frames");
  CHECK(read.board == "chessboard:7x5:0.03");
  pmcal::ParameterSet geometry = kModel.nominal();
  geometry.load_yaml(read.geometry_file);
  CHECK(geometry.values() == nominal.values());

  REQUIRE(read.samples.size() == data.samples.size());
  for (std::size_t k = 0; k < data.samples.size(); ++k) {
    const Sample &a = data.samples[k], &b = read.samples[k];
    INFO("sample " << k);
    CHECK(b.image == a.image);
    CHECK(b.set == a.set);
    CHECK(b.q == a.q);
    REQUIRE(b.board.has_value() == a.board.has_value());
    if (a.board) {
      CHECK(b.board->X_CT.translation() == a.board->X_CT.translation());
      // Stored as a rotation vector: the matrix comes back to rounding only.
      CHECK((b.board->X_CT.linear() - a.board->X_CT.linear()).cwiseAbs().maxCoeff() < 1e-15);
      CHECK((b.board->sigma - a.board->sigma).cwiseAbs().maxCoeff() <= 1e-15 * a.board->sigma.maxCoeff());
      REQUIRE(b.board->covariance.has_value() == a.board->covariance.has_value());
      if (a.board->covariance) CHECK(*b.board->covariance == *a.board->covariance);
    }
    REQUIRE(b.rods.size() == a.rods.size());
    for (std::size_t r = 0; r < a.rods.size(); ++r) {
      CHECK(b.rods[r].rod == a.rods[r].rod);
      CHECK(b.rods[r].u_C == a.rods[r].u_C);
      REQUIRE(b.rods[r].m_C.has_value() == a.rods[r].m_C.has_value());
      if (a.rods[r].m_C) CHECK(*b.rods[r].m_C == *a.rods[r].m_C);
      CHECK(b.rods[r].sigma_u == a.rods[r].sigma_u);
      CHECK(b.rods[r].sigma_m == a.rods[r].sigma_m);
      REQUIRE(b.rods[r].covariance.has_value() == a.rods[r].covariance.has_value());
      if (a.rods[r].covariance) CHECK(*b.rods[r].covariance == *a.rods[r].covariance);
    }
  }
  int temporaries = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    temporaries += entry.path().filename().string().front() == '.';
  CHECK(temporaries == 0);
}

TEST_CASE("The example of docs/dataset.md reads, with defaults and normalised directions",
          "[dataset]") {
  const fs::path dir = write_files("example", example_files());
  const Dataset data = pmcal::read_dataset(dir, 4);
  REQUIRE(data.samples.size() == 2);
  CHECK_FALSE(data.camera_file);
  const Sample& s = data.samples[0];
  CHECK(s.image == "0");
  CHECK(s.set == "identification");
  CHECK(s.q[3] == -0.459);
  REQUIRE(s.board);
  CHECK(s.board->X_CT.translation() == Eigen::Vector3d(0.102, -0.410, 2.25));
  CHECK(Eigen::AngleAxisd(s.board->X_CT.linear()).angle() ==
        Approx(Eigen::Vector3d(1.2, -1.1, 1.2).norm()));
  CHECK(s.board->sigma == pmcal::BoardObservation().sigma);  // documented defaults
  REQUIRE(s.rods.size() == 2);
  CHECK(s.rods[0].u_C.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(s.rods[0].u_C.isApprox(Eigen::Vector3d(0.5, -0.1, 0.86).normalized(), 1e-15));
  CHECK_FALSE(s.rods[0].m_C);
  REQUIRE(s.rods[1].m_C);
  CHECK(*s.rods[1].m_C == Eigen::Vector3d(0.01, 0.2, -0.0058));
  CHECK(s.rods[1].sigma_u == pmcal::RodObservation().sigma_u);
  CHECK(data.samples[1].rods.size() == 1);

  auto select = pmcal::select(data.samples, pmcal::sets::kIdentification);
  CHECK(select.size() == 2);
  CHECK(select[1] == &data.samples[1]);
  CHECK(pmcal::select(data.samples, pmcal::sets::kLine).empty());
}

TEST_CASE("Observation files are optional, and may be renamed in dataset.yaml", "[dataset]") {
  auto files = example_files();
  files.erase("board_poses.csv");
  files.erase("leg_lines.csv");
  Dataset data = pmcal::read_dataset(write_files("joints_only", files), 4);
  CHECK_FALSE(data.samples[0].board);
  CHECK(data.samples[0].rods.empty());

  files = example_files();
  files["dataset.yaml"] =
      "mechanism: i4\ngeometry: geometry.yaml\njoints: encoders.csv\nleg_lines: legs/lines.csv\n";
  files["encoders.csv"] = files["joints.csv"];
  files.erase("joints.csv");
  const fs::path dir = write_files("renamed", files);
  fs::create_directories(dir / "legs");
  write(dir / "legs" / "lines.csv", "image,rod,ux,uy,uz\n1,7,0,0,-2\n");
  data = pmcal::read_dataset(dir, 4);
  CHECK(data.samples[0].board);
  REQUIRE(data.samples[1].rods.size() == 1);
  CHECK(data.samples[1].rods[0].rod == 7);
  CHECK(data.samples[1].rods[0].u_C == Eigen::Vector3d(0, 0, -1));
}

TEST_CASE("Malformed dataset.yaml and missing files are named", "[dataset]") {
  CHECK_THROWS_WITH(pmcal::read_dataset(fresh_dir("empty"), 4),
                    Catch::Contains("is not a dataset directory") && Catch::Contains("dataset.yaml"));
  CHECK_THROWS_WITH(pmcal::read_dataset_mechanism(fresh_dir("empty")),
                    Catch::Contains("has no dataset.yaml"));
  fails("dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\ncamra: camera.yaml\n",
        {"dataset.yaml:3", "unknown field 'camra'"});
  fails("dataset.yaml", "geometry: geometry.yaml\n", {"dataset.yaml", "missing field 'mechanism'"});
  fails("dataset.yaml", "mechanism: i4\n", {"missing field 'geometry'"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: [a, b]\n", {"dataset.yaml:2", "'geometry' must be a name"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: nominal.yaml\n",
        {"geometry file", "nominal.yaml", "does not exist"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\ncamera: camera.yaml\n",
        {"camera file", "camera.yaml", "does not exist"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\nimages: frames\n",
        {"images directory", "frames", "does not exist"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\nboard_poses: boards.csv\n",
        {"board_poses file", "boards.csv", "does not exist"});
  fails("dataset.yaml", "mechanism: i4\ngeometry: geometry.yaml\njoints: q.csv\n",
        {"joints file", "q.csv", "does not exist"});
  fails("dataset.yaml", "mechanism: [i4\n", {"dataset.yaml:", "not valid YAML"});

  auto files = example_files();
  files.erase("joints.csv");
  CHECK_THROWS_WITH(pmcal::read_dataset(write_files("no_joints", files), 4),
                    Catch::Contains("joints file") && Catch::Contains("joints.csv"));
}

TEST_CASE("Malformed joints.csv is named with its row", "[dataset]") {
  fails("joints.csv", "image,set,q1,q2,q3\n0,identification,1,2,3\n",
        {"joints.csv", "missing column 'q4'"});
  fails("joints.csv", "image,set,q1,q2,q3,q4,q5\n0,identification,1,2,3,4,5\n",
        {"joints.csv", "column 'q5' but the mechanism has 4 actuators"});
  fails("joints.csv", "image,q1,q2,q3,q4\n0,1,2,3,4\n", {"missing column 'set'"});
  fails("joints.csv", "image,set,q1,q2,q3,q4\n0,identification,1,2,3,4\n0,validation,1,2,3,4\n",
        {"joints.csv: row 2 (line 3)", "duplicate image '0'", "row 1"});
  fails("joints.csv", "image,set,q1,q2,q3,q4\n0,identification,1,nan,3,4\n",
        {"joints.csv: row 1 (line 2)", "column 'q2'", "not a finite number"});
  fails("joints.csv", "image,set,q1,q2,q3,q4\n0,identification,1,,3,4\n",
        {"row 1", "column 'q2' is not a number"});
  fails("joints.csv", "image,set,q1,q2,q3,q4\n0,,1,2,3,4\n", {"row 1", "empty 'set'"});
  fails("joints.csv", "image,set,q1,q2,q3,q4\n", {"joints.csv", "no samples"});
}

TEST_CASE("Malformed board_poses.csv and leg_lines.csv are named with their row", "[dataset]") {
  fails("board_poses.csv", "image,rx,ry,rz,tx,ty,tz\n0,0,0,0,0,0,1\n7,0,0,0,0,0,1\n",
        {"board_poses.csv: row 2 (line 3)", "image '7' is not in the joint values file"});
  fails("board_poses.csv", "image,rx,ry,rz,tx,ty,tz\n0,0,0,0,0,0,1\n0,0,0,0,0,0,2\n",
        {"board_poses.csv: row 2", "a second board pose for image '0'"});
  fails("board_poses.csv", "image,rx,ry,rz,tx,ty,tz\n0,0,0,0,inf,0,1\n",
        {"board_poses.csv: row 1", "column 'tx'", "not a finite number"});
  fails("board_poses.csv", "image,rx,ry,tx,ty,tz\n0,0,0,0,0,1\n", {"missing column 'rz'"});
  fails("board_poses.csv", "image,rx,ry,rz,tx,ty,tz,sd_rz\n0,0,0,0,0,0,1,0\n",
        {"board_poses.csv: row 1", "column 'sd_rz' must be positive"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,0,1,0,0\nimg9,1,1,0,0\n",
        {"leg_lines.csv: row 2 (line 3)", "image 'img9' is not in the joint values file"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,2,1,0,0\n1,2,1,0,0\n0,2,0,1,0\n",
        {"leg_lines.csv: row 3 (line 4)", "a second line for rod 2 of image '0'"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,0,0,0,0\n",
        {"leg_lines.csv: row 1", "direction (ux, uy, uz) is zero"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,0,1,-nan,0\n", {"column 'uy'", "not a finite number"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,-1,1,0,0\n",
        {"row 1", "'rod' must be a non-negative integer, got '-1'"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz\n0,1.5,1,0,0\n", {"non-negative integer, got '1.5'"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz,mx,my\n0,1,1,0,0,0,0\n", {"missing column 'mz'"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz,mx,my,mz\n0,1,1,0,0,0.1,,0\n",
        {"row 1", "moment (mx, my, mz) must be given in full or left empty"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz,mx,my,mz\n0,1,1,0,0,0.1,x,0\n",
        {"column 'my' is not a number: 'x'"});
  fails("leg_lines.csv", "image,rod,ux,uy,uz,sd_u\n0,1,1,0,0,-1e-3\n",
        {"column 'sd_u' must be positive"});
  // Covariance columns: all 21 or none, all cells of a row or none, and a covariance.
  std::string header = "image,rx,ry,rz,tx,ty,tz", identity, partial, negative;
  const char* axes[] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      header += fmt::format(",cov_{}_{}", axes[i], axes[j]);
      identity += i == j ? ",1e-6" : ",0";
      partial += i == j && i > 0 ? ",1e-6" : (i == j ? "," : ",0");
      negative += i == j ? ",1e-6" : (i == 0 && j == 1 ? ",2e-6" : ",0");
    }
  fails("board_poses.csv", "image,rx,ry,rz,tx,ty,tz,cov_tx_tx\n0,0,0,0,0,0,1,1e-6\n",
        {"missing column 'cov_tx_ty'"});
  fails("board_poses.csv", header + "\n0,0,0,0,0,0,1" + partial + "\n",
        {"board_poses.csv: row 1", "must be given in full or left empty"});
  fails("board_poses.csv", header + "\n0,0,0,0,0,0,1" + negative + "\n",
        {"board_poses.csv: row 1", "not symmetric positive semi-definite"});
  const fs::path dir = write_files("covariance", example_files());
  write(dir / "board_poses.csv", header + "\n0,0,0,0,0,0,1" + identity + "\n1,0,0,0,0,0,1" +
                                     std::string(21, ',') + "\n");
  const Dataset read = pmcal::read_dataset(dir, 4);
  REQUIRE(read.samples[0].board);
  REQUIRE(read.samples[0].board->covariance);
  CHECK(read.samples[0].board->sigma[3] == Approx(1e-3));  // the covariance's diagonal
  REQUIRE(read.samples[1].board);
  CHECK_FALSE(read.samples[1].board->covariance);  // empty cells: the defaults
}

TEST_CASE("write_dataset refuses what would not read back", "[dataset]") {
  const fs::path dir = fresh_dir("bad_write");
  Dataset data = synthetic_dataset();
  CHECK_THROWS_WITH(pmcal::write_dataset(data, dir, pmcal::ParameterSet("h4", {})),
                    Catch::Contains("its mechanism is 'i4' but the geometry is for 'h4'"));
  data.samples[1].image = "a,b";
  CHECK_THROWS_WITH(pmcal::write_dataset(data, dir, kModel.nominal()),
                    Catch::Contains("cannot write image 'a,b'"));
  data.samples[1].image = "#1";
  CHECK_THROWS_WITH(pmcal::write_dataset(data, dir, kModel.nominal()), Catch::Contains("'#1'"));
  data = synthetic_dataset();
  data.samples[2].image = data.samples[0].image;
  CHECK_THROWS_WITH(pmcal::write_dataset(data, dir, kModel.nominal()),
                    Catch::Contains("duplicate image 'img_000.png'"));
  data = synthetic_dataset();
  data.samples[2].rods[0].u_C.setZero();
  CHECK_THROWS_WITH(pmcal::write_dataset(data, dir, kModel.nominal()),
                    Catch::Contains("cannot write rod 0 of image 'img_002.png'"));
  CHECK(fs::is_empty(dir));  // checked before anything is written
}
