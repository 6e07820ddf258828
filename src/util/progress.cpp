// The progress of a run (see include/sphark/progress.hpp).
#include "sphark/progress.hpp"

#include <cmath>
#include <cstdio>

namespace sphark {
namespace {

std::string Duration(double s) {
  char buf[64];
  if (s < 60) std::snprintf(buf, sizeof(buf), "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof(buf), "%d min %02d s", (int)(s / 60), (int)std::fmod(s, 60));
  else std::snprintf(buf, sizeof(buf), "%d h %02d min", (int)(s / 3600), (int)std::fmod(s / 60, 60));
  return buf;
}

}  // namespace

std::string ProgressText(double t0, double t, double t_end, double elapsed) {
  char buf[160];
  const double span = t_end - t0, done = t - t0;
  const double fraction = span > 0 ? std::fmin(std::fmax(done / span, 0.0), 1.0) : 1.0;
  const std::string eta = done > 0 && elapsed > 0 ? "ETA " + Duration(elapsed * (t_end - t) / done)
                                                 : std::string("ETA unknown");
  std::snprintf(buf, sizeof(buf), "%.1f%% of t in [%g, %g], %s", 100 * fraction, t0, t_end,
                eta.c_str());
  return buf;
}

}  // namespace sphark
