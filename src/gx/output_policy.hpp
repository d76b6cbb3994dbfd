// One output-path policy for every tool (docs/architecture.md, "Outputs"):
//  - an output never overwrites an input: the same file by any name (symlinks, "./", hard links:
//    device + inode) is refused with UsageError (exit 2) before any work;
//  - an output folder that is replaced as a whole (compare -o DIR) may not hold an input;
//  - two outputs of one command may not be the same file.
// Checked in main() right after parsing, with every input and output of the command line.
#pragma once
#include <string>
#include <vector>

namespace gx {

struct OutputCheck {
  std::vector<std::string> inputs;   // files read (patterns and "-" are skipped)
  std::vector<std::string> outputs;  // files written (empty strings and "-" are skipped)
  std::vector<std::string> folders;  // output folders replaced as a whole
};

// Throws UsageError naming both paths when an output is an input, a folder holds an input, or two
// outputs are one file.
void check_outputs(const OutputCheck& check);

// True when a and b name the same existing file (device and inode), or resolve to the same path.
bool same_file(const std::string& a, const std::string& b);

}  // namespace gx
