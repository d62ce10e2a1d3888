// Small file helpers shared by every writer and reader, and the output transaction
// that puts a command's files in place whole or not at all (docs/formats.md "Outputs").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace pmcal {

/// Whole content of a text file; InputError naming the file if it cannot be read.
std::string read_text_file(const std::filesystem::path& file);

/// Writes `content` to a temporary file beside `file`, then renames it over `file`,
/// so that a reader never sees a half-written file. Throws InputError on failure.
/// Test hook: with PMCAL_FAIL_WRITE=k in the environment, the k-th call of the process
/// fails as on a full disk (ENOSPC).
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

/// What a structured input file may hold before pmcal refuses it (docs/formats.md,
/// "Limits and refusals"). The parsers behind them (yaml-cpp, cv::FileStorage,
/// tinyxml, nlohmann::json) recurse once per level and keep every node in memory.
inline constexpr std::uintmax_t kMaxStructuredFileBytes = std::uintmax_t{64} << 20;
inline constexpr int kMaxNestingDepth = 64;
inline constexpr std::size_t kMaxStructuredItems = 1'000'000;  ///< values, keys and entries

enum class TextFormat { kYaml, kXml, kJson };

/// Throws InputError naming `source` and the line if `text` nests deeper than
/// kMaxNestingDepth (brackets and indentation for YAML, brackets for JSON, elements
/// for XML) or, for YAML and JSON, holds more than kMaxStructuredItems items. One
/// linear scan; it does not validate the syntax, which the parser does afterwards.
void check_nesting_depth(std::string_view text, std::string_view source, TextFormat format);

/// read_text_file() for a file a recursive parser reads next: refuses a file larger
/// than kMaxStructuredFileBytes, one that is not a regular file, and one that
/// check_nesting_depth() refuses; `what` names the file's role ("geometry file").
std::string read_structured_file(const std::filesystem::path& file, TextFormat format,
                                 std::string_view what);

/// Shortest decimal text that reads back as exactly `value`.
std::string format_double(double value);

/// What an output transaction puts in place.
enum class OutputKind {
  kFolder,  ///< a folder, staged whole beside it, then exchanged with the previous one
  kFiles,   ///< files beside the target in its (existing) folder; the target is renamed last
};

struct OutputOptions {
  OutputKind kind = OutputKind::kFolder;
  std::string what = "output";  ///< for messages: "dataset", "experiment report", ...
  /// kFolder: a file every output of this kind holds. An existing non-empty folder
  /// without it is refused: a transaction replaces a previous output, never other files.
  std::string marker;
  /// Keep what a killed or interrupted run left in the staging folder (to resume);
  /// otherwise it is cleared.
  bool keep_partial = false;
};

/// A command's output written whole or not at all. The constructor checks the target
/// (its folder exists, it is of the right kind, it can be written) and creates and
/// locks the staging folder `.<name>.partial` beside it (flock: a second run to the
/// same output is refused while the first holds it). Files are written into staging();
/// commit() puts them in place; without commit() (an error, a signal) the staging
/// folder is removed and the previous output is untouched.
class OutputTransaction {
 public:
  OutputTransaction(const std::filesystem::path& target, OutputOptions options);
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  /// True when the staging folder held files of an earlier run, kept (keep_partial).
  bool resumed() const { return resumed_; }
  /// Writes staging()/name atomically.
  void write(const std::filesystem::path& name, std::string_view content) const;
  /// Leaves the staging folder in place when the transaction is not committed.
  void keep() { keep_ = true; }
  /// kFolder: the staging folder becomes the target (renameat2 RENAME_EXCHANGE with a
  /// previous one, which is then removed). kFiles: each staged file is renamed beside
  /// the target, the target last. Throws Interrupted, before any rename, after a signal.
  void commit();

 private:
  void lock();
  std::filesystem::path target_, display_, staging_;
  OutputOptions options_;
  int fd_ = -1;
  bool committed_ = false, keep_ = false, resumed_ = false;
};

}  // namespace pmcal
