// The Kelvin–Helmholtz instability with the smoothed initial conditions of McNally, Lyra &
// Passy (2012, ApJS 201, 18, §2, eqs. 1–4), which have a converged reference solution:
//   periodic unit square; for 0 <= y < 1/4:  rho = rho1 - rho_m e^{(y - 1/4)/L},
//   vx = U1 - U_m e^{(y - 1/4)/L}; 1/4 <= y < 1/2: rho = rho2 + rho_m e^{(1/4 - y)/L},
//   vx = U2 + U_m e^{(1/4 - y)/L}; mirrored about y = 1/2 above (with 3/4 for 1/4);
//   rho1 = 1, rho2 = 2, rho_m = (rho1 - rho2)/2, U1 = 0.5, U2 = -0.5, U_m = (U1 - U2)/2,
//   L = 0.025 (-scene_l), P = 2.5 (-scene_p), gamma from -sph_gamma (5/3), vy = 0.01 sin(4 pi x).
// Particles (-scene_lattice, -scene_masses; n = -scene_n is the number per unit length of the
// rho1 = 1 lattice):
//   unequal  one lattice (square: n x n; hex: n per row, an even number ~ 2n/sqrt(3) of rows),
//            m_a = rho(y_a) times the particle's area;
//   equal    one mass m = rho1 A1 (A1 = the area per particle of the rho1 lattice); each row
//            holds a whole number of particles at the local spacing sqrt(m / (aspect rho)) (so
//            the lattice is isotropic where rho = 2 too, with sqrt(2) times more per row) and
//            lies where the cumulative mass int_0^y rho dy' puts it; rows are mirrored about
//            y = 1/2. Equal masses avoid the unequal-mass noise at the contact (Price 2008,
//            J. Comput. Phys. 227, 10040, §4); hexagonal rows are the stable SPH lattice.
// The internal energy is P / ((gamma - 1) rho(y)): the summation density differs from rho(y) by
// about 1% inside the layers at n = 64, so P starts within +-1.5% of 2.5 there.
// Diagnostic "mode_amplitude": McNally et al.'s y-velocity mode amplitude (§3, the sums s_i, c_i,
// d_i in the area-weighted form for particles and unequal cells), with the weight
// w_i = exp(-4 pi |y_i - 1/4|) for y_i < 1/2 and exp(-4 pi |(1 - y_i) - 1/4|) otherwise (both
// interfaces, mirrored) and the particle area h_i^2,
//   s = sum vy_i h_i^2 sin(4 pi x_i) w_i, c = sum vy_i h_i^2 cos(4 pi x_i) w_i,
//   d = sum h_i^2 w_i,   M = 2 sqrt((s/d)^2 + (c/d)^2).
// For the seed vy = A sin(4 pi x) on any lattice M(0) = A (s/d = A/2); in their converged
// reference M grows roughly exponentially in the linear phase (t < ~1) to about 0.1 by t = 1.5.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sphark/scene.hpp"

namespace sphark {
namespace {

class KelvinHelmholtzScene : public Scene {
 public:
  const char *name() const override { return "kh2d"; }
  double ExpectedParticles() const override { return (double)n_ * n_; }
  double EndTime() const override { return 1.5; }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Kelvin-Helmholtz scene (McNally et al. 2012)", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Lattice particles per side", "", n_, &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_l", "Smoothing length L of the shear layers", "", l_, &l_, nullptr));
    PetscCall(PetscOptionsReal("-scene_amp", "Amplitude of vy = A sin(4 pi x)", "", amp_, &amp_, nullptr));
    PetscCall(PetscOptionsReal("-scene_p", "Uniform pressure P (2.5: Mach 0.49 for the shear 1 in the light layer at gamma 5/3; 0.3: Mach 1.4)", "", pressure_, &pressure_, nullptr));
    PetscCall(PetscOptionsEList("-scene_lattice", "Particle lattice", "", kLattices, 2, kLattices[lattice_], &lattice_, nullptr));
    PetscCall(PetscOptionsEList("-scene_masses", "unequal: one lattice, m = rho(y) dA; equal: one mass, spacing from rho(y)", "", kMasses, 2, kMasses[masses_], &masses_, nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-scene_n %" PetscInt_FMT " must be at least 8", n_);
    PetscCheck(l_ > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-scene_l must be positive");
    PetscCheck(pressure_ > 0 && std::isfinite(pressure_), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-scene_p must be positive");
    PetscFunctionReturn(0);
  }

  // rho(y) and vx(y) of McNally et al. eqs. 1–4.
  void Profile(double y, double *rho, double *vx) const {
    const double rho1 = 1, rho2 = 2, rm = (rho1 - rho2) / 2, u1 = 0.5, u2 = -0.5,
                 um = (u1 - u2) / 2;
    if (y < 0.25) {
      const double e = std::exp((y - 0.25) / l_);
      *rho = rho1 - rm * e, *vx = u1 - um * e;
    } else if (y < 0.5) {
      const double e = std::exp((0.25 - y) / l_);
      *rho = rho2 + rm * e, *vx = u2 + um * e;
    } else if (y < 0.75) {
      const double e = std::exp((y - 0.75) / l_);
      *rho = rho2 + rm * e, *vx = u2 + um * e;
    } else {
      const double e = std::exp((0.75 - y) / l_);
      *rho = rho1 - rm * e, *vx = u1 - um * e;
    }
  }

  // Cumulative mass per unit width C(y) = int_0^y rho dy' on a fine table (Simpson panels), and
  // its inverse by bisection and linear interpolation: the row heights of the equal-mass lattice.
  void BuildMassTable() {
    const int m = 1 << 16;
    cum_.assign(m + 1, 0.0);
    for (int i = 0; i < m; ++i) {
      const double y0 = (double)i / m, y1 = (double)(i + 1) / m;
      double r0, r1, rh, v;
      Profile(y0, &r0, &v), Profile(0.5 * (y0 + y1), &rh, &v), Profile(y1, &r1, &v);
      cum_[i + 1] = cum_[i] + (y1 - y0) * (r0 + 4 * rh + r1) / 6;
    }
  }
  double InverseMass(double c) const {
    const int m = (int)cum_.size() - 1;
    const auto it = std::upper_bound(cum_.begin(), cum_.end(), c);
    const int i = std::clamp((int)(it - cum_.begin()) - 1, 0, m - 1);
    return (i + (c - cum_[i]) / (cum_[i + 1] - cum_[i])) / m;
  }

  // Rows of the lattice in [0, 1/2), mirrored about y = 1/2 (the profile is symmetric): height,
  // particles per row, and mass per particle.
  struct Row {
    double y;
    PetscInt nx;
    double mass;  // 0: rho(y) times the particle's area (unequal masses)
  };
  std::vector<Row> Rows() const {
    const bool hex = lattice_ == 1;
    const double aspect = hex ? std::sqrt(3.0) / 2 : 1.0;  // row height / spacing along x
    std::vector<Row> half;
    if (masses_ == 0) {
      // Unequal masses: one lattice of spacing 1/n along x, rows aspect/n apart (an even count
      // of rows in the box, so that the hexagonal rows alternate across the periodic edge).
      PetscInt ny = 2 * std::max<PetscInt>(1, (PetscInt)std::lround(n_ / aspect / 2));
      for (PetscInt j = 0; j < ny / 2; ++j) half.push_back({(j + 0.5) / ny, n_, 0.0});
    } else {
      // Equal masses m = rho1 aspect / n^2: the rho1 lattice has spacing 1/n; each row takes the
      // local spacing sqrt(m / (aspect rho)) (so the lattice stays isotropic where rho = 2),
      // rounded to a whole number of particles along x, and the height that holds its mass.
      const double rho1 = 1, m = rho1 * aspect / ((double)n_ * n_), c_half = cum_.back() / 2;
      std::vector<PetscInt> counts;
      double c = 0, y = 0;
      while (c < c_half) {
        double rho, vx, y_mid = y;
        PetscInt nx = n_;
        for (int it = 0; it < 3; ++it) {  // the row's count from the density at its middle
          Profile(std::min(y_mid, 0.5), &rho, &vx);
          nx = std::max<PetscInt>(1, (PetscInt)std::lround(1 / std::sqrt(m / (aspect * rho))));
          y_mid = 0.5 * (y + InverseMass(std::min(c + nx * m, c_half)));
        }
        counts.push_back(nx);
        c += nx * m;
        y = InverseMass(std::min(c, c_half));
      }
      // The last row overshoots the half box: spread the difference over all masses.
      PetscInt total = 0;
      for (PetscInt nx : counts) total += nx;
      const double m_final = c_half / total;
      double below = 0;
      for (PetscInt nx : counts) {
        half.push_back({InverseMass(below + 0.5 * nx * m_final), nx, m_final});
        below += nx * m_final;
      }
    }
    std::vector<Row> rows = half;
    for (auto it = half.rbegin(); it != half.rend(); ++it) rows.push_back({1 - it->y, it->nx, it->mass});
    return rows;
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    ParticleSet &p = s->parts;
    p.box.dim = 2;
    for (int k = 0; k < 3; ++k) {
      p.box.lo[k] = 0;
      p.box.len[k] = k < 2 ? 1 : 0;
      p.box.periodic[k] = k < 2;
    }
    BuildMassTable();
    const std::vector<Row> rows = Rows();
    PetscInt n = 0;
    for (const Row &r : rows) n += r.nx;
    p.resize(n);
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.resize(n);
    s->density.clear();
    PetscInt a = 0;
    for (size_t j = 0; j < rows.size(); ++j) {
      const Row &r = rows[j];
      // Hexagonal: every other row shifted by half a spacing.
      const double shift = lattice_ == 1 && j % 2 ? 0.5 : 0.0;
      double rho, vx;
      Profile(r.y, &rho, &vx);
      for (PetscInt i = 0; i < r.nx; ++i, ++a) {
        const double x = (i + 0.5 + shift) / r.nx;
        p.x[3 * a] = x - std::floor(x), p.x[3 * a + 1] = r.y;
        p.mass[a] = r.mass > 0 ? r.mass : rho / ((double)r.nx * (double)rows.size());
        s->velocity[3 * a] = vx;
        s->velocity[3 * a + 1] = amp_ * std::sin(4 * M_PI * p.x[3 * a]);
        s->energy[a] = pressure_ / ((opts.gamma - 1) * rho);
      }
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    (void)opts;
    double s = 0, c = 0, d = 0;
    for (PetscInt a = 0; a < v.parts->size(); ++a) {
      const double x = v.parts->x[3 * (size_t)a], y = v.parts->x[3 * (size_t)a + 1];
      const double h2 = v.aux->h[a] * v.aux->h[a], vy = (*v.velocity)[3 * (size_t)a + 1];
      const double w = std::exp(-4 * M_PI * std::fabs((y < 0.5 ? y : 1 - y) - 0.25));
      s += vy * h2 * std::sin(4 * M_PI * x) * w;
      c += vy * h2 * std::cos(4 * M_PI * x) * w;
      d += h2 * w;
    }
    *errors = {{"mode_amplitude", 2 * std::sqrt((s / d) * (s / d) + (c / d) * (c / d))}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()}, {"scene_n", std::to_string(n_)}, {"scene_l", std::to_string(l_)},
            {"scene_amp", std::to_string(amp_)}, {"scene_p", std::to_string(pressure_)},
            {"scene_lattice", kLattices[lattice_]}, {"scene_masses", kMasses[masses_]}};
  }

 private:
  static constexpr const char *kLattices[] = {"square", "hex"};
  static constexpr const char *kMasses[] = {"unequal", "equal"};
  PetscInt n_ = 64;
  PetscInt lattice_ = 0, masses_ = 0;  // indices into kLattices, kMasses
  double l_ = 0.025, amp_ = 0.01, pressure_ = 2.5;
  std::vector<double> cum_;  // C(y) of BuildMassTable
};

}  // namespace

std::unique_ptr<Scene> MakeKelvinHelmholtz2D() { return std::make_unique<KelvinHelmholtzScene>(); }

}  // namespace sphark
