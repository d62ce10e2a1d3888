// The campaign's internals shared by its phases (experiment/src/phases.cpp): what a
// trial needs, one trial through every method, and the helpers of results.json.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pmcal/experiment/experiment.hpp"
#include "pmcal/identification/method.hpp"

namespace pmcal::internal {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// SplitMix64: the seed of trial `index` from the campaign seed.
std::uint64_t trial_seed(std::uint64_t seed, std::uint64_t index);

std::vector<std::string> parameter_names(const ParameterSet& g);

/// What a trial needs, shared read-only by the threads.
struct Campaign {
  const ExperimentConfig* config = nullptr;
  const MechanismModel* model = nullptr;
  std::vector<std::string> names;
  std::vector<Combination> combinations;
  std::map<std::string, std::shared_ptr<const Method>> methods;  ///< by their names in config->methods
  std::vector<Sample> joints;

  /// The compared combinations' values for geometry g.
  Eigen::VectorXd values(const ParameterSet& g) const;
  /// Standard deviations of the combinations from an identification's covariance.
  Eigen::VectorXd sds(const Identification& id) const;
};

json vec(const Eigen::VectorXd& v);
json vec3(const Eigen::Vector3d& v);
json noise_json(const NoiseLevels& n);
/// The base noise `n` with the factor `s` on what `which` names (all, legs or boards).
NoiseLevels scaled(const NoiseLevels& n, double s, const std::string& which);

/// One trial: the nominal and true geometries validated, then every method run and
/// validated on `samples`. `detail` keeps per-pose figures.
json run_trial(const Campaign& c, int index, int level, double scale,
               const std::vector<Sample>& samples, const std::string& measurement, bool detail);

/// Progress on stderr: a bar on a terminal, otherwise a line every 10%.
class Progress {
 public:
  Progress(std::ostream* log, bool bar, int total)
      : log_(log), bar_(bar), total_(total), t0_(Clock::now()) {}
  void tick();

 private:
  std::ostream* log_;
  bool bar_;
  int total_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
  Clock::time_point t0_;
};

}  // namespace pmcal::internal
