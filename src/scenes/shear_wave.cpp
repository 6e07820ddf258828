// Viscous decay of a periodic shear wave, 2-D: the verification scene of SPH physical viscosity
// (include/sphark/implicit_physics.hpp; Morris, Fox & Zhu 1997).
//   Periodic unit square, a square lattice of -scene_n particles per side, rho = 1, P = 1
//   (gamma = 5/3), v_x = A sin(k y), v_y = 0, k = 2 pi. The flow is divergence-free and the
//   pressure uniform, so the momentum equation reduces to dv_x/dt = nu d^2 v_x/dy^2, with the
//   exact solution v_x = A exp(-nu k^2 t) sin(k y) (Stokes' first decaying mode; e.g. Landau &
//   Lifshitz, Fluid Mechanics, §24). Hydrodynamics stays on; artificial viscosity and
//   conductivity are off in options/shearwave2d.opts so that nu alone damps the wave.
//   t_end = 1 / (nu k^2) (one e-folding; -ts_max_time overrides).
// Error norms: the mode amplitude M = 2 sum_a m_a v_x,a sin(k y_a) / sum_a m_a (exact on the
// lattice rows), decay_rate_rel = ln(A / M) / (nu k^2 t) - 1, and L1(vx)/A = mean_a |v_x,a -
// A exp(-nu k^2 t) sin(k y_a)| / A.
#include <cmath>
#include <string>

#include "sphark/initial_conditions.hpp"
#include "sphark/scene.hpp"

namespace sphark {
namespace {

class ShearWaveScene : public Scene {
 public:
  const char *name() const override { return "shearwave2d"; }
  double ExpectedParticles() const override { return (double)n_ * n_; }
  double EndTime() const override { return 1 / (nu_ * kK * kK); }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Shear wave scene", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Particles per side of the unit square (lattice)", "",
                              n_, &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_amplitude", "Velocity amplitude A (the sound speed is 1.29)",
                               "", amp_, &amp_, nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Shear wave: -scene_n %" PetscInt_FMT " must be at least 8", n_);
    PetscCheck(amp_ > 0 && amp_ <= 0.1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Shear wave: -scene_amplitude %g must be in (0, 0.1] (subsonic)", amp_);
    PetscFunctionReturn(0);
  }

  PetscErrorCode SetPhysics(const HydroOptions &opts) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.viscosity > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Shear wave: give a kinematic viscosity, e.g. -sph_viscosity 1");
    nu_ = opts.viscosity;
    PetscFunctionReturn(0);
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    PetscCall(GenerateLattice(n_ * n_, 2, &s->parts));
    const PetscInt n = s->parts.size();
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->density.clear();
    const bool ideal = opts.eos == EquationOfState::kIdealGas;
    s->energy.assign(ideal ? n : 0, ideal ? kP / ((opts.gamma - 1) * kRho) : 0.0);
    for (PetscInt a = 0; a < n; ++a) {
      s->parts.mass[a] = kRho / n;
      s->velocity[3 * (size_t)a] = amp_ * std::sin(kK * s->parts.x[3 * (size_t)a + 1]);
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    const PetscInt n = v.parts->size();
    const double exact = amp_ * std::exp(-nu_ * kK * kK * v.time);
    double mode = 0, mass = 0, l1 = 0;
    for (PetscInt a = 0; a < n; ++a) {
      const double m = v.parts->mass[a], s = std::sin(kK * v.parts->x[3 * (size_t)a + 1]);
      const double vx = (*v.velocity)[3 * (size_t)a];
      mode += 2 * m * vx * s;
      mass += m;
      l1 += std::fabs(vx - exact * s);
    }
    mode /= mass;
    const double rate = v.time > 0 ? std::log(amp_ / mode) / (nu_ * kK * kK * v.time) - 1 : 0;
    *errors = {{"mode_amplitude", mode}, {"decay_rate_rel", rate}, {"L1(vx)/A", l1 / n / amp_}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()},
            {"scene_n", std::to_string(n_)},
            {"scene_amplitude", ExactText(amp_)},
            {"scene_nu", ExactText(nu_)}};
  }

 private:
  static constexpr double kRho = 1.0, kP = 1.0, kK = 2 * M_PI;
  PetscInt n_ = 32;
  double amp_ = 1e-2, nu_ = 1;
};

}  // namespace

std::unique_ptr<Scene> MakeShearWave2D() { return std::make_unique<ShearWaveScene>(); }

}  // namespace sphark
