// The command that resumes an interrupted run: this process's own command line with its -i and
// -restart replaced by -restart CHECKPOINT, run from the same folder.
#pragma once

#include <string>

namespace sphark::cli {

std::string ResumeCommand(const std::string &checkpoint);

}  // namespace sphark::cli
