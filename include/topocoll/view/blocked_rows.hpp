#pragma once
// Rows of a relation stored in blocks of 2^9 rows, each block immutable and shared,
// reached through spines of 64 blocks, shared too: the form in which a View keeps
// its relations, so that the view after an edit shares every block and spine the
// edit left alone with the view before it. Replacing a few rows copies the spine
// pointers (O(rows / 32768)), the spines that hold changes (64 pointers each), and
// rebuilds only the blocks that hold them; a reader holding the old view keeps its
// blocks, a consistent snapshot, and letting it go costs as little.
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
  /// Blocks are reached through spines of 64, shared the same way: copying rows
  /// copies one pointer per 32768 rows, and an edit copies the spines it touches.
  static constexpr std::size_t spine_bits = 6;
  static constexpr std::size_t spine_blocks = std::size_t{1} << spine_bits;

  /// A row's new contents: `row` replaced by `values`.
  struct Replacement {
    std::size_t row = 0;
    std::vector<T> values;
  };

  BlockedRows() = default;
  /// The rows of a flat CSR (offsets of rows + 1 entries).
  BlockedRows(std::span<const std::int64_t> offsets, std::span<const T> values) {
    const std::size_t rows = offsets.empty() ? 0 : offsets.size() - 1;
    std::vector<BlockPtr> blocks;
    for (std::size_t first = 0; first < rows; first += block_rows) {
      auto block = std::make_shared<Block>();
      const std::size_t last = std::min(rows, first + block_rows);
      block->ends.reserve(last - first);
      for (std::size_t i = first; i < last; ++i)
        block->ends.push_back(static_cast<std::uint32_t>(offsets[i + 1] - offsets[first]));
      block->values.assign(values.begin() + offsets[first], values.begin() + offsets[last]);
      blocks.push_back(std::move(block));
    }
    for (std::size_t b = 0; b < blocks.size(); b += spine_blocks) {
      auto spine = std::make_shared<Spine>();
      spine->blocks.assign(
          blocks.begin() + static_cast<std::ptrdiff_t>(b),
          blocks.begin() + static_cast<std::ptrdiff_t>(std::min(blocks.size(), b + spine_blocks)));
      spines_.push_back(std::move(spine));
    }
    rows_ = rows;
    nnz_ = rows ? static_cast<std::size_t>(offsets[rows] - offsets[0]) : 0;
  }

  std::size_t rows() const { return rows_; }
  std::size_t nnz() const { return nnz_; }
  std::span<const T> row(std::size_t i) const {
    const Block& b = block(i >> block_bits);
    const std::size_t r = i & (block_rows - 1);
    const std::uint32_t begin = r ? b.ends[r - 1] : 0;
    return {b.values.data() + begin, b.ends[r] - begin};
  }

  /// These rows, `rows` of them, with the rows `changes` names replaced (sorted by
  /// row, each at most once). Rows at and above the old count must all be given.
  /// Cost: O(rows / 32768) to share the spines, plus the spines and blocks holding changes.
  BlockedRows with(std::size_t rows, std::vector<Replacement>& changes) const& {
    BlockedRows out = *this;
    out.replace(rows, changes);
    return out;
  }
  /// The same from rows no one else reads (their spines are moved, not copied).
  BlockedRows with(std::size_t rows, std::vector<Replacement>& changes) && {
    BlockedRows out = std::move(*this);
    out.replace(rows, changes);
    return out;
  }

  /// Calls visit(i, same) for every row i of this or `older` (i below the larger
  /// count) that the two do not share a block for: `same` tells whether both hold
  /// row i with equal contents. Rows in shared blocks are equal and not visited.
  /// Cost: O(rows / 32768) for the shared spines, O(64) per other spine, plus
  /// O(entries) of the unshared blocks.
  template <class Visit>
  void for_each_unshared_row(const BlockedRows& older, Visit&& visit) const {
    const std::size_t rows = std::max(rows_, older.rows_);
    const std::size_t spine_rows = block_rows << spine_bits;
    for (std::size_t first = 0; first < rows; first += block_rows) {
      const std::size_t s = first / spine_rows;
      if (s < spines_.size() && s < older.spines_.size() && spines_[s] == older.spines_[s]) {
        first = (s + 1) * spine_rows - block_rows;  // the whole spine is shared
        continue;
      }
      const std::size_t b = first >> block_bits;
      if (b < blocks() && b < older.blocks() && &block(b) == &older.block(b)) continue;
      const std::size_t last = std::min(rows, first + block_rows);
      for (std::size_t i = first; i < last; ++i) {
        const bool both = i < rows_ && i < older.rows_;
        visit(i, both && std::ranges::equal(row(i), older.row(i)));
      }
    }
  }

  /// The flat CSR form.
  void flatten(std::vector<std::int64_t>& offsets, std::vector<T>& values) const {
    offsets.assign(1, 0);
    offsets.reserve(rows_ + 1);
    values.clear();
    values.reserve(nnz_);
    for (const auto& spine : spines_)
      for (const auto& b : spine->blocks) {
        const auto base = static_cast<std::int64_t>(values.size());
        for (std::uint32_t e : b->ends) offsets.push_back(base + e);
        values.insert(values.end(), b->values.begin(), b->values.end());
      }
  }

  /// Memory held, in bytes (blocks shared with other views counted in full).
  std::size_t bytes() const {
    std::size_t total = spines_.capacity() * sizeof(SpinePtr);
    for (const auto& spine : spines_) {
      total += spine->blocks.capacity() * sizeof(BlockPtr);
      for (const auto& b : spine->blocks) total += b->ends.capacity() * 4 + b->values.capacity() * sizeof(T);
    }
    return total;
  }

 private:
  struct Block {
    std::vector<std::uint32_t> ends;  // the end of each row in `values`
    std::vector<T> values;
  };
  using BlockPtr = std::shared_ptr<const Block>;
  struct Spine {
    std::vector<BlockPtr> blocks;  // spine_blocks of them, fewer in the last spine
  };
  using SpinePtr = std::shared_ptr<const Spine>;

  std::size_t blocks() const { return (rows_ + block_rows - 1) / block_rows; }
  const Block& block(std::size_t b) const {
    return *spines_[b >> spine_bits]->blocks[b & (spine_blocks - 1)];
  }

  void replace(std::size_t rows, std::vector<Replacement>& changes) {
    const std::size_t blocks = (rows + block_rows - 1) / block_rows;
    const std::size_t spines = (blocks + spine_blocks - 1) / spine_blocks;
    const std::size_t old_rows_total = rows_;
    // Entries of the blocks dropped at the end.
    for (std::size_t b = blocks; b < this->blocks(); ++b) nnz_ -= block(b).values.size();
    spines_.resize(std::min(spines_.size(), spines));
    auto next = changes.begin();
    for (std::size_t s = 0; s < spines; ++s) {
      const std::size_t first_block = s * spine_blocks,
                        last_block = std::min(blocks, first_block + spine_blocks);
      const std::size_t last = std::min(rows, last_block * block_rows);
      const Spine* old = s < spines_.size() ? spines_[s].get() : nullptr;
      const bool has_changes = next != changes.end() && next->row < last;
      // The old spine holds exactly these rows (a shrunk last block is rebuilt).
      const bool same_rows = old && old_rows_total >= last && (last < rows || old_rows_total == rows) &&
                             old->blocks.size() == last_block - first_block;
      if (!has_changes && same_rows) continue;
      auto spine = std::make_shared<Spine>();
      spine->blocks.resize(last_block - first_block);
      for (std::size_t b = first_block; b < last_block; ++b) {
        const std::size_t bf = b * block_rows, bl = std::min(rows, bf + block_rows);
        const Block* old_block =
            old && b - first_block < old->blocks.size() ? old->blocks[b - first_block].get() : nullptr;
        const std::size_t old_rows = bf < old_rows_total ? std::min(old_rows_total, bf + block_rows) - bf : 0;
        const bool block_changes = next != changes.end() && next->row < bl;
        if (old_block && !block_changes && old_rows == bl - bf)
          spine->blocks[b - first_block] = old->blocks[b - first_block];
        else
          spine->blocks[b - first_block] = rebuild(old_block, bf, bl, next, changes.end());
      }
      if (s < spines_.size())
        spines_[s] = std::move(spine);
      else
        spines_.push_back(std::move(spine));
    }
    rows_ = rows;
  }

  using Changes = typename std::vector<Replacement>::iterator;
  /// Block `old` (null: none) with its rows first .. last, the changes among them applied.
  BlockPtr rebuild(const Block* old, std::size_t first, std::size_t last, Changes& next, Changes end) {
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

  std::vector<SpinePtr> spines_;
  std::size_t rows_ = 0;
  std::size_t nnz_ = 0;
};

}  // namespace topocoll
