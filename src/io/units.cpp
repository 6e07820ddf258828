// The unit system of a run (see include/sphark/units.hpp). Named systems: cgs (1 g, 1 cm, 1 s),
// si (1 kg, 1 m, 1 s) and galactic, GADGET-2's default (10^10 solar masses, 1 kpc, 1 km/s;
// Springel 2005, MNRAS 364, 1105, user guide §3.3), with the constants of SWIFT's
// physical_constants_cgs.h (solar mass 1.98841e33 g, parsec 3.08567758149e18 cm).
#include "sphark/units.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace sphark {
namespace {

struct NamedSystem {
  const char *name;
  double mass, length, velocity;  // cgs; time = length / velocity
};
constexpr NamedSystem kSystems[] = {
    {"cgs", 1.0, 1.0, 1.0},
    {"si", 1e3, 1e2, 1e2},
    {"galactic", 1.98841e43, 3.08567758149e21, 1e5},
};
constexpr const char *kSystemNames[] = {"cgs", "si", "galactic"};

}  // namespace

double CgsFactor(const UnitSystem &u, const UnitExponents &e) {
  return std::pow(u.mass, e.mass) * std::pow(u.length, e.length) * std::pow(u.time, e.time);
}

std::string CgsExpression(const UnitSystem &u, const UnitExponents &e) {
  char buf[160];
  std::string units;
  auto term = [&](const char *symbol, double power) {
    if (power == 0) return;
    char t[32];
    if (power == 1) std::snprintf(t, sizeof(t), "%s ", symbol);
    else std::snprintf(t, sizeof(t), "%s^%g ", symbol, power);
    units += t;
  };
  term("g", e.mass);
  term("cm", e.length);
  term("s", e.time);
  std::snprintf(buf, sizeof(buf), "%.5e [ %s]", CgsFactor(u, e), units.c_str());
  return buf;
}

PetscErrorCode UnitSystemFromOptions(UnitSystem *u) {
  PetscFunctionBeginUser;
  PetscInt which = 0;
  double velocity = 1;
  PetscBool set_m, set_l, set_v, set_i, set_t;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Unit system of the snapshots (SWIFT Units group)",
                    "units");
  PetscCall(PetscOptionsEList("-units", "Unit system: cgs (1 g, 1 cm, 1 s), si (1 kg, 1 m, 1 s), "
                              "galactic (1e10 Msun, 1 kpc, 1 km/s)", "", kSystemNames, 3,
                              kSystemNames[0], &which, nullptr));
  const NamedSystem &s = kSystems[which];
  u->name = s.name;
  u->mass = s.mass;
  u->length = s.length;
  velocity = s.velocity;
  u->current = 1;
  u->temperature = 1;
  PetscCall(PetscOptionsReal("-units_mass_in_cgs", "Grams per code unit of mass", "", u->mass, &u->mass, &set_m));
  PetscCall(PetscOptionsReal("-units_length_in_cgs", "Centimetres per code unit of length", "", u->length, &u->length, &set_l));
  PetscCall(PetscOptionsReal("-units_velocity_in_cgs", "cm/s per code unit of velocity (time unit = length / velocity)", "", velocity, &velocity, &set_v));
  PetscCall(PetscOptionsReal("-units_current_in_cgs", "Amperes per code unit of current", "", u->current, &u->current, &set_i));
  PetscCall(PetscOptionsReal("-units_temperature_in_cgs", "Kelvin per code unit of temperature", "", u->temperature, &u->temperature, &set_t));
  PetscOptionsEnd();
  for (double x : {u->mass, u->length, velocity, u->current, u->temperature})
    PetscCheck(x > 0 && std::isfinite(x), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "A -units_*_in_cgs value is %g: unit sizes must be positive and finite", x);
  u->time = u->length / velocity;
  if (set_m || set_l || set_v || set_i || set_t) u->name = "custom";
  PetscFunctionReturn(0);
}

}  // namespace sphark
