// Command-line plumbing shared by the sphark subcommands: short error messages, the check for
// misspelled options, and the top-level usage text.
#pragma once

#include <petscsys.h>

#include <string>

namespace sphark::cli {

// Prints PETSc errors as one line "sphark: error: <message>" (the traceback only with
// -sph_traceback), so users see what is wrong and what to do.
PetscErrorCode InstallErrorHandler();

// Errors if any option on the command line (or in an options file) was never read: a typo such
// as -density_kn would otherwise be silently ignored. Call once all options have been read.
PetscErrorCode CheckUnusedOptions();

// Errors if an option's value is an integer outside this build's PetscInt range (32 bits: PETSc
// would wrap -ic_n 4294967306 to 10). Call before the options are read.
PetscErrorCode CheckIntegerOptions();

// While capturing, the first error message is kept (CapturedError) instead of printed, so that
// the caller can replace it with a diagnosis; EndCapture prints nothing either.
void BeginCapture();
std::string EndCapture();

// True when -help (or -h) was given.
bool HelpRequested();

}  // namespace sphark::cli
