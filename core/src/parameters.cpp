#include "pmcal/core/parameters.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"

namespace pmcal {

ParameterSet::ParameterSet(std::string mechanism, std::vector<ParameterInfo> info, Strokes strokes)
    : mechanism_(std::move(mechanism)), info_(std::move(info)), values_(info_.size()),
      strokes_(std::move(strokes)) {
  assert(strokes_.lower.size() == strokes_.upper.size());
  for (std::size_t i = 0; i < info_.size(); ++i) {
    values_[static_cast<Eigen::Index>(i)] = info_[i].nominal;
    fixed_.push_back(info_[i].fixed);
  }
}

void ParameterSet::set_strokes(const Strokes& strokes, std::string_view source) {
  const Eigen::Index n = strokes_.lower.size();
  PMCAL_THROW_UNLESS(strokes.lower.size() == n && strokes.upper.size() == n, InputError,
                     "{}: {} strokes (lower) and {} (upper) for mechanism '{}', which has {} "
                     "actuators",
                     source, strokes.lower.size(), strokes.upper.size(), mechanism_, n);
  for (Eigen::Index i = 0; i < n; ++i)
    PMCAL_THROW_UNLESS(strokes.lower[i] < strokes.upper[i], InputError,
                       "{}: the stroke of q{} is [{}, {}]; it needs lower < upper, no NaN",
                       source, i + 1, strokes.lower[i], strokes.upper[i]);
  strokes_ = strokes;
}

std::optional<std::size_t> ParameterSet::find(std::string_view name) const {
  for (std::size_t i = 0; i < info_.size(); ++i)
    if (info_[i].name == name) return i;
  return std::nullopt;
}

namespace {
std::string unknown_parameter(const ParameterSet& set, std::string_view name) {
  std::vector<std::string> names;
  for (const auto& p : set.info()) names.push_back(p.name);
  return fmt::format("mechanism '{}' has no parameter '{}'; its parameters are: {}",
                     set.mechanism(), name, fmt::join(names, ", "));
}
}  // namespace

std::size_t ParameterSet::index(std::string_view name) const {
  if (auto i = find(name)) return *i;
  throw InputError(unknown_parameter(*this, name));
}

void ParameterSet::set(std::string_view name, double value) {
  values_[static_cast<Eigen::Index>(index(name))] = value;
}

void ParameterSet::set_checked(std::string_view name, double value, std::string_view where) {
  const auto i = find(name);
  PMCAL_THROW_UNLESS(i.has_value(), InputError, "{}: {}", where, unknown_parameter(*this, name));
  const ParameterInfo& p = info_[*i];
  PMCAL_THROW_UNLESS(std::isfinite(value), InputError,
                     "{}: parameter '{}' must be a finite number, got {}", where, name, value);
  PMCAL_THROW_UNLESS(p.lower <= value && value <= p.upper, InputError,
                     "{}: parameter '{}' is {} {}, outside its physical bounds [{}, {}] ({})",
                     where, name, value, p.unit, p.lower, p.upper, p.description);
  values_[static_cast<Eigen::Index>(*i)] = value;
}

std::vector<std::size_t> ParameterSet::free_indices() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < fixed_.size(); ++i)
    if (!fixed_[i]) out.push_back(i);
  return out;
}

namespace {

std::string where(std::string_view source, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return std::string(source);
  return fmt::format("{}:{}", source, mark.line + 1);
}

std::vector<std::string> name_list(const YAML::Node& node, std::string_view source,
                                   std::string_view field) {
  PMCAL_THROW_UNLESS(node.IsSequence(), InputError, "{}: '{}' must be a list of parameter names",
                     where(source, node), field);
  std::vector<std::string> names;
  for (const auto& item : node) {
    PMCAL_THROW_UNLESS(item.IsScalar(), InputError, "{}: '{}' must list parameter names",
                       where(source, item), field);
    names.push_back(item.as<std::string>());
  }
  return names;
}

/// One side of a stroke: a finite number, or ~ (null) for no limit.
double stroke_side(const YAML::Node& node, double unlimited, std::string_view source,
                   const std::string& field) {
  if (node.IsNull()) return unlimited;
  double value = 0.0;
  const bool is_number = node.IsScalar() && YAML::convert<double>::decode(node, value);
  PMCAL_THROW_UNLESS(is_number && std::isfinite(value), InputError,
                     "{}: '{}' must hold finite numbers (or ~ for no limit), got '{}'",
                     where(source, node), field, node.IsScalar() ? node.Scalar() : "a non-scalar");
  return value;
}

/// `strokes: {q1: [lower, upper], ...}`, every actuator exactly once.
Strokes parse_strokes(const YAML::Node& node, const ParameterSet& set, std::string_view source) {
  const int n = set.num_actuators();
  const std::string names = n > 0 ? fmt::format("q1 to q{}", n) : std::string("none");
  PMCAL_THROW_UNLESS(node.IsMap(), InputError,
                     "{}: 'strokes' must be a map of actuator: [lower, upper] ({})",
                     where(source, node), names);
  constexpr double inf = std::numeric_limits<double>::infinity();
  Strokes strokes{Eigen::VectorXd::Constant(n, std::nan("")), Eigen::VectorXd::Constant(n, std::nan(""))};
  std::map<int, bool> seen;
  for (const auto& entry : node) {
    const auto name = entry.first.as<std::string>();
    int i = 0;
    for (int k = 1; k <= n; ++k)
      if (name == fmt::format("q{}", k)) i = k;
    PMCAL_THROW_UNLESS(i > 0, InputError,
                       "{}: 'strokes': mechanism '{}' has no actuator '{}'; its actuators are {}",
                       where(source, entry.first), set.mechanism(), name, names);
    PMCAL_THROW_UNLESS(!seen[i], InputError, "{}: 'strokes' gives {} twice",
                       where(source, entry.first), name);
    seen[i] = true;
    const std::string field = "strokes." + name;
    PMCAL_THROW_UNLESS(entry.second.IsSequence() && entry.second.size() == 2, InputError,
                       "{}: '{}' must be [lower, upper]", where(source, entry.second), field);
    const double lower = stroke_side(entry.second[0], -inf, source, field);
    const double upper = stroke_side(entry.second[1], inf, source, field);
    PMCAL_THROW_UNLESS(lower < upper, InputError, "{}: '{}' is [{}, {}]: lower must be below upper",
                       where(source, entry.second), field, lower, upper);
    strokes.lower[i - 1] = lower;
    strokes.upper[i - 1] = upper;
  }
  std::vector<std::string> missing;
  for (int i = 1; i <= n; ++i)
    if (!seen[i]) missing.push_back(fmt::format("q{}", i));
  PMCAL_THROW_UNLESS(missing.empty(), InputError,
                     "{}: 'strokes' gives {} of the {} actuators of '{}'; missing: {}",
                     where(source, node), n - static_cast<int>(missing.size()), n, set.mechanism(),
                     fmt::join(missing, ", "));
  return strokes;
}

}  // namespace

// A function-try-block: a field of the wrong YAML kind (a map or a tagged node as a name)
// makes yaml-cpp's conversions throw; that is the file's fault, reported as such.
void ParameterSet::update_from_yaml(std::string_view yaml_text, std::string_view source) try {
  const YAML::Node doc = parse_yaml(std::string(yaml_text), source);
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError,
                     "{}: a geometry file is a map with 'mechanism' and 'parameters'", source);
  static const std::set<std::string> kKnownFields = {"mechanism", "parameters", "fixed", "free",
                                                     "strokes"};
  for (const auto& field : doc) {
    const auto key = field.first.as<std::string>();
    PMCAL_THROW_UNLESS(kKnownFields.count(key), InputError,
                       "{}: unknown field '{}' (expected mechanism, parameters, fixed, free, "
                       "strokes)",
                       where(source, field.first), key);
  }
  PMCAL_THROW_UNLESS(doc["mechanism"] && doc["mechanism"].IsScalar(), InputError,
                     "{}: missing field 'mechanism'", source);
  const auto mechanism = doc["mechanism"].as<std::string>();
  PMCAL_THROW_UNLESS(mechanism == mechanism_, InputError,
                     "{}: geometry is for mechanism '{}', expected '{}'",
                     where(source, doc["mechanism"]), mechanism, mechanism_);

  const auto named = [&](const std::string& name, const YAML::Node& list) {
    const auto i = find(name);
    PMCAL_THROW_UNLESS(i.has_value(), InputError, "{}: {}", where(source, list),
                       unknown_parameter(*this, name));
    return *i;
  };
  Eigen::VectorXd values = values_;
  std::vector<bool> fixed = fixed_;
  if (const YAML::Node params = doc["parameters"]) {
    PMCAL_THROW_UNLESS(params.IsMap(), InputError,
                       "{}: 'parameters' must be a map of name: value", where(source, params));
    for (const auto& entry : params) {
      const auto name = entry.first.as<std::string>();
      const auto i = find(name);
      PMCAL_THROW_UNLESS(i.has_value(), InputError, "{}: {}", where(source, entry.first),
                         unknown_parameter(*this, name));
      double value = 0.0;
      const bool is_number = entry.second.IsScalar() && YAML::convert<double>::decode(entry.second, value);
      PMCAL_THROW_UNLESS(is_number && std::isfinite(value), InputError,
                         "{}: parameter '{}' must be a finite number, got '{}'",
                         where(source, entry.second), name,
                         entry.second.IsScalar() ? entry.second.Scalar() : "a non-scalar");
      const ParameterInfo& p = info_[*i];
      PMCAL_THROW_UNLESS(p.lower <= value && value <= p.upper, InputError,
                         "{}: parameter '{}' is {} {}, outside its physical bounds [{}, {}] ({})",
                         where(source, entry.second), name, value, p.unit, p.lower, p.upper,
                         p.description);
      values[static_cast<Eigen::Index>(*i)] = value;
    }
  }
  if (const YAML::Node node = doc["fixed"]) {
    std::fill(fixed.begin(), fixed.end(), false);
    for (const auto& name : name_list(node, source, "fixed")) fixed[named(name, node)] = true;
  }
  if (const YAML::Node node = doc["free"])
    for (const auto& name : name_list(node, source, "free")) fixed[named(name, node)] = false;
  const Strokes strokes = doc["strokes"] ? parse_strokes(doc["strokes"], *this, source) : strokes_;
  values_ = values;
  fixed_ = fixed;
  strokes_ = strokes;
} catch (const YAML::Exception& e) {
  throw InputError(fmt::format("{}:{}: a field of the wrong kind: {}", source, e.mark.line + 1, e.msg));
}

void ParameterSet::load_yaml(const std::filesystem::path& file) {
  update_from_yaml(read_structured_file(file, TextFormat::kYaml, "geometry file"), file.string());
}

std::string ParameterSet::to_yaml() const {
  std::string out = fmt::format("mechanism: {}\nparameters:\n", mechanism_);
  std::size_t width = 0;
  for (const auto& p : info_) width = std::max(width, p.name.size());
  std::vector<std::string> fixed_names;
  for (std::size_t i = 0; i < info_.size(); ++i) {
    const std::string value = format_double(values_[static_cast<Eigen::Index>(i)]);
    out += fmt::format("  {:<{}} {:<24} # {}{}\n", info_[i].name + ":", width + 1, value,
                       info_[i].unit, info_[i].description.empty() ? "" : ", " + info_[i].description);
    if (fixed_[i]) fixed_names.push_back(info_[i].name);
  }
  out += fmt::format("fixed: [{}]\n", fmt::join(fixed_names, ", "));
  // Written even when no side is limited: a file without `strokes:` keeps the kernel's
  // default strokes on reading, which would undo "no limit".
  if (strokes_.lower.size() == 0) return out;
  out += "strokes:  # actuator strokes [lower, upper] in joint units (~: no limit); not identified\n";
  const auto side = [](double v) { return std::isfinite(v) ? format_double(v) : std::string("~"); };
  for (Eigen::Index i = 0; i < strokes_.lower.size(); ++i)
    out += fmt::format("  q{}: [{}, {}]\n", i + 1, side(strokes_.lower[i]), side(strokes_.upper[i]));
  return out;
}

void ParameterSet::save_yaml(const std::filesystem::path& file) const {
  write_file_atomically(file, to_yaml());
}

}  // namespace pmcal
