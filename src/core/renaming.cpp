#include "topocoll/core/renaming.hpp"

#include <algorithm>

#include "core/check.hpp"

namespace topocoll {

Renaming::Renaming(const Counts& before, const Counts& after,
                   std::array<std::vector<Change>, max_dimension + 1> changes)
    : before_(before), after_(after), changes_(std::move(changes)) {
  for (int d = 0; d <= max_dimension; ++d) {
    const auto& c = changes_[static_cast<std::size_t>(d)];
    for (std::size_t k = 0; k < c.size(); ++k) {
      TC_REQUIRE(c[k].from >= 0 && (k == 0 || c[k - 1].from < c[k].from), ValueError,
                 "Renaming: the changes of dimension " << d << " are not sorted by their old ids");
      TC_REQUIRE(c[k].to >= -1 && c[k].to < after[static_cast<std::size_t>(d)], ValueError,
                 "Renaming: " << d << "-cell " << c[k].from << " is renamed " << c[k].to << ", out of range");
    }
  }
}

Index Renaming::operator()(int d, Index id) const {
  TC_REQUIRE(d >= 0 && d <= max_dimension, IndexError, "Renaming: dimension " << d << " is not in 0..3");
  const auto& c = changes_[static_cast<std::size_t>(d)];
  const auto it =
      std::lower_bound(c.begin(), c.end(), id, [](const Change& x, Index v) { return x.from < v; });
  if (it != c.end() && it->from == id) return it->to;
  return id >= 0 && id < after_[static_cast<std::size_t>(d)] ? id : -1;
}

bool Renaming::identity() const {
  if (before_ != after_) return false;
  return std::all_of(changes_.begin(), changes_.end(), [](const auto& c) { return c.empty(); });
}

std::vector<Index> Renaming::table(int d) const {
  std::vector<Index> out(static_cast<std::size_t>(before_[static_cast<std::size_t>(d)]));
  for (std::size_t x = 0; x < out.size(); ++x) out[x] = static_cast<Index>(x);
  for (const Change& c : changes_[static_cast<std::size_t>(d)])
    if (static_cast<std::size_t>(c.from) < out.size()) out[static_cast<std::size_t>(c.from)] = c.to;
  return out;
}

Renumbering Renaming::tables() const {
  Renumbering out;
  for (int d = 0; d <= max_dimension; ++d) out[static_cast<std::size_t>(d)] = table(d);
  return out;
}

Renaming Renaming::then(const Renaming& next) const {
  std::array<std::vector<Change>, max_dimension + 1> out;
  for (int d = 0; d <= max_dimension; ++d) {
    const auto& first = changes_[static_cast<std::size_t>(d)];
    auto& merged = out[static_cast<std::size_t>(d)];
    // Ids this change renamed go on through `next`; ids it left alone take next's change.
    for (const Change& c : first) merged.push_back({c.from, c.to < 0 ? -1 : next(d, c.to)});
    for (const Change& c : next.changes(d)) {
      const bool renamed_here = std::binary_search(
          first.begin(), first.end(), c, [](const Change& a, const Change& b) { return a.from < b.from; });
      if (!renamed_here) merged.push_back(c);
    }
    std::sort(merged.begin(), merged.end(), [](const Change& a, const Change& b) { return a.from < b.from; });
    // An id unchanged overall need not be listed.
    std::erase_if(merged, [](const Change& c) { return c.from == c.to; });
  }
  return Renaming(before_, next.after_, std::move(out));
}

}  // namespace topocoll
