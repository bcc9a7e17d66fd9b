#pragma once
// Writes go to a hidden temporary file next to the target and are renamed into
// place when complete (rename is atomic within a directory on POSIX).
#include <filesystem>
#include <string>

namespace topocoll::core {

class AtomicPath {
 public:
  explicit AtomicPath(const std::filesystem::path& target);
  ~AtomicPath();  // removes the temporary file unless committed
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;

  const std::filesystem::path& temporary() const { return temporary_; }
  const std::filesystem::path& target() const { return target_; }
  /// Renames the temporary file onto the target; throws IoError on failure.
  void commit();
  /// Removes the temporary file now.
  void discard();
  /// Removes the temporaries of `target` that processes no longer running left
  /// (a killed run's), and returns how many.
  static int remove_stale(const std::filesystem::path& target);

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  bool committed_ = false;
};

}  // namespace topocoll::core
