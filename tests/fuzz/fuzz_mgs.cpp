// libFuzzer target over the MGS front end: lexer, parser, checker and lowering to the
// rewrite IR, then the summary of what was lowered. Nothing is run (no Runner).
// The documented exceptions (topocoll::ValueError with SyntaxError, KeyError,
// IndexError, TypeError) are the expected way to refuse an input; anything else
// escapes and is a crash for the fuzzer, as are sanitizer reports, leaks and hangs.
//   scripts/fuzz_mgs.sh [SECONDS] [libFuzzer args]   (builds into build/fuzz)
#include <cstddef>
#include <cstdint>
#include <string>

#include "topocoll/core/error.hpp"
#include "topocoll/lang/program.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const topocoll::lang::Program program =
        topocoll::lang::compile(std::string(reinterpret_cast<const char*>(data), size), "fuzz.mgs");
    const std::string summary = program.describe();
    (void)summary;
  } catch (const topocoll::ValueError& e) {  // SyntaxError and TypeError among them
    (void)e.what();
  } catch (const topocoll::KeyError& e) {
    (void)e.what();
  } catch (const topocoll::IndexError& e) {
    (void)e.what();
  }
  return 0;
}
