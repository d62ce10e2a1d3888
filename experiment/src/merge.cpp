// Merging the results of a campaign's shards (pmcal experiment --merge).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>

#include <fmt/format.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "report.hpp"

namespace pmcal {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string merge_experiments(const std::vector<fs::path>& dirs, const fs::path& out,
                              std::ostream* log) {
  PMCAL_THROW_UNLESS(!dirs.empty(), InputError, "--merge: no shard folder given");
  OutputTransaction tx(out, {.what = "experiment report", .marker = "results.json"});
  json merged;
  json all = json::array();
  std::set<int> seen;
  int shards = 0;
  std::set<int> shard_indices;
  double wall = 0;
  for (const fs::path& d : dirs) {
    const fs::path file = d / "results.json";
    PMCAL_THROW_UNLESS(fs::is_regular_file(file), InputError, "--merge: '{}' has no results.json",
                       d.string());
    json r;
    try {
      r = json::parse(read_structured_file(file, TextFormat::kJson, "results file"));
    } catch (const json::exception& e) {
      throw InputError(
          fmt::format("{}: not a pmcal experiment result: {}", file.string(), e.what()));
    }
    PMCAL_THROW_UNLESS(r.contains("config") && r.contains("trials") && r.contains("shard"),
                       InputError, "{}: not a pmcal experiment result (no config, trials or shard)",
                       file.string());
    json same = r;
    for (const char* k : {"trials", "shard", "run", "summary"}) same.erase(k);
    if (merged.is_null()) {
      merged = same;
      shards = r["shard"]["count"].get<int>();
    } else {
      PMCAL_THROW_UNLESS(
          same == merged, InputError,
          "--merge: '{}' is not a shard of the same campaign as '{}' (configuration, seed or "
          "base noise differ)",
          d.string(), dirs.front().string());
      PMCAL_THROW_UNLESS(r["shard"]["count"].get<int>() == shards, InputError,
                         "--merge: '{}' is shard {}/{}, the others are of {}", d.string(),
                         r["shard"]["index"].get<int>(), r["shard"]["count"].get<int>(), shards);
    }
    PMCAL_THROW_UNLESS(shard_indices.insert(r["shard"]["index"].get<int>()).second, InputError,
                       "--merge: shard {} given twice ('{}')", r["shard"]["index"].get<int>(),
                       d.string());
    if (r.contains("run") && r["run"].contains("wall_seconds"))
      wall += r["run"]["wall_seconds"].get<double>();
    for (const auto& t : r["trials"]) {
      PMCAL_THROW_UNLESS(seen.insert(t["trial"].get<int>()).second, InputError,
                         "--merge: trial {} appears twice", t["trial"].get<int>());
      all.push_back(t);
    }
  }
  PMCAL_THROW_UNLESS(static_cast<int>(shard_indices.size()) == shards, InputError,
                     "--merge: {} of {} shards given; the campaign is incomplete",
                     shard_indices.size(), shards);
  std::sort(all.begin(), all.end(),
            [](const json& a, const json& b) { return a["trial"] < b["trial"]; });
  merged["trials"] = all;
  merged["shard"] = {{"index", 1}, {"count", 1}};
  merged["run"] = {{"merged_from", dirs.size()}, {"wall_seconds_sum", wall}};
  const std::string text = internal::write_report(merged, tx.staging(), log);
  tx.commit();
  return text;
}

}  // namespace pmcal
