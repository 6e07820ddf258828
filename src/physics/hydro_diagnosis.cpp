// Diagnosis of a failed smoothing-length solve (see Hydro::DiagnoseSmoothingLength): from the
// particle's neighbourhood, the likely cause and what to change. Brute force over all particles
// (O(N) once, on failure only).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sphark/hydro.hpp"

namespace sphark {

std::string Hydro::DiagnoseSmoothingLength(PetscInt a) const {
  const int dim = box_.dim;
  const double *xa = &xw_[3 * (size_t)a];
  std::vector<std::pair<double, PetscInt>> r;
  r.reserve(n_);
  for (PetscInt b = 0; b < n_; ++b) {
    if (b == a) continue;
    double r2 = 0;
    for (int k = 0; k < dim; ++k) {
      const double d = box_.delta(k, xa[k], xw_[3 * (size_t)b + k]);
      r2 += d * d;
    }
    r.push_back({std::sqrt(r2), b});
  }
  std::sort(r.begin(), r.end());
  // The neighbour number the kernel asks for: the particles inside h = eta (m/rho)^(1/d).
  const double ngb = dim == 1 ? 2 * eta_ : dim == 2 ? M_PI * eta_ * eta_ : 4.0 / 3 * M_PI * eta_ * eta_ * eta_;
  char where[160], text[640];
  std::snprintf(where, sizeof(where), "particle %lld (at %.6g, %.6g, %.6g)", (long long)a, xa[0],
                xa[1], xa[2]);
  if (!r.empty() && r.front().first == 0) {
    std::snprintf(text, sizeof(text),
                  "%s sits on particle %lld: coincident particles have no smoothing length. In a "
                  "run this means particles crossed in a step too large: lower -sph_cfl (now %g) "
                  "or tighten -ts_rtol",
                  where, (long long)r.front().second, opts_.cfl);
    return text;
  }
  if (ngb < 1.5) {
    std::snprintf(text, sizeof(text),
                  "%s: -sph_eta %g leaves about %.2g neighbours inside the kernel, too few for a "
                  "density; use the default -sph_eta 0 (SWIFT's neighbour number) or at least 1.5",
                  where, eta_, ngb);
    return text;
  }
  const size_t k = std::min(r.size(), (size_t)std::ceil(ngb)) - 1;
  const double h = r.empty() ? 0 : r[k].first;  // about the h the solve is looking for
  for (int ax = 0; ax < dim; ++ax)
    if (box_.periodic[ax] && h > 0.5 * box_.len[ax]) {
      std::snprintf(text, sizeof(text),
                    "%s: its kernel would need a radius of about %.3g to hold %.0f neighbours, "
                    "more than half the periodic box (%g on axis %d): the box holds too few "
                    "particles for the kernel; use more particles or a smaller -sph_eta",
                    where, h, std::ceil(ngb), box_.len[ax], ax);
      return text;
    }
  std::snprintf(text, sizeof(text),
                "%s: the smoothing length did not converge in %lld iterations (nearest neighbour "
                "at %.3g); raise -sph_h_max_iter or loosen -sph_h_tol",
                where, (long long)opts_.h_max_iter, r.empty() ? 0.0 : r.front().first);
  return text;
}

}  // namespace sphark
