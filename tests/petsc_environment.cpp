// GoogleTest main for sphark tests: PETSc (and so MPI) is initialised once around all tests.
#include <gtest/gtest.h>
#include <petscsys.h>

#include "sphark/startup.hpp"

int main(int argc, char **argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // PETSc must not see GoogleTest's flags; give it only the program name.
  int pargc = 1;
  char **pargv = argv;
  sphark::PrepareSingletonMpi();  // a fast MPI_Init when no launcher started us
  if (PetscInitialize(&pargc, &pargv, nullptr, nullptr)) return 1;
  // Errors inside tests are checked through return codes, not printed tracebacks.
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const int result = RUN_ALL_TESTS();
  PetscPopErrorHandler();
  if (PetscFinalize()) return 1;
  return result;
}
