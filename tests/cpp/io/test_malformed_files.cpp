// The file fuzzer's regression corpus (tests/python/corpus/files, written by
// bench/fuzz_files.py --write-corpus) through the C++ readers: every file loads into a
// valid complex or throws IoError, and no HDF5 object stays open after either. Under
// the sanitizer job this is also the loader's leak check (LeakSanitizer is on for
// ctest, off for the Python tests).
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "topocoll/complex/complex.hpp"
#include "topocoll/io/mesh_text.hpp"
#include "topocoll/io/state.hpp"

using namespace topocoll;
namespace fs = std::filesystem;

namespace {

/// Loads one file; "" when it loaded into a valid complex or was refused with IoError,
/// else what went wrong.
std::string problem_loading(const fs::path& p) {
  try {
    const Complex c = is_mesh_text(p) ? read_mesh_text(p) : load(p);
    return c.is_valid() ? "" : "loaded an invalid complex: " + c.validation_report();
  } catch (const IoError& e) {
    const std::string what = e.what();
    return what.find(p.string()) == std::string::npos ? "an error that does not name the file: " + what : "";
  } catch (const std::exception& e) {
    return std::string("an exception other than IoError: ") + e.what();
  }
}

}  // namespace

TEST_CASE("every file of the malformed-file corpus loads validly or throws IoError, leaving nothing open") {
  const fs::path corpus = TOPOCOLL_FILE_CORPUS;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(corpus)) {
    const fs::path p = entry.path();
    if (p.extension() != ".h5" && !is_mesh_text(p)) continue;
    ++files;
    INFO(p.filename().string());
    CHECK(problem_loading(p) == "");
    CHECK(H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_ALL) == 0);
  }
  CHECK(files >= 200);
}
