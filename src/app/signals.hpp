// Signals of a run: SIGTERM and SIGINT (a batch system's time limit, Ctrl-C) ask the run to
// finish the step in progress, write a checkpoint and stop; a second signal ends the process at
// once. The handler only records the signal; the run polls Pending() between steps.
#pragma once

namespace sphark::signals {

// Installs the handlers for SIGTERM and SIGINT (replacing PETSc's for those two).
void Install();
// Puts back the handlers Install replaced.
void Restore();
// The first signal received since Install (SIGTERM or SIGINT), or 0.
int Pending();
// "SIGTERM", "SIGINT", ...
const char *Name(int sig);

}  // namespace sphark::signals
