// The resume command (see resume.hpp), shell-quoted so that it can be pasted as printed.
#include "app/resume.hpp"

#include <petscsys.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

namespace sphark::cli {
namespace {

std::string Quote(const std::string &arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789_-+=./:,@%") == std::string::npos)
    return arg;
  std::string q = "'";
  for (char ch : arg) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// Options that take a value and are replaced in the resume command.
bool Replaced(const char *arg) {
  return !std::strcmp(arg, "-i") || !std::strcmp(arg, "-restart");
}

}  // namespace

std::string ResumeCommand(const std::string &checkpoint) {
  int argc = 0;
  char **argv = nullptr;
  if (PetscGetArgs(&argc, &argv) || argc < 1) return "sphark run -restart " + Quote(checkpoint);
  std::string cmd = Quote(argv[0]) + " run";  // PETSc's argv lacks the command word
  for (int i = 1; i < argc; ++i) {
    if (Replaced(argv[i])) {
      ++i;  // and its value
      continue;
    }
    cmd += " " + Quote(argv[i]);
  }
  cmd += " -restart " + Quote(checkpoint);
  std::error_code ec;
  const std::string here = std::filesystem::current_path(ec).string();
  return ec ? cmd : "cd " + Quote(here) + " && " + cmd;
}

}  // namespace sphark::cli
