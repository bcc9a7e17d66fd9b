#include "core/atomic_path.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>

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

namespace {
/// The pid in a temporary's name ".<file>.tmp-<pid>-<n>", or 0.
pid_t pid_in(const std::string& name, const std::string& prefix) {
  if (name.rfind(prefix, 0) != 0) return 0;
  const std::string rest = name.substr(prefix.size());
  const auto dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos) return 0;
  pid_t pid = 0;
  for (char ch : rest.substr(0, dash)) {
    if (ch < '0' || ch > '9') return 0;
    pid = pid * 10 + (ch - '0');
  }
  return pid;
}
}  // namespace

int AtomicPath::remove_stale(const std::filesystem::path& target) {
  const std::string prefix = "." + target.filename().string() + ".tmp-";
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  int removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const pid_t pid = pid_in(entry.path().filename().string(), prefix);
    // kill(pid, 0) fails with ESRCH only when no such process exists.
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH && std::filesystem::remove(entry.path(), ec))
      ++removed;
  }
  return removed;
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
