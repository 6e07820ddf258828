// Process start-up before MPI_Init (see include/sphark/startup.hpp).
#include "sphark/startup.hpp"

#include <ftw.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace sphark {

namespace {

// The session directory made for this process, removed at exit.
std::string g_session_base;

void RemoveSessionBase() {
  if (g_session_base.empty()) return;
  // Open MPI removes its own session directory at MPI_Finalize; remove what is left (nothing,
  // normally, but the folder itself), deepest entries first.
  nftw(g_session_base.c_str(),
       [](const char *path, const struct stat *, int, struct FTW *) { return std::remove(path); }, 16,
       FTW_DEPTH | FTW_PHYS);
}

}  // namespace

void PrepareSingletonMpi() {
  // Rank variables of Open MPI's and MPICH's launchers, PMIx and PMI (Slurm's srun among them).
  for (const char *launched : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(launched)) return;
  if (std::getenv("OMPI_MCA_ess_singleton_isolated")) return;  // the user has chosen
  // Isolated singletons all name their session directory alike (job family 0) and remove it at
  // exit, so concurrent runs would pull it from under each other: give this one its own.
  const char *tmp = std::getenv("TMPDIR");
  std::string base = std::string(tmp && *tmp ? tmp : "/tmp") + "/sphark-mpi-XXXXXX";
  if (!mkdtemp(base.data())) return;  // no private folder: keep Open MPI's default start-up
  g_session_base = base;
  std::atexit(RemoveSessionBase);
  setenv("OMPI_MCA_orte_tmpdir_base", base.c_str(), 1);
  setenv("OMPI_MCA_ess_singleton_isolated", "1", 1);  // no runtime daemon (no MPI_Comm_spawn)
  setenv("OMPI_MCA_pml", "ob1", 0);                    // shared-memory/self transports, no UCX
}

}  // namespace sphark
