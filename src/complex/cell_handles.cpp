#include "complex/cell_handles.hpp"

#include <atomic>
#include <vector>

namespace topocoll::detail {

namespace {
std::atomic<std::uint64_t> next_key{1};
}  // namespace

std::uint64_t CellHandles::key(int d, Index id) {
  const std::lock_guard lock(mutex_);
  Table& t = tables_[static_cast<std::size_t>(d)];
  const auto [it, inserted] = t.key_of.try_emplace(id, 0);
  if (inserted) {
    it->second = next_key.fetch_add(1, std::memory_order_relaxed);
    t.id_of.emplace(it->second, id);
  }
  return it->second;
}

std::optional<Index> CellHandles::find(int d, std::uint64_t key) const {
  const std::lock_guard lock(mutex_);
  const Table& t = tables_[static_cast<std::size_t>(d)];
  const auto it = t.id_of.find(key);
  if (it == t.id_of.end()) return std::nullopt;
  return it->second;
}

void CellHandles::follow(int d, std::span<const Index> gone, std::span<const std::pair<Index, Index>> moves) {
  const std::lock_guard lock(mutex_);
  Table& t = tables_[static_cast<std::size_t>(d)];
  if (t.key_of.empty()) return;
  for (Index x : gone)
    if (const auto it = t.key_of.find(x); it != t.key_of.end()) {
      t.id_of.erase(it->second);
      t.key_of.erase(it);
    }
  // A move's target is a freed id and its source a live one, so no key is read after
  // it was moved; the keys are still collected first so that this does not depend on
  // the order of the moves.
  std::vector<std::pair<std::uint64_t, Index>> moved;
  for (const auto& [from, to] : moves)
    if (const auto it = t.key_of.find(from); it != t.key_of.end()) {
      moved.emplace_back(it->second, to);
      t.key_of.erase(it);
    }
  for (const auto& [key, to] : moved) {
    t.key_of[to] = key;
    t.id_of[key] = to;
  }
}

std::unique_ptr<CellHandles> CellHandles::clone() const {
  const std::lock_guard lock(mutex_);
  auto out = std::make_unique<CellHandles>();
  out->tables_ = tables_;
  return out;
}

}  // namespace topocoll::detail
