#pragma once
// Rows of a relation stored in blocks of 2^9 rows, each block immutable and shared:
// the form in which a View keeps its relations, so that the view after an edit
// shares every block the edit left alone with the view before it. Replacing a few
// rows copies the block pointers (O(rows / 512)) and rebuilds only the blocks that
// hold them; a reader holding the old view keeps its blocks, a consistent snapshot.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

namespace topocoll {

template <class T>
class BlockedRows {
 public:
  static constexpr std::size_t block_bits = 9;
  static constexpr std::size_t block_rows = std::size_t{1} << block_bits;

  /// A row's new contents: `row` replaced by `values`.
  struct Replacement {
    std::size_t row = 0;
    std::vector<T> values;
  };

  BlockedRows() = default;
  /// The rows of a flat CSR (offsets of rows + 1 entries).
  BlockedRows(std::span<const std::int64_t> offsets, std::span<const T> values) {
    const std::size_t rows = offsets.empty() ? 0 : offsets.size() - 1;
    for (std::size_t first = 0; first < rows; first += block_rows) {
      auto block = std::make_shared<Block>();
      const std::size_t last = std::min(rows, first + block_rows);
      block->ends.reserve(last - first);
      for (std::size_t i = first; i < last; ++i)
        block->ends.push_back(static_cast<std::uint32_t>(offsets[i + 1] - offsets[first]));
      block->values.assign(values.begin() + offsets[first], values.begin() + offsets[last]);
      blocks_.push_back(std::move(block));
    }
    rows_ = rows;
    nnz_ = rows ? static_cast<std::size_t>(offsets[rows] - offsets[0]) : 0;
  }

  std::size_t rows() const { return rows_; }
  std::size_t nnz() const { return nnz_; }
  std::span<const T> row(std::size_t i) const {
    const Block& b = *blocks_[i >> block_bits];
    const std::size_t r = i & (block_rows - 1);
    const std::uint32_t begin = r ? b.ends[r - 1] : 0;
    return {b.values.data() + begin, b.ends[r] - begin};
  }

  /// These rows, `rows` of them, with the rows `changes` names replaced (sorted by
  /// row, each at most once). Rows at and above the old count must all be given.
  /// Cost: O(rows / 512) to share the blocks, plus the blocks holding changes.
  BlockedRows with(std::size_t rows, std::vector<Replacement>& changes) const& {
    BlockedRows out = *this;
    out.replace(rows, changes);
    return out;
  }
  /// The same from rows no one else reads: their blocks are taken, not shared, so
  /// the cost is only the blocks holding changes.
  BlockedRows with(std::size_t rows, std::vector<Replacement>& changes) && {
    BlockedRows out = std::move(*this);
    out.replace(rows, changes);
    return out;
  }

  /// The flat CSR form.
  void flatten(std::vector<std::int64_t>& offsets, std::vector<T>& values) const {
    offsets.assign(1, 0);
    offsets.reserve(rows_ + 1);
    values.clear();
    values.reserve(nnz_);
    for (const auto& b : blocks_) {
      const auto base = static_cast<std::int64_t>(values.size());
      for (std::uint32_t e : b->ends) offsets.push_back(base + e);
      values.insert(values.end(), b->values.begin(), b->values.end());
    }
  }

  /// Memory held, in bytes (blocks shared with other views counted in full).
  std::size_t bytes() const {
    std::size_t total = blocks_.capacity() * sizeof(std::shared_ptr<const Block>);
    for (const auto& b : blocks_) total += b->ends.capacity() * 4 + b->values.capacity() * sizeof(T);
    return total;
  }

 private:
  struct Block {
    std::vector<std::uint32_t> ends;  // the end of each row in `values`
    std::vector<T> values;
  };

  void replace(std::size_t rows, std::vector<Replacement>& changes) {
    const std::size_t blocks = (rows + block_rows - 1) / block_rows;
    for (std::size_t b = blocks; b < blocks_.size(); ++b) nnz_ -= blocks_[b]->values.size();
    if (blocks < blocks_.size()) blocks_.resize(blocks);
    const std::size_t old_blocks = blocks_.size();
    blocks_.resize(blocks);
    auto next = changes.begin();
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t first = b * block_rows, last = std::min(rows, first + block_rows);
      const std::size_t old_rows = first < rows_ ? std::min(rows_, first + block_rows) - first : 0;
      const bool has_changes = next != changes.end() && next->row < last;
      if (!has_changes && old_rows == last - first) continue;
      blocks_[b] = rebuild(b < old_blocks ? blocks_[b].get() : nullptr, first, last, next, changes.end());
    }
    rows_ = rows;
  }

  using Changes = typename std::vector<Replacement>::iterator;
  /// Block `old` (null: none) with its rows first .. last, the changes among them applied.
  std::shared_ptr<const Block> rebuild(const Block* old, std::size_t first, std::size_t last, Changes& next,
                                       Changes end) {
    auto block = std::make_shared<Block>();
    block->ends.reserve(last - first);
    if (old) {
      block->values.reserve(old->values.size());
      nnz_ -= old->values.size();
    }
    const std::size_t old_rows = old ? old->ends.size() : 0;
    std::size_t i = first;
    while (i < last) {
      if (next != end && next->row == i) {
        block->values.insert(block->values.end(), next->values.begin(), next->values.end());
        block->ends.push_back(static_cast<std::uint32_t>(block->values.size()));
        ++next, ++i;
        continue;
      }
      // A run of unchanged rows up to the next change: one copy, its ends shifted.
      const std::size_t stop = std::min(last, next != end ? next->row : last);
      const std::size_t r0 = i - first, r1 = stop - first;
      if (r1 > old_rows) throw std::logic_error("BlockedRows::with: a new row without its contents");
      const std::uint32_t begin = r0 ? old->ends[r0 - 1] : 0;
      const auto shift = static_cast<std::int64_t>(block->values.size()) - begin;
      block->values.insert(block->values.end(), old->values.begin() + begin,
                           old->values.begin() + old->ends[r1 - 1]);
      for (std::size_t r = r0; r < r1; ++r)
        block->ends.push_back(static_cast<std::uint32_t>(static_cast<std::int64_t>(old->ends[r]) + shift));
      i = stop;
    }
    nnz_ += block->values.size();
    return block;
  }

  std::vector<std::shared_ptr<const Block>> blocks_;
  std::size_t rows_ = 0;
  std::size_t nnz_ = 0;
};

}  // namespace topocoll
