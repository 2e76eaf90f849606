// A fuzz target without libFuzzer, for the ordinary build and CI (tools/fuzz.sh needs clang): calls
// the target's LLVMFuzzerInitialize when it has one, then LLVMFuzzerTestOneInput on every file of
// the folders and files given, and on near neighbours of each: cut to a few lengths and with a few
// bytes flipped, chosen deterministically so that a failure is reproducible. The `fuzz` ctests run
// it over each target's seeds and the inputs of the crashes fuzzing found
// (tools/fuzz/corpus/<target>/), so every crash stays a regression test where no fuzzer runs.
// A crash or sanitizer report ends the process (the test fails); exit 2 for a path that is missing.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace {

namespace fs = std::filesystem;

void run(const std::string& bytes) {
  // A copy of exactly `size` bytes on the heap, so that a read past the end is past an allocation.
  std::vector<uint8_t> copy(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(copy.data(), copy.size());
}

// The input, cut to 4 lengths, and with one byte flipped at 8 places; returns the runs made (13).
size_t run_with_neighbours(const std::string& bytes) {
  size_t runs = 0;
  const auto once = [&runs](const std::string& input) {
    run(input);
    ++runs;
  };
  once(bytes);
  for (const size_t length :
       {size_t{0}, bytes.size() / 3, bytes.size() / 2, bytes.size() - std::min<size_t>(bytes.size(), 1)}) {
    once(bytes.substr(0, length));
  }
  if (bytes.empty()) return runs;
  for (uint64_t k = 1; k <= 8; ++k) {
    std::string flipped = bytes;
    const size_t at = static_cast<size_t>((k * 2654435761u) % bytes.size());
    flipped[at] = static_cast<char>(flipped[at] ^ static_cast<char>(0xA5 >> (k % 4)));
    once(flipped);
  }
  return runs;
}

}  // namespace

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path path = argv[i];
    std::error_code error;
    if (fs::is_directory(path, error)) {
      for (const auto& entry : fs::directory_iterator(path)) {
        if (entry.is_regular_file()) inputs.push_back(entry.path());
      }
    } else if (fs::is_regular_file(path, error)) {
      inputs.push_back(path);
    } else {
      std::fprintf(stderr, "%s: no such file or folder: %s\n", argv[0], path.c_str());
      return 2;
    }
  }
  std::sort(inputs.begin(), inputs.end());
  size_t runs = 0;
  for (const fs::path& input : inputs) {
    std::ifstream in(input, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    runs += run_with_neighbours(bytes);
  }
  std::printf("%s: %zu inputs, %zu runs, no crash\n", argv[0], inputs.size(), runs);
  return inputs.empty() ? 2 : 0;
}
