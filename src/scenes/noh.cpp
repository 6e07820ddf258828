// The Noh (1987, J. Comput. Phys. 72, 78) implosion in 1, 2 and 3-D (planar, cylindrical,
// spherical): cold gas, rho0 = 1, P0 = 1e-6 (negligible), flowing in at unit speed, v = -r_hat.
// A shock reflects from the origin at speed u_s = (gamma - 1)/2 (1/3 for gamma = 5/3), so
// r_s = t/3. The exact solution (Noh 1987, for planar, cylindrical and spherical geometry):
//   r < r_s:  rho = rho0 ((gamma + 1)/(gamma - 1))^d  (4, 16, 64), v = 0, e = 1/2
//   r > r_s:  rho = rho0 (1 + t/r)^(d - 1),                          v = -r_hat
// Initial condition: a lattice of -scene_n particles per side (even, so none sits at the origin;
// 100 / 64 / 24 in 1/2/3-D) filling the open box [-1, 1]^d, equal masses, v = -r_hat, e =
// P0 / ((gamma - 1) rho0). No boundary particles: the gas at radius r at time t started at r + t,
// so inside r < 1 - t it is the gas of the infinite problem (the box's inscribed ball), and the
// free edge (moving in at unit speed, cold: no rarefaction to speak of) only starves the kernel
// sums of the outermost particles, within a smoothing length of the edge. The error norms are
// taken over r < R(t) = 1 - t - 0.1, where the exact solution applies (0.3 at t_end = 0.6; 0.1
// is about two smoothing lengths of the compressed gas near the edge at the default 1-D and 2-D
// resolutions, one in 3-D):
//   L1(rho)       mean over r < R of |rho_a - rho_exact(r_a, t)|
//   L1(v)         mean over r < R of |v_a - v_exact(r_a, t)| (vector difference)
//   rho_post      median of rho over r < r_s/2 (the post-shock plateau), to compare with 4^d
// t_end = 0.6. This is the stress test of the scheme: a strong shock (infinite Mach number),
// the wall-heating dip at the origin (Noh 1987) and the pre-shock compression heating of
// artificial viscosity in 2/3-D (every pair approaches in a converging flow).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "sphark/scene.hpp"

namespace sphark {
namespace {

class NohScene : public Scene {
 public:
  explicit NohScene(int dim) : dim_(dim), n_(dim == 1 ? 100 : dim == 2 ? 64 : 24) {}
  const char *name() const override { return dim_ == 1 ? "noh1d" : dim_ == 2 ? "noh2d" : "noh3d"; }
  double ExpectedParticles() const override { return std::pow((double)n_, dim_); }
  double EndTime() const override { return 0.6; }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Noh implosion scene", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Particles per side of the box [-1, 1]^d (even)", "", n_,
                              &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_p0", "Initial (negligible) pressure", "", p0_, &p0_,
                               nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8 && n_ % 2 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Noh: -scene_n %" PetscInt_FMT " must be even and at least 8", n_);
    PetscCheck(p0_ > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Noh: -scene_p0 %g must be positive", p0_);
    PetscFunctionReturn(0);
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.eos == EquationOfState::kIdealGas, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Noh: needs -sph_eos ideal");
    ParticleSet &p = s->parts;
    Box &box = p.box;
    box.dim = dim_;
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = k < dim_ ? -1.0 : 0.0;
      box.len[k] = k < dim_ ? 2.0 : 0.0;
      box.periodic[k] = false;
    }
    const PetscInt ny = dim_ >= 2 ? n_ : 1, nz = dim_ == 3 ? n_ : 1;
    const PetscInt n = n_ * ny * nz;
    p.resize(n);
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.assign(n, p0_ / ((opts.gamma - 1) * kRho0));
    s->density.clear();
    const double dx = 2.0 / n_;
    const double mass = kRho0 * std::pow(2.0, dim_) / n;
    PetscInt a = 0;
    for (PetscInt i = 0; i < n_; ++i)
      for (PetscInt j = 0; j < ny; ++j)
        for (PetscInt l = 0; l < nz; ++l, ++a) {
          const double q[3] = {-1 + (i + 0.5) * dx, dim_ >= 2 ? -1 + (j + 0.5) * dx : 0.0,
                               dim_ == 3 ? -1 + (l + 0.5) * dx : 0.0};
          const double r = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
          for (int k = 0; k < 3; ++k) {
            p.x[3 * (size_t)a + k] = q[k];
            s->velocity[3 * (size_t)a + k] = -q[k] / r;
          }
          p.mass[a] = mass;
        }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    const double t = v.time, g = opts.gamma;
    const double rs = 0.5 * (g - 1) * t, rho_in = kRho0 * std::pow((g + 1) / (g - 1), dim_);
    const double r_score = 1 - t - 0.1;
    double l1_rho = 0, l1_v = 0;
    PetscInt count = 0;
    std::vector<double> plateau;
    for (PetscInt a = 0; a < v.parts->size(); ++a) {
      const double *q = &v.parts->x[3 * (size_t)a];
      const double r = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      const double *va = &(*v.velocity)[3 * (size_t)a];
      if (r < 0.5 * rs) plateau.push_back(v.aux->rho[a]);
      if (!(r < r_score)) continue;
      double rho_e, dv2 = 0;
      if (r < rs) {
        rho_e = rho_in;
        for (int k = 0; k < 3; ++k) dv2 += va[k] * va[k];
      } else {
        rho_e = kRho0 * std::pow(1 + t / r, dim_ - 1);
        for (int k = 0; k < 3; ++k) dv2 += (va[k] + q[k] / r) * (va[k] + q[k] / r);
      }
      l1_rho += std::fabs(v.aux->rho[a] - rho_e);
      l1_v += std::sqrt(dv2);
      ++count;
    }
    *errors = {{"L1(rho)", count ? l1_rho / count : NAN}, {"L1(v)", count ? l1_v / count : NAN}};
    if (!plateau.empty()) {  // (none before the shock has passed a particle)
      std::nth_element(plateau.begin(), plateau.begin() + plateau.size() / 2, plateau.end());
      errors->push_back({"rho_post", plateau[plateau.size() / 2]});
      errors->push_back({"rho_post_exact", rho_in});
    }
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()},
            {"scene_n", std::to_string(n_)},
            {"scene_p0", ExactText(p0_)},
            {"scene_rho0", ExactText(kRho0)},
            {"scene_score_margin", "0.1"}};
  }

 private:
  static constexpr double kRho0 = 1.0;
  int dim_;
  PetscInt n_;
  double p0_ = 1e-6;
};

}  // namespace

std::unique_ptr<Scene> MakeNoh1D() { return std::make_unique<NohScene>(1); }
std::unique_ptr<Scene> MakeNoh2D() { return std::make_unique<NohScene>(2); }
std::unique_ptr<Scene> MakeNoh3D() { return std::make_unique<NohScene>(3); }

}  // namespace sphark
