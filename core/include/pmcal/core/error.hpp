// User-facing errors. Programmer errors are asserts; everything a user can cause
// (a file, a field, a value, a pose, a plugin) throws one of these, with a message
// that names what and where.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace pmcal {

/// Base of every error pmcal reports to a user.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~Error() override;
};

/// A malformed file, a missing or unknown field, a value out of range.
class InputError : public Error {
 public:
  using Error::Error;
  ~InputError() override;
};

/// A pose or joint vector outside the mechanism's workspace, or at a singularity.
class WorkspaceError : public Error {
 public:
  using Error::Error;
  ~WorkspaceError() override;
};

/// A plugin that cannot be found, opened, or does not match this pmcal.
class PluginError : public Error {
 public:
  using Error::Error;
  ~PluginError() override;
};

/// A numerical method that did not converge or whose result failed a check.
class NumericalError : public Error {
 public:
  using Error::Error;
  ~NumericalError() override;
};

}  // namespace pmcal

/// Throws `ErrorType` with a fmt-formatted message unless `cond` holds.
#define PMCAL_THROW_UNLESS(cond, ErrorType, ...)       \
  do {                                                 \
    if (!(cond)) throw ErrorType(fmt::format(__VA_ARGS__)); \
  } while (false)
