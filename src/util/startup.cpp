// Process start-up before MPI_Init (see include/sphark/startup.hpp).
#include "sphark/startup.hpp"

#include <cstdlib>
#include <initializer_list>

namespace sphark {

void PrepareSingletonMpi() {
  // Rank variables of Open MPI's and MPICH's launchers, PMIx and PMI (Slurm's srun among them).
  for (const char *launched : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(launched)) return;
  setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);  // no runtime daemon (no MPI_Comm_spawn)
  setenv("OMPI_MCA_pml", "ob1", 0);                    // shared-memory/self transports, no UCX
}

}  // namespace sphark
