#pragma once
// The thread options of both DEM commands (`thixodem dem`, `thixodem bench dem`), declared once so
// that their words, checks and help stay the same: --pin-threads (dem/thread_affinity.hpp) and
// --balance (dem::WorldConfig::balance, docs/DEM.md §5).
#include <CLI/CLI.hpp>

#include <string>

namespace thixodem::app {

inline CLI::Option* add_pin_threads_option(CLI::App& cmd, std::string& into) {
  return cmd
      .add_option("--pin-threads", into,
                  "bind OpenMP thread t to the t-th usable CPU: auto (default: when the threads "
                  "fill the usable CPUs), on, off; OMP_PROC_BIND / OMP_PLACES, when set, win")
      ->check(CLI::IsMember({"auto", "on", "off"}));
}

// `into`: a std::string (the command's own default) or a std::optional<std::string> (unset: the
// scene decides); `default_note` ends the help text.
template <class Into>
CLI::Option* add_balance_option(CLI::App& cmd, Into& into, const std::string& default_note) {
  return cmd
      .add_option("--balance", into,
                  "how the particles are split between the threads: measured (each thread's "
                  "share follows its measured speed) or cost (bit-identical repeats); " +
                      default_note)
      ->check(CLI::IsMember({"cost", "measured"}));
}

}  // namespace thixodem::app
