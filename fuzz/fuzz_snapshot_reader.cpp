// libFuzzer harness: the snapshot reader on arbitrary bytes. The input is written to a file and
// read as `sphark run -i` and `sphark density -i` read it (SnapshotRead, HydroInitialStateRead
// for an ideal gas and the continuity equation, the restart record and a checkpoint's state).
// Any error must come back as a PETSc error code; a crash, a sanitizer report or a hang is a bug.
//   build-sanitize/fuzz/fuzz_snapshot_reader fuzz/corpus/snapshot_reader -max_total_time=600
#include <petscsys.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "sphark/checkpoint.hpp"
#include "sphark/hydro_snapshot.hpp"

namespace {
std::string g_path;
}

// A damaged file can make HDF5's metadata cache ask malloc for absurd sizes (a fuzzed header asked
// for 0xb000000000 bytes in H5C_protect); malloc then returns NULL and HDF5 reports an error, as
// the release build does. ASan's default treats such a request as fatal: let it return NULL too.
extern "C" const char *__asan_default_options() { return "allocator_may_return_null=1:detect_leaks=0"; }

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  int argc = 1;
  static char name[] = "fuzz_snapshot_reader", nosig[] = "-no_signal_handler";
  static char *args[] = {name, nosig, nullptr};  // crashes reach libFuzzer, not PETSc's handler
  char **argv = args;
  argc = 2;
  if (PetscInitialize(&argc, &argv, nullptr, nullptr)) return 1;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);  // errors are expected, silently
  g_path = "/tmp/sphark_fuzz_snapshot_" + std::to_string((long)getpid()) + ".hdf5";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  FILE *f = std::fopen(g_path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  sphark::ParticleSet parts;
  (void)sphark::SnapshotRead(g_path, true, &parts);
  for (int continuity = 0; continuity < 2; ++continuity) {
    sphark::HydroOptions opts;
    opts.density = continuity ? sphark::DensityMethod::kContinuity : sphark::DensityMethod::kSummation;
    sphark::HydroInitialState state;
    if (sphark::HydroInitialStateRead(g_path, opts, &state)) continue;
    std::vector<double> y;
    bool found;
    (void)sphark::CheckpointReadState(g_path, state.parts.size(), 4, &y, &found);
  }
  sphark::RunPosition pos;
  bool found;
  (void)sphark::RunPositionRead(g_path, &pos, &found);
  std::remove(g_path.c_str());
  return 0;
}
