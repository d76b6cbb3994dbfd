// main() of the AFL++ targets: reads one input (the file named by argv[1], else stdin) and hands it
// to the target's LLVMFuzzerTestOneInput, as LLVM's StandaloneFuzzTargetMain does. AFL++'s
// libAFLDriver.a needs the runtime of its GCC plugin or clang pass; Debian 12's afl-g++ only has
// the assembler instrumentation (afl-as), whose fork server forks before every input.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  std::FILE* in = argc > 1 ? std::fopen(argv[1], "rb") : stdin;
  if (!in) return 2;
  std::vector<uint8_t> data;
  uint8_t buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, in)) > 0;) data.insert(data.end(), buf, buf + n);
  if (in != stdin) std::fclose(in);
  return LLVMFuzzerTestOneInput(data.data(), data.size());
}
