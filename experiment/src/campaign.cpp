#include "campaign.hpp"

#include <algorithm>
#include <limits>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"
#include "pmcal/identification/calibrate.hpp"

namespace pmcal::internal {

std::uint64_t trial_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + index + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::vector<std::string> parameter_names(const ParameterSet& g) {
  std::vector<std::string> names;
  for (const auto& i : g.info()) names.push_back(i.name);
  return names;
}

Eigen::VectorXd Campaign::values(const ParameterSet& g) const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(combinations.size()));
  for (std::size_t k = 0; k < combinations.size(); ++k)
    v[static_cast<Eigen::Index>(k)] = combinations[k].vector(names).dot(g.values());
  return v;
}
Eigen::VectorXd Campaign::sds(const Identification& id) const {
  Eigen::MatrixXd C(static_cast<Eigen::Index>(combinations.size()),
                    static_cast<Eigen::Index>(id.estimated.size()));
  for (std::size_t k = 0; k < combinations.size(); ++k) {
    const Eigen::VectorXd c = combinations[k].vector(names);
    for (std::size_t i = 0; i < id.estimated.size(); ++i)
      C(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) =
          c[static_cast<Eigen::Index>(id.estimated[i])];
  }
  Eigen::VectorXd sd = (C * id.covariance * C.transpose()).diagonal().cwiseSqrt();
  // A combination along a direction the data do not see is not identified: no sd.
  for (const Combination& n : id.identifiability.unidentifiable) {
    const Eigen::VectorXd d = n.vector(names).normalized();
    for (std::size_t k = 0; k < combinations.size(); ++k) {
      const Eigen::VectorXd c = combinations[k].vector(names).normalized();
      if (std::abs(c.dot(d)) > 1e-6) sd[static_cast<Eigen::Index>(k)] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  return sd;
}

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}
json vec3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

json noise_json(const NoiseLevels& n) {
  return {{"board_position", n.board_position},
          {"board_angle", n.board_angle},
          {"leg_direction", n.leg_direction},
          {"leg_moment", n.leg_moment}};
}
NoiseLevels scaled(const NoiseLevels& n, double s, const std::string& which) {
  const double b = which == "legs" ? 1.0 : s, l = which == "boards" ? 1.0 : s;
  return {n.board_position * b, n.board_angle * b, n.leg_direction * l, n.leg_moment * l};
}

namespace {

/// Gaps, straightness and held-out prediction of geometry `xi` seen with `setup`.
void validate(const Campaign& c, const Eigen::VectorXd& xi, const Setup& setup,
              const std::vector<Sample>& samples, bool detail, json& out) {
  const Eigen::Vector3d p_ET = setup.X_ET.translation();
  const bool has_validation = !select(samples, sets::kValidation).empty();
  const std::string set(has_validation ? sets::kValidation : sets::kIdentification);
  const DisplacementGaps g = displacement_gaps(*c.model, xi, samples, set, p_ET);
  out["gap_mean"] = g.stats.mean;
  out["gap_rms"] = g.stats.rms;
  out["gap_max"] = g.stats.max_abs;
  if (select(samples, sets::kLine).size() >= 3)
    out["straightness"] = straightness(*c.model, xi, samples, sets::kLine, p_ET).rms;
  if (has_validation) {
    const PredictionErrors p =
        prediction_errors(*c.model, xi, samples, setup.X_CB.inverse(), sets::kValidation, p_ET);
    out["prediction_rms"] = p.stats.rms;
    if (detail) {
      json rows = json::array();
      std::map<std::string, const Sample*> by_image;
      for (const Sample& s : samples) by_image[s.image] = &s;
      for (const auto& s : p.samples)
        rows.push_back({{"image", s.image},
                        {"X", vec(c.model->dkm(xi, by_image.at(s.image)->q))},
                        {"p_BT", vec3(s.predicted_p_BT)},
                        {"error", vec3(s.measured_p_BT - s.predicted_p_BT)}});
      out["prediction"] = rows;
    }
  }
  if (detail) {
    json gaps = json::array();
    for (const auto& p : g.pairs) gaps.push_back(p.gap);
    out["gaps"] = gaps;
  }
}

json run_method(const Campaign& c, const std::string& name, const std::vector<Sample>& samples,
                bool detail, bool checked) {
  json out;
  try {
    MethodOptions options;
    options.checked = checked;
    options.identify.scale_sd = c.config->scale_sd;
    const MethodResult r = c.methods.at(name)->run(*c.model, c.config->session.nominal, samples, options);
    out["combinations"] = vec(c.values(r.geometry));
    if (r.identification) {
      out["sd"] = vec(c.sds(*r.identification));
      out["variance_factor"] = r.identification->variance_factor;
      if (r.identification->groups.size() > 1) {
        json terms;
        for (const GroupFit& g : r.identification->groups)
          terms[g.name] = {{"variance_factor", g.variance_factor},
                           {"weight", g.weight},
                           {"downweighted", g.downweighted.size()}};
        out["terms"] = terms;
      }
      if (!r.identification->warnings.empty()) out["warnings"] = r.identification->warnings;
    }
    validate(c, r.geometry.values(),
             fit_setup(*c.model, r.geometry.values(), select(samples, sets::kIdentification)),
             samples, detail, out);
    if (detail && r.identification) out["singular_values"] = vec(r.identification->identifiability.singular_values);
  } catch (const Error& e) {
    out = json{{"error", e.what()}};
  }
  return out;
}

}  // namespace

json run_trial(const Campaign& c, int index, int level, double scale,
               const std::vector<Sample>& samples, const std::string& measurement, bool detail) {
  const ExperimentConfig& cfg = *c.config;
  json t;
  t["trial"] = index;
  t["level"] = level;
  t["scale"] = scale;
  t["measurement"] = measurement;
  for (const char* which : {"nominal", "true"}) {
    const ParameterSet& g =
        std::string(which) == "nominal" ? cfg.session.nominal : cfg.session.truth;
    json e;
    e["combinations"] = vec(c.values(g));
    try {
      validate(c, g.values(),
               fit_setup(*c.model, g.values(), select(samples, sets::kIdentification)), samples,
               detail, e);
    } catch (const Error& err) {
      e["error"] = err.what();
    }
    t[which] = e;
  }
  json methods;
  // Every trial, the image one too, takes the fast path: the pose sets were checked at
  // the truth. (calibrate()'s reference check copies the first identification image's
  // rods to 100 poses, which fails when the observers missed that image's rods.)
  const bool checked = false;
  for (const std::string& m : cfg.methods) methods[m] = run_method(c, m, samples, detail, checked);
  t["methods"] = methods;
  return t;
}

void Progress::tick() {
  const int done = ++done_;
  if (!log_ || total_ == 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const double s = seconds_since(t0_);
  if (bar_) {
    const int width = 30, filled = width * done / total_;
    *log_ << fmt::format("\r  trials [{}{}] {}/{}  {:.0f} s, ~{:.0f} s left ",
                         std::string(filled, '#'), std::string(width - filled, '.'), done, total_,
                         s, done > 0 ? s * (total_ - done) / done : 0.0)
          << std::flush;
    if (done == total_) *log_ << '\n';
  } else if (done == total_ || (10 * done) / total_ != (10 * (done - 1)) / total_) {
    *log_ << fmt::format("  trials: {}/{} done, {:.0f} s\n", done, total_, s) << std::flush;
  }
}

}  // namespace pmcal::internal
