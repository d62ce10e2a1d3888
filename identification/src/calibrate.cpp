#include "pmcal/identification/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"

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

/// Every term's blocks over `samples`, linearised at `xi`; with `groups`, one group per
/// term, weighted by `weights` (per term). In a mixture with a board term, a term that
/// reads leg lines only is a leg group: the group loss and the consistency test act on it.
std::vector<ResidualBlock> blocks_for(const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                                      const TermContext& context,
                                      const std::vector<const Sample*>& samples,
                                      std::vector<BlockGroup>* groups = nullptr,
                                      const std::vector<double>* weights = nullptr) {
  bool boards = false;
  for (const auto& term : terms) boards = boards || term->uses_boards();
  std::vector<ResidualBlock> blocks;
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const auto& term = terms[t];
    BlockGroup g{term->name(), blocks.size(), 0, boards && term->uses_legs() && !term->uses_boards(),
                 weights ? (*weights)[t] : 1.0, {}};
    append(blocks, term->blocks(context, samples));
    g.count = blocks.size() - g.first;
    if (groups && g.robust) {
      // A leg term with one block per measured rod, in sample order (leg_blocks,
      // line_jacobian_blocks): its blocks are named by image and rod.
      for (const Sample* s : samples)
        for (const RodObservation& r : s->rods) g.labels.push_back(fmt::format("image '{}' rod {}", s->image, r.rod));
      if (g.labels.size() != g.count) g.labels.clear();
    }
    if (groups) groups->push_back(std::move(g));
  }
  return blocks;
}

/// Whether a leg-only term (legs, jacobian) of a mixture with a board term fails the
/// chi-square test at 1 %.
bool leg_term(const ErrorTerm& term) { return term.uses_legs() && !term.uses_boards(); }
bool legs_fail(const std::vector<std::shared_ptr<const ErrorTerm>>& terms, const Identification& id) {
  if (id.groups.size() != terms.size()) return false;
  for (std::size_t t = 0; t < terms.size(); ++t)
    if (leg_term(*terms[t]) && chi_square_high(id.groups[t].chi2, id.groups[t].redundancy)) return true;
  return false;
}

/// The consistency test between terms (IdentifyOptions::consistency): new weights for the
/// leg terms whose variance factor fails the chi-square test at 1 % and exceeds
/// `boards_alone`, the board terms' own variance factor without them: 1 / sqrt(factor).
/// Empty when no weight changes by more than 5 %.
std::vector<double> consistency_weights(const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                                        const Identification& id, double boards_alone,
                                        std::vector<double> weights) {
  bool changed = false;
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const GroupFit& g = id.groups[t];
    if (!leg_term(*terms[t]) || !chi_square_high(g.chi2, g.redundancy)) continue;
    if (g.variance_factor <= boards_alone) continue;
    const double w = 1 / std::sqrt(g.variance_factor);
    if (std::abs(w - weights[t]) > 0.05 * weights[t]) {
      weights[t] = w;
      changed = true;
    }
  }
  return changed ? weights : std::vector<double>{};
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
  std::vector<double> weights(terms.size(), 1.0);
  const auto solve = [&](const ParameterSet& start, const FrameUnknowns& unknowns) {
    const Eigen::VectorXd xi = start.values();
    const TermContext context{model, xi, samples, unknowns};
    const std::vector<Sample> predicted = predicted_samples(model, xi, unknowns.reference, identification);
    const std::vector<ResidualBlock> analysis = blocks_for(terms, context, pointers(predicted));
    std::vector<BlockGroup> groups;
    const std::vector<ResidualBlock> blocks = blocks_for(terms, context, identification, &groups, &weights);
    return identify(start, blocks, static_cast<int>(identification.size()), options,
                    unknowns.start(), &analysis, &groups);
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
    // Then, in a mixture, leg terms that disagree with the boards are down-weighted by
    // their own variance factor (at most 3 rounds).
    int rounds = 0;
    double boards_alone = -1;
    for (int pass = 0; pass < 8; ++pass) {
      FrameUnknowns refined;
      refined.reference = at;
      const double before = id.variance_factor;
      id = solve(id.geometry, refined);
      at = refined.at(id.nuisance.values);
      if (pass < 4 && std::abs(id.variance_factor - before) >= 0.01 * before) continue;
      if (!options.consistency || rounds == 3 || !legs_fail(terms, id)) break;
      if (boards_alone < 0) {
        // What the board terms say on their own: the reference the leg terms are tested against.
        std::vector<std::shared_ptr<const ErrorTerm>> board_terms;
        for (const auto& term : terms)
          if (term->uses_boards()) board_terms.push_back(term);
        IdentifyOptions alone = options;
        alone.consistency = false;
        try {
          boards_alone = identify_terms(model, nominal, samples, board_terms, alone).variance_factor;
        } catch (const Error&) {
          break;  // the boards alone give no reference: no test
        }
      }
      std::vector<double> next = consistency_weights(terms, id, boards_alone, weights);
      if (next.empty()) break;
      weights = std::move(next);
      ++rounds;
      pass = std::min(pass, 4);
    }
    for (std::size_t t = 0; t < terms.size() && t < id.groups.size(); ++t)
      if (weights[t] != 1.0)
        id.warnings.push_back(fmt::format(
            "the '{}' term disagrees with the board terms (its variance factor {:.3g} fails the "
            "chi-square test at 1 %; the boards' alone: {:.3g}): its {} block(s) were "
            "down-weighted by 1/sqrt({:.3g})",
            terms[t]->name(), id.groups[t].variance_factor, boards_alone, id.groups[t].blocks,
            1 / (weights[t] * weights[t])));
  }
  if (setup) *setup = at;
  return id;
}

Setup fit_setup(const MechanismModel& model, const Eigen::VectorXd& xi,
                const std::vector<const Sample*>& samples) {
  FrameUnknowns u;
  u.reference = initial_setup(model, xi, samples);
  std::vector<Eigen::Isometry3d> X_BE;
  std::vector<const BoardObservation*> boards;
  for (const Sample* s : samples)
    if (s->board) {
      X_BE.push_back(model.end_effector(xi, model.dkm(xi, s->q)));
      boards.push_back(&*s->board);
    }
  const auto residuals = [&](const Eigen::VectorXd& nu) {
    const Setup setup = u.at(nu);
    Eigen::VectorXd r(6 * static_cast<Eigen::Index>(boards.size()));
    for (std::size_t k = 0; k < boards.size(); ++k) {
      const Eigen::Isometry3d X = setup.X_CB * X_BE[k] * setup.X_ET;
      const auto& b = *boards[k];
      r.segment<3>(6 * static_cast<Eigen::Index>(k)) =
          (X.translation() - b.X_CT.translation()).cwiseQuotient(b.sigma.head<3>());
      r.segment<3>(6 * static_cast<Eigen::Index>(k) + 3) =
          log_so3(X.linear() * b.X_CT.linear().transpose()).cwiseQuotient(b.sigma.tail<3>());
    }
    return r;
  };
  // Levenberg-Marquardt. The board offset and the camera position along an axis
  // the end-effector never turns about are one unknown: the damping holds it.
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(12);
  Eigen::VectorXd r = residuals(nu);
  double cost = r.squaredNorm(), lambda = -1;
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::MatrixXd J(r.size(), 12);
    for (int j = 0; j < 12; ++j) {
      Eigen::VectorXd plus = nu, minus = nu;
      plus[j] += 1e-7;
      minus[j] -= 1e-7;
      J.col(j) = (residuals(plus) - residuals(minus)) / 2e-7;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    if (lambda < 0) lambda = 1e-4 * JtJ.diagonal().maxCoeff();
    bool accepted = false;
    for (int attempt = 0; attempt < 20 && !accepted; ++attempt) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal().array() += lambda;
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      const Eigen::VectorXd r_new = residuals(nu + step);
      if (r_new.allFinite() && r_new.squaredNorm() < cost) {
        nu += step;
        r = r_new;
        const double previous = cost;
        cost = r.squaredNorm();
        lambda = std::max(lambda / 10, 1e-12 * JtJ.diagonal().maxCoeff());
        accepted = true;
        if (previous - cost < 1e-12 * previous) iteration = 1000;
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
  }
  return u.at(nu);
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
  // The nominal with its own board offset and camera pose, not the identified geometry's.
  const std::vector<const Sample*> identification = select(samples, sets::kIdentification);
  int boards = 0;
  for (const Sample* s : identification) boards += s->board.has_value();
  const Setup nominal_setup = boards >= 3 ? fit_setup(model, xi0, identification) : setup;
  const Eigen::Vector3d p_ET = setup.X_ET.translation(), p_ET0 = nominal_setup.X_ET.translation();
  v.gaps_nominal = displacement_gaps(model, xi0, samples, v.validation_set, p_ET0);
  v.gaps_identified = displacement_gaps(model, xi, samples, v.validation_set, p_ET);
  if (has_validation) {
    v.prediction_nominal = prediction_errors(model, xi0, samples, nominal_setup.X_CB.inverse(),
                                             sets::kValidation, p_ET0);
    v.prediction_identified =
        prediction_errors(model, xi, samples, setup.X_CB.inverse(), sets::kValidation, p_ET);
  }
  if (select(samples, sets::kLine).size() >= 3) {
    v.line_nominal = straightness(model, xi0, samples, sets::kLine, p_ET0);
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

  // Encoders never leave the strokes: a joint value outside is refused by name. A board
  // pose whose IKM falls outside by its noise is fine: the IKM term does not check strokes.
  const Strokes& strokes = nominal.strokes();
  for (const Sample& s : samples)
    for (Eigen::Index i = 0; i < s.q.size() && i < strokes.lower.size(); ++i)
      PMCAL_THROW_UNLESS(s.q[i] >= strokes.lower[i] && s.q[i] <= strokes.upper[i], InputError,
                         "image '{}' (set '{}'): q{} = {} is outside its stroke [{}, {}] in the "
                         "nominal geometry",
                         s.image, s.set, i + 1, s.q[i], strokes.lower[i], strokes.upper[i]);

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
