// Matching: candidates for the anchor (from the symbol index, or every cell), then
// extension element by element through the p-neighbour CSR, level by level so
// that each element's test is evaluated column-wise over all partial matches of a
// batch at once. Workers take contiguous ranges of anchor candidates and their
// results are joined in candidate order, so the matches (and their order) do not
// depend on the number of threads.
#include <algorithm>
#include <limits>
#include <mutex>
#include <numeric>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "core/scratch.hpp"
#include "rewrite/compile/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll::rewrite {

namespace {

/// 0, 1, 2, ...: the cells of `every_cell` match sets, shared by all of them.
std::span<const Index> identity(std::size_t n) {
  static std::mutex mutex;
  static std::vector<std::unique_ptr<std::vector<Index>>> kept;  // old ones stay valid for their readers
  std::lock_guard lock(mutex);
  if (kept.empty() || kept.back()->size() < n) {
    auto v = std::make_unique<std::vector<Index>>(std::max(n, kept.empty() ? n : 2 * kept.back()->size()));
    std::iota(v->begin(), v->end(), Index{0});
    kept.push_back(std::move(v));
  }
  return {kept.back()->data(), n};
}

}  // namespace

std::span<const Index> MatchSet::all_cells() const {
  if (every_cell > 0) return identity(every_cell);
  return cells;
}

std::size_t MatchSet::size() const {
  if (every_cell > 0) return every_cell;
  if (variable()) return offsets.size() - 1;
  return elements > 0 ? cells.size() / static_cast<std::size_t>(elements) : 0;
}

std::span<const Index> MatchSet::match(std::size_t m) const {
  if (every_cell > 0) return all_cells().subspan(m, 1);
  if (variable()) return {cells.data() + offsets[m], static_cast<std::size_t>(offsets[m + 1] - offsets[m])};
  const auto e = static_cast<std::size_t>(elements);
  return {cells.data() + m * e, e};
}

std::span<const Index> MatchSet::element(std::size_t m, int k) const {
  if (every_cell > 0) return all_cells().subspan(m, 1);
  if (variable()) {
    const std::int64_t* b = bounds.data() + m * static_cast<std::size_t>(elements + 1) + k;
    return {cells.data() + b[0], static_cast<std::size_t>(b[1] - b[0])};
  }
  return {cells.data() + m * static_cast<std::size_t>(elements) + k, 1};
}

void MatchSet::append(const MatchSet& other) {
  TC_REQUIRE(every_cell == 0 && other.every_cell == 0, ValueError, "MatchSet::append: a set of every cell");
  const auto base = static_cast<std::int64_t>(cells.size());
  cells.insert(cells.end(), other.cells.begin(), other.cells.end());
  if (other.variable()) {
    if (offsets.empty()) offsets.push_back(0);
    for (std::size_t m = 1; m < other.offsets.size(); ++m) offsets.push_back(other.offsets[m] + base);
    for (std::int64_t b : other.bounds) bounds.push_back(b + base);
  }
}

namespace detail {

namespace {

constexpr std::size_t batch_rows = 512;

/// Which of `cells` pass element `el`'s tests (value-field symbol, record type,
/// test expression).
void filter(const CompiledElement& el, int element, int elements, const Binding& b, const CompiledRule& rule,
            Evaluator& ev, const std::vector<Index>& cells, std::vector<std::uint8_t>& pass) {
  pass.assign(cells.size(), el.never ? 0 : 1);
  if (el.never || cells.empty()) return;
  if (el.symbol >= 0) {
    const Column& value = *b.columns[static_cast<std::size_t>(rule.value_slot)];
    const auto* ids = reinterpret_cast<const std::int32_t*>(value.bytes());
    const std::int32_t want = b.symbol_ids[static_cast<std::size_t>(el.symbol)];
    const bool all = value.all_present();
    for (std::size_t r = 0; r < cells.size(); ++r) {
      const auto c = static_cast<std::size_t>(cells[r]);
      pass[r] = pass[r] && ids[c] == want && (all || value.present(c));
    }
  }
  for (const auto& [slot, type] : el.type_fields) {
    const Column& col = *b.columns[static_cast<std::size_t>(slot)];
    if (col.all_present()) continue;
    for (std::size_t r = 0; r < cells.size(); ++r)
      pass[r] = pass[r] && col.present(static_cast<std::size_t>(cells[r]));
  }
  if (!el.test) return;
  std::vector<const Index*> columns(static_cast<std::size_t>(elements), nullptr);
  for (std::size_t start = 0; start < cells.size(); start += batch_rows) {
    const std::size_t rows = std::min(batch_rows, cells.size() - start);
    columns[static_cast<std::size_t>(element)] = cells.data() + start;
    ev.reset(rows, columns);
    const Reg& v = ev.eval(el.test);
    for (std::size_t r = 0; r < rows; ++r) pass[start + r] = pass[start + r] && ev.ok[r] && v.i[r] != 0;
  }
}

/// Partial matches of a batch as a column per element (one row per partial match);
/// repeated elements also keep their run of cells per row.
struct Partial {
  std::vector<std::vector<Index>> at;                 // at[k][row]: element k's (first) cell
  std::vector<std::vector<std::vector<Index>>> runs;  // runs[k][row], for repeated elements
  std::size_t rows = 0;
};

class Worker {
 public:
  Worker(const CompiledRule& rule, const Binding& b, std::span<const std::uint8_t> consumed)
      : rule_(rule),
        b_(b),
        consumed_(consumed),
        E_(static_cast<int>(rule.elements.size())),
        ev_(b),
        neighbors_(b.view->neighbors(b.n, b.p)) {
    for (const auto& el : rule.elements) variable_ = variable_ || el.repeated();
    out.elements = E_;
    out.cells = topocoll::detail::ScratchPool<Index>::take();
    out.cells.clear();
    if (variable_) out.offsets.push_back(0);
  }

  /// Matches anchored at `anchors` (element `anchor`), appended to `out`.
  void run(int anchor, std::vector<Index>& anchors) {
    std::erase_if(anchors, [&](Index c) { return !free(c); });
    filter(rule_.elements[static_cast<std::size_t>(anchor)], anchor, E_, b_, rule_, ev_, anchors, pass_);
    Partial part;
    part.at.assign(static_cast<std::size_t>(E_), {});
    part.runs.assign(static_cast<std::size_t>(E_), {});
    auto& first = part.at[static_cast<std::size_t>(anchor)];
    for (std::size_t i = 0; i < anchors.size(); ++i)
      if (pass_[i]) first.push_back(anchors[i]);
    part.rows = first.size();
    if (E_ == 1) {
      emit(part, guard(part));
      return;
    }
    // Extend to the right of the anchor, then to the left.
    std::vector<int> order;
    for (int k = anchor + 1; k < E_; ++k) order.push_back(k);
    for (int k = anchor - 1; k >= 0; --k) order.push_back(k);
    for (int k : order) {
      extend(part, k, k > anchor);
      if (part.rows == 0) return;
    }
    emit(part, guard(part));
  }

  MatchSet out;

 private:
  bool free(Index c) const { return consumed_.empty() || !consumed_[static_cast<std::size_t>(c)]; }

  /// Whether row `row` already uses cell c (a path never revisits a cell).
  bool used(const Partial& part, std::size_t row, Index c) const {
    for (int k = 0; k < E_; ++k) {
      const auto& col = part.at[static_cast<std::size_t>(k)];
      if (!col.empty() && col[row] == c) return true;
      const auto& runs = part.runs[static_cast<std::size_t>(k)];
      if (!runs.empty() && std::find(runs[row].begin(), runs[row].end(), c) != runs[row].end()) return true;
    }
    return false;
  }

  void extend(Partial& part, int k, bool right) {
    const int from = right ? k - 1 : k + 1;
    const CompiledElement& el = rule_.elements[static_cast<std::size_t>(k)];
    // The cell the new element must neighbour: the near end of the adjacent element.
    auto end_of = [&](std::size_t row) {
      const auto& runs = part.runs[static_cast<std::size_t>(from)];
      if (!runs.empty() && !runs[row].empty()) return right ? runs[row].back() : runs[row].front();
      return part.at[static_cast<std::size_t>(from)][row];
    };
    Partial next;
    next.at.assign(static_cast<std::size_t>(E_), {});
    next.runs.assign(static_cast<std::size_t>(E_), {});
    std::vector<std::size_t> parent;
    if (!el.repeated()) {
      cand_.clear();
      owner_.clear();
      for (std::size_t row = 0; row < part.rows; ++row)
        for (Index c : neighbors_.row(static_cast<std::size_t>(end_of(row))))
          if (free(c) && !used(part, row, c)) {
            cand_.push_back(c);
            owner_.push_back(row);
          }
      filter(el, k, E_, b_, rule_, ev_, cand_, pass_);
      for (std::size_t i = 0; i < cand_.size(); ++i)
        if (pass_[i]) {
          parent.push_back(owner_[i]);
          next.at[static_cast<std::size_t>(k)].push_back(cand_[i]);
        }
    } else {
      // A run: greedily the smallest-id unvisited neighbour that passes.
      for (std::size_t row = 0; row < part.rows; ++row) {
        std::vector<Index> run;
        Index at = end_of(row);
        while (static_cast<int>(run.size()) < el.max_repeat) {
          cand_.clear();
          for (Index c : neighbors_.row(static_cast<std::size_t>(at)))
            if (free(c) && !used(part, row, c) && std::find(run.begin(), run.end(), c) == run.end())
              cand_.push_back(c);
          filter(el, k, E_, b_, rule_, ev_, cand_, pass_);
          auto pick = std::find(pass_.begin(), pass_.end(), 1);
          if (pick == pass_.end()) break;
          at = cand_[static_cast<std::size_t>(pick - pass_.begin())];
          run.push_back(at);
        }
        if (static_cast<int>(run.size()) < el.min_repeat) continue;
        parent.push_back(row);
        next.at[static_cast<std::size_t>(k)].push_back(run.empty() ? end_of(row) : run.front());
        next.runs[static_cast<std::size_t>(k)].push_back(std::move(run));
      }
    }
    // Carry the other elements' cells and runs to the surviving rows.
    for (int j = 0; j < E_; ++j) {
      if (j == k) continue;
      const auto& col = part.at[static_cast<std::size_t>(j)];
      if (!col.empty())
        for (std::size_t x : parent) next.at[static_cast<std::size_t>(j)].push_back(col[x]);
      const auto& runs = part.runs[static_cast<std::size_t>(j)];
      if (!runs.empty())
        for (std::size_t x : parent) next.runs[static_cast<std::size_t>(j)].push_back(runs[x]);
    }
    next.rows = parent.size();
    part = std::move(next);
  }

  /// The guard over complete matches: 1 to keep a row.
  std::vector<std::uint8_t> guard(const Partial& part) {
    std::vector<std::uint8_t> keep(part.rows, 1);
    if (!rule_.guard || part.rows == 0) return keep;
    std::vector<const Index*> cols(static_cast<std::size_t>(E_));
    for (std::size_t start = 0; start < part.rows; start += batch_rows) {
      const std::size_t rows = std::min(batch_rows, part.rows - start);
      for (int k = 0; k < E_; ++k) {
        // A repeated element is not readable by guards; its column holds the run's first cell.
        const auto& col = part.at[static_cast<std::size_t>(k)];
        cols[static_cast<std::size_t>(k)] = col.empty() ? nullptr : col.data() + start;
      }
      ev_.reset(rows, cols);
      const Reg& v = ev_.eval(rule_.guard);
      for (std::size_t row = 0; row < rows; ++row) keep[start + row] = ev_.ok[row] && v.i[row] != 0;
    }
    return keep;
  }

  void emit(const Partial& part, const std::vector<std::uint8_t>& keep) {
    if (E_ == 1 && !variable_) {
      const auto& at = part.at[0];
      if (std::find(keep.begin(), keep.end(), 0) == keep.end()) {
        out.cells.insert(out.cells.end(), at.begin(), at.end());
        return;
      }
      for (std::size_t row = 0; row < part.rows; ++row)
        if (keep[row]) out.cells.push_back(at[row]);
      return;
    }
    for (std::size_t row = 0; row < part.rows; ++row) {
      if (!keep[row]) continue;
      if (!variable_) {
        if (E_ == 1) continue;  // below, in one piece
        for (int k = 0; k < E_; ++k) out.cells.push_back(part.at[static_cast<std::size_t>(k)][row]);
        continue;
      }
      for (int k = 0; k < E_; ++k) {
        out.bounds.push_back(static_cast<std::int64_t>(out.cells.size()));
        if (rule_.elements[static_cast<std::size_t>(k)].repeated()) {
          const auto& run = part.runs[static_cast<std::size_t>(k)][row];
          out.cells.insert(out.cells.end(), run.begin(), run.end());
        } else {
          out.cells.push_back(part.at[static_cast<std::size_t>(k)][row]);
        }
      }
      out.bounds.push_back(static_cast<std::int64_t>(out.cells.size()));
      out.offsets.push_back(static_cast<std::int64_t>(out.cells.size()));
    }
  }

  const CompiledRule& rule_;
  const Binding& b_;
  std::span<const std::uint8_t> consumed_;
  int E_;
  bool variable_ = false;
  Evaluator ev_;
  const Csr& neighbors_;
  std::vector<std::uint8_t> pass_;
  std::vector<Index> cand_;
  std::vector<std::size_t> owner_;
};

/// Where the search starts: among symbol-tested elements, the one whose symbol fewest
/// cells hold (its holders, sorted, are the candidates); otherwise the best-ranked
/// element, over every cell.
struct Anchor {
  int element = -1;
  std::vector<Index> indexed;
  bool from_index = false;
};

Anchor choose_anchor(const CompiledRule& rule, const Binding& b) {
  Anchor anchor;
  anchor.element = rule.anchor_order.front();
  if (rule.value_slot < 0) return anchor;
  const SymbolIndex& index = b.columns[static_cast<std::size_t>(rule.value_slot)]->symbol_index();
  std::size_t best = std::numeric_limits<std::size_t>::max();
  for (int k : rule.anchor_order) {
    const auto& el = rule.elements[static_cast<std::size_t>(k)];
    if (el.symbol < 0) continue;
    const std::size_t holders = index.count(b.symbol_ids[static_cast<std::size_t>(el.symbol)]);
    if (holders < best) {
      best = holders;
      anchor.element = k;
    }
  }
  if (best != std::numeric_limits<std::size_t>::max()) {
    auto cells = index.cells(b.symbol_ids[static_cast<std::size_t>(
        rule.elements[static_cast<std::size_t>(anchor.element)].symbol)]);
    anchor.indexed.assign(cells.begin(), cells.end());
    // The index keeps no order; results must not depend on it.
    std::sort(anchor.indexed.begin(), anchor.indexed.end());
    anchor.from_index = true;
  }
  return anchor;
}

/// A single element that every free cell passes (a wildcard, or a record type whose
/// fields are present everywhere).
bool every_free_cell_matches(const CompiledRule& rule, const Binding& b, const Anchor& anchor) {
  const auto& el0 = rule.elements[0];
  return rule.single() && !anchor.from_index && el0.symbol < 0 && !el0.test && !el0.never && !rule.guard &&
         !rule.guard_function &&
         std::all_of(
             el0.type_fields.begin(), el0.type_fields.end(),
             [&](const auto& f) { return b.columns[static_cast<std::size_t>(f.first)]->all_present(); });
}

/// The free cells, in order, as matches of one element.
MatchSet free_cells(std::span<const std::uint8_t> consumed, std::size_t ncells) {
  MatchSet all;
  all.elements = 1;
  const bool none_consumed =
      consumed.empty() || std::find(consumed.begin(), consumed.begin() + static_cast<std::ptrdiff_t>(ncells),
                                    1) == consumed.begin() + static_cast<std::ptrdiff_t>(ncells);
  if (none_consumed && ncells > 0) {
    all.every_cell = ncells;
  } else {
    all.cells = topocoll::detail::ScratchPool<Index>::take();
    all.cells.clear();
    for (std::size_t c = 0; c < ncells; ++c)
      if (!consumed[c]) all.cells.push_back(static_cast<Index>(c));
  }
  return all;
}

/// The matches from each chunk of the candidate anchors, in batches of batch_rows.
std::vector<MatchSet> match_chunks(const CompiledRule& rule, const Binding& b,
                                   std::span<const std::uint8_t> consumed, const Anchor& anchor,
                                   std::size_t candidates, int threads) {
  std::vector<MatchSet> found(topocoll::detail::chunks(candidates, threads));
  topocoll::detail::parallel_chunks(
      candidates, threads, [&](std::size_t chunk, std::size_t lo, std::size_t hi) {
        Worker worker(rule, b, consumed);
        std::vector<Index> anchors;
        for (std::size_t start = lo; start < hi; start += batch_rows) {
          const std::size_t end = std::min(hi, start + batch_rows);
          anchors.resize(end - start);
          if (anchor.from_index)
            std::copy(anchor.indexed.begin() + static_cast<std::ptrdiff_t>(start),
                      anchor.indexed.begin() + static_cast<std::ptrdiff_t>(end), anchors.begin());
          else
            std::iota(anchors.begin(), anchors.end(), static_cast<Index>(start));
          worker.run(anchor.element, anchors);
        }
        found[chunk] = std::move(worker.out);
      });
  return found;
}

/// The chunks' matches joined in order, in parallel into a recycled buffer; each
/// worker's piece goes back to its thread's pool (the same thread takes the same piece
/// next step).
MatchSet join_chunks(std::vector<MatchSet>& found) {
  if (found.size() == 1) return std::move(found[0]);
  MatchSet all;
  all.elements = found[0].elements;
  std::vector<std::size_t> at(found.size() + 1, 0);
  for (std::size_t c = 0; c < found.size(); ++c) at[c + 1] = at[c] + found[c].cells.size();
  all.cells = topocoll::detail::ScratchPool<Index>::take();
  all.cells.resize(at.back());
  if (found[0].variable()) {
    all.offsets.push_back(0);
    for (std::size_t c = 0; c < found.size(); ++c) {
      const auto base = static_cast<std::int64_t>(at[c]);
      for (std::size_t m = 1; m < found[c].offsets.size(); ++m)
        all.offsets.push_back(found[c].offsets[m] + base);
      for (std::int64_t x : found[c].bounds) all.bounds.push_back(x + base);
    }
  }
  topocoll::detail::parallel_items(found.size(), static_cast<int>(found.size()), [&](std::size_t c) {
    std::copy(found[c].cells.begin(), found[c].cells.end(),
              all.cells.begin() + static_cast<std::ptrdiff_t>(at[c]));
    topocoll::detail::ScratchPool<Index>::give(std::move(found[c].cells));
  });
  return all;
}

/// The matches the rule's guard function accepts.
MatchSet keep_guarded(const CompiledRule& rule, Complex& complex, const MatchSet& all) {
  MatchSet kept;
  kept.elements = all.elements;
  if (all.variable()) kept.offsets.push_back(0);
  for (std::size_t m = 0; m < all.size(); ++m) {
    auto cells = all.match(m);
    std::vector<CellId> ids(cells.begin(), cells.end());
    if (!rule.guard_function(complex, ids)) continue;
    if (all.variable()) {
      const auto shift = static_cast<std::int64_t>(kept.cells.size()) - all.offsets[m];
      for (int k = 0; k <= all.elements; ++k)
        kept.bounds.push_back(
            all.bounds[m * static_cast<std::size_t>(all.elements + 1) + static_cast<std::size_t>(k)] + shift);
    }
    kept.cells.insert(kept.cells.end(), cells.begin(), cells.end());
    if (all.variable()) kept.offsets.push_back(static_cast<std::int64_t>(kept.cells.size()));
  }
  return kept;
}

}  // namespace

MatchSet match_rule(const CompiledRule& rule, const Binding& b, Complex& complex,
                    std::span<const std::uint8_t> consumed, int threads) {
  const auto ncells = static_cast<std::size_t>(b.view->count(b.n));
  TC_REQUIRE(consumed.empty() || consumed.size() >= ncells, ValueError,
             "match: the consumed mask has " << consumed.size() << " entries for " << ncells << " cells");
  const Anchor anchor = choose_anchor(rule, b);
  if (every_free_cell_matches(rule, b, anchor)) return free_cells(consumed, ncells);
  const std::size_t candidates = anchor.from_index ? anchor.indexed.size() : ncells;
  if (rule.guard_function) threads = 1;  // user code: not assumed thread-safe
  std::vector<MatchSet> found = match_chunks(rule, b, consumed, anchor, candidates, threads);
  MatchSet all = join_chunks(found);
  if (!rule.guard_function) return all;
  return keep_guarded(rule, complex, all);
}

}  // namespace detail

MatchSet CompiledTransformation::match(Complex& complex, std::size_t r,
                                       std::span<const std::uint8_t> consumed,
                                       const std::map<std::string, Value>& params, int threads) const {
  TC_REQUIRE(r < rules_.size(), IndexError,
             "transformation '" << source_.name << "': rule " << r << " of " << rules_.size());
  const detail::Binding b = detail::bind(*program_, complex, params, source_.n, source_.p);
  return detail::match_rule(*rules_[r], b, complex, consumed, topocoll::detail::thread_count(threads));
}

}  // namespace topocoll::rewrite
