// A uniform gas cooling to its floor: the verification scene of the cooling term
// (include/sphark/implicit_physics.hpp) and of the temporal order of the IMEX pairs.
//   Periodic unit line, -scene_n particles on a lattice, rho = 1, at rest, e(0) = -scene_e0.
//   Uniform, so the hydrodynamic terms vanish and each particle follows
//   de/dt = -lambda rho sgn(w)|w|^beta, w = e - e_floor, whose closed form CoolingExact gives:
//   w = w0 exp(-lambda rho t) for beta = 1, else |w|^(1-beta) = |w0|^(1-beta) + (beta-1) lambda
//   rho t.
//   t_end: w falls to a tenth of w0.
// Error norms: e_rel = max_a |e_a / e(t) - 1| and L1(e) = mean_a |e_a - e(t)|, e(t) at the
// particles' mean SPH density.
#include <algorithm>
#include <cmath>
#include <string>

#include "sphark/implicit_physics.hpp"
#include "sphark/initial_conditions.hpp"
#include "sphark/scene.hpp"

namespace sphark {
namespace {

class CoolingScene : public Scene {
 public:
  const char *name() const override { return "cooling"; }
  double ExpectedParticles() const override { return (double)n_; }
  double EndTime() const override {
    const double w0 = std::fabs(e0_ - opts_.cooling_floor), k = opts_.cooling_rate * kRho;
    const double beta = opts_.cooling_beta;
    if (beta == 1) return std::log(10.0) / k;
    return (std::pow(0.1 * w0, 1 - beta) - std::pow(w0, 1 - beta)) / ((beta - 1) * k);
  }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Cooling scene", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Particles on the unit line (lattice)", "", n_, &n_,
                              nullptr));
    PetscCall(PetscOptionsReal("-scene_e0", "Initial specific internal energy", "", e0_, &e0_,
                               nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 4, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Cooling: -scene_n %" PetscInt_FMT " must be at least 4", n_);
    PetscCheck(e0_ > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Cooling: -scene_e0 %g must be positive", e0_);
    PetscFunctionReturn(0);
  }

  PetscErrorCode SetPhysics(const HydroOptions &opts) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.cooling_rate > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Cooling: give a cooling rate, e.g. -sph_cooling_rate 100");
    opts_ = opts;
    PetscFunctionReturn(0);
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    PetscCheck(e0_ != opts.cooling_floor, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Cooling: -scene_e0 equals -sph_cooling_floor: nothing would cool");
    PetscCall(GenerateLattice(n_, 1, &s->parts));
    const PetscInt n = s->parts.size();
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.assign(n, e0_);
    s->density.clear();
    for (PetscInt a = 0; a < n; ++a) s->parts.mass[a] = kRho / n;
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    // The rate uses the SPH density, which on the lattice differs from 1 by the kernel sum's
    // bias (~1e-5): the exact solution takes the same density.
    double rho = 0;
    for (double r : v.aux->rho) rho += r;
    rho /= (double)v.aux->rho.size();
    const double exact = CoolingExact(e0_, v.time, rho, opts_);
    double worst = 0, l1 = 0;
    for (double e : *v.energy) {
      worst = std::max(worst, std::fabs(e / exact - 1));
      l1 += std::fabs(e - exact);
    }
    *errors = {{"e_rel", worst}, {"L1(e)", l1 / (double)v.energy->size()}, {"e_exact", exact}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()}, {"scene_n", std::to_string(n_)}, {"scene_e0", ExactText(e0_)}};
  }

 private:
  static constexpr double kRho = 1.0;
  PetscInt n_ = 16;
  double e0_ = 2;
  HydroOptions opts_;
};

}  // namespace

std::unique_ptr<Scene> MakeCooling() { return std::make_unique<CoolingScene>(); }

}  // namespace sphark
