#pragma once
// SIGINT / SIGTERM during a run: the run's loop polls the flag, writes a checkpoint of the
// state reached and stops (exit 128 + signal), so that an interrupted run loses nothing; a
// second signal kills at once. A signal handler can only reach static storage, hence one flag
// for the process (inline: shared by the commands' translation units).
#include <csignal>

namespace thixodem::app {

inline volatile std::sig_atomic_t stop_signal = 0;

inline void on_stop_signal(int sig) {
  stop_signal = sig;
  std::signal(sig, SIG_DFL);
}

// Installs the handler for its lifetime (the command's), restoring the previous ones after.
class StopOnSignals {
 public:
  StopOnSignals() {
    stop_signal = 0;
    old_int_ = std::signal(SIGINT, on_stop_signal);
    old_term_ = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopOnSignals() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};

}  // namespace thixodem::app
