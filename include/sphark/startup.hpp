// sphark/startup.hpp — process start-up: what to do before PetscInitialize.
#pragma once

namespace sphark {

// Call before PetscInitialize (MPI_Init). If this process was not started by an MPI launcher
// (mpiexec, srun: none of their rank variables is set), it runs as an MPI singleton, and
// Open MPI then spends most of a second on what only matters between processes: starting its
// runtime daemon for dynamic process management, and selecting the UCX messaging layer. This
// tells it to skip both (OMPI_MCA_ess_singleton_isolated=1, OMPI_MCA_pml=ob1), which brings
// MPI_Init from ~0.8 s to ~0.1 s on a small machine. Isolated singletons would share one session
// directory, so the process gets a private one (OMPI_MCA_orte_tmpdir_base, a new folder under
// $TMPDIR or /tmp, removed at exit). A choice the user has made in the environment is kept, and
// other MPI implementations ignore these variables. Launched processes are left alone.
void PrepareSingletonMpi();

}  // namespace sphark
