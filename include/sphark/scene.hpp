// sphark/scene.hpp — a scene: initial conditions, physics defaults and the exact solution it is
// scored against. Scenes register under a name (-scene NAME) and read their own -scene_*
// options; options/<scene>.opts holds a scene's full set of options.
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sphark/hydro.hpp"
#include "sphark/particles.hpp"
#include "sphark/snapshot.hpp"

namespace sphark {

// The initial state of a hydrodynamics run (outside the state vector's packing).
struct HydroInitialState {
  ParticleSet parts;             // positions, masses, IDs, box
  std::vector<double> velocity;  // 3 per particle
  std::vector<double> energy;    // specific internal energy (ideal gas)
  std::vector<double> density;   // initial density for the continuity equation; empty: summation
};

// The state at a time, as monitors and error norms see it.
struct HydroSnapshotView {
  double time;
  const ParticleSet *parts;          // positions (wrapped into the box), masses
  const std::vector<double> *velocity;  // 3 per particle
  const HydroAuxiliaries *aux;       // h, rho, P, c
  const std::vector<double> *energy; // specific internal energy (empty if isothermal)
  // The switches' coefficients in Y (null or empty without the switch): the viscosity alpha
  // (-sph_av_switch cullen-dehnen) and the conductivity alpha_u (-sph_ac_switch sphenix).
  const std::vector<double> *alpha = nullptr, *alpha_u = nullptr;
};

class Scene {
 public:
  virtual ~Scene() = default;
  virtual const char *name() const = 0;
  // Reads the scene's -scene_* options (listed by -help).
  virtual PetscErrorCode SetFromOptions() = 0;
  // Takes the physics settings the exact solution depends on (e.g. a conductivity); called
  // before EndTime, Initialise and Errors, also when a run restarts from a snapshot.
  virtual PetscErrorCode SetPhysics(const HydroOptions &opts) {
    (void)opts;
    return 0;
  }
  // About how many particles Initialise will make with the options read (0: unknown), so that
  // the memory a run needs is checked before anything is allocated.
  virtual double ExpectedParticles() const { return 0; }
  // The time the scene runs to unless -ts_max_time says otherwise.
  virtual double EndTime() const = 0;
  // Builds the initial state for the given physics.
  virtual PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *state) = 0;
  // Error norms against the exact solution at the view's time, printed; the names and values
  // are returned for the caller (e.g. {"L1(rho)", 3.1e-3}). Scenes without one return none.
  virtual PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &view,
                                std::vector<std::pair<std::string, double>> *errors) {
    errors->clear();
    (void)opts;
    (void)view;
    return 0;
  }
  // The scene's settings, stored in snapshots for plot scripts.
  virtual SnapshotParameters Parameters() const = 0;
};

// Noisy initial conditions (-scene_jitter F): moves every particle by a uniform random offset of
// up to +-F/2 of its nearest-neighbour distance per axis (wrapped into periodic boxes, kept in
// open ones); F in [0, 0.5). The same seed gives the same set (src/scenes/jitter.cpp).
PetscErrorCode JitterParticles(double fraction, std::uint64_t seed, ParticleSet *parts);

// Creates the scene registered as `name`; errors listing the known scenes otherwise.
PetscErrorCode SceneCreate(const char *name, std::unique_ptr<Scene> *scene);
// Names of the registered scenes, comma-separated.
std::string SceneNames();

}  // namespace sphark
