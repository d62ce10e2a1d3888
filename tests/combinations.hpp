// Evaluating a method's identifiable combinations on a geometry: what the
// identification tests compare between the truth and an estimate.
#pragma once

#include <Eigen/Core>

#include "pmcal/identification/identifiability.hpp"
#include "pmcal/core/parameters.hpp"

namespace pmcal::testing {

/// A combination's value on a geometry: sum of coefficient * parameter.
inline double value_of(const Combination& combination, const ParameterSet& g) {
  double sum = 0;
  for (const auto& [name, c] : combination.terms) sum += c * g.value(name);
  return sum;
}

/// Every identifiable combination of the report, evaluated on a geometry.
inline Eigen::VectorXd combinations(const IdentifiabilityReport& report, const ParameterSet& g) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(report.identifiable.size()));
  for (std::size_t i = 0; i < report.identifiable.size(); ++i)
    v[static_cast<Eigen::Index>(i)] = value_of(report.identifiable[i], g);
  return v;
}

}  // namespace pmcal::testing
