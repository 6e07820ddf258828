// The library's version (include/sphark/version.hpp).
#include "sphark/version.hpp"

#include <petscversion.h>
#include <sundials/sundials_config.h>

#define SPHARK_STR2(x) #x
#define SPHARK_STR(x) SPHARK_STR2(x)

namespace sphark {

const char *Version() { return SPHARK_VERSION; }

const char *VersionLine() {
  return "sphark " SPHARK_VERSION " (PETSc " SPHARK_STR(PETSC_VERSION_MAJOR) "." SPHARK_STR(
      PETSC_VERSION_MINOR) "." SPHARK_STR(PETSC_VERSION_SUBMINOR) ", SUNDIALS " SUNDIALS_VERSION ")";
}

}  // namespace sphark
