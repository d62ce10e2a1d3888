#include "pmcal/identification/calibrate.hpp"

#include <cmath>
#include <random>

#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

std::vector<const Sample*> pointers(const std::vector<Sample>& samples) {
  std::vector<const Sample*> out;
  for (const Sample& s : samples) out.push_back(&s);
  return out;
}

void append(std::vector<ResidualBlock>& to, const std::vector<ResidualBlock>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

/// Every term's blocks over `samples`, linearised at `xi`.
std::vector<ResidualBlock> blocks_for(const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                                      const TermContext& context,
                                      const std::vector<const Sample*>& samples) {
  std::vector<ResidualBlock> blocks;
  for (const auto& term : terms) append(blocks, term->blocks(context, samples));
  return blocks;
}

}  // namespace

Identification identify_terms(const MechanismModel& model, const ParameterSet& nominal,
                              const std::vector<Sample>& samples,
                              const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                              const IdentifyOptions& options, Setup* setup) {
  const std::vector<const Sample*> identification = select(samples, sets::kIdentification);
  int boards = 0;
  bool uses_boards = false;
  for (const Sample* s : identification) boards += s->board.has_value();
  for (const auto& term : terms) {
    PMCAL_THROW_UNLESS(!term->uses_boards() || boards >= 3, InputError,
                       "the '{}' term needs board poses in the identification set, found {}",
                       term->name(), boards);
    uses_boards = uses_boards || term->uses_boards();
  }
  // Weigh at `xi` and the reference setup, identify from `start`.
  const auto solve = [&](const ParameterSet& start, const FrameUnknowns& unknowns) {
    const Eigen::VectorXd xi = start.values();
    const TermContext context{model, xi, samples, unknowns};
    const std::vector<Sample> predicted = predicted_samples(model, xi, unknowns.reference, identification);
    const std::vector<ResidualBlock> analysis = blocks_for(terms, context, pointers(predicted));
    return identify(start, blocks_for(terms, context, identification),
                    static_cast<int>(identification.size()), options, unknowns.start(), &analysis);
  };
  // The camera and the board as first seen with the nominal geometry.
  FrameUnknowns unknowns;
  if (boards >= 3) unknowns.reference = initial_setup(model, nominal.values(), identification);
  Identification id = solve(nominal, unknowns);
  Setup at = unknowns.at(id.nuisance.values);
  if (uses_boards) {
    // The board terms' weights depend on the camera pose and the board offset, and the
    // first reference leaves the offset along a rotation axis arbitrary (the IKM alone
    // cannot see it; leg lines can). Weigh again at the solution and solve once more,
    // or a joint problem mixes board and leg residuals with the wrong weights. Until the
    // weights settle: the variance factor changes by less than 1 % (at most 5 times).
    for (int pass = 0; pass < 5; ++pass) {
      FrameUnknowns refined;
      refined.reference = at;
      const double before = id.variance_factor;
      id = solve(id.geometry, refined);
      at = refined.at(id.nuisance.values);
      if (std::abs(id.variance_factor - before) < 0.01 * before) break;
    }
  }
  if (setup) *setup = at;
  return id;
}

CalibrationValidation validate_calibration(const MechanismModel& model, const Eigen::VectorXd& xi0,
                                           const Eigen::VectorXd& xi, const Setup& setup,
                                           const std::vector<Sample>& samples) {
  CalibrationValidation v;
  const bool has_validation = !select(samples, sets::kValidation).empty();
  v.validation_set = std::string(has_validation ? sets::kValidation : sets::kIdentification);
  int validation_boards = 0;
  for (const Sample* s : select(samples, v.validation_set)) validation_boards += s->board.has_value();
  if (validation_boards < 2) return v;
  const Eigen::Vector3d p_ET = setup.X_ET.translation();
  v.gaps_nominal = displacement_gaps(model, xi0, samples, v.validation_set, p_ET);
  v.gaps_identified = displacement_gaps(model, xi, samples, v.validation_set, p_ET);
  if (has_validation) {
    const Eigen::Isometry3d X_BC = setup.X_CB.inverse();
    v.prediction_nominal = prediction_errors(model, xi0, samples, X_BC, sets::kValidation, p_ET);
    v.prediction_identified = prediction_errors(model, xi, samples, X_BC, sets::kValidation, p_ET);
  }
  if (select(samples, sets::kLine).size() >= 3) {
    v.line_nominal = straightness(model, xi0, samples, sets::kLine, p_ET);
    v.line_identified = straightness(model, xi, samples, sets::kLine, p_ET);
  }
  return v;
}

CalibrationReport calibrate(const MechanismModel& model, const ParameterSet& nominal,
                            const std::vector<Sample>& samples,
                            const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                            const IdentifyOptions& options) {
  PMCAL_THROW_UNLESS(!terms.empty(), InputError, "no error term to calibrate with");
  CalibrationReport report;
  bool uses_boards = false, uses_rods = false;
  for (const auto& term : terms) {
    report.method += (report.method.empty() ? "" : "+") + term->name();
    uses_boards = uses_boards || term->uses_boards();
    uses_rods = uses_rods || term->uses_legs();
  }
  const std::string& method = report.method;
  const Eigen::VectorXd xi0 = nominal.values();
  const std::vector<const Sample*> identification = select(samples, sets::kIdentification);
  PMCAL_THROW_UNLESS(!identification.empty(), InputError,
                     "no sample in the '{}' set: nothing to identify from", sets::kIdentification);
  report.poses = static_cast<int>(identification.size());
  int boards = 0, rods = 0;
  for (const Sample* s : identification) {
    boards += s->board.has_value();
    rods += static_cast<int>(s->rods.size());
  }
  PMCAL_THROW_UNLESS(!uses_boards || boards >= 3, InputError,
                     "the '{}' method needs board poses in the identification set, found {}", method, boards);
  PMCAL_THROW_UNLESS(!uses_rods || rods > 0, InputError,
                     "the '{}' method needs leg lines in the identification set, found none", method);

  const std::size_t rod_count = model.legs(xi0, (model.workspace_box().lower + model.workspace_box().upper) / 2).size();
  for (const Sample& s : samples)
    for (const RodObservation& r : s.rods)
      PMCAL_THROW_UNLESS(r.rod >= 0 && static_cast<std::size_t>(r.rod) < rod_count, InputError,
                         "image '{}': rod {} does not exist (mechanism '{}' has {} rods)", s.image,
                         r.rod, model.name(), rod_count);

  // The camera and the board as first seen with the nominal geometry.
  FrameUnknowns unknowns;
  if (boards >= 3) unknowns.reference = initial_setup(model, xi0, identification);
  const TermContext context{model, xi0, samples, unknowns};

  const std::vector<Sample> predicted = predicted_samples(model, xi0, unknowns.reference, identification);
  const std::vector<ResidualBlock> analysis = blocks_for(terms, context, pointers(predicted));

  // What a rich pose set would identify with the same method, to name what this one loses.
  // Each rich pose sees what the identification set saw at least once: the board and
  // every rod observed, with their recorded standard deviations.
  Sample seen = *identification.front();
  seen.rods.clear();
  std::vector<bool> rod_seen(rod_count, false);
  for (const Sample* s : identification) {
    if (!seen.board && s->board) seen.board = s->board;
    for (const RodObservation& r : s->rods)
      if (!rod_seen[static_cast<std::size_t>(r.rod)]) {
        rod_seen[static_cast<std::size_t>(r.rod)] = true;
        seen.rods.push_back(r);
      }
  }
  std::mt19937_64 rng(1);
  std::vector<Sample> rich;
  for (const Eigen::VectorXd& X : sample_workspace(model, nominal, 100, rng)) {
    Sample s = seen;
    s.q = model.ikm(xi0, X);
    rich.push_back(s);
  }
  rich = predicted_samples(model, xi0, unknowns.reference, pointers(rich));
  const IdentifiabilityReport reference =
      analyse_blocks(blocks_for(terms, context, pointers(rich)), nominal, 100, unknowns.start());
  const IdentifiabilityReport actual = analyse_blocks(analysis, nominal, report.poses, unknowns.start());
  const std::vector<Combination> lost = lost_combinations(reference, actual);
  if (!lost.empty()) {
    std::vector<std::string> names;
    for (const auto& c : lost) names.push_back(c.text());
    throw InputError(fmt::format(
        "the identification set ({} poses) identifies {} combination(s) with the '{}' method where "
        "the workspace allows {}; it loses: {}",
        report.poses, actual.rank, method, reference.rank, fmt::join(names, "; ")));
  }

  report.identification = identify_terms(model, nominal, samples, terms, options, &report.setup);
  // The jacobian and legs terms do not see the board offset: for validation, locate
  // it with the identified geometry.
  if (!uses_boards && boards >= 3)
    report.setup = initial_setup(model, report.identification.geometry.values(), identification);

  static_cast<CalibrationValidation&>(report) = validate_calibration(
      model, xi0, report.identification.geometry.values(), report.setup, samples);
  return report;
}

}  // namespace pmcal
