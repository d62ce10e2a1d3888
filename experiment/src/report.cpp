#include "report.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <thread>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/io.hpp"

#ifndef PMCAL_INSTALL_DATADIR
#define PMCAL_INSTALL_DATADIR ""
#endif

namespace pmcal::internal {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

/// A number of results.json, or NaN where it holds null (a NaN written out).
double number_or_nan(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double x = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(x));
  const double f = x - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
double rms(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}
double mean(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}
json stats(const std::vector<double>& v) {
  if (v.empty()) return json{{"count", 0}};
  return {{"count", v.size()},        {"median", quantile(v, 0.5)},
          {"p25", quantile(v, 0.25)}, {"p75", quantile(v, 0.75)},
          {"mean", mean(v)},          {"rms", rms(v)},
          {"min", quantile(v, 0)},    {"max", quantile(v, 1)}};
}
double num(const json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}
std::string mm(double v, int digits = 3) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", 1e3 * v, digits) : "-";
}
std::string csv_num(double v) { return std::isfinite(v) ? format_double(v) : ""; }

/// Every method's name, "nominal" first and "true" (the true geometry) last.
std::vector<std::string> sets_of(const json& r) {
  std::vector<std::string> s = {"nominal"};
  for (const auto& m : r["config"]["methods"]) s.push_back(m.get<std::string>());
  s.push_back("true");
  return s;
}
bool is_method(const std::string& s) { return s != "nominal" && s != "true"; }
const json& entry(const json& trial, const std::string& set) {
  return is_method(set) ? trial["methods"][set] : trial[set];
}
std::string label(const std::string& s) {
  return s == "nominal" ? "a priori" : s == "true" ? "true geom." : s;
}

json summarise(const json& r) {
  const auto sets = sets_of(r);
  const std::string proposed = r["config"]["proposed"];
  const auto& combos = r["combinations"];
  json summary;
  json levels = json::array();
  const auto scales = r["config"]["noise_scales"];
  for (std::size_t l = 0; l < scales.size(); ++l) {
    json level;
    level["scale"] = scales[l];
    std::vector<const json*> trials;
    for (const auto& t : r["trials"])
      if (t["level"].get<int>() == static_cast<int>(l)) trials.push_back(&t);
    level["trials"] = trials.size();
    json per;
    for (const std::string& s : sets) {
      json m;
      std::vector<double> gap, gap_mean, line, pred, vf;
      std::vector<std::vector<double>> err(combos.size()), sd(combos.size());
      int failed = 0, warned = 0;
      for (const json* t : trials) {
        const json& e = entry(*t, s);
        if (e.contains("error")) {
          ++failed;
          continue;
        }
        warned += e.contains("warnings");
        if (std::isfinite(num(e, "gap_rms"))) gap.push_back(num(e, "gap_rms"));
        if (std::isfinite(num(e, "gap_mean"))) gap_mean.push_back(num(e, "gap_mean"));
        if (std::isfinite(num(e, "straightness"))) line.push_back(num(e, "straightness"));
        if (std::isfinite(num(e, "prediction_rms"))) pred.push_back(num(e, "prediction_rms"));
        if (std::isfinite(num(e, "variance_factor"))) vf.push_back(num(e, "variance_factor"));
        for (std::size_t k = 0; k < combos.size(); ++k) {
          err[k].push_back(e["combinations"][k].get<double>() - combos[k]["true"].get<double>());
          if (e.contains("sd")) sd[k].push_back(number_or_nan(e["sd"][k]));
        }
      }
      m["failed"] = failed;
      m["warned"] = warned;  // trials with a variance-factor warning
      m["gap_rms"] = stats(gap);
      m["gap_mean"] = stats(gap_mean);
      m["straightness"] = stats(line);
      m["prediction_rms"] = stats(pred);
      m["variance_factor"] = stats(vf);
      json ce = json::array();
      for (std::size_t k = 0; k < combos.size(); ++k) {
        json c = stats(err[k]);
        c["reported_sd_mean"] = sd[k].empty() ? json() : json(mean(sd[k]));
        // The bound scales with the noise when all of it is scaled.
        const bool linear = !r["config"].contains("noise_scaled") ||
                            r["config"]["noise_scaled"] == "all" || scales[l].get<double>() == 1.0;
        if (linear && r["crb"].contains(s) && r["crb"][s].is_array())
          c["crb"] = r["crb"][s][k].get<double>() * scales[l].get<double>();
        ce.push_back(c);
      }
      m["combination_errors"] = ce;
      per[s] = m;
    }
    level["methods"] = per;
    // Ranking: in how many trials the proposed method's RMS gap is below each other's.
    json ranking;
    for (const std::string& s : sets) {
      if (s == proposed || s == "true") continue;
      int wins = 0, compared = 0;
      for (const json* t : trials) {
        const double a = num(entry(*t, proposed), "gap_rms"), b = num(entry(*t, s), "gap_rms");
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        ++compared;
        wins += a < b;
      }
      ranking[s] = {{"wins", wins},
                    {"compared", compared},
                    {"fraction", compared ? static_cast<double>(wins) / compared : std::nan("")}};
    }
    level["proposed_beats"] = ranking;
    // The same on the identified combinations: sum of squared errors against the truth.
    const auto combination_error = [&](const json& e) {
      if (!e.contains("combinations") || e.contains("error")) return std::nan("");
      double s2 = 0;
      for (std::size_t k = 0; k < combos.size(); ++k) {
        const double d = e["combinations"][k].get<double>() - combos[k]["true"].get<double>();
        s2 += d * d;
      }
      return s2;
    };
    json by_combinations;
    for (const std::string& s : sets) {
      if (s == proposed || !is_method(s)) continue;
      int wins = 0, compared = 0;
      for (const json* t : trials) {
        const double a = combination_error(entry(*t, proposed)),
                     b = combination_error(entry(*t, s));
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        ++compared;
        wins += a < b;
      }
      by_combinations[s] = {
          {"wins", wins},
          {"compared", compared},
          {"fraction", compared ? static_cast<double>(wins) / compared : std::nan("")}};
    }
    level["proposed_beats_on_combinations"] = by_combinations;
    // Mean rank of each method (1 = smallest RMS gap) over the trials where all succeeded.
    std::map<std::string, double> rank_sum;
    int ranked = 0;
    for (const json* t : trials) {
      std::vector<std::pair<double, std::string>> g;
      for (const std::string& s : sets)
        if (is_method(s)) g.emplace_back(num(entry(*t, s), "gap_rms"), s);
      if (std::any_of(g.begin(), g.end(), [](const auto& p) { return !std::isfinite(p.first); }))
        continue;
      std::sort(g.begin(), g.end());
      for (std::size_t k = 0; k < g.size(); ++k)
        rank_sum[g[k].second] += static_cast<double>(k + 1);
      ++ranked;
    }
    json mean_rank;
    for (auto& [s, v] : rank_sum) mean_rank[s] = v / ranked;
    level["mean_rank"] = mean_rank;
    levels.push_back(level);
  }
  summary["levels"] = levels;
  return summary;
}

const json* first_trial(const json& r) {
  for (const auto& t : r["trials"])
    if (t["measurement"] == "images") return &t;
  return r["trials"].empty() ? nullptr : &r["trials"][0];
}

std::string tables(const json& r) {
  const auto sets = sets_of(r);
  const auto& combos = r["combinations"];
  std::string out;
  const json* t0 = first_trial(r);
  const std::string which = t0 && (*t0)["measurement"] == "images"
                                ? "trial 0, rendered images through the observers"
                                : "the first Monte Carlo trial";
  // Few combinations (the I4's four): one row per set. Many (a Gough-Stewart's 30): one
  // row per combination, so that the table stays readable.
  const bool by_row = combos.size() > 6;
  std::size_t name_width = 12;
  for (const auto& c : combos) name_width = std::max(name_width, c["text"].get<std::string>().size());
  const auto cell = [&](const json& e, std::size_t k) {
    const double v = e["combinations"][k];
    if (e.contains("sd") && std::isnan(number_or_nan(e["sd"][k])))  // not identified
      return fmt::format(" {:>12.5f} (not ident.)", v);
    return e.contains("sd") ? fmt::format(" {:>12.5f} +- {:>6.3f}", v, 1e3 * e["sd"][k].get<double>())
                            : fmt::format(" {:>22.5f}", v);
  };
  if (t0) {
    out += fmt::format("Table I: identifiable combinations, m ({}); sd in mm\n", which);
    if (by_row) {
      std::string failures;
      out += fmt::format("  {:<{}}", "combination", name_width);
      for (const std::string& s : sets)
        if (s != "true") out += fmt::format(" {:>22}", label(s));
      out += fmt::format(" {:>22}\n", "true");
      for (std::size_t k = 0; k < combos.size(); ++k) {
        out += fmt::format("  {:<{}}", combos[k]["text"].get<std::string>(), name_width);
        for (const std::string& s : sets) {
          if (s == "true") continue;
          const json& e = entry(*t0, s);
          out += e.contains("error") ? fmt::format(" {:>22}", "failed") : cell(e, k);
        }
        out += fmt::format(" {:>22.5f}\n", combos[k]["true"].get<double>());
      }
      for (const std::string& s : sets)
        if (entry(*t0, s).contains("error"))
          out += fmt::format("  {} failed: {}\n", label(s), entry(*t0, s)["error"].get<std::string>());
      out += "\n";
    } else {
      out += fmt::format("  {:<12}", "set");
      for (const auto& c : combos) out += fmt::format(" {:>22}", c["text"].get<std::string>());
      out += "\n";
      for (const std::string& s : sets) {
        const json& e = entry(*t0, s);
        if (s == "true") continue;
        out += fmt::format("  {:<12}", label(s));
        if (e.contains("error")) {
          out += fmt::format(" failed: {}\n", e["error"].get<std::string>());
          continue;
        }
        for (std::size_t k = 0; k < combos.size(); ++k) out += cell(e, k);
        out += "\n";
      }
      out += fmt::format("  {:<12}", "true");
      for (const auto& c : combos) out += fmt::format(" {:>22.5f}", c["true"].get<double>());
      out += "\n\n";
    }
  }
  if (t0) {
    // Variance factors far from 1, with the term responsible (identify.hpp).
    std::string vf;
    for (const std::string& s : sets) {
      const json& e = entry(*t0, s);
      if (!is_method(s) || !e.contains("variance_factor")) continue;
      vf += fmt::format("  {:<12} {:.3f}", label(s), e["variance_factor"].get<double>());
      if (e.contains("terms")) {
        std::vector<std::string> terms;
        for (auto& [name, g] : e["terms"].items())
          terms.push_back(fmt::format("{} {:.3f}{}", name, g["variance_factor"].get<double>(),
                                      g["weight"].get<double>() != 1.0
                                          ? fmt::format(" (weight {:.3f})", g["weight"].get<double>())
                                          : std::string()));
        vf += fmt::format("  ({})", fmt::join(terms, ", "));
      }
      vf += "\n";
      if (e.contains("warnings"))
        for (const auto& w : e["warnings"]) vf += fmt::format("    warning: {}\n", w.get<std::string>());
    }
    if (!vf.empty())
      out += fmt::format("Variance factors ({}; about 1 when the noise model fits; sd {}scaled by them)\n{}\n",
                         which, r["config"].value("scale_sd", false) ? "" : "not ", vf);
  }
  const auto levels = r["summary"]["levels"];
  const auto mc = [&](const json& level, const std::string& s, const char* key) {
    const json& st = level["methods"][s][key];
    if (st["count"].get<int>() == 0) return std::string("-");
    return fmt::format("{} [{}, {}]", mm(st["median"]), mm(st["p25"]), mm(st["p75"]));
  };
  out += fmt::format("Table II: end-effector displacement gaps on the validation set, mm\n");
  out += fmt::format("  {:<12} {:>9} {:>9}", "set", "mean", "RMS");
  for (const auto& level : levels)
    out += fmt::format("   MC x{} RMS median [quartiles] ({} trials)", level["scale"].get<double>(),
                       level["trials"].get<int>());
  out += "\n";
  for (const std::string& s : sets) {
    out += fmt::format("  {:<12}", label(s));
    if (t0 && !entry(*t0, s).contains("error"))
      out += fmt::format(" {:>9} {:>9}", mm(num(entry(*t0, s), "gap_mean"), 4),
                         mm(num(entry(*t0, s), "gap_rms")));
    else
      out += fmt::format(" {:>9} {:>9}", "-", "-");
    for (const auto& level : levels) out += fmt::format("   {:<40}", mc(level, s, "gap_rms"));
    out += "\n";
  }
  std::map<std::string, std::string> published;
  if (r["config"].contains("published"))
    published = r["config"]["published"].get<std::map<std::string, std::string>>();
  const auto published_line = [&](const char* table) {
    const auto it = published.find(table);
    return it == published.end() ? std::string() : "  " + it->second + "\n";
  };
  out += published_line("table_ii");
  out += "\n";
  out += "Table III: straightness of the DKM poses along the line, mm RMS\n";
  for (const std::string& s : sets) {
    out += fmt::format("  {:<12}", label(s));
    out += t0 ? fmt::format(" {:>9}", mm(num(entry(*t0, s), "straightness"))) : std::string(" -");
    for (const auto& level : levels)
      out +=
          fmt::format("   MC x{}: {}", level["scale"].get<double>(), mc(level, s, "straightness"));
    out += "\n";
  }
  out += published_line("table_iii");
  out += "\n";
  for (const auto& level : levels) {
    out += fmt::format(
        "Monte Carlo, noise x{} ({} trials): combination errors, RMS over trials / Cramer-Rao "
        "bound, mm\n",
        level["scale"].get<double>(), level["trials"].get<int>());
    const auto error_cell = [&](const json& ce) {
      const std::string crb = ce.contains("crb") ? mm(ce["crb"].get<double>()) : "-";
      return fmt::format(" {:>20}", ce["count"].get<int>() ? mm(ce["rms"].get<double>()) + " / " + crb : "-");
    };
    if (by_row) {
      out += fmt::format("  {:<{}}", "combination", name_width);
      for (const std::string& s : sets)
        if (is_method(s)) out += fmt::format(" {:>20}", s);
      out += "\n";
      for (std::size_t k = 0; k < combos.size(); ++k) {
        out += fmt::format("  {:<{}}", combos[k]["text"].get<std::string>(), name_width);
        for (const std::string& s : sets)
          if (is_method(s)) out += error_cell(level["methods"][s]["combination_errors"][k]);
        out += "\n";
      }
      out += fmt::format("  {:<{}}", "failed", name_width);
      for (const std::string& s : sets)
        if (is_method(s)) out += fmt::format(" {:>20}", level["methods"][s]["failed"].get<int>());
      out += "\n";
    } else {
      out += fmt::format("  {:<12}", "method");
      for (const auto& c : combos) out += fmt::format(" {:>20}", c["text"].get<std::string>());
      out += fmt::format(" {:>8}\n", "failed");
      for (const std::string& s : sets) {
        if (!is_method(s)) continue;
        const json& m = level["methods"][s];
        out += fmt::format("  {:<12}", s);
        for (const auto& ce : m["combination_errors"]) out += error_cell(ce);
        out += fmt::format(" {:>8}\n", m["failed"].get<int>());
      }
    }
    out += fmt::format("  ranking (RMS gap): the proposed method ({}) beats",
                       r["config"]["proposed"].get<std::string>());
    bool first = true;
    for (auto& [s, v] : level["proposed_beats"].items()) {
      out += fmt::format("{} {} in {}/{}", first ? "" : ",", label(s), v["wins"].get<int>(),
                         v["compared"].get<int>());
      first = false;
    }
    out += "\n  ranking (combination errors): it beats";
    first = true;
    for (auto& [s, v] : level["proposed_beats_on_combinations"].items()) {
      out += fmt::format("{} {} in {}/{}", first ? "" : ",", label(s), v["wins"].get<int>(),
                         v["compared"].get<int>());
      first = false;
    }
    out += "\n  mean rank by RMS gap (1 = best):";
    for (auto& [s, v] : level["mean_rank"].items())
      out += fmt::format(" {} {:.2f}", s, v.get<double>());
    out += "\n\n";
  }
  return out;
}

void write_csvs(const json& r, const fs::path& dir) {
  const auto sets = sets_of(r);
  const auto& combos = r["combinations"];
  std::string trials =
      "trial,level,scale,measurement,set,gap_mean,gap_rms,gap_max,straightness,prediction_rms,"
      "variance_factor";
  for (std::size_t k = 0; k < combos.size(); ++k)
    trials += fmt::format(",c{}_value,c{}_sd", k + 1, k + 1);
  trials += ",error\n";
  for (const auto& t : r["trials"])
    for (const std::string& s : sets) {
      const json& e = entry(t, s);
      trials += fmt::format("{},{},{},{},{}", t["trial"].get<int>(), t["level"].get<int>(),
                            format_double(t["scale"].get<double>()),
                            t["measurement"].get<std::string>(), s);
      for (const char* k :
           {"gap_mean", "gap_rms", "gap_max", "straightness", "prediction_rms", "variance_factor"})
        trials += "," + csv_num(num(e, k));
      for (std::size_t k = 0; k < combos.size(); ++k) {
        trials +=
            "," + (e.contains("combinations") ? csv_num(e["combinations"][k].get<double>()) : "");
        trials += "," + (e.contains("sd") && !std::isnan(number_or_nan(e["sd"][k])) ? csv_num(e["sd"][k].get<double>()) : "");
      }
      std::string err = e.contains("error") ? e["error"].get<std::string>() : "";
      std::replace(err.begin(), err.end(), ',', ';');
      std::replace(err.begin(), err.end(), '\n', ' ');
      trials += "," + err + "\n";
    }
  write_file_atomically(dir / "trials.csv", trials);

  std::string combos_csv = "index,combination,true,nominal\n";
  for (std::size_t k = 0; k < combos.size(); ++k)
    combos_csv += fmt::format("c{},{},{},{}\n", k + 1, combos[k]["text"].get<std::string>(),
                              format_double(combos[k]["true"].get<double>()),
                              format_double(combos[k]["nominal"].get<double>()));
  write_file_atomically(dir / "combinations.csv", combos_csv);

  std::string mc =
      "scale,set,trials,failed,gap_rms_median,gap_rms_p25,gap_rms_p75,gap_mean_median,straightness_"
      "median,prediction_rms_median";
  for (std::size_t k = 0; k < combos.size(); ++k)
    mc += fmt::format(",c{}_error_rms,c{}_error_mean,c{}_crb", k + 1, k + 1, k + 1);
  mc += "\n";
  std::string ranking = "scale,against,wins,compared,fraction\n";
  for (const auto& level : r["summary"]["levels"]) {
    for (const std::string& s : sets) {
      const json& m = level["methods"][s];
      mc += fmt::format(
          "{},{},{},{},{},{},{},{},{},{}", format_double(level["scale"].get<double>()), s,
          level["trials"].get<int>(), m["failed"].get<int>(), csv_num(num(m["gap_rms"], "median")),
          csv_num(num(m["gap_rms"], "p25")), csv_num(num(m["gap_rms"], "p75")),
          csv_num(num(m["gap_mean"], "median")), csv_num(num(m["straightness"], "median")),
          csv_num(num(m["prediction_rms"], "median")));
      for (const auto& ce : m["combination_errors"])
        mc += fmt::format(",{},{},{}", csv_num(num(ce, "rms")), csv_num(num(ce, "mean")),
                          csv_num(num(ce, "crb")));
      mc += "\n";
    }
    for (auto& [s, v] : level["proposed_beats"].items())
      ranking +=
          fmt::format("{},{},{},{},{}\n", format_double(level["scale"].get<double>()), s,
                      v["wins"].get<int>(), v["compared"].get<int>(), csv_num(num(v, "fraction")));
  }
  write_file_atomically(dir / "monte_carlo.csv", mc);
  write_file_atomically(dir / "ranking.csv", ranking);
}

/// The plotting script: $PMCAL_REPORT_SCRIPT, <exe>/../share/pmcal, or the install's.
std::optional<fs::path> find_script() {
  if (const char* env = std::getenv("PMCAL_REPORT_SCRIPT"); env && *env) return fs::path(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec)
    candidates.push_back(exe.parent_path().parent_path() / "share" / "pmcal" / "pmcal_report.py");
  if (std::string(PMCAL_INSTALL_DATADIR).size())
    candidates.push_back(fs::path(PMCAL_INSTALL_DATADIR) / "pmcal" / "pmcal_report.py");
  for (const auto& c : candidates)
    if (fs::is_regular_file(c)) return c;
  return std::nullopt;
}

/// Runs `command` with /bin/sh in its own process group and returns its exit status
/// (-1: it died of a signal). std::system() would ignore SIGINT in pmcal meanwhile;
/// here a signal stops the child and throws Interrupted.
int shell(const std::string& command) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::setpgid(0, 0);
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return -1;
    if (interrupt_signal() != 0) {
      ::kill(-pid, SIGTERM);
      ::waitpid(pid, &status, 0);
      throw_if_interrupted();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  throw_if_interrupted();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Runs the plotting script; returns "" or why there are no plots.
std::string make_plots(const fs::path& dir) {
  const auto script = find_script();
  if (!script)
    return "the plotting script pmcal_report.py was not found (looked in <exe>/../share/pmcal and "
           "the install)";
  // The first Python that has matplotlib and numpy: $PMCAL_PYTHON, python3 on the PATH, Debian's.
  std::vector<std::string> pythons = {"python3", "/usr/bin/python3"};
  if (const char* env = std::getenv("PMCAL_PYTHON"); env && *env)
    pythons.insert(pythons.begin(), env);
  std::string python;
  for (const auto& p : pythons)
    if (shell(fmt::format("'{}' -c 'import matplotlib, numpy' > /dev/null 2>&1", p)) == 0) {
      python = p;
      break;
    }
  if (python.empty())
    return "python3 with matplotlib and numpy is not installed (Debian: apt install "
           "python3-matplotlib python3-numpy)";
  const fs::path log = dir / "plots.log";
  const int rc = shell(fmt::format("'{}' '{}' '{}' > '{}' 2>&1", python, script->string(),
                                   dir.string(), log.string()));
  if (rc != 0) return fmt::format("the plotting script failed (exit {}); see plots.log in the report", rc);
  std::error_code ec;
  fs::remove(log, ec);
  return "";
}

std::string markdown(const json& r, const std::string& text, const std::string& plots_error,
                     const fs::path& dir) {
  std::string md = "# pmcal experiment report\n\n";
  md += fmt::format(
      "pmcal {}, OpenCV {}, Ceres {}. Mechanism `{}`, methods {}, {} Monte Carlo trials per noise "
      "level, seed {}, measurement: {}.\n\n",
      r["pmcal_version"].get<std::string>(), r["opencv_version"].get<std::string>(),
      r["ceres_version"].get<std::string>(), r["config"]["mechanism"].get<std::string>(),
      r["config"]["methods"].dump(), r["config"]["trials"].get<int>(), r["config"]["seed"].dump(),
      r["config"]["measurement"].get<std::string>());
  const json& n = r["base_noise"];
  md += fmt::format(
      "Base noise ({}): board position {:.4f} mm, board angle {:.4f} mrad, leg direction {:.4f} "
      "mrad, "
      "leg line position {:.4f} mm (per axis, 1 sd).\n\n",
      r["noise_source"].get<std::string>(), 1e3 * n["board_position"].get<double>(),
      1e3 * n["board_angle"].get<double>(), 1e3 * n["leg_direction"].get<double>(),
      1e3 * n["leg_moment"].get<double>());
  md += "## Tables\n\n```\n" + text + "```\n\n";
  md +=
      "Files: `results.json` (every figure and the configuration), `trials.csv`, "
      "`monte_carlo.csv`, "
      "`ranking.csv`, `combinations.csv`.\n\n## Plots\n\n";
  if (!plots_error.empty()) {
    md += "No plots: " + plots_error + ".\n";
  } else {
    const std::vector<std::pair<std::string, std::string>> plots = {
        {"combination_errors.png",
         "Identified combination error per method over the trials, with the Cramer-Rao bound"},
        {"gaps.png", "Distribution of the RMS displacement gap per method (validation set)"},
        {"gap_pairs.png", "Displacement gaps of every validation pair (trial 0)"},
        {"residuals_workspace.png",
         "Prediction error of held-out board positions over the workspace (trial 0)"},
        {"singular_values.png", "Identifiability: singular values of each method at the truth"},
        {"noise_sweep.png", "Median RMS gap against the noise level"},
        {"sample_overlay.png", "A camera image of trial 0 with the observers' overlay"}};
    for (const auto& [file, caption] : plots)
      if (fs::is_regular_file(dir / file))
        md += fmt::format("### {}\n\n![{}]({})\n\n", caption, caption, file);
  }
  return md;
}

}  // namespace

std::string write_report(json& results, const fs::path& dir, std::ostream* log) {
  results["summary"] = summarise(results);
  const std::string text = tables(results);
  fs::create_directories(dir);
  write_file_atomically(dir / "results.json", results.dump(1) + "\n");
  write_csvs(results, dir);
  write_file_atomically(dir / "tables.txt", text);
  const std::string plots_error = make_plots(dir);
  if (!plots_error.empty() && log) *log << "warning: no plots: " << plots_error << '\n';
  write_file_atomically(dir / "report.md", markdown(results, text, plots_error, dir));
  return text;
}

}  // namespace pmcal::internal
