// sphark/units.hpp — the unit system a run's numbers are in, as SWIFT records it in snapshots.
//
// sphark's equations are unit-free; the unit system says what one code unit of mass, length,
// time, current and temperature is in cgs, so that readers (yt, swiftsimio) attach physical
// units to the data (SWIFT's `Units` group, "Unit mass in cgs (U_M)" ...; SWIFT's
// InternalUnitSystem parameters). Chosen with -units NAME and the -units_*_in_cgs overrides.
#pragma once

#include <petscsys.h>

#include <string>

namespace sphark {

struct UnitSystem {
  std::string name = "cgs";  // cgs, si, galactic, or custom
  double mass = 1;           // grams per code unit of mass
  double length = 1;         // centimetres per code unit of length
  double time = 1;           // seconds per code unit of time
  double current = 1;        // amperes per code unit of current
  double temperature = 1;    // kelvin per code unit of temperature
};

// Powers of the base units a quantity carries: mass^m length^l time^t (SWIFT's "U_M exponent",
// "U_L exponent", "U_t exponent"; current and temperature do not occur in sphark's fields).
struct UnitExponents {
  double mass = 0, length = 0, time = 0;
  bool dimensionless() const { return mass == 0 && length == 0 && time == 0; }
};

// cgs value of one code unit of a quantity with these exponents.
double CgsFactor(const UnitSystem &u, const UnitExponents &e);
// The factor and unit expression as SWIFT writes "Expression for physical CGS units":
// e.g. "1.00000e+05 [ cm s^-1 ]".
std::string CgsExpression(const UnitSystem &u, const UnitExponents &e);

// Reads -units cgs|si|galactic (default cgs: 1 g, 1 cm, 1 s) and the overrides
// -units_mass_in_cgs, -units_length_in_cgs, -units_velocity_in_cgs, -units_current_in_cgs,
// -units_temperature_in_cgs (time = length / velocity, as in SWIFT). Listed by -help.
PetscErrorCode UnitSystemFromOptions(UnitSystem *u);

}  // namespace sphark
