// Diffusion of a Gaussian temperature pulse in a static uniform medium (1-D line, 2-D square):
// the verification scene of SPH heat conduction (include/sphark/implicit_physics.hpp) and the
// problem of the IMEX benchmark (bench/imex.py).
//   Periodic unit box, a lattice of -scene_n particles per side, rho = 1, at rest, with
//   -sph_static (no hydrodynamic forces: the pulse's pressure would otherwise drive sound
//   waves). e(x, 0) = e0 + A exp(-|x - x_c|^2 / (2 sigma0^2)), x_c the box centre.
//   Exact solution of de/dt = chi lap e, chi = kappa / rho (heat equation; Carslaw & Jaeger
//   1959, §10.2), summed over the periodic images n:
//     e(x, t) = e0 + A (sigma0^2 / sigma^2)^(d/2) sum_n exp(-|x - x_c - n|^2 / (2 sigma^2)),
//     sigma^2 = sigma0^2 + 2 chi t.
//   t_end: the pulse's variance quadruples, sigma(t_end) = 2 sigma0, t_end = 3 sigma0^2/(2 chi).
// Error norms, normalised by A: L1(e)/A = mean_a |e_a - e(x_a, t)| / A and the peak's relative
// error peak_rel = (max_a e_a - e0) / (max_a e(x_a, t) - e0) - 1.
#include <algorithm>
#include <cmath>
#include <string>

#include "sphark/initial_conditions.hpp"
#include "sphark/scene.hpp"

namespace sphark {
namespace {

class DiffusionScene : public Scene {
 public:
  explicit DiffusionScene(int dim) : dim_(dim), n_(dim == 1 ? 200 : 48) {}
  const char *name() const override { return dim_ == 1 ? "diffusion1d" : "diffusion2d"; }
  double ExpectedParticles() const override { return std::pow((double)n_, dim_); }
  double EndTime() const override { return 1.5 * sigma0_ * sigma0_ / chi_; }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Gaussian diffusion scene", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Particles per side of the unit box (lattice)", "", n_,
                              &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_sigma", "Initial width sigma0 of the pulse", "", sigma0_,
                               &sigma0_, nullptr));
    PetscCall(PetscOptionsReal("-scene_amplitude", "Pulse amplitude A in e", "", amp_, &amp_,
                               nullptr));
    PetscCall(PetscOptionsReal("-scene_e0", "Background specific internal energy e0", "", e0_,
                               &e0_, nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Diffusion: -scene_n %" PetscInt_FMT " must be at least 8", n_);
    PetscCheck(sigma0_ > 0 && sigma0_ <= 0.15, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Diffusion: -scene_sigma %g must be in (0, 0.15] (the pulse must fit the box)",
               sigma0_);
    PetscCheck(amp_ > 0 && e0_ > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "Diffusion: -scene_amplitude and -scene_e0 must be positive");
    PetscFunctionReturn(0);
  }

  PetscErrorCode SetPhysics(const HydroOptions &opts) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.conductivity > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Diffusion: give a conductivity, e.g. -sph_conductivity 0.01");
    chi_ = opts.conductivity / kRho;
    PetscFunctionReturn(0);
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.static_medium, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Diffusion: needs -sph_static (a static medium; the pulse's pressure gradient would "
               "drive sound waves the exact solution does not have)");
    PetscCheck(opts.eos == EquationOfState::kIdealGas, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "Diffusion: needs -sph_eos ideal (conduction acts on the internal energy)");
    PetscInt total = n_;
    for (int k = 1; k < dim_; ++k) total *= n_;
    PetscCall(GenerateLattice(total, dim_, &s->parts));
    const PetscInt n = s->parts.size();
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.resize(n);
    s->density.clear();
    for (PetscInt a = 0; a < n; ++a) {
      s->parts.mass[a] = kRho / n;
      s->energy[a] = Exact(&s->parts.x[3 * (size_t)a], 0);
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    const PetscInt n = v.parts->size();
    double l1 = 0, peak = -INFINITY, exact_peak = -INFINITY;
    for (PetscInt a = 0; a < n; ++a) {
      const double e = (*v.energy)[a], exact = Exact(&v.parts->x[3 * (size_t)a], v.time);
      l1 += std::fabs(e - exact);
      peak = std::max(peak, e);
      exact_peak = std::max(exact_peak, exact);
    }
    *errors = {{"L1(e)/A", l1 / n / amp_}, {"peak_rel", (peak - e0_) / (exact_peak - e0_) - 1}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()},
            {"scene_n", std::to_string(n_)},
            {"scene_sigma", ExactText(sigma0_)},
            {"scene_amplitude", ExactText(amp_)},
            {"scene_e0", ExactText(e0_)},
            {"scene_chi", ExactText(chi_)}};
  }

 private:
  // The exact e at position x (3 values) and time t, with the periodic images.
  double Exact(const double *x, double t) const {
    const double s2 = sigma0_ * sigma0_ + 2 * chi_ * t;
    double sum = 1;
    for (int k = 0; k < dim_; ++k) {  // the Gaussian factorises over the axes
      double axis = 0;
      for (int image = -3; image <= 3; ++image) {
        const double dx = x[k] - 0.5 - image;
        axis += std::exp(-dx * dx / (2 * s2));
      }
      sum *= axis;
    }
    return e0_ + amp_ * std::pow(sigma0_ * sigma0_ / s2, 0.5 * dim_) * sum;
  }

  static constexpr double kRho = 1.0;
  int dim_;
  PetscInt n_;
  double sigma0_ = 0.05, amp_ = 1, e0_ = 1, chi_ = 1;
};

}  // namespace

std::unique_ptr<Scene> MakeDiffusion1D() { return std::make_unique<DiffusionScene>(1); }
std::unique_ptr<Scene> MakeDiffusion2D() { return std::make_unique<DiffusionScene>(2); }

}  // namespace sphark
