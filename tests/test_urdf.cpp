// URDF export and import (docs/urdf.md): round trips for every built-in mechanism
// and a revolute-actuated test mechanism, urdfdom and check_urdf, hand edits, bad
// input through the library and through the `pmcal urdf` command.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <urdf_parser/urdf_parser.h>

#include "builtin_kernels.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/urdf/urdf.hpp"
#include "cli_helpers.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using Eigen::VectorXd;
using pmcal::MechanismModel;
using pmcal::ParameterSet;

namespace {

// ---- a planar five-bar: two revolute actuators, to exercise UrdfLeg::kRevolute ------
//
// Cranks of length c turn about y_B at O_1,2 = (-+a, 0, 0): A_i = O_i + c (cos q_i, 0,
// -sin q_i). Rods of length l join A_i to the point end-effector E = (x, 0, z).
struct FiveBarKinematics {
  static constexpr int kActuators = 2, kPoseDim = 2, kParams = 4, kRods = 2;
  enum Param { A, C, L, RADIUS };
  static std::string Name() { return "fivebar"; }
  static std::vector<std::string> PoseNames() { return {"x", "z"}; }
  static std::vector<pmcal::ParameterInfo> Parameters() {
    return {{"a", 0.15, "m", "half distance between the crank axes"},
            {"c", 0.2, "m", "crank length"},
            {"l", 0.4, "m", "rod length"},
            {"rod_radius", 0.01, "m", "rod radius", true}};
  }
  static pmcal::PoseBox Workspace() {
    return {Eigen::Vector2d(-0.1, -0.5), Eigen::Vector2d(0.1, -0.3)};
  }
  template <typename T>
  static void CrankEnd(const T* xi, T q, int i, T* p_BA) {
    using std::cos;
    using std::sin;
    p_BA[0] = (i == 0 ? -xi[A] : xi[A]) + xi[C] * cos(q);
    p_BA[1] = T(0);
    p_BA[2] = -xi[C] * sin(q);
  }
  // dx cos q - dz sin q = k, i.e. rho cos(q + phi) = k with (dx, dz) = rho (cos phi, sin phi).
  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::acos;
    using std::atan2;
    using std::sqrt;
    for (int i = 0; i < 2; ++i) {
      const T dx = X[0] - (i == 0 ? -xi[A] : xi[A]), dz = X[1];
      const T rho = sqrt(dx * dx + dz * dz);
      const T k = (dx * dx + dz * dz + xi[C] * xi[C] - xi[L] * xi[L]) / (T(2) * xi[C]);
      if (!(k / rho < T(1 - 1e-9)) || !(k / rho > T(-1 + 1e-9))) return i + 1;
      q[i] = -atan2(dz, dx) + (i == 0 ? T(-1) : T(1)) * acos(k / rho);
    }
    return 0;
  }
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::cos;
    using std::sin;
    T q[2];
    Ikm(xi, X, q);
    for (int i = 0; i < 2; ++i) {
      T Ai[3];
      CrankEnd(xi, q[i], i, Ai);
      const T ex = X[0] - Ai[0], ez = X[1] - Ai[2];
      const T df_dq = T(-2) * (ex * (-xi[C] * sin(q[i])) + ez * (-xi[C] * cos(q[i])));
      J[2 * i] = -T(2) * ex / df_dq;
      J[2 * i + 1] = -T(2) * ez / df_dq;
    }
  }
  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    T q[2];
    Ikm(xi, X, q);
    for (int i = 0; i < 2; ++i) {
      CrankEnd(xi, q[i], i, ends + 6 * i);
      ends[6 * i + 3] = X[0];
      ends[6 * i + 4] = T(0);
      ends[6 * i + 5] = X[1];
    }
  }
  template <typename T>
  static void EndEffector(const T*, const T* X, T* p, T* R) {
    p[0] = X[0];
    p[1] = T(0);
    p[2] = X[1];
    for (int k = 0; k < 9; ++k) R[k] = T(k % 4 == 0 ? 1 : 0);
  }
  static int RodLeg(int rod) { return rod; }
  static double RodRadius(const double* xi, int) { return xi[RADIUS]; }
};

struct FiveBarKernel : FiveBarKinematics {
  static pmcal::UrdfGeometry Urdf(const double* xi, const double*) {
    pmcal::UrdfGeometry g;
    for (int i = 0; i < 2; ++i) {
      pmcal::UrdfLeg leg;
      leg.actuator = pmcal::UrdfLeg::Actuator::kRevolute;
      leg.axis_B = Eigen::Vector3d::UnitY();
      leg.p_BO = Eigen::Vector3d(i == 0 ? -xi[A] : xi[A], 0, 0);
      leg.p_BA = leg.p_BO + Eigen::Vector3d(xi[C], 0, 0);
      leg.rod_length = xi[L];
      leg.rod_radius = xi[RADIUS];
      g.legs.push_back(leg);
    }
    g.X_EP.push_back(Eigen::Isometry3d::Identity());
    return g;
  }
  static void FromUrdf(const pmcal::UrdfGeometry& g, double* xi) {
    xi[A] = -g.legs[0].p_BO.x();
    xi[C] = g.legs[0].p_BA.x() - g.legs[0].p_BO.x();
    xi[L] = g.legs[0].rod_length;
    xi[RADIUS] = g.legs[0].rod_radius;
  }
};

/// The same mechanism without a URDF description.
struct NoUrdfKernel : FiveBarKinematics {
  static std::string Name() { return "no_urdf"; }
};

// ---- helpers ----------------------------------------------------------------------

fs::path scratch() {
  static const fs::path dir = pmcal::testing::scratch_dir("urdf");
  return dir;
}

fs::path write(const std::string& name, const std::string& content) {
  return pmcal::testing::write_file(scratch(), name, content);
}

/// The nominal geometry with every parameter moved by up to 2 mm (or 2 mrad).
ParameterSet perturbed(const MechanismModel& model, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> delta(-2e-3, 2e-3);
  ParameterSet geometry = model.nominal();
  for (Eigen::Index k = 0; k < geometry.values().size(); ++k) geometry.values()[k] += delta(rng);
  return geometry;
}

double max_difference(const VectorXd& a, const VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>();
}

/// Offset of the begin of element `<tag name="name"`; FAILs if absent.
std::size_t find_element(const std::string& text, const std::string& tag, const std::string& name) {
  const std::size_t at = text.find(fmt::format("<{} name=\"{}\"", tag, name));
  REQUIRE(at != std::string::npos);
  return at;
}

/// `text` with the xyz of the origin of joint `name` moved by `delta`.
std::string move_origin(std::string text, const std::string& joint, const Eigen::Vector3d& delta) {
  const std::size_t at = text.find("xyz=\"", find_element(text, "joint", joint)) + 5;
  const std::size_t end = text.find('"', at);
  std::istringstream in(text.substr(at, end - at));
  Eigen::Vector3d p;
  in >> p.x() >> p.y() >> p.z();
  REQUIRE(in);
  p += delta;
  return text.replace(at, end - at, fmt::format("{} {} {}", p.x(), p.y(), p.z()));
}

/// `text` without the element `<tag name="name" ...>` (one line, or up to `</tag>`).
std::string remove_element(std::string text, const std::string& tag, const std::string& name) {
  const std::size_t at = find_element(text, tag, name);
  const std::size_t line_end = text.find('\n', at);
  const std::size_t self_closed = text.rfind("/>", line_end);
  std::size_t end = (self_closed != std::string::npos && self_closed > at &&
                     text.find('>', at) == self_closed + 1)
                        ? line_end
                        : text.find(fmt::format("</{}>", tag), at) + tag.size() + 3;
  return text.erase(at, end - at);
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

using pmcal::testing::Run;

Run run_pmcal(const std::string& args) { return pmcal::testing::run_pmcal_in(scratch(), args); }

bool have_check_urdf() { return std::system("command -v check_urdf > /dev/null 2>&1") == 0; }

struct Models {
  pmcal::i4::I4Model i4;
  pmcal::gough::GoughModel gough;
  pmcal::h4::H4Model h4;
  pmcal::KernelModel<FiveBarKernel> fivebar;
  std::vector<std::shared_ptr<const MechanismModel>> builtin = pmcal::testing::builtin_models();
  std::vector<const MechanismModel*> all() const {
    std::vector<const MechanismModel*> models;
    for (const auto& model : builtin) models.push_back(model.get());
    models.push_back(&fivebar);
    return models;
  }
};

}  // namespace

TEST_CASE("each kernel's FromUrdf inverts its Urdf", "[urdf]") {
  const Models models;
  for (const MechanismModel* model : models.all()) {
    INFO(model->name());
    const ParameterSet geometry = perturbed(*model, 1);
    const pmcal::PoseBox box = model->workspace_box();
    const VectorXd X = (box.lower + box.upper) / 2;
    const VectorXd back = model->geometry_from_urdf(model->urdf_geometry(geometry.values(), X));
    CHECK(max_difference(back, geometry.values()) <= 1e-15);
    CHECK(model->describes_urdf());
  }
}

TEST_CASE("URDF export then import gives the same geometry to 1e-12", "[urdf]") {
  const Models models;
  for (const MechanismModel* model : models.all()) {
    INFO(model->name());
    const ParameterSet geometry = perturbed(*model, 2);
    const fs::path file = scratch() / fmt::format("{}.urdf", model->name());
    pmcal::export_urdf(*model, geometry, file);
    const ParameterSet back = pmcal::import_urdf(*model, file);
    CHECK(back.mechanism() == model->name());
    const double error = max_difference(back.values(), geometry.values());
    CHECK(error <= 1e-12);
    for (std::size_t k = 0; k < back.size(); ++k) CHECK(back.fixed(k) == model->nominal().fixed(k));
    const pmcal::UrdfHeader header = pmcal::read_urdf_header(file);
    CHECK(header.mechanism == model->name());
    CHECK(header.pose_names == model->pose_names());
  }
}

TEST_CASE("URDF round trip at a reference pose away from the workspace centre", "[urdf]") {
  const Models models;
  const std::vector<std::pair<const MechanismModel*, VectorXd>> cases = {
      {&models.i4, Eigen::Vector4d(0.6, 0.1, -0.5, 0.03)},
      {&models.gough, (VectorXd(6) << 0.05, -0.04, 0.9, 0.1, -0.08, 0.15).finished()},
      {&models.h4, Eigen::Vector4d(0.05, -0.05, -0.55, 0.4)},
      {&models.fivebar, Eigen::Vector2d(0.05, -0.35)}};
  for (const auto& [model, X] : cases) {
    INFO(model->name());
    const ParameterSet geometry = perturbed(*model, 3);
    pmcal::UrdfExportOptions options;
    options.reference_pose = X;
    options.robot_name = "my_robot";
    const std::string text = pmcal::urdf_string(*model, geometry, options);
    CHECK_THAT(text, Catch::Contains("<robot name=\"my_robot\">"));
    const fs::path file = write(fmt::format("{}_posed.urdf", model->name()), text);
    CHECK(max_difference(pmcal::read_urdf_header(file).reference_pose, X) == 0.0);
    CHECK(max_difference(pmcal::import_urdf(*model, file).values(), geometry.values()) <= 1e-12);
  }
}

TEST_CASE("the exported URDF parses with urdfdom and check_urdf accepts it", "[urdf]") {
  const Models models;
  for (const MechanismModel* model : models.all()) {
    INFO(model->name());
    const fs::path file = scratch() / fmt::format("{}_check.urdf", model->name());
    pmcal::export_urdf(*model, model->nominal(), file);
    const auto urdf = urdf::parseURDF(pmcal::read_text_file(file));
    REQUIRE(urdf);
    CHECK(urdf->getName() == model->name());
    CHECK(urdf->getRoot()->name == "base");
    for (int i = 1; i <= model->num_actuators(); ++i) {
      CHECK(urdf->getJoint(fmt::format("leg{}_actuator", i)));
      CHECK(urdf->getLink(fmt::format("leg{}_rod", i))->visual);
      CHECK(urdf->getLink(fmt::format("leg{}_B_leg", i)));
      CHECK(urdf->getLink(fmt::format("leg{}_B_platform", i)));
    }
    CHECK(urdf->getLink("end_effector"));
    if (have_check_urdf()) {
      const fs::path out = scratch() / "check_urdf.out";
      const int status = std::system(
          fmt::format("check_urdf '{}' > '{}' 2>&1", file.string(), out.string()).c_str());
      const std::string printed = pmcal::read_text_file(out);
      INFO(printed);
      CHECK(WIFEXITED(status));
      CHECK(WEXITSTATUS(status) == 0);
      CHECK_THAT(printed, Catch::Contains("Successfully Parsed XML") &&
                              Catch::Contains(fmt::format("robot name is: {}", model->name())));
    } else {
      WARN("check_urdf is not on PATH (Debian: liburdfdom-tools): not run");
    }
  }
}

/// X_B,link of a parsed URDF with the joints in `values` set and all others at zero.
Eigen::Isometry3d link_frame(const urdf::ModelInterface& urdf, std::string name,
                             const std::map<std::string, double>& values) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const auto pose = [](const urdf::Pose& p) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    double x, y, z, w;
    p.rotation.getQuaternion(x, y, z, w);
    T.linear() = Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    return T;
  };
  while (name != "base") {
    const auto joint = urdf.getLink(name)->parent_joint;
    const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    const double v = values.count(joint->name) ? values.at(joint->name) : 0.0;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (joint->type == urdf::Joint::PRISMATIC) motion.translation() = v * axis;
    if (joint->type == urdf::Joint::REVOLUTE)
      motion.linear() = Eigen::AngleAxisd(v, axis).toRotationMatrix();
    X = pose(joint->parent_to_joint_origin_transform) * motion * X;
    name = joint->parent_link_name;
  }
  return X;
}

TEST_CASE("at the reference pose the URDF draws the mechanism's own rods", "[urdf]") {
  const Models models;
  for (const MechanismModel* model : {static_cast<const MechanismModel*>(&models.i4),
                                      static_cast<const MechanismModel*>(&models.h4),
                                      static_cast<const MechanismModel*>(&models.fivebar)}) {
    INFO(model->name());
    const ParameterSet geometry = perturbed(*model, 6);
    const pmcal::PoseBox box = model->workspace_box();
    const VectorXd X = (box.lower + box.upper) / 2;
    const auto urdf = urdf::parseURDF(pmcal::urdf_string(*model, geometry));
    REQUIRE(urdf);
    const VectorXd q = model->ikm(geometry.values(), X);
    std::map<std::string, double> values;
    for (int i = 0; i < model->num_actuators(); ++i)
      values[fmt::format("leg{}_actuator", i + 1)] = q[i];
    // Every rod of legs() is one cylinder of its leg's rod link, end to end.
    for (const pmcal::Rod& rod : model->legs(geometry.values(), X)) {
      const std::string name = fmt::format("leg{}_rod", rod.leg + 1);
      const Eigen::Isometry3d X_BL = link_frame(*urdf, name, values);
      double best = 1e9;
      for (const auto& visual : urdf->getLink(name)->visual_array) {
        const auto& c = static_cast<const urdf::Cylinder&>(*visual->geometry);
        const Eigen::Vector3d centre(visual->origin.position.x, visual->origin.position.y,
                                     visual->origin.position.z);
        const Eigen::Vector3d end_A = X_BL * (centre - Eigen::Vector3d(0, 0, c.length / 2));
        const Eigen::Vector3d end_B = X_BL * (centre + Eigen::Vector3d(0, 0, c.length / 2));
        best = std::min(best, std::max((end_A - rod.A).norm(), (end_B - rod.B).norm()));
        CHECK(c.radius == rod.radius);
      }
      CHECK(best <= 1e-12);
    }
  }
}

TEST_CASE("a URDF edited by hand imports as the moved geometry", "[urdf]") {
  const Models models;
  struct Edit {
    const MechanismModel* model;
    std::string joint;
    Eigen::Vector3d delta;
    std::string parameter;
  };
  const std::vector<Edit> edits = {
      // An actuator origin moved along its axis: the encoder offset moves with it.
      {&models.i4, "leg2_actuator", {1e-3, 0, 0}, "q02"},
      {&models.h4, "leg3_actuator", {0, 0, 1e-3}, "q0_3"},
      // An extensible leg made 1 mm longer at q = 0: its l0 (the actuator takes it up).
      {&models.gough, "leg4_B_leg", {0, 0, 1e-3}, "l0_4"},
  };
  for (const Edit& edit : edits) {
    INFO(edit.model->name() << ": " << edit.joint);
    const ParameterSet geometry = perturbed(*edit.model, 4);
    const std::string text = pmcal::urdf_string(*edit.model, geometry);
    const fs::path file = write(fmt::format("{}_edited.urdf", edit.model->name()),
                                move_origin(text, edit.joint, edit.delta));
    const ParameterSet back = pmcal::import_urdf(*edit.model, file);
    ParameterSet expected = geometry;
    expected.set(edit.parameter, geometry.value(edit.parameter) + 1e-3);
    CHECK(max_difference(back.values(), expected.values()) <= 1e-12);
    CHECK(back.value(edit.parameter) - geometry.value(edit.parameter) ==
          Approx(1e-3).epsilon(1e-9));
  }
}

TEST_CASE("a URDF that is not XML is refused, naming the file", "[urdf]") {
  const pmcal::i4::I4Model i4;
  const auto refuses = [&](const std::string& name, const std::string& content,
                           const std::string& reason) {
    const fs::path file = write(name, content);
    CHECK_THROWS_AS(pmcal::import_urdf(i4, file), pmcal::InputError);
    CHECK_THROWS_WITH(pmcal::import_urdf(i4, file),
                      Catch::Contains(file.string()) && Catch::Contains(reason));
  };
  refuses("text.urdf", "mechanism: i4\nparameters: {L: 1}\n", "is not XML");
  refuses("cut.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"i4\">\n  <link name=\"base\">\n",
          "is not XML at line 4, column 1: Error reading end tag");  // where the file ends
  refuses("empty.urdf", "", "is not XML");
  refuses("other.urdf", "<sdf version=\"1.6\"/>", "the root element is <sdf>");
  const std::string good = pmcal::urdf_string(i4, i4.nominal());
  refuses("nopmcal.urdf",
          replace_once(replace_once(good, "<pmcal ", "<other "), "</pmcal>", "</other>"),
          "no <pmcal> element");
  refuses("convention.urdf", replace_once(good, "convention=\"1\"", "convention=\"7\""),
          "convention=\"7\"");
  refuses("pose.urdf", replace_once(good, "name=\"T\" value=\"0\"", "name=\"T\" value=\"zero\""),
          "value 'zero' is not a finite number");
}

TEST_CASE("a URDF lacking a joint or link the mechanism needs is refused, naming it", "[urdf]") {
  const pmcal::i4::I4Model i4;
  const std::string good = pmcal::urdf_string(i4, i4.nominal());
  const auto refuses = [&](const std::string& name, const std::string& content,
                           const std::string& reason) {
    const fs::path file = write(name, content);
    CHECK_THROWS_WITH(pmcal::import_urdf(i4, file),
                      Catch::Contains(file.string()) && Catch::Contains(reason));
  };
  // A closure frame removed with its joint: urdfdom reads the rest, pmcal misses it.
  refuses(
      "noframe.urdf",
      remove_element(remove_element(good, "joint", "leg2_B_platform"), "link", "leg2_B_platform"),
      "no joint 'leg2_B_platform' (the platform-side closure frame of leg 2)");
  // A rod link removed: the joint that names it breaks urdfdom's tree.
  refuses("norod.urdf", remove_element(good, "link", "leg3_rod"), "leg3_rod");
  refuses("nopinion.urdf", replace_once(good, "name=\"pinion\"", "name=\"gear\""),
          "link 'end_effector' has no visual named 'pinion'");
  refuses(
      "retyped.urdf",
      replace_once(good, "<joint name=\"leg4_actuator\" type=\"prismatic\">",
                   "<joint name=\"leg4_actuator\" type=\"fixed\">"),
      "joint 'leg4_actuator' (the actuator of leg 4) is fixed, the convention makes it prismatic");
  // A URDF of another mechanism.
  const pmcal::h4::H4Model h4;
  CHECK_THROWS_WITH(pmcal::import_urdf(h4, write("i4_for_h4.urdf", good)),
                    Catch::Contains("describes mechanism 'i4', not 'h4'"));
}

TEST_CASE("a URDF whose values disagree, or whose closures do not meet, is refused", "[urdf]") {
  const Models models;
  const auto refuses = [](const MechanismModel& model, const std::string& name,
                          const std::string& content, const std::vector<std::string>& reasons) {
    const fs::path file = write(name, content);
    try {
      pmcal::import_urdf(model, file);
      FAIL("imported " << name);
    } catch (const pmcal::InputError& e) {
      const std::string message = e.what();
      INFO(message);
      CHECK_THAT(message, Catch::Contains(file.string()));
      for (const std::string& reason : reasons) CHECK_THAT(message, Catch::Contains(reason));
    }
  };
  const std::string i4 = pmcal::urdf_string(models.i4, models.i4.nominal());
  // The I4 has one rod length L (from leg 1) and its A_i on the lines y = -+H.
  refuses(models.i4, "i4_rod.urdf", move_origin(i4, "leg2_B_leg", {0, 0, 1e-3}),
          {"joint 'leg2_B_leg' origin: the rod length of leg 2 is 1.002 m", "give 1.001 m"});
  refuses(models.i4, "i4_line.urdf", move_origin(i4, "leg3_actuator", {0, 1e-3, 0}),
          {"joint 'leg3_actuator' origin", "actuator origin O_3"});
  // Leg 1's actuator origin is the base frame's origin along x (q01 = 0).
  refuses(models.i4, "i4_origin.urdf", move_origin(i4, "leg1_actuator", {1e-3, 0, 0}),
          {"joint 'leg1_actuator' origin"});
  // The H4's legs have their own lengths: one changed without re-aiming the leg
  // leaves its closure frames apart.
  const std::string h4 = pmcal::urdf_string(models.h4, models.h4.nominal());
  refuses(
      models.h4, "h4_rod.urdf", move_origin(h4, "leg3_B_leg", {0, 0, 1e-3}),
      {"closure frames do not meet at the reference pose", "'leg3_B_leg' and 'leg3_B_platform'"});
  // A Gough base joint moved across its leg: the leg no longer points at its platform joint.
  const std::string gough = pmcal::urdf_string(models.gough, models.gough.nominal());
  refuses(models.gough, "gough_base.urdf", move_origin(gough, "leg5_A1", {2e-3, 0, 0}),
          {"'leg5_B_leg' and 'leg5_B_platform'"});
  // Within a looser tolerance, the same file is accepted.
  const fs::path loose = write("gough_loose.urdf", move_origin(gough, "leg5_A1", {2e-3, 0, 0}));
  const ParameterSet moved =
      pmcal::import_urdf(models.gough, loose, pmcal::UrdfImportOptions{5e-3});
  CHECK(moved.value("a5_x") - models.gough.nominal().value("a5_x") == Approx(2e-3).epsilon(1e-9));
}

TEST_CASE("a mechanism without a URDF description says so", "[urdf]") {
  const pmcal::KernelModel<NoUrdfKernel> model;
  CHECK_FALSE(model.describes_urdf());
  CHECK_THROWS_AS(pmcal::urdf_string(model, model.nominal()), pmcal::Error);
  CHECK_THROWS_WITH(pmcal::urdf_string(model, model.nominal()),
                    Catch::Contains("mechanism 'no_urdf' does not describe its URDF"));
  CHECK_THROWS_WITH(pmcal::import_urdf(model, write("any.urdf", "<robot/>")),
                    Catch::Contains("no <pmcal>"));
}

TEST_CASE("pmcal urdf export and import round-trip through files", "[urdf][cli]") {
  const pmcal::i4::I4Model i4;
  ParameterSet geometry = perturbed(i4, 5);
  const fs::path yaml = scratch() / "cli_in.yaml";
  geometry.save_yaml(yaml);
  const fs::path urdf = scratch() / "cli.urdf", out = scratch() / "cli_out.yaml";
  fs::remove(urdf);
  fs::remove(out);
  const Run exported = run_pmcal(
      fmt::format("urdf export i4 --geometry '{}' -o '{}'", yaml.string(), urdf.string()));
  INFO(exported.err);
  REQUIRE(exported.exit_code == 0);
  CHECK(exported.out.empty());
  CHECK_THAT(pmcal::read_text_file(urdf), Catch::Contains("mechanism_version=\"1.0.0\""));
  const Run imported =
      run_pmcal(fmt::format("urdf import '{}' -o '{}'", urdf.string(), out.string()));
  INFO(imported.err);
  REQUIRE(imported.exit_code == 0);
  ParameterSet back = i4.nominal();
  back.load_yaml(out);
  CHECK(max_difference(back.values(), geometry.values()) <= 1e-12);

  const fs::path gough = scratch() / "cli_gough.urdf", gough_yaml = scratch() / "cli_gough.yaml";
  REQUIRE(run_pmcal(fmt::format("urdf export gough -o '{}'", gough.string())).exit_code == 0);
  REQUIRE(run_pmcal(fmt::format("urdf import '{}' -o '{}'", gough.string(), gough_yaml.string()))
              .exit_code == 0);
  CHECK_THAT(pmcal::read_text_file(gough_yaml), Catch::Contains("mechanism: gough"));
}

TEST_CASE("pmcal urdf rejects bad input with a named reason and writes no file", "[urdf][cli]") {
  const pmcal::i4::I4Model i4;
  const std::string good = pmcal::urdf_string(i4, i4.nominal());
  const fs::path dir = scratch() / "cli_bad";
  fs::create_directories(dir);
  const auto rejects = [&](const std::string& args, const fs::path& output,
                           const std::string& reason) {
    fs::remove(output);
    const Run run = run_pmcal(args);
    CHECK(run.exit_code != 0);
    CHECK_THAT(run.err, Catch::Contains(reason));
    CHECK_FALSE(fs::exists(output));
    for (const auto& entry : fs::directory_iterator(dir))  // no temporary left behind
      CHECK(entry.path().filename().string().find(".tmp") == std::string::npos);
  };
  const fs::path yaml = dir / "out.yaml";
  const auto import = [&](const std::string& name, const std::string& content) {
    return fmt::format("urdf import '{}' -o '{}'", write(name, content).string(), yaml.string());
  };
  rejects(import("text.urdf", "not xml <"), yaml, "is not XML");
  rejects(import("noframe.urdf", remove_element(remove_element(good, "joint", "leg2_B_platform"),
                                                "link", "leg2_B_platform")),
          yaml, "no joint 'leg2_B_platform'");
  rejects(import("rod.urdf", move_origin(good, "leg2_B_leg", {0, 0, 1e-3})), yaml,
          "the rod length of leg 2");
  const pmcal::h4::H4Model h4;
  rejects(import("h4_rod.urdf",
                 move_origin(pmcal::urdf_string(h4, h4.nominal()), "leg3_B_leg", {0, 0, 1e-3})),
          yaml, "closure frames do not meet");
  rejects(import("nosuch.urdf", replace_once(good, "mechanism=\"i4\"", "mechanism=\"nosuch\"")),
          yaml, "no mechanism plugin named 'nosuch'");
  const fs::path urdf = dir / "out.urdf";
  rejects(fmt::format("urdf export nosuch -o '{}'", urdf.string()), urdf,
          "no mechanism plugin named 'nosuch'");
  rejects(fmt::format("urdf export i4 --geometry '{}' -o '{}'",
                      write("bad.yaml", "mechanism: i4\nparameters:\n  Lx: 1\n").string(),
                      urdf.string()),
          urdf, "no parameter 'Lx'");
  // A geometry whose reference pose is out of reach: nothing is written.
  rejects(fmt::format("urdf export i4 --geometry '{}' -o '{}'",
                      write("short.yaml", "mechanism: i4\nparameters:\n  L: 0.5\n").string(),
                      urdf.string()),
          urdf, "outside the workspace");
  rejects("urdf import /no/such/file.urdf -o out.yaml", dir / "out.yaml", "/no/such/file.urdf");
}

namespace {
/// `text` with the <limit .../> of joint `joint` replaced by `limit`.
std::string with_limit(const std::string& text, const std::string& joint, const std::string& limit) {
  const std::size_t at = text.find(fmt::format("<joint name=\"{}\"", joint));
  REQUIRE(at != std::string::npos);
  const std::size_t from = text.find("<limit ", at), to = text.find("/>", from);
  REQUIRE(from < text.find("</joint>", at));
  return text.substr(0, from) + limit + text.substr(to + 2);
}
}  // namespace

TEST_CASE("strokes go out as each actuator's <limit> and come back bit for bit", "[urdf][strokes]") {
  const Models models;
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (const MechanismModel* model : models.all()) {
    INFO(model->name());
    ParameterSet geometry = perturbed(*model, 4);
    const pmcal::PoseBox box = model->workspace_box();
    const VectorXd q_ref = model->ikm(geometry.values(), (box.lower + box.upper) / 2);
    pmcal::Strokes strokes = geometry.strokes();
    for (int i = 0; i < model->num_actuators(); ++i) {
      strokes.lower[i] = q_ref[i] - 0.01 - 1e-3 / (3 + i);  // no short decimal form
      strokes.upper[i] = q_ref[i] + 0.02 + 1e-3 / 7;
    }
    strokes.lower[1] = -inf;  // one side without a limit
    geometry.set_strokes(strokes);
    const std::string text = pmcal::urdf_string(*model, geometry);

    // urdfdom itself reads the strokes from the actuator joints.
    const auto urdf = urdf::parseURDF(text);
    REQUIRE(urdf);
    for (int i = 0; i < model->num_actuators(); ++i) {
      const auto joint = urdf->getJoint(fmt::format("leg{}_actuator", i + 1));
      REQUIRE(joint);
      REQUIRE(joint->limits);
      if (i != 1) CHECK(joint->limits->lower == strokes.lower[i]);
      CHECK(joint->limits->upper == strokes.upper[i]);
    }
    // Leg 2's lower side is a viewer's range, marked as no limit.
    CHECK(std::isfinite(urdf->getJoint("leg2_actuator")->limits->lower));
    CHECK_THAT(text, Catch::Contains(R"(<unlimited_stroke joint="leg2_actuator" side="lower"/>)"));

    const ParameterSet back = pmcal::parse_urdf(*model, text, "strokes.urdf");
    CHECK(back.strokes().lower == strokes.lower);
    CHECK(back.strokes().upper == strokes.upper);
  }
  // The defaults: the Gough's [0, 0.3] m as limits, the I4's none at all.
  const auto gough = urdf::parseURDF(pmcal::urdf_string(models.gough, models.gough.nominal()));
  REQUIRE(gough);
  CHECK(gough->getJoint("leg4_actuator")->limits->lower == 0.0);
  CHECK(gough->getJoint("leg4_actuator")->limits->upper == 0.3);
  const std::string i4 = pmcal::urdf_string(models.i4, models.i4.nominal());
  CHECK_THAT(i4, Catch::Contains(R"(<unlimited_stroke joint="leg4_actuator" side="both"/>)"));
  CHECK(pmcal::parse_urdf(models.i4, i4, "i4.urdf").strokes().upper.array().isInf().all());
}

TEST_CASE("a URDF limit without a side keeps the default there, a bad one is refused", "[urdf][strokes]") {
  const Models models;
  const std::string gough = pmcal::urdf_string(models.gough, models.gough.nominal());
  const auto import = [&](const std::string& text) {
    return pmcal::parse_urdf(models.gough, text, "edited.urdf");
  };
  // No upper attribute: urdfdom would read 0; the kernel's 0.3 m is kept.
  const ParameterSet lower_only =
      import(with_limit(gough, "leg3_actuator", R"(<limit lower="0.01" effort="0" velocity="0"/>)"));
  CHECK(lower_only.strokes().lower[2] == 0.01);
  CHECK(lower_only.strokes().upper[2] == 0.3);
  CHECK(lower_only.strokes().upper[1] == 0.3);
  const auto refuses = [&](const std::string& text, const std::string& reason) {
    CHECK_THROWS_WITH(import(text), Catch::Contains("URDF 'edited.urdf'") && Catch::Contains(reason));
  };
  refuses(with_limit(gough, "leg3_actuator", R"(<limit lower="0.3" upper="0.1" effort="0" velocity="0"/>)"),
          "joint 'leg3_actuator': the stroke [0.3, 0.1] of its <limit> needs lower < upper");
  // At the reference pose (the workspace centre, z = 0.85 m) every leg is out by more than 0.01 m.
  refuses(with_limit(gough, "leg3_actuator", R"(<limit lower="0" upper="0.01" effort="0" velocity="0"/>)"),
          "the actuator <limit>s exclude the reference pose");
  std::string marked = gough;
  marked.replace(marked.find("</reference_pose>"), 17,
                 "</reference_pose><unlimited_stroke joint=\"leg3_A1\" side=\"both\"/>");
  refuses(marked, "<unlimited_stroke> names joint 'leg3_A1', which is not an actuator");
}
