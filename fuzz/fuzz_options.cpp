// libFuzzer harness: the option parsers on arbitrary option strings. The input is inserted into
// PETSc's options database (PetscOptionsInsertString) and read by everything that reads options
// before a run: the -sph_* physics options, the integer-range check of the command line, every
// scene's -scene_* options, the units, and the TS types arkode and cvode (TSSetFromOptions).
// Errors must come back as PETSc error codes; a crash or a sanitizer report is a bug.
//   build-sanitize/fuzz/fuzz_options fuzz/corpus/options -max_total_time=600
#include <petscts.h>

#include <cstdint>
#include <memory>
#include <sstream>
#include <string>

#include "app/cli.hpp"
#include "sphark/hydro.hpp"
#include "sphark/integrators.hpp"
#include "sphark/scene.hpp"
#include "sphark/units.hpp"

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  int argc = 1;
  static char name[] = "fuzz_options", nosig[] = "-no_signal_handler";
  static char *args[] = {name, nosig, nullptr};  // crashes reach libFuzzer, not PETSc's handler
  char **argv = args;
  argc = 2;
  if (PetscInitialize(&argc, &argv, nullptr, nullptr)) return 1;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  return sphark::RegisterTSTypes() ? 1 : 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > 4096) return 0;
  const std::string text(reinterpret_cast<const char *>(data), size);
  if (text.find('\0') != std::string::npos) return 0;
  // No options that make PETSc itself open files, print help or exit.
  for (const char *bad : {"options_file", "help", "-h", "version", "log", "malloc", "info", "trajectory",
                          "history", "on_error", "view", "monitor", "_viewer", "draw", "prefix_push"})
    if (text.find(bad) != std::string::npos) return 0;
  PetscOptionsClear(nullptr);
  if (PetscOptionsInsertString(nullptr, text.c_str())) return 0;
  (void)sphark::cli::CheckIntegerOptions();
  sphark::HydroOptions ho;
  (void)sphark::HydroOptionsFromCommandLine(&ho);
  sphark::UnitSystem units;
  (void)sphark::UnitSystemFromOptions(&units);
  std::stringstream names(sphark::SceneNames());
  std::string scene;
  while (std::getline(names, scene, ',')) {
    while (!scene.empty() && scene[0] == ' ') scene.erase(0, 1);
    std::unique_ptr<sphark::Scene> s;
    if (sphark::SceneCreate(scene.c_str(), &s)) continue;
    (void)s->SetFromOptions();
  }
  for (const char *type : {"arkode", "cvode"}) {
    TS ts;
    if (TSCreate(PETSC_COMM_SELF, &ts)) continue;
    if (!TSSetType(ts, type)) (void)TSSetFromOptions(ts);
    TSDestroy(&ts);
  }
  PetscOptionsClear(nullptr);
  return 0;
}
