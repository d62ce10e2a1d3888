#include "pmcal/core/interrupt.hpp"

#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstring>

namespace pmcal {

namespace {
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler needs a lock-free flag");

extern "C" void record_signal(int signal) { g_signal.store(signal, std::memory_order_relaxed); }

const char* signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal";
}
}  // namespace

Interrupted::Interrupted(int signal)
    : signal_(signal), message_(fmt::format("interrupted by {}", signal_name(signal))) {}

void install_interrupt_handlers() {
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = record_signal;
  sigemptyset(&action.sa_mask);
  // SA_RESTART: reads and writes in progress carry on; SA_RESETHAND: a second
  // signal takes the default action (the user insists).
  action.sa_flags = SA_RESTART | SA_RESETHAND;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

void throw_if_interrupted() {
  if (const int s = interrupt_signal(); s != 0) throw Interrupted(s);
}

void set_interrupt_for_testing(int signal) { g_signal.store(signal); }

}  // namespace pmcal
