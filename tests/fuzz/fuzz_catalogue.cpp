// Surface 8: a catalogue file (layouts/*.json) as read_catalogue_entry reads it: the bytes are
// written to a file in a private temporary folder and read back, as read_catalogue and
// resolve_layout do for every entry.
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "fuzz_common.hpp"
#include "pupilxt/catalogue.hpp"

using namespace pupilxt;

namespace {
std::filesystem::path entry_file;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  entry_file = std::filesystem::temp_directory_path() / ("pupilxt-fuzz-catalogue-" + std::to_string(getpid()));
  std::filesystem::create_directories(entry_file);
  entry_file /= "entry.json";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(entry_file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  fuzz::expect_input_errors_only([&] {
    const CatalogueEntry entry = read_catalogue_entry(entry_file);
    fuzz::exercise_layout(entry.layout);
  });
  return 0;
}
