// Running the `pmcal` command from a test, with a scratch folder per process
// (ctest runs test cases in parallel).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>

#include "pmcal/core/io.hpp"

namespace pmcal::testing {

struct Run {
  int exit_code;
  std::string out, err;
};

/// A folder of this test process, named after `what`.
inline std::filesystem::path scratch_dir(const std::string& what) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / fmt::format("pmcal_test_{}_{}", what, ::getpid());
  std::filesystem::create_directories(d);
  return d;
}

inline std::filesystem::path write_file(const std::filesystem::path& dir, const std::string& name,
                                        const std::string& content) {
  const std::filesystem::path file = dir / name;
  std::ofstream(file) << content;
  return file;
}

/// Runs `pmcal ARGS`, capturing its exit code, standard output and error in `dir`.
inline Run run_pmcal_in(const std::filesystem::path& dir, const std::string& args) {
  const std::filesystem::path out = dir / "stdout", err = dir / "stderr";
  const std::string command =
      fmt::format("'{}' {} > '{}' 2> '{}'", PMCAL_TEST_PMCAL_EXE, args, out.string(), err.string());
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text_file(out), read_text_file(err)};
}

}  // namespace pmcal::testing
