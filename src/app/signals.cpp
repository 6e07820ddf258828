// Signals of a run (see signals.hpp). The handler is async-signal-safe: it stores the signal
// number, and on a second signal writes a fixed message with write(2) and calls _exit(2).
#include "app/signals.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace sphark::signals {
namespace {

volatile sig_atomic_t g_pending = 0;
struct sigaction g_old_term, g_old_int;
bool g_installed = false;

void Handler(int sig) {
  if (g_pending) {
    static const char msg[] =
        "\nsphark: second signal: stopping at once, without a checkpoint\n";
    (void)!write(STDERR_FILENO, msg, sizeof(msg) - 1);
    _exit(128 + sig);
  }
  g_pending = sig;
  static const char msg[] =
      "\nsphark: signal received: finishing the step, then writing a checkpoint (signal again to "
      "stop at once)\n";
  (void)!write(STDERR_FILENO, msg, sizeof(msg) - 1);
}

}  // namespace

void Install() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = Handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // system calls in progress (file writes) continue
  g_pending = 0;
  sigaction(SIGTERM, &sa, &g_old_term);
  sigaction(SIGINT, &sa, &g_old_int);
  g_installed = true;
}

void Restore() {
  if (!g_installed) return;
  sigaction(SIGTERM, &g_old_term, nullptr);
  sigaction(SIGINT, &g_old_int, nullptr);
  g_installed = false;
}

int Pending() { return g_pending; }

const char *Name(int sig) {
  switch (sig) {
    case SIGTERM: return "SIGTERM";
    case SIGINT: return "SIGINT";
    default: return "a signal";
  }
}

}  // namespace sphark::signals
