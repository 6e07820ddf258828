// Google Benchmark main for sphark benchmarks: PETSc (and so MPI) is initialised around the
// benchmarks, which see their own flags; PETSc sees only the program name.
#include <benchmark/benchmark.h>
#include <petscsys.h>

#include "sphark/startup.hpp"

int main(int argc, char **argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  int pargc = 1;
  char **pargv = argv;
  sphark::PrepareSingletonMpi();  // a fast MPI_Init when no launcher started us
  if (PetscInitialize(&pargc, &pargv, nullptr, nullptr)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return PetscFinalize() ? 1 : 0;
}
