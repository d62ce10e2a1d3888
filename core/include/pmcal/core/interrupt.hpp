// SIGINT and SIGTERM: the handler only records the signal; long loops (trials,
// images, frames, solver iterations) poll it and unwind by throwing Interrupted,
// which main() turns into exit status 128 + signal (130, 143) and "interrupted".
#pragma once

#include <exception>
#include <string>

namespace pmcal {

/// Thrown when the user interrupted the run. Deliberately not a pmcal::Error, so
/// that no `catch (const Error&)` that records a failure and carries on swallows it.
class Interrupted : public std::exception {
 public:
  explicit Interrupted(int signal);
  const char* what() const noexcept override { return message_.c_str(); }
  int signal() const { return signal_; }
  int exit_status() const { return 128 + signal_; }

 private:
  int signal_;
  std::string message_;
};

/// Installs the handlers of SIGINT and SIGTERM (once per process). A second signal
/// of the same kind kills at once (the default action is restored by the first).
void install_interrupt_handlers();

/// The signal received (SIGINT, SIGTERM) or 0. Async-signal-safe, lock-free.
int interrupt_signal();

/// Throws Interrupted if a signal was received.
void throw_if_interrupted();

/// Test hook: records `signal` as if it had been received (0 clears it).
void set_interrupt_for_testing(int signal);

}  // namespace pmcal
