// The generic URDF writer and reader of docs/urdf.md. Mechanisms describe their
// geometry as a UrdfGeometry; this file turns it into links and joints and back.
//
// Frames follow the monogram notation: X_BR is the pose of frame R in frame B,
// p_BA the position of point A in B. B: base; O: actuator joint origin; C: the link
// the actuator moves (carriage or crank); R: rod frame (origin A, z_R along A -> B at
// the reference pose); P: platform part; E: end-effector.
#include "pmcal/urdf/urdf.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <system_error>

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {
namespace {

using Actuator = UrdfLeg::Actuator;

// ---- names of the convention --------------------------------------------------

constexpr const char* kBase = "base";
constexpr const char* kEndEffector = "end_effector";

std::string leg_name(int i, std::string_view what) { return fmt::format("leg{}_{}", i + 1, what); }
std::string part_name(int k) { return fmt::format("platform{}", k + 1); }
std::string actuated_link(const UrdfLeg& leg, int i) {
  return leg_name(i, leg.actuator == Actuator::kRevolute ? "crank" : "carriage");
}
/// Link whose origin slides with the rod end: the rod, or the piston of an extensible leg.
std::string rod_end_link(const UrdfLeg& leg, int i) {
  return leg_name(i, leg.actuator == Actuator::kPrismaticRod ? "piston" : "rod");
}
/// Child of the k-th (1-based) of `count` revolutes named `prefix`k.
std::string revolute_child(int i, const char* prefix, int k, int count, std::string_view last) {
  return k == count ? leg_name(i, last) : leg_name(i, fmt::format("{}{}", prefix, k));
}
/// The leg that carries platform part 0 in the tree: the first one ending on it.
int carrier_leg(const UrdfGeometry& g) {
  for (std::size_t i = 0; i < g.legs.size(); ++i)
    if (g.legs[i].part == 0) return static_cast<int>(i);
  return -1;
}

// ---- small geometry -----------------------------------------------------------

Eigen::Isometry3d make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}
Eigen::Isometry3d translation(const Eigen::Vector3d& p) {
  return make_pose(Eigen::Matrix3d::Identity(), p);
}
double rotation_angle(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(Eigen::Quaterniond(R).normalized()).angle();
}
/// A rotation whose z axis is `z` and whose x axis is `hint` made orthogonal to z
/// (or the base axis least aligned with z when hint is too close to it).
Eigen::Matrix3d frame_with_z(const Eigen::Vector3d& z, const Eigen::Vector3d& hint) {
  Eigen::Vector3d x = hint - hint.dot(z) * z;
  if (x.norm() < 1e-6) {
    Eigen::Index k;
    z.cwiseAbs().minCoeff(&k);
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    x = e - e.dot(z) * z;
  }
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

// ---- writing --------------------------------------------------------------------

std::string escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}
/// Text for an XML comment, which may not contain "--".
std::string comment_safe(std::string text) {
  for (std::size_t at; (at = text.find("--")) != std::string::npos;) text.replace(at, 2, "- -");
  return text;
}
std::string num(double v) { return format_double(v == 0.0 ? 0.0 : v); }  // no "-0"
std::string xyz(const Eigen::Vector3d& v) {
  return fmt::format("{} {} {}", num(v.x()), num(v.y()), num(v.z()));
}
/// URDF's roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Vector3d rpy(const Eigen::Matrix3d& R) {
  const double sin_pitch = -R(2, 0);
  if (std::abs(sin_pitch) < 1.0 - 1e-12)
    return {std::atan2(R(2, 1), R(2, 2)), std::atan2(sin_pitch, std::hypot(R(0, 0), R(1, 0))),
            std::atan2(R(1, 0), R(0, 0))};
  // Gimbal lock: only yaw - roll (or yaw + roll) is defined; take roll = 0.
  return {0.0, std::copysign(M_PI / 2, sin_pitch), std::atan2(-R(0, 1), R(1, 1))};
}
std::string origin(const Eigen::Isometry3d& X) {
  const bool identity = X.linear() == Eigen::Matrix3d::Identity();
  return fmt::format(R"(<origin xyz="{}" rpy="{}"/>)", xyz(X.translation()),
                     identity ? "0 0 0" : xyz(rpy(X.linear())));
}

enum class Shape { kCylinder, kBox };
struct Drawing {
  Shape shape = Shape::kCylinder;
  double a = 0.0, b = 0.0;  ///< cylinder: radius, length; box: edge (a)
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const char* material = "pmcal_rod";
  std::string name;  ///< the visual's name, empty for none
};

class Writer {
 public:
  std::string xml;

  void link(const std::string& name, const std::vector<Drawing>& drawings = {}) {
    if (drawings.empty()) {
      xml += fmt::format("  <link name=\"{}\"/>\n", escape(name));
      return;
    }
    xml += fmt::format("  <link name=\"{}\">\n", escape(name));
    for (const Drawing& d : drawings) {
      const std::string geometry =
          d.shape == Shape::kCylinder
              ? fmt::format(R"(<cylinder radius="{}" length="{}"/>)", num(d.a), num(d.b))
              : fmt::format(R"(<box size="{0} {0} {0}"/>)", num(d.a));
      const std::string name_attr =
          d.name.empty() ? "" : fmt::format(" name=\"{}\"", escape(d.name));
      xml +=
          fmt::format("    <visual{}>{}<geometry>{}</geometry><material name=\"{}\"/></visual>\n",
                      name_attr, origin(d.X), geometry, d.material);
      xml += fmt::format("    <collision{}>{}<geometry>{}</geometry></collision>\n", name_attr,
                         origin(d.X), geometry);
    }
    xml += "  </link>\n";
  }

  struct Limits {
    double lower, upper;
  };
  void joint(const std::string& name, const char* type, const std::string& parent,
             const std::string& child, const Eigen::Isometry3d& X_parent_joint,
             const Eigen::Vector3d* axis = nullptr, std::optional<Limits> limits = {}) {
    xml += fmt::format(
        "  <joint name=\"{}\" type=\"{}\">\n    <parent link=\"{}\"/><child link=\"{}\"/>{}",
        escape(name), type, escape(parent), escape(child), origin(X_parent_joint));
    if (axis) xml += fmt::format(R"(<axis xyz="{}"/>)", xyz(*axis));
    if (limits)
      xml += fmt::format(R"(<limit lower="{}" upper="{}" effort="0" velocity="0"/>)",
                         num(limits->lower), num(limits->upper));
    xml += "\n  </joint>\n";
  }
  /// `count` revolutes at one point, about the columns of R_joint_axes (in the first
  /// joint's frame): the first at X_parent_first from `parent`, the others on top.
  void revolutes(int i, const char* prefix, int count, const std::string& parent,
                 const Eigen::Isometry3d& X_parent_first, const Eigen::Matrix3d& axes,
                 std::string_view last_child) {
    std::string from = parent;
    for (int k = 1; k <= count; ++k) {
      const std::string child = revolute_child(i, prefix, k, count, last_child);
      if (k < count) link(child);
      const Eigen::Vector3d axis = axes.col(k - 1);
      joint(leg_name(i, fmt::format("{}{}", prefix, k)), "revolute", from, child,
            k == 1 ? X_parent_first : Eigen::Isometry3d::Identity(), &axis, Limits{-M_PI, M_PI});
      from = child;
    }
  }
};

[[noreturn]] void bad_description(const MechanismModel& model, const std::string& what) {
  throw Error(
      fmt::format("mechanism '{}': its URDF description is invalid: {}", model.name(), what));
}

/// The invariants of UrdfGeometry that the writer and reader rely on.
void check_description(const MechanismModel& model, const UrdfGeometry& g) {
  if (static_cast<int>(g.legs.size()) != model.num_actuators())
    bad_description(model,
                    fmt::format("{} legs for {} actuators", g.legs.size(), model.num_actuators()));
  if (g.X_EP.empty()) bad_description(model, "no platform part");
  if (carrier_leg(g) < 0) bad_description(model, "no leg ends on platform part 0");
  for (std::size_t i = 0; i < g.legs.size(); ++i) {
    const UrdfLeg& leg = g.legs[i];
    const auto bad = [&](std::string_view what) {
      bad_description(model, fmt::format("leg {}: {}", i + 1, what));
    };
    if (leg.part < 0 || leg.part >= static_cast<int>(g.X_EP.size())) bad("part out of range");
    for (const int count : {leg.base_revolutes, leg.platform_revolutes})
      if (count != 2 && count != 3) bad("a passive joint is 2 or 3 revolutes");
    if (!leg.p_BA.allFinite() || !leg.p_PB.allFinite() || !leg.p_BO.allFinite() ||
        !leg.axis_B.allFinite() || !std::isfinite(leg.rod_length) ||
        !std::isfinite(leg.rod_radius) || !std::isfinite(leg.rod_spacing))
      bad("a value is not finite");
    if (!(leg.rod_length > 0) || leg.rod_radius < 0 || leg.rod_spacing < 0)
      bad("rod length, radius or spacing out of range");
    if (leg.actuator != Actuator::kPrismaticRod && !(leg.axis_B.norm() > 0.5))
      bad("actuator axis is not a unit vector");
    if (leg.actuator == Actuator::kPrismaticRod && leg.rod_spacing > 0)
      bad("an extensible leg cannot be a parallelogram");
  }
  for (std::size_t a = 0; a < g.cylinders.size(); ++a) {
    const UrdfCylinder& c = g.cylinders[a];
    if (c.name.empty() || !(c.radius > 0) || !(c.length > 0))
      bad_description(model, fmt::format("cylinder {} needs a name, a radius and a length", a + 1));
    for (std::size_t b = 0; b < a; ++b)
      if (g.cylinders[b].name == c.name)
        bad_description(model, fmt::format("two cylinders are named '{}'", c.name));
  }
}

std::string describe_pose(const MechanismModel& model, const Eigen::VectorXd& X) {
  std::vector<std::string> parts;
  for (Eigen::Index j = 0; j < X.size(); ++j)
    parts.push_back(fmt::format("{}={:.9g}", model.pose_names()[j], X[j]));
  return fmt::format("{}", fmt::join(parts, ", "));
}

/// Stroke written in each actuator's <limit>: the geometry's, or on a side without a
/// limit, where the workspace box's corners and centre put the joint (a viewer's
/// slider range, marked by <unlimited_stroke>).
std::vector<Writer::Limits> actuator_limits(const MechanismModel& model, const ParameterSet& geometry,
                                            const Eigen::VectorXd& q_ref) {
  const Strokes& stroke = geometry.strokes();
  const Eigen::VectorXd& xi = geometry.values();
  const PoseBox box = model.workspace_box();
  const int n = model.num_actuators(), m = model.pose_dim();
  Eigen::VectorXd lo = q_ref, hi = q_ref;
  if (m <= 10) {
    for (int corner = 0; corner <= (1 << m); ++corner) {
      Eigen::VectorXd X = (box.lower + box.upper) / 2;
      if (corner < (1 << m))
        for (int j = 0; j < m; ++j) X[j] = (corner >> j) & 1 ? box.upper[j] : box.lower[j];
      try {
        const Eigen::VectorXd q = model.ikm(xi, X);
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      } catch (const WorkspaceError&) {
      }
    }
  }
  std::vector<Writer::Limits> limits(n);
  for (int i = 0; i < n; ++i) {
    const double pad = std::max(0.1 * (hi[i] - lo[i]), 0.01);
    limits[i].lower = std::isfinite(stroke.lower[i]) ? stroke.lower[i] : lo[i] - pad;
    limits[i].upper = std::isfinite(stroke.upper[i]) ? stroke.upper[i] : hi[i] + pad;
  }
  return limits;
}

// ---- reading --------------------------------------------------------------------

Eigen::Isometry3d to_eigen(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  return make_pose(Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix(),
                   Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z));
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

/// urdfdom reports through console_bridge; this collects its messages while it lives.
/// console_bridge has one process-wide handler: two imports must not run concurrently.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::optional<double> parse_number(std::string_view text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return {};
  return value;
}

[[noreturn]] void header_error(std::string_view source, const std::string& what) {
  throw InputError(fmt::format("URDF '{}': {}", source, what));
}

UrdfHeader parse_header(std::string_view text, std::string_view source) {
  check_nesting_depth(text, source, TextFormat::kXml);  // tinyxml recurses per element
  TiXmlDocument doc;
  doc.Parse(std::string(text).c_str());
  if (doc.Error()) {
    const std::string where =
        doc.ErrorRow() > 0 ? fmt::format(" at line {}, column {}", doc.ErrorRow(), doc.ErrorCol())
                           : "";
    const std::string why = doc.ErrorId() == TiXmlBase::TIXML_ERROR_DOCUMENT_EMPTY
                                ? std::string("it has no XML element")
                                : std::string(doc.ErrorDesc());
    throw InputError(fmt::format("URDF '{}' is not XML{}: {}", source, where, why));
  }
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) header_error(source, "the document has no root element");
  if (std::string_view(robot->Value()) != "robot")
    header_error(source,
                 fmt::format("the root element is <{}>, a URDF's is <robot>", robot->Value()));
  const TiXmlElement* pm = robot->FirstChildElement("pmcal");
  if (!pm)
    header_error(
        source,
        "no <pmcal> element in <robot>: pmcal reads the mechanism and the reference pose from "
        "it (docs/urdf.md); `pmcal urdf export` writes it");
  UrdfHeader header;
  const char* mechanism = pm->Attribute("mechanism");
  if (!mechanism || !*mechanism) header_error(source, "<pmcal> has no 'mechanism' attribute");
  header.mechanism = mechanism;
  if (const char* version = pm->Attribute("mechanism_version")) header.mechanism_version = version;
  const char* convention = pm->Attribute("convention");
  if (!convention) header_error(source, "<pmcal> has no 'convention' attribute");
  if (const auto c = parse_number(convention); !c || *c != kUrdfConvention)
    header_error(source,
                 fmt::format("<pmcal convention=\"{}\">: this pmcal reads URDF convention {} only",
                             convention, kUrdfConvention));
  header.convention = kUrdfConvention;
  const TiXmlElement* ref = pm->FirstChildElement("reference_pose");
  if (!ref) header_error(source, "<pmcal> has no <reference_pose> element");
  std::vector<double> values;
  for (const TiXmlElement* c = ref->FirstChildElement("coordinate"); c;
       c = c->NextSiblingElement("coordinate")) {
    const char* name = c->Attribute("name");
    const char* value = c->Attribute("value");
    if (!name || !value)
      header_error(source, "a <coordinate> of <reference_pose> lacks 'name' or 'value'");
    const auto number = parse_number(value);
    if (!number)
      header_error(
          source,
          fmt::format("<coordinate name=\"{}\">: value '{}' is not a finite number", name, value));
    header.pose_names.emplace_back(name);
    values.push_back(*number);
  }
  if (values.empty()) header_error(source, "<reference_pose> has no <coordinate>");
  header.reference_pose = Eigen::Map<const Eigen::VectorXd>(values.data(), values.size());
  for (const TiXmlElement* u = pm->FirstChildElement("unlimited_stroke"); u;
       u = u->NextSiblingElement("unlimited_stroke")) {
    const char* joint = u->Attribute("joint");
    const char* side = u->Attribute("side");
    if (!joint || !side)
      header_error(source, "an <unlimited_stroke> of <pmcal> lacks 'joint' or 'side'");
    const std::string s = side;
    if (s != "lower" && s != "upper" && s != "both")
      header_error(source, fmt::format("<unlimited_stroke joint=\"{}\">: side '{}' is not lower, "
                                       "upper or both",
                                       joint, s));
    if (!header.unlimited_strokes.emplace(joint, s).second)
      header_error(source, fmt::format("<unlimited_stroke> names joint '{}' twice", joint));
  }
  return header;
}

/// Reads a URDF's links and joints by the names of the convention.
class Reader {
 public:
  Reader(const urdf::ModelInterface& urdf, std::string_view source, double tolerance)
      : urdf_(urdf), source_(source), tolerance_(tolerance) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("URDF '{}': {}", source_, what));
  }

  /// Joint `name` of one of `types`, between `parent` and `child`; `role` says what it is.
  const urdf::Joint& joint(const std::string& name, const std::vector<int>& types,
                           const std::string& parent, const std::string& child,
                           std::string_view role) const {
    const auto j = urdf_.getJoint(name);
    if (!j) fail(fmt::format("no joint '{}' ({})", name, role));
    if (std::find(types.begin(), types.end(), j->type) == types.end())
      fail(fmt::format("joint '{}' ({}) is {}, the convention makes it {}", name, role,
                       type_name(j->type), type_name(*types.begin())));
    if (j->parent_link_name != parent)
      fail(fmt::format("joint '{}' ({}) has parent link '{}', the convention's is '{}'", name, role,
                       j->parent_link_name, parent));
    if (j->child_link_name != child)
      fail(fmt::format("joint '{}' ({}) has child link '{}', the convention's is '{}'", name, role,
                       j->child_link_name, child));
    return *j;
  }
  Eigen::Vector3d axis(const urdf::Joint& j) const {
    const Eigen::Vector3d a(j.axis.x, j.axis.y, j.axis.z);
    if (!(a.norm() > 0)) fail(fmt::format("joint '{}' has a zero axis", j.name));
    return a.normalized();
  }
  const urdf::Link& link(const std::string& name, std::string_view role) const {
    const auto l = urdf_.getLink(name);
    if (!l) fail(fmt::format("no link '{}' ({})", name, role));
    return *l;
  }
  const urdf::Cylinder& cylinder(const urdf::Visual& v, const std::string& link_name) const {
    if (!v.geometry || v.geometry->type != urdf::Geometry::CYLINDER)
      fail(fmt::format("link '{}': a visual is not a cylinder", link_name));
    return static_cast<const urdf::Cylinder&>(*v.geometry);
  }

  /// X_B,link with the joints named in `values` at those values and all others at 0.
  Eigen::Isometry3d frame(const std::string& link_name,
                          const std::map<std::string, double>& values) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (std::string name = link_name; name != kBase;) {
      const auto l = urdf_.getLink(name);
      if (!l) fail(fmt::format("no link '{}'", name));
      const auto j = l->parent_joint;
      if (!j) fail(fmt::format("link '{}' is not below link '{}'", link_name, kBase));
      const auto it = values.find(j->name);
      const double v = it == values.end() ? 0.0 : it->second;
      Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
        motion.linear() = Eigen::AngleAxisd(v, axis(*j)).toRotationMatrix();
      else if (j->type == urdf::Joint::PRISMATIC)
        motion.translation() = v * axis(*j);
      X = to_eigen(j->parent_to_joint_origin_transform) * motion * X;
      name = j->parent_link_name;
    }
    return X;
  }

  /// The description the file carries, in the shape of `shape` (the mechanism's own).
  UrdfGeometry read(const UrdfGeometry& shape) const {
    UrdfGeometry g = shape;
    const int carrier = carrier_leg(shape);
    for (std::size_t index = 0; index < shape.legs.size(); ++index)
      read_leg(static_cast<int>(index), static_cast<int>(index) == carrier, g.legs[index]);

    const std::string carrier_end = leg_name(carrier, "B_leg");
    joint(part_name(0), {urdf::Joint::FIXED}, carrier_end, part_name(0),
          fmt::format("platform part 1 on leg {}", carrier + 1));
    const auto& je = joint(kEndEffector, {urdf::Joint::FIXED}, part_name(0), kEndEffector,
                           "the end-effector frame on platform part 1");
    g.X_EP[0] = to_eigen(je.parent_to_joint_origin_transform).inverse();
    for (std::size_t k = 1; k < shape.X_EP.size(); ++k) {
      const int part = static_cast<int>(k);
      const auto& jp = joint(part_name(part), {urdf::Joint::FIXED}, kEndEffector, part_name(part),
                             fmt::format("platform part {} on the end-effector", k + 1));
      g.X_EP[k] = to_eigen(jp.parent_to_joint_origin_transform);
    }
    const urdf::Link& ee = link(kEndEffector, "the end-effector frame");
    for (UrdfCylinder& c : g.cylinders) {
      const urdf::Visual* visual = nullptr;
      for (const auto& v : ee.visual_array)
        if (v && v->name == c.name) visual = v.get();
      if (!visual) fail(fmt::format("link '{}' has no visual named '{}'", kEndEffector, c.name));
      const urdf::Cylinder& cyl = cylinder(*visual, kEndEffector);
      c.radius = cyl.radius;
      c.length = cyl.length;
      c.X_EC = to_eigen(visual->origin);
    }
    return g;
  }

 private:
  void read_leg(int i, bool carrier, UrdfLeg& leg) const {
    const std::string what = fmt::format("leg {}", i + 1);
    const std::string rod = leg_name(i, "rod");
    const std::string first_child = revolute_child(i, "A", 1, leg.base_revolutes, "rod");
    if (leg.actuator == Actuator::kPrismaticRod) {
      const auto& a1 = joint(leg_name(i, "A1"), {urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
                             kBase, first_child, "the base-side joint of " + what);
      leg.p_BA = to_eigen(a1.parent_to_joint_origin_transform).translation();
      leg.p_BO = leg.p_BA;
    } else {
      const bool prismatic = leg.actuator == Actuator::kPrismatic;
      const std::string moved = actuated_link(leg, i);
      const auto& act =
          joint(leg_name(i, "actuator"),
                prismatic ? std::vector<int>{urdf::Joint::PRISMATIC}
                          : std::vector<int>{urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
                kBase, moved, "the actuator of " + what);
      const Eigen::Isometry3d X_BO = to_eigen(act.parent_to_joint_origin_transform);
      leg.p_BO = X_BO.translation();
      leg.axis_B = X_BO.linear() * axis(act);
      const auto& a1 = joint(leg_name(i, "A1"), {urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
                             moved, first_child, "the base-side joint of " + what);
      leg.p_BA = X_BO * to_eigen(a1.parent_to_joint_origin_transform).translation();
    }
    for (int k = 2; k <= leg.base_revolutes; ++k)
      joint(leg_name(i, fmt::format("A{}", k)), {urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
            revolute_child(i, "A", k - 1, leg.base_revolutes, "rod"),
            revolute_child(i, "A", k, leg.base_revolutes, "rod"), "the base-side joint of " + what);

    const urdf::Link& rod_link = link(rod, "the rod of " + what);
    if (rod_link.visual_array.empty() || rod_link.visual_array.size() > 2)
      fail(
          fmt::format("link '{}' has {} visuals; the convention draws one rod, or two for a "
                      "parallelogram",
                      rod, rod_link.visual_array.size()));
    std::vector<Eigen::Vector3d> centres;
    for (const auto& v : rod_link.visual_array) {
      const urdf::Cylinder& c = cylinder(*v, rod);
      if (centres.empty())
        leg.rod_radius = c.radius;
      else if (!(std::abs(c.radius - leg.rod_radius) <= tolerance_))
        fail(fmt::format("link '{}': its two cylinders have radii {} and {}", rod, leg.rod_radius,
                         c.radius));
      centres.push_back(to_eigen(v->origin).translation());
    }
    leg.rod_spacing = centres.size() == 2 ? (centres[1] - centres[0]).norm() : 0.0;

    const std::string end = rod_end_link(leg, i);
    if (leg.actuator == Actuator::kPrismaticRod)
      joint(leg_name(i, "actuator"), {urdf::Joint::PRISMATIC}, rod, end, "the actuator of " + what);
    const std::string leg_frame = leg_name(i, "B_leg");
    if (carrier) {
      const auto& b1 = joint(leg_name(i, "B1"), {urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
                             end, revolute_child(i, "B", 1, leg.platform_revolutes, "B_leg"),
                             "the platform-side joint of " + what);
      leg.rod_length = to_eigen(b1.parent_to_joint_origin_transform).translation().norm();
      for (int k = 2; k <= leg.platform_revolutes; ++k)
        joint(leg_name(i, fmt::format("B{}", k)), {urdf::Joint::REVOLUTE, urdf::Joint::CONTINUOUS},
              revolute_child(i, "B", k - 1, leg.platform_revolutes, "B_leg"),
              revolute_child(i, "B", k, leg.platform_revolutes, "B_leg"),
              "the platform-side joint of " + what);
    } else {
      const auto& bl = joint(leg_frame, {urdf::Joint::FIXED}, end, leg_frame,
                             "the leg-side closure frame of " + what);
      leg.rod_length = to_eigen(bl.parent_to_joint_origin_transform).translation().norm();
    }
    const std::string platform_frame = leg_name(i, "B_platform");
    const auto& bp = joint(platform_frame, {urdf::Joint::FIXED}, part_name(leg.part),
                           platform_frame, "the platform-side closure frame of " + what);
    leg.p_PB = to_eigen(bp.parent_to_joint_origin_transform).translation();
  }

  const urdf::ModelInterface& urdf_;
  std::string_view source_;
  double tolerance_;
};

std::string vec_text(const Eigen::Vector3d& v) {
  return fmt::format("({:.9g}, {:.9g}, {:.9g})", v.x(), v.y(), v.z());
}

/// Describing the geometry read gives the file back: else the file's values disagree.
void check_agreement(const Reader& reader, const MechanismModel& model, const UrdfGeometry& read,
                     const UrdfGeometry& expected, double tol) {
  const auto disagree = [&](const std::string& element, const std::string& what,
                            const std::string& in_file, const std::string& implied, double gap) {
    reader.fail(fmt::format(
        "{}: {} is {}, but the {} parameters read from this file give {} ({:.3g} apart, "
        "tolerance {:.3g}); the file's values disagree (docs/urdf.md says which element "
        "carries each parameter)",
        element, what, in_file, model.name(), implied, gap, tol));
  };
  const auto point = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const std::string& element, const std::string& what) {
    if (const double gap = (a - b).norm(); !(gap <= tol))
      disagree(element, what, vec_text(a) + " m", vec_text(b) + " m", gap);
  };
  const auto scalar = [&](double a, double b, const std::string& element, const std::string& what) {
    if (const double gap = std::abs(a - b); !(gap <= tol))
      disagree(element, what, fmt::format("{:.9g} m", a), fmt::format("{:.9g} m", b), gap);
  };
  const auto pose = [&](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                        const std::string& element, const std::string& what) {
    point(a.translation(), b.translation(), element, what + " (position)");
    if (const double angle = rotation_angle(a.linear().transpose() * b.linear()); !(angle <= tol))
      disagree(element, what + " (orientation)", "turned", fmt::format("{:.3g} rad away", angle),
               angle);
  };
  for (std::size_t index = 0; index < read.legs.size(); ++index) {
    const int i = static_cast<int>(index);
    const UrdfLeg& a = read.legs[index];
    const UrdfLeg& b = expected.legs[index];
    const std::string actuator = fmt::format("joint '{}'", leg_name(i, "actuator"));
    if (a.actuator != Actuator::kPrismaticRod) {
      point(a.p_BO, b.p_BO, actuator + " origin", fmt::format("the actuator origin O_{}", i + 1));
      if (const double gap = (a.axis_B - b.axis_B.normalized()).norm(); !(gap <= tol))
        disagree(actuator + " axis",
                 fmt::format("the axis of actuator {} in the base frame", i + 1),
                 vec_text(a.axis_B), vec_text(b.axis_B.normalized()), gap);
    }
    point(a.p_BA, b.p_BA, fmt::format("joint '{}' origin", leg_name(i, "A1")),
          fmt::format("the base-side joint centre A_{} at q{} = 0", i + 1, i + 1));
    point(a.p_PB, b.p_PB, fmt::format("joint '{}' origin", leg_name(i, "B_platform")),
          fmt::format("the platform-side joint centre B_{} in {}", i + 1, part_name(a.part)));
    const bool carrier = i == carrier_leg(read);
    scalar(a.rod_length, b.rod_length,
           fmt::format("joint '{}' origin", leg_name(i, carrier ? "B1" : "B_leg")),
           a.actuator == Actuator::kPrismaticRod
               ? fmt::format("the length of leg {} at q{} = 0", i + 1, i + 1)
               : fmt::format("the rod length of leg {}", i + 1));
    scalar(a.rod_radius, b.rod_radius, fmt::format("link '{}'", leg_name(i, "rod")),
           "the cylinder radius");
    scalar(a.rod_spacing, b.rod_spacing, fmt::format("link '{}'", leg_name(i, "rod")),
           "the distance between its two cylinders");
  }
  for (std::size_t k = 0; k < read.X_EP.size(); ++k)
    pose(read.X_EP[k], expected.X_EP[k],
         fmt::format("joint '{}' origin", k == 0 ? kEndEffector : part_name(static_cast<int>(k))),
         fmt::format("the pose of {} in the end-effector frame", part_name(static_cast<int>(k))));
  for (std::size_t c = 0; c < read.cylinders.size(); ++c) {
    const std::string element =
        fmt::format("link '{}' visual '{}'", kEndEffector, read.cylinders[c].name);
    scalar(read.cylinders[c].radius, expected.cylinders[c].radius, element, "the radius");
    scalar(read.cylinders[c].length, expected.cylinders[c].length, element, "the length");
    pose(read.cylinders[c].X_EC, expected.cylinders[c].X_EC, element, "the origin");
  }
}

/// At the reference pose, with the actuators at the IKM's values and every passive
/// joint at zero, both closure frames of every leg meet, and the end-effector link
/// is where the model puts the end-effector.
void check_closures(const Reader& reader, const MechanismModel& model, const UrdfGeometry& g,
                    const Eigen::VectorXd& xi, const Eigen::VectorXd& X_ref, double tol) {
  Eigen::VectorXd q;
  try {
    q = model.ikm(xi, X_ref);
  } catch (const WorkspaceError& e) {
    reader.fail(
        fmt::format("the reference pose of <pmcal> cannot be reached with the geometry "
                    "read from the file: {}",
                    e.what()));
  }
  std::map<std::string, double> values;
  for (Eigen::Index i = 0; i < q.size(); ++i)
    values[leg_name(static_cast<int>(i), "actuator")] = q[i];
  std::vector<std::string> gaps;
  for (std::size_t index = 0; index < g.legs.size(); ++index) {
    const int i = static_cast<int>(index);
    const Eigen::Vector3d on_leg = reader.frame(leg_name(i, "B_leg"), values).translation();
    const Eigen::Vector3d on_platform =
        reader.frame(leg_name(i, "B_platform"), values).translation();
    if (const double gap = (on_leg - on_platform).norm(); !(gap <= tol))
      gaps.push_back(fmt::format("'{}' and '{}' are {:.3g} m apart", leg_name(i, "B_leg"),
                                 leg_name(i, "B_platform"), gap));
  }
  if (!gaps.empty())
    reader.fail(fmt::format(
        "closure frames do not meet at the reference pose ({}), with the actuators at q = ({}) "
        "and the passive joints at zero (tolerance {:.3g} m): {}. A rod length or a joint "
        "origin of the leg disagrees with the rest of the file",
        describe_pose(model, X_ref), fmt::format("{:.9g}", fmt::join(q, ", ")), tol,
        fmt::join(gaps, "; ")));
  const Eigen::Isometry3d X_BE_file = reader.frame(kEndEffector, values);
  const Eigen::Isometry3d X_BE = model.end_effector(xi, X_ref);
  const double gap = (X_BE_file.translation() - X_BE.translation()).norm();
  const double angle = rotation_angle(X_BE_file.linear().transpose() * X_BE.linear());
  if (!(gap <= tol) || !(angle <= tol))
    reader.fail(
        fmt::format("link '{}' is {:.3g} m and {:.3g} rad away from the end-effector frame "
                    "that the geometry read from the file gives at the reference pose ({}) "
                    "(tolerance {:.3g})",
                    kEndEffector, gap, angle, describe_pose(model, X_ref), tol));
}

/// Which sides of each joint's <limit> the file writes (urdfdom reads a missing one as 0).
struct DeclaredLimit {
  bool lower = false, upper = false;
};
std::map<std::string, DeclaredLimit> declared_limits(std::string_view text) {
  TiXmlDocument doc;
  doc.Parse(std::string(text).c_str());  // parse_header has checked it
  std::map<std::string, DeclaredLimit> out;
  const TiXmlElement* robot = doc.RootElement();
  for (const TiXmlElement* j = robot ? robot->FirstChildElement("joint") : nullptr; j;
       j = j->NextSiblingElement("joint"))
    if (const TiXmlElement* limit = j->FirstChildElement("limit"); limit && j->Attribute("name"))
      out[j->Attribute("name")] = {limit->Attribute("lower") != nullptr,
                                   limit->Attribute("upper") != nullptr};
  return out;
}

/// The strokes the actuator joints carry (docs/urdf.md, Strokes): their <limit>, but
/// none on a side that <unlimited_stroke> marks, and the kernel's default on a side
/// the file does not write.
Strokes read_strokes(const Reader& reader, const urdf::ModelInterface& urdf,
                     const MechanismModel& model, const UrdfHeader& header, std::string_view text) {
  const PoseBox defaults = model.joint_limits();
  const std::map<std::string, DeclaredLimit> declared = declared_limits(text);
  const int n = model.num_actuators();
  Strokes strokes{defaults.lower, defaults.upper};
  for (const auto& [joint, side] : header.unlimited_strokes) {
    bool known = false;
    for (int i = 0; i < n; ++i) known = known || joint == leg_name(i, "actuator");
    if (!known)
      reader.fail(fmt::format("<unlimited_stroke> names joint '{}', which is not an actuator "
                              "(leg1_actuator to leg{}_actuator)",
                              joint, n));
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const std::string name = leg_name(i, "actuator");
    const auto j = urdf.getJoint(name);  // Reader::read has checked that it exists
    const auto d = declared.find(name);
    if (j && j->limits && d != declared.end()) {
      if (d->second.lower) strokes.lower[i] = j->limits->lower;
      if (d->second.upper) strokes.upper[i] = j->limits->upper;
    }
    const auto u = header.unlimited_strokes.find(name);
    if (u != header.unlimited_strokes.end() && u->second != "upper") strokes.lower[i] = -inf;
    if (u != header.unlimited_strokes.end() && u->second != "lower") strokes.upper[i] = inf;
    if (!(strokes.lower[i] < strokes.upper[i]))
      reader.fail(fmt::format("joint '{}': the stroke [{}, {}] of its <limit> needs lower < upper",
                              name, strokes.lower[i], strokes.upper[i]));
  }
  return strokes;
}

std::vector<std::string> actuator_values(const Eigen::VectorXd& q) {
  std::vector<std::string> out;
  for (Eigen::Index i = 0; i < q.size(); ++i)
    out.push_back(fmt::format("{} = {}", leg_name(static_cast<int>(i), "actuator"), num(q[i])));
  return out;
}

Eigen::VectorXd workspace_centre(const MechanismModel& model) {
  const PoseBox box = model.workspace_box();
  return (box.lower + box.upper) / 2;
}

}  // namespace

// ---- export -----------------------------------------------------------------------

std::string urdf_string(const MechanismModel& model, const ParameterSet& geometry,
                        const UrdfExportOptions& options) {
  PMCAL_THROW_UNLESS(geometry.mechanism() == model.name(), InputError,
                     "a geometry of mechanism '{}' cannot be exported as '{}'",
                     geometry.mechanism(), model.name());
  const Eigen::VectorXd& xi = geometry.values();
  const Eigen::VectorXd X_ref =
      options.reference_pose.size() ? options.reference_pose : workspace_centre(model);
  const UrdfGeometry g = model.urdf_geometry(xi, X_ref);
  check_description(model, g);
  Eigen::VectorXd q_ref;
  try {
    q_ref = ikm_within_strokes(model, geometry, X_ref);
  } catch (const WorkspaceError& e) {
    throw WorkspaceError(fmt::format("the URDF's reference pose: {}", e.what()));
  }
  const Eigen::Isometry3d X_BE = model.end_effector(xi, X_ref);
  const std::vector<Writer::Limits> limits = actuator_limits(model, geometry, q_ref);
  const int carrier = carrier_leg(g);

  Writer w;
  w.xml = fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<!-- {} -->\n"
      "<robot name=\"{}\">\n",
      comment_safe(fmt::format(
          "Mechanism '{}'{} drawn by pmcal after its URDF convention {} (docs/urdf.md), at the "
          "reference pose {}.\n     The tree reaches the platform through leg {}; every leg ends "
          "at a closure frame legN_B_leg that meets legN_B_platform\n     when the passive joints "
          "are at 0 and the actuators at their values for the reference pose,\n     {}.\n     "
          "`pmcal urdf import` reads the geometry back from joint origins and link geometry.",
          model.name(), options.mechanism_version.empty() ? "" : " " + options.mechanism_version,
          kUrdfConvention, describe_pose(model, X_ref), carrier + 1,
          fmt::join(actuator_values(q_ref), ", "))),
      escape(options.robot_name.empty() ? model.name() : options.robot_name));
  w.xml +=
      fmt::format("  <pmcal mechanism=\"{}\"{} convention=\"{}\">\n    <reference_pose>\n",
                  escape(model.name()),
                  options.mechanism_version.empty()
                      ? ""
                      : fmt::format(" mechanism_version=\"{}\"", escape(options.mechanism_version)),
                  kUrdfConvention);
  for (Eigen::Index j = 0; j < X_ref.size(); ++j)
    w.xml += fmt::format("      <coordinate name=\"{}\" value=\"{}\"/>\n",
                         escape(model.pose_names()[j]), num(X_ref[j]));
  w.xml += "    </reference_pose>\n";
  const Strokes& strokes = geometry.strokes();
  for (Eigen::Index i = 0; i < strokes.lower.size(); ++i) {
    const bool lower = !std::isfinite(strokes.lower[i]), upper = !std::isfinite(strokes.upper[i]);
    if (lower || upper)
      w.xml += fmt::format("    <unlimited_stroke joint=\"{}\" side=\"{}\"/>\n",
                           leg_name(static_cast<int>(i), "actuator"),
                           lower && upper ? "both" : lower ? "lower" : "upper");
  }
  w.xml += "  </pmcal>\n";
  w.xml +=
      "  <material name=\"pmcal_actuator\"><color rgba=\"0.25 0.4 0.7 1\"/></material>\n"
      "  <material name=\"pmcal_rod\"><color rgba=\"0.8 0.8 0.82 1\"/></material>\n"
      "  <material name=\"pmcal_platform\"><color rgba=\"0.85 0.5 0.15 1\"/></material>\n";
  w.link(kBase);

  for (std::size_t index = 0; index < g.legs.size(); ++index) {
    const int i = static_cast<int>(index);
    const UrdfLeg& leg = g.legs[index];
    const double q = q_ref[i];
    const Eigen::Vector3d axis = leg.axis_B.normalized();
    // The link the actuator moves, at the reference pose, and A there.
    Eigen::Matrix3d R_BC = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_BA_ref = leg.p_BA;
    if (leg.actuator == Actuator::kPrismatic) p_BA_ref += q * axis;
    if (leg.actuator == Actuator::kRevolute) {
      R_BC = Eigen::AngleAxisd(q, axis).toRotationMatrix();
      p_BA_ref = leg.p_BO + R_BC * (leg.p_BA - leg.p_BO);
    }
    const Eigen::Isometry3d X_BP = X_BE * g.X_EP[leg.part];
    const Eigen::Vector3d p_BB = X_BP * leg.p_PB;
    const Eigen::Vector3d d = p_BB - p_BA_ref;
    const double length =
        leg.actuator == Actuator::kPrismaticRod ? leg.rod_length + q : leg.rod_length;
    if (!(std::abs(d.norm() - length) <= 1e-9 * std::max(1.0, length)))
      throw Error(
          fmt::format("mechanism '{}': its URDF description disagrees with its inverse "
                      "kinematics at the reference pose ({}): leg {} spans {} m from A "
                      "to B, where its rod is {} m long",
                      model.name(), describe_pose(model, X_ref), i + 1, d.norm(), length));
    const Eigen::Matrix3d R_BR = frame_with_z(d.normalized(), leg.spacing_axis_B);
    const Eigen::Matrix3d R_RP = R_BR.transpose() * X_BP.linear();
    const double r = leg.rod_radius;

    // Actuator and base-side joint.
    std::string a_parent = kBase;
    Eigen::Vector3d p_parent_A = leg.p_BA;
    if (leg.actuator != Actuator::kPrismaticRod) {
      const bool prismatic = leg.actuator == Actuator::kPrismatic;
      const std::string moved = actuated_link(leg, i);
      std::vector<Drawing> drawing;
      const Eigen::Vector3d p_OA = leg.p_BA - leg.p_BO;
      if (prismatic) {
        drawing.push_back(
            {Shape::kBox, std::max(4 * r, 0.02), 0.0, translation(p_OA), "pmcal_actuator", ""});
      } else if (p_OA.norm() > 0) {
        drawing.push_back(
            {Shape::kCylinder, std::max(r, 0.005), p_OA.norm(),
             make_pose(frame_with_z(p_OA.normalized(), Eigen::Vector3d::UnitX()), p_OA / 2),
             "pmcal_actuator", ""});
      }
      w.link(moved, drawing);
      w.joint(leg_name(i, "actuator"), prismatic ? "prismatic" : "revolute", kBase, moved,
              translation(leg.p_BO), &axis, limits[index]);
      a_parent = moved;
      p_parent_A = p_OA;
    }
    w.revolutes(i, "A", leg.base_revolutes, a_parent,
                make_pose(R_BC.transpose() * R_BR, p_parent_A), Eigen::Matrix3d::Identity(), "rod");

    // Rod (or barrel and piston), and the platform-side joint or closure frame.
    std::vector<Drawing> rods;
    const double L = leg.rod_length;
    if (leg.actuator == Actuator::kPrismaticRod) {
      rods.push_back(
          {Shape::kCylinder, r, 0.7 * L, translation({0, 0, 0.35 * L}), "pmcal_actuator", ""});
      w.link(leg_name(i, "rod"), rods);
      w.link(leg_name(i, "piston"), {{Shape::kCylinder, 0.6 * r, 0.7 * L,
                                      translation({0, 0, 0.65 * L}), "pmcal_rod", ""}});
      const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
      w.joint(leg_name(i, "actuator"), "prismatic", leg_name(i, "rod"), leg_name(i, "piston"),
              Eigen::Isometry3d::Identity(), &z, limits[index]);
    } else {
      const Eigen::Vector3d offset =
          R_BR.transpose() * leg.spacing_axis_B.normalized() * (leg.rod_spacing / 2);
      for (const double side :
           leg.rod_spacing > 0 ? std::vector<double>{-1, 1} : std::vector<double>{0})
        rods.push_back({Shape::kCylinder, r, L,
                        translation(Eigen::Vector3d(0, 0, L / 2) + side * offset), "pmcal_rod",
                        ""});
      w.link(leg_name(i, "rod"), rods);
    }
    const std::string end = rod_end_link(leg, i);
    const Eigen::Isometry3d X_end_B = make_pose(R_RP, Eigen::Vector3d(0, 0, L));
    if (i == carrier) {
      Eigen::Matrix3d axes;  // about z_R, y_R, x_R, or y_R, x_R, expressed in the joint frame
      for (int k = 0; k < leg.platform_revolutes; ++k)
        axes.col(k) = R_RP.transpose().col(leg.platform_revolutes - 1 - k);
      w.revolutes(i, "B", leg.platform_revolutes, end, X_end_B, axes, "B_leg");
    } else {
      w.joint(leg_name(i, "B_leg"), "fixed", end, leg_name(i, "B_leg"), X_end_B);
    }
    w.link(leg_name(i, "B_leg"));
  }

  // Platform parts, end-effector, and the platform-side closure frames.
  for (std::size_t k = 0; k < g.X_EP.size(); ++k) {
    double extent = 0.0, thickness = 0.0;
    for (const UrdfLeg& leg : g.legs)
      if (leg.part == static_cast<int>(k)) {
        extent = std::max(extent, leg.p_PB.norm() + leg.rod_radius);
        thickness = std::max(thickness, 2 * leg.rod_radius);
      }
    w.link(part_name(static_cast<int>(k)),
           {{Shape::kCylinder, std::max(extent, 0.01), std::max(thickness, 0.005),
             Eigen::Isometry3d::Identity(), "pmcal_platform", ""}});
  }
  w.joint(part_name(0), "fixed", leg_name(carrier, "B_leg"), part_name(0),
          translation(-g.legs[carrier].p_PB));
  std::vector<Drawing> ee;
  for (const UrdfCylinder& c : g.cylinders)
    ee.push_back({Shape::kCylinder, c.radius, c.length, c.X_EC, "pmcal_platform", c.name});
  w.link(kEndEffector, ee);
  w.joint(kEndEffector, "fixed", part_name(0), kEndEffector, g.X_EP[0].inverse());
  for (std::size_t k = 1; k < g.X_EP.size(); ++k)
    w.joint(part_name(static_cast<int>(k)), "fixed", kEndEffector, part_name(static_cast<int>(k)),
            g.X_EP[k]);
  for (std::size_t index = 0; index < g.legs.size(); ++index) {
    const int i = static_cast<int>(index);
    w.link(leg_name(i, "B_platform"));
    w.joint(leg_name(i, "B_platform"), "fixed", part_name(g.legs[index].part),
            leg_name(i, "B_platform"), translation(g.legs[index].p_PB));
  }
  w.xml += "</robot>\n";

  // Never trust the writer: read the text back and compare.
  const std::string source = fmt::format("the URDF written for '{}'", model.name());
  ParameterSet back;
  try {
    back = parse_urdf(model, w.xml, source, UrdfImportOptions{1e-9});
  } catch (const InputError& e) {
    throw Error(
        fmt::format("mechanism '{}': its URDF does not read back ({}); its kernel's "
                    "Urdf and FromUrdf do not invert each other",
                    model.name(), e.what()));
  }
  for (Eigen::Index i = 0; i < strokes.lower.size(); ++i)
    if (back.strokes().lower[i] != strokes.lower[i] || back.strokes().upper[i] != strokes.upper[i])
      throw Error(fmt::format("mechanism '{}': the stroke of q{} is written as [{}, {}] to its "
                              "URDF and reads back as [{}, {}]",
                              model.name(), i + 1, strokes.lower[i], strokes.upper[i],
                              back.strokes().lower[i], back.strokes().upper[i]));
  for (std::size_t k = 0; k < back.size(); ++k) {
    const double a = xi[static_cast<Eigen::Index>(k)],
                 b = back.values()[static_cast<Eigen::Index>(k)];
    if (!(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a))))
      throw Error(
          fmt::format("mechanism '{}': parameter '{}' is written as {} to its URDF and "
                      "reads back as {}; its kernel's FromUrdf does not invert Urdf",
                      model.name(), back.info()[k].name, a, b));
  }
  return w.xml;
}

void export_urdf(const MechanismModel& model, const ParameterSet& geometry,
                 const std::filesystem::path& file, const UrdfExportOptions& options) {
  write_file_atomically(file, urdf_string(model, geometry, options));
}

// ---- import -----------------------------------------------------------------------

UrdfHeader read_urdf_header(const std::filesystem::path& file) {
  return parse_header(read_structured_file(file, TextFormat::kXml, "URDF file"), file.string());
}

ParameterSet import_urdf(const MechanismModel& model, const std::filesystem::path& file,
                         const UrdfImportOptions& options) {
  return parse_urdf(model, read_structured_file(file, TextFormat::kXml, "URDF file"),
                    file.string(), options);
}

ParameterSet parse_urdf(const MechanismModel& model, std::string_view text, std::string_view source,
                        const UrdfImportOptions& options) {
  PMCAL_THROW_UNLESS(options.tolerance >= 0 && std::isfinite(options.tolerance), InputError,
                     "URDF tolerance must be a finite number >= 0, not {}", options.tolerance);
  const UrdfHeader header = parse_header(text, source);
  PMCAL_THROW_UNLESS(header.mechanism == model.name(), InputError,
                     "URDF '{}' describes mechanism '{}', not '{}'", source, header.mechanism,
                     model.name());
  PMCAL_THROW_UNLESS(header.pose_names == model.pose_names(), InputError,
                     "URDF '{}': the reference pose has coordinates ({}), mechanism '{}' has ({})",
                     source, fmt::join(header.pose_names, ", "), model.name(),
                     fmt::join(model.pose_names(), ", "));

  urdf::ModelInterfaceSharedPtr parsed;
  std::vector<std::string> messages;
  {
    const CapturedLog captured;
    try {
      parsed = urdf::parseURDF(std::string(text));
    } catch (const std::exception& e) {
      messages.push_back(e.what());
    }
    messages.insert(messages.end(), captured.messages.begin(), captured.messages.end());
  }
  PMCAL_THROW_UNLESS(parsed, InputError, "URDF '{}' is not a URDF that urdfdom reads: {}", source,
                     messages.empty() ? std::string("no reason given")
                                      : fmt::format("{}", fmt::join(messages, "; ")));

  const Reader reader(*parsed, source, options.tolerance);
  const UrdfGeometry shape = model.urdf_geometry(model.nominal().values(), workspace_centre(model));
  check_description(model, shape);
  const UrdfGeometry read = reader.read(shape);
  Eigen::VectorXd xi;
  try {
    xi = model.geometry_from_urdf(read);
  } catch (const InputError& e) {
    reader.fail(e.what());
  }
  check_agreement(reader, model, read, model.urdf_geometry(xi, header.reference_pose),
                  options.tolerance);
  check_closures(reader, model, read, xi, header.reference_pose, options.tolerance);

  ParameterSet geometry = model.nominal();
  for (std::size_t i = 0; i < geometry.size(); ++i) {
    const std::string& name = geometry.info()[i].name;
    try {
      geometry.set_checked(name, xi[static_cast<Eigen::Index>(i)], "the geometry it describes");
    } catch (const InputError& e) {
      reader.fail(e.what());
    }
  }
  geometry.set_strokes(read_strokes(reader, *parsed, model, header, text), source);
  try {
    check_strokes(model, geometry.strokes(), model.ikm(xi, header.reference_pose),
                  &header.reference_pose);
  } catch (const WorkspaceError& e) {
    reader.fail(fmt::format("the actuator <limit>s exclude the reference pose of <pmcal>: {}",
                            e.what()));
  }
  return geometry;
}

}  // namespace pmcal
