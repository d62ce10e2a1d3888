// Outputs whole or absent: the output transaction (a folder replaced whole, files
// renamed beside each other, a lock against a second run), a full disk injected with
// PMCAL_FAIL_WRITE, SIGINT/SIGTERM stopping a run without a partial output, and
// `pmcal experiment --resume` giving the figures of an uninterrupted run.
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_helpers.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace pmcal;

namespace {

const fs::path& scratch() {
  static const fs::path dir = testing::scratch_dir("outputs");
  return dir;
}

testing::Run run(const std::string& args) { return testing::run_pmcal_in(scratch(), args); }

/// Every entry of `dir`, names only, sorted (to see what a run left beside its output).
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// name -> content of every regular file under `dir`.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = read_text_file(e.path());
  return out;
}

fs::path fresh(const std::string& name) {
  const fs::path d = scratch() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A small direct-path session (simulate) and campaign (experiment) on the I4.
std::string session(int seed) {
  return fmt::format(
      "mechanism: i4\npose_sets: {{base_rotation: 10, base_translation: 10, identification: 16, "
      "validation: 6, line: 5, locked: 0}}\nmeasurement: direct\nnoise: {{board_position: "
      "1.0e-4, board_angle: 5.0e-4, leg_direction: 1.0e-3, leg_moment: 1.0e-3}}\nseed: {}\n",
      seed);
}
std::string campaign(int trials) {
  return session(5) + fmt::format("methods: [ikm, jacobian]\ntrials: {}\n", trials);
}

/// pmcal started in the background, its output in dir/child.out and dir/child.err.
struct Child {
  pid_t pid;
  fs::path err;
};
Child spawn(const fs::path& dir, const std::vector<std::string>& args,
            const std::vector<std::pair<std::string, std::string>>& env = {}) {
  const fs::path out = dir / "child.out", err = dir / "child.err";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv = {const_cast<char*>(PMCAL_TEST_PMCAL_EXE)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(PMCAL_TEST_PMCAL_EXE, argv.data());
    ::_exit(127);
  }
  return {pid, err};
}

/// Waits until `file` exists (true) or the child ended or 120 s passed (false).
bool wait_for_file(const Child& c, const fs::path& file) {
  for (int k = 0; k < 12000; ++k) {
    if (fs::exists(file)) return true;
    int status = 0;
    if (::waitpid(c.pid, &status, WNOHANG) == c.pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// The child's exit status (128 + signal if a signal killed it) and how long it took
/// to end after `since`; a child still running after 60 s is killed (status -1).
std::pair<int, double> wait_exit(const Child& c, std::chrono::steady_clock::time_point since) {
  int status = 0;
  for (int k = 0; k < 6000; ++k) {
    if (::waitpid(c.pid, &status, WNOHANG) == c.pid) {
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
      return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), s};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(c.pid, SIGKILL);
  ::waitpid(c.pid, &status, 0);
  return {-1, 60.0};
}

/// 64-bit FNV-1a, computed here apart from calibrate's.
std::string fnv1a64(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

}  // namespace

TEST_CASE("a folder output is replaced whole, or left as it was", "[outputs]") {
  const fs::path parent = fresh("folder"), target = parent / "report";
  fs::create_directories(target);
  testing::write_file(target, "results.json", "old");
  testing::write_file(target, "stale_plot.png", "old plot");
  const OutputOptions options{.what = "report", .marker = "results.json"};
  {  // not committed (an error, a signal): the previous report stays, the staging goes
    OutputTransaction tx(target, options);
    tx.write("results.json", "new");
    CHECK(fs::is_regular_file(parent / ".report.partial" / "results.json"));
  }
  CHECK(contents(target) == std::map<std::string, std::string>{{"results.json", "old"},
                                                               {"stale_plot.png", "old plot"}});
  CHECK(listing(parent) == std::vector<std::string>{"report"});
  {
    OutputTransaction tx(target, options);
    tx.write("results.json", "new");
    tx.commit();
  }
  // The stale plot of the earlier report is gone with it; nothing is left beside.
  CHECK(contents(target) == std::map<std::string, std::string>{{"results.json", "new"}});
  CHECK(listing(parent) == std::vector<std::string>{"report"});

  // Refusals name the path and say why.
  testing::write_file(parent, "a_file", "x");
  CHECK_THROWS_WITH(OutputTransaction(parent / "a_file", options),
                    Catch::Contains("a_file' exists and is not a folder"));
  CHECK_THROWS_WITH(OutputTransaction(parent / "none" / "report", options),
                    Catch::Contains("none' does not exist"));
  CHECK_THROWS_WITH(OutputTransaction(parent / "a_file" / "report", options),
                    Catch::Contains("a_file' is not a folder"));
  fs::create_directories(parent / "home");
  testing::write_file(parent / "home", "notes.txt", "mine");
  CHECK_THROWS_WITH(OutputTransaction(parent / "home", options),
                    Catch::Contains("holds no report (no results.json)"));
  CHECK(read_text_file(parent / "home" / "notes.txt") == "mine");
}

TEST_CASE("files beside each other are renamed into place, the target last", "[outputs]") {
  const fs::path dir = fresh("files");
  testing::write_file(dir, "result.yaml", "old result");
  testing::write_file(dir, "result-geometry.yaml", "old geometry");
  testing::write_file(dir, "other.txt", "not ours");
  const OutputOptions options{.kind = OutputKind::kFiles, .what = "result file"};
  {
    OutputTransaction tx(dir / "result.yaml", options);
    tx.write("result-geometry.yaml", "new geometry");
  }
  CHECK(read_text_file(dir / "result-geometry.yaml") == "old geometry");
  {
    OutputTransaction tx(dir / "result.yaml", options);
    tx.write("result-geometry.yaml", "new geometry");
    tx.write("result.yaml", "new result");
    tx.commit();
  }
  CHECK(contents(dir) ==
        std::map<std::string, std::string>{{"other.txt", "not ours"},
                                           {"result-geometry.yaml", "new geometry"},
                                           {"result.yaml", "new result"}});
  CHECK_THROWS_WITH(OutputTransaction(dir, options),
                    Catch::Contains("is a folder; give a file name"));
}

TEST_CASE("a second run to one output is refused while the first writes it", "[outputs]") {
  const fs::path parent = fresh("lock"), target = parent / "dataset";
  const OutputOptions options{.what = "dataset", .marker = "dataset.yaml"};
  {
    OutputTransaction first(target, options);
    CHECK_THROWS_WITH(OutputTransaction(target, options),
                      Catch::Contains("another pmcal run is writing it"));
    // Another process, pmcal simulate, is refused as well, and writes nothing.
    const fs::path scene = testing::write_file(parent, "scene.yaml", session(3));
    const testing::Run r =
        run(fmt::format("simulate '{}' -o '{}'", scene.string(), target.string()));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Catch::Contains("another pmcal run is writing it"));
  }
  // The first gone (as if killed: its staging folder stays, unlocked), a run proceeds
  // and clears what it left.
  fs::create_directories(parent / ".dataset.partial");
  testing::write_file(parent / ".dataset.partial", "half.csv", "x");
  {
    OutputTransaction tx(target, options);
    CHECK_FALSE(tx.resumed());
    CHECK(fs::is_empty(tx.staging()));
    tx.keep();
  }
  testing::write_file(parent / ".dataset.partial", "half.csv", "x");
  OutputOptions resuming = options;
  resuming.keep_partial = true;
  OutputTransaction tx(target, resuming);
  CHECK(tx.resumed());
  CHECK(fs::is_regular_file(tx.staging() / "half.csv"));
}

TEST_CASE("a full disk leaves the previous dataset and result files as they were",
          "[outputs][cli]") {
  const fs::path parent = fresh("disk_full"), dataset = parent / "dataset";
  const fs::path scene = testing::write_file(parent, "scene.yaml", session(3));
  const fs::path scene2 = testing::write_file(parent, "scene2.yaml", session(4));
  REQUIRE(run(fmt::format("simulate '{}' -o '{}'", scene.string(), dataset.string())).exit_code ==
          0);
  const auto before = contents(dataset);
  const std::vector<std::string> beside = listing(parent);
  // The k-th file write fails with ENOSPC; the hook is read from the environment.
  for (int k : {1, 3, 6}) {
    INFO("PMCAL_FAIL_WRITE=" << k);
    const std::string command = fmt::format(
        "env PMCAL_FAIL_WRITE={} '{}' simulate '{}' -o '{}' > /dev/null 2> '{}'", k,
        PMCAL_TEST_PMCAL_EXE, scene2.string(), dataset.string(), (parent / "err").string());
    const int status = std::system(command.c_str());
    CHECK(WEXITSTATUS(status) == 1);
    CHECK_THAT(read_text_file(parent / "err"), Catch::Contains("No space left on device"));
    fs::remove(parent / "err");
    CHECK(contents(dataset) == before);
    CHECK(listing(parent) == beside);
  }

  // calibrate: result.yaml and result-geometry.yaml are both old or both new.
  const fs::path result = parent / "result.yaml", geometry = parent / "result-geometry.yaml";
  REQUIRE(run(fmt::format("calibrate '{}' -o '{}'", dataset.string(), result.string())).exit_code ==
          0);
  const std::string old_result = read_text_file(result), old_geometry = read_text_file(geometry);
  // The result file names its companion with its hash: a mixed pair can be told.
  CHECK_THAT(old_result,
             Catch::Contains(fmt::format("{{file: \"result-geometry.yaml\", fnv1a64: \"{}\"}}",
                                         fnv1a64(old_geometry))));
  const std::vector<std::string> with_result = listing(parent);
  for (int k : {1, 2}) {
    const std::string command = fmt::format(
        "env PMCAL_FAIL_WRITE={} '{}' calibrate '{}' --method ikm -o '{}' > /dev/null 2> '{}'", k,
        PMCAL_TEST_PMCAL_EXE, dataset.string(), result.string(), (parent / "err").string());
    const int status = std::system(command.c_str());
    CHECK(WEXITSTATUS(status) == 1);
    CHECK_THAT(read_text_file(parent / "err"), Catch::Contains("No space left on device"));
    fs::remove(parent / "err");
    CHECK(read_text_file(result) == old_result);
    CHECK(read_text_file(geometry) == old_geometry);
    CHECK(listing(parent) == with_result);
  }
  REQUIRE(run(fmt::format("calibrate '{}' --method ikm -o '{}'", dataset.string(), result.string()))
              .exit_code == 0);
  CHECK(read_text_file(result) != old_result);
  CHECK_THAT(read_text_file(result), Catch::Contains(fnv1a64(read_text_file(geometry))));
}

TEST_CASE("observe puts the dataset's files and its overlay in place whole, or leaves them",
          "[outputs][cli]") {
  const fs::path parent = fresh("observe"), dataset = parent / "dataset",
                 overlay = parent / "overlay";
  const fs::path scene = testing::write_file(
      parent, "scene.yaml",
      "mechanism: i4\npose_sets: {base_rotation: 4, base_translation: 4, identification: 6, "
      "validation: 2, line: 0, locked: 0}\nseed: 3\n");
  REQUIRE(run(fmt::format("simulate '{}' -o '{}'", scene.string(), dataset.string())).exit_code ==
          0);
  const std::string observe =
      fmt::format("observe '{}' --overlay '{}'", dataset.string(), overlay.string());
  const testing::Run first = run(observe);
  INFO(first.err);
  REQUIRE(first.exit_code == 0);
  const auto before = contents(dataset), overlay_before = contents(overlay);
  const std::vector<std::string> beside = listing(parent), inside = listing(dataset);
  CHECK(overlay_before.count("overlay.txt") == 1);
  CHECK(overlay_before.size() == 17);  // the marker and the 16 images' overlays
  CHECK(std::count(inside.begin(), inside.end(), "observe_diagnostics.csv") == 1);
  CHECK(read_text_file(dataset / "board_poses.csv").find("0015.png") != std::string::npos);
  // A second run with the board observer alone would write other files (no rod lines,
  // other diagnostics and overlays). Its writes: the diagnostics, 16 overlays, 5 dataset
  // files (camera.yaml is the same file), the overlay's marker; a full disk at any of
  // them leaves both outputs as they were.
  for (int k : {1, 9, 19, 22, 23}) {
    INFO("PMCAL_FAIL_WRITE=" << k);
    const std::string command = fmt::format("env PMCAL_FAIL_WRITE={} '{}' {} --observers board "
                                            "> /dev/null 2> '{}'",
                                            k, PMCAL_TEST_PMCAL_EXE, observe,
                                            (scratch() / "observe.err").string());
    const int status = std::system(command.c_str());
    CHECK(WEXITSTATUS(status) == 1);
    CHECK_THAT(read_text_file(scratch() / "observe.err"), Catch::Contains("No space left"));
    CHECK(contents(dataset) == before);
    CHECK(contents(overlay) == overlay_before);
    CHECK(listing(parent) == beside);
    CHECK(listing(dataset) == inside);
  }
  // A folder of other files is not taken for an overlay.
  const fs::path other = parent / "other";
  fs::create_directories(other);
  testing::write_file(other, "notes.txt", "mine\n");
  const testing::Run refused =
      run(fmt::format("observe '{}' --overlay '{}'", dataset.string(), other.string()));
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Catch::Contains("overlay.txt"));
  CHECK(listing(other) == std::vector<std::string>{"notes.txt"});
  CHECK(contents(dataset) == before);
  // And without a failure the board-only run replaces both.
  REQUIRE(run(observe + " --observers board").exit_code == 0);
  CHECK(contents(dataset) != before);
  CHECK(contents(overlay) != overlay_before);
  CHECK(listing(dataset) == inside);
}

TEST_CASE("a reused report folder holds only the new campaign's files", "[outputs][cli]") {
  const fs::path parent = fresh("reused"), report = parent / "report";
  const fs::path config = testing::write_file(parent, "c.yaml", campaign(2));
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 1", config.string(), report.string()))
              .exit_code == 0);
  testing::write_file(report, "level_2_plot.png", "a plot of an earlier campaign");
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 1 --seed 8", config.string(),
                          report.string()))
              .exit_code == 0);
  CHECK_FALSE(fs::exists(report / "level_2_plot.png"));
  CHECK(json::parse(read_text_file(report / "results.json"))["config"]["seed"] == 8);
  CHECK(listing(parent) == std::vector<std::string>{"c.yaml", "report"});
}

TEST_CASE("SIGINT stops an experiment, and --resume gives the figures of an uninterrupted run",
          "[outputs][cli][signal]") {
  const fs::path parent = fresh("resume"), report = parent / "report", whole = parent / "whole";
  const int trials = 40;
  const fs::path config = testing::write_file(parent, "c.yaml", campaign(trials));
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 1", config.string(), whole.string()))
              .exit_code == 0);

  const fs::path store = parent / ".report.partial" / ".resume";
  const Child c =
      spawn(parent, {"experiment", config.string(), "-o", report.string(), "--threads", "1"});
  REQUIRE(wait_for_file(c, store / "trial-000005.cbor"));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(c.pid, SIGINT);
  const auto [status, seconds] = wait_exit(c, t0);
  INFO("exited " << seconds << " s after SIGINT");
  CHECK(status == 130);
  CHECK_THAT(read_text_file(c.err), Catch::Contains("interrupted by SIGINT"));
  CHECK_THAT(read_text_file(c.err), Catch::Contains("--resume"));
  CHECK_FALSE(fs::exists(report));  // no complete-looking report
  CHECK_FALSE(fs::exists(parent / ".report.partial" / "results.json"));
  int kept = 0;
  for (const auto& e : fs::directory_iterator(store)) kept += e.path().extension() == ".cbor";
  CHECK(kept >= 5);
  CHECK(kept < trials);

  // Another campaign does not resume these trials.
  const testing::Run other = run(
      fmt::format("experiment '{}' -o '{}' --seed 9 --resume", config.string(), report.string()));
  CHECK(other.exit_code == 1);
  CHECK_THAT(other.err, Catch::Contains("partial run of another campaign"));
  CHECK(fs::is_regular_file(store / "trial-000005.cbor"));

  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 2 --resume", config.string(),
                          report.string()))
              .exit_code == 0);
  json resumed = json::parse(read_text_file(report / "results.json"));
  const json whole_results = json::parse(read_text_file(whole / "results.json"));
  CHECK(resumed["run"]["resumed_trials"].get<int>() == kept);
  resumed.erase("run");
  json expected = whole_results;
  expected.erase("run");
  CHECK(resumed.dump() == expected.dump());  // every figure, to the last digit
  CHECK(read_text_file(report / "trials.csv") == read_text_file(whole / "trials.csv"));
  CHECK_FALSE(fs::exists(parent / ".report.partial"));
  CHECK_FALSE(fs::exists(report / ".resume"));
}

TEST_CASE("SIGTERM stops pmcal simulate while it renders, and nothing is left",
          "[outputs][cli][signal]") {
  const fs::path parent = fresh("sigterm"), dataset = parent / "dataset";
  const fs::path scene = testing::write_file(
      parent, "scene.yaml",
      "mechanism: i4\npose_sets: {base_rotation: 20, base_translation: 20, identification: 20, "
      "validation: 10, line: 5, locked: 0}\nseed: 2\n");
  const Child c =
      spawn(parent, {"simulate", scene.string(), "-o", dataset.string(), "--threads", "1"});
  REQUIRE(wait_for_file(c, parent / ".dataset.partial" / "images" / "0003.png"));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(c.pid, SIGTERM);
  const auto [status, seconds] = wait_exit(c, t0);
  INFO("exited " << seconds << " s after SIGTERM");
  CHECK(status == 143);
  CHECK_THAT(read_text_file(c.err), Catch::Contains("interrupted by SIGTERM"));
  CHECK(listing(parent) == std::vector<std::string>{"child.err", "child.out", "scene.yaml"});
}

TEST_CASE("SIGINT while the report's plotting script runs is not swallowed",
          "[outputs][cli][signal]") {
  const fs::path parent = fresh("plots"), report = parent / "report";
  const fs::path config = testing::write_file(parent, "c.yaml", campaign(2));
  // A stand-in for Python that says it has matplotlib, then hangs in the plotting script.
  const fs::path python = testing::write_file(
      parent, "python.sh",
      fmt::format("#!/bin/sh\n[ \"$1\" = -c ] && exit 0\ntouch '{}'\nsleep 60\n",
                  (parent / "plotting").string()));
  fs::permissions(python, fs::perms::owner_all);
  const Child c =
      spawn(parent, {"experiment", config.string(), "-o", report.string(), "--threads", "1"},
            {{"PMCAL_PYTHON", python.string()}});
  REQUIRE(wait_for_file(c, parent / "plotting"));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(c.pid, SIGINT);
  const auto [status, seconds] = wait_exit(c, t0);
  INFO("exited " << seconds << " s after SIGINT");
  CHECK(status == 130);
  CHECK_FALSE(fs::exists(report));
}
