#include "core/atomic_path.hpp"

#include <unistd.h>

#include <atomic>

#include "core/check.hpp"

namespace topocoll::core {

namespace {
std::atomic<unsigned> counter{0};
}

AtomicPath::AtomicPath(const std::filesystem::path& target) : target_(target) {
  TC_REQUIRE(!target.empty() && target.has_filename(), IoError,
             "'" << target.string() << "' is not a file path");
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(counter++);
  temporary_ = target.parent_path() / name;
}

AtomicPath::~AtomicPath() {
  if (!committed_) discard();
}

void AtomicPath::discard() {
  std::error_code ec;
  std::filesystem::remove(temporary_, ec);
}

void AtomicPath::commit() {
  std::error_code ec;
  std::filesystem::rename(temporary_, target_, ec);
  TC_REQUIRE(!ec, IoError,
             "cannot move the finished file onto '" << target_.string() << "': " << ec.message());
  committed_ = true;
}

}  // namespace topocoll::core
