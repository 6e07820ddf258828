// sphark/progress.hpp — the progress of a run in simulated time: the fraction of [t0, t_end]
// done and the wall time still to go at the rate so far.
#pragma once

#include <string>

namespace sphark {

// "42.0% of t in [0, 0.2], ETA 1 min 5 s" for simulated time t after `elapsed` seconds of wall
// time; the ETA is elapsed (t_end - t) / (t - t0), "ETA unknown" before any progress.
std::string ProgressText(double t0, double t, double t_end, double elapsed);

}  // namespace sphark
