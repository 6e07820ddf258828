// The square test of Saitoh & Makino (2013, ApJ 768, 44, §4.2): a dense square in pressure
// equilibrium with its surroundings, which standard SPH turns into a circle (the spurious
// surface tension at the contact discontinuity) and which artificial conductivity (Price 2008)
// or pressure-based SPH keep square.
//   periodic unit square; rho = 4 in [1/4, 3/4)^2, rho = 1 outside; P = 2.5; v = (vx, 0)
//   (-scene_vx, 0 by default); gamma from -sph_gamma (5/3). Equal masses: a square lattice of
//   spacing dx = 1/n outside (-scene_n, a multiple of 4) and dx/2 inside (n^2 particles in the
//   square, 3 n^2 / 4 outside).
// Error-like diagnostic "edge_rms": the particles of the square's outermost lattice ring start
// at Chebyshev distance d0 = 1/4 - dx/4 from its centre (advected by vx t); edge_rms is the RMS
// over them of (d_a(t) - d0) / d0, d_a = max(|x_a - x_c|, |y_a - y_c|) (minimum image). It is
// 0 initially and grows as the corners round off (a circle through the edge midpoints gives
// about 0.2). "edge_max" is the largest |d_a - d0| / d0; "corner_rel" the mean (d_a - d0)/d0
// of the ring's four corner particles (negative when the corners round off).
#include <algorithm>
#include <cmath>
#include <string>

#include "sphark/scene.hpp"

namespace sphark {
namespace {

class SquareScene : public Scene {
 public:
  const char *name() const override { return "square2d"; }
  double ExpectedParticles() const override { return 2.0 * n_ * n_; }
  double EndTime() const override { return 1.0; }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Square test scene (Saitoh & Makino 2013)", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Outer lattice particles per side (multiple of 4; the square has n^2 particles)", "", n_, &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_vx", "Uniform advection velocity along x", "", vx_, &vx_, nullptr));
    PetscCall(PetscOptionsReal("-scene_p", "Pressure", "", p_, &p_, nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8 && n_ % 4 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-scene_n %" PetscInt_FMT " must be a multiple of 4, at least 8", n_);
    PetscCheck(p_ > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-scene_p must be positive");
    PetscFunctionReturn(0);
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
    const double dx = 1.0 / n_;
    std::vector<double> x;
    for (PetscInt i = 0; i < n_; ++i)  // the square first: indices [0, n^2)
      for (PetscInt j = 0; j < n_; ++j) x.insert(x.end(), {0.25 + (i + 0.5) * dx / 2, 0.25 + (j + 0.5) * dx / 2, 0.0});
    for (PetscInt i = 0; i < n_; ++i)
      for (PetscInt j = 0; j < n_; ++j) {
        const double xi = (i + 0.5) * dx, yj = (j + 0.5) * dx;
        if (xi > 0.25 && xi < 0.75 && yj > 0.25 && yj < 0.75) continue;
        x.insert(x.end(), {xi, yj, 0.0});
      }
    const PetscInt n = (PetscInt)(x.size() / 3);
    p.resize(n);
    p.x = x;
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.resize(n);
    s->density.clear();
    for (PetscInt a = 0; a < n; ++a) {
      p.mass[a] = dx * dx;
      s->velocity[3 * a] = vx_;
      s->energy[a] = p_ / ((opts.gamma - 1) * (a < n_ * n_ ? 4.0 : 1.0));
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    (void)opts;
    const double dx = 1.0 / n_, d0 = 0.25 - dx / 4;
    double xc = 0.5 + vx_ * v.time;
    xc -= std::floor(xc);
    const Box &box = v.parts->box;
    double sum = 0, worst = 0, corner = 0;
    PetscInt count = 0;
    for (PetscInt i = 0; i < n_; ++i)
      for (PetscInt j = 0; j < n_; ++j) {
        if (i != 0 && j != 0 && i != n_ - 1 && j != n_ - 1) continue;
        const PetscInt a = i * n_ + j;
        const double *xa = &v.parts->x[3 * (size_t)a];
        const double d = std::max(std::fabs(box.delta(0, xa[0], xc)), std::fabs(box.delta(1, xa[1], 0.5)));
        const double rel = (d - d0) / d0;
        sum += rel * rel;
        worst = std::max(worst, std::fabs(rel));
        if ((i == 0 || i == n_ - 1) && (j == 0 || j == n_ - 1)) corner += rel / 4;
        ++count;
      }
    *errors = {{"edge_rms", std::sqrt(sum / count)}, {"edge_max", worst}, {"corner_rel", corner}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()}, {"scene_n", std::to_string(n_)},
            {"scene_vx", std::to_string(vx_)}, {"scene_p", std::to_string(p_)},
            {"scene_n_square", std::to_string(n_ * n_)}};
  }

 private:
  PetscInt n_ = 32;
  double vx_ = 0, p_ = 2.5;
};

}  // namespace

std::unique_ptr<Scene> MakeSquare2D() { return std::make_unique<SquareScene>(); }

}  // namespace sphark
