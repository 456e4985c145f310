#pragma once
// Ctrl-C and SIGTERM. A long command (study, tune) stops at the next point it can, keeps what is
// resumable and exits 130 (docs/cli.md, "Exit codes"); at any other time the program removes the
// temporary files it was writing and exits 130 at once. Nothing here is active until the program
// calls install_interrupt_handlers(), so a library user's own signal handling is left alone.
#include <string>

namespace dfmrac {

/// Installs the SIGINT / SIGTERM handlers (once, from main).
void install_interrupt_handlers();

/// True once a SIGINT or SIGTERM has arrived (since the handlers were installed), or once
/// request_interrupt() was called.
bool interrupted();

/// For an embedding program with signal handling of its own (the Python module): ask the running
/// study, tuning or margin study to stop as if Ctrl-C had arrived inside a CooperativeStop, and
/// clear that request before the next run.
void request_interrupt();
void clear_interrupt();

/// While one of these lives, the first signal only sets interrupted(): the code polls it and stops
/// cleanly. A second signal, or one outside such a scope, removes the registered temporaries and
/// exits 130.
class CooperativeStop {
 public:
  CooperativeStop();
  ~CooperativeStop();
  CooperativeStop(const CooperativeStop&) = delete;
  CooperativeStop& operator=(const CooperativeStop&) = delete;
};

/// While one lives on this thread, a simulation run on it polls interrupted() every 4096 steps and
/// ends with Interrupted once it is set: for one run that an embedding program may stop (the Python
/// module's simulate). Runs inside a study, batch or tuning run have none: a run they started
/// finishes, so that its row stays true.
class AbortableRun {
 public:
  AbortableRun();
  ~AbortableRun();
  AbortableRun(const AbortableRun&) = delete;
  AbortableRun& operator=(const AbortableRun&) = delete;
};
/// True inside an AbortableRun once interrupted() is.
bool run_abort_requested();

/// Temporary files to remove if the program is ended by a signal (async-signal-safe removal).
/// Paths longer than 4095 bytes or beyond 256 at once are not tracked.
void register_temporary(const std::string& path);
void unregister_temporary(const std::string& path);

}  // namespace dfmrac
