#include "dfmrac/core/interrupt.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>

namespace dfmrac {

namespace {

constexpr int kSlots = 256, kPathMax = 4096;
// state: 0 free, 1 claimed (path being written), 2 ready (the handler may unlink it).
struct Slot {
  std::atomic<int> state{0};
  char path[kPathMax];
};
Slot g_slots[kSlots];
std::atomic<bool> g_interrupted{false};
std::atomic<int> g_cooperative{0};

void remove_temporaries() {
  for (Slot& s : g_slots)
    if (s.state.load() == 2) ::unlink(s.path);
}

extern "C" void on_signal(int) {
  const bool first = !g_interrupted.exchange(true);
  if (first && g_cooperative.load() > 0) return;  // the running command stops by itself
  remove_temporaries();
  static const char msg[] = "dfmrac: interrupted\n";
  (void)!::write(2, msg, sizeof msg - 1);
  ::_exit(130);
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool interrupted() { return g_interrupted.load(); }
void request_interrupt() { g_interrupted.store(true); }
void clear_interrupt() { g_interrupted.store(false); }

namespace {
thread_local int t_abortable = 0;
}  // namespace

AbortableRun::AbortableRun() { ++t_abortable; }
AbortableRun::~AbortableRun() { --t_abortable; }
bool run_abort_requested() { return t_abortable > 0 && g_interrupted.load(); }

CooperativeStop::CooperativeStop() { ++g_cooperative; }
CooperativeStop::~CooperativeStop() { --g_cooperative; }

void register_temporary(const std::string& path) {
  if (path.size() >= static_cast<std::size_t>(kPathMax)) return;
  for (Slot& s : g_slots) {
    int expected = 0;
    if (!s.state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(s.path, path.c_str(), path.size() + 1);
    s.state.store(2);  // only a complete path is ever unlinked
    return;
  }
}

void unregister_temporary(const std::string& path) {
  for (Slot& s : g_slots) {
    int expected = 2;
    if (s.state.load() == 2 && path == s.path && s.state.compare_exchange_strong(expected, 1)) {
      s.state.store(0);
      return;
    }
  }
}

}  // namespace dfmrac
