// Matching: candidates for the anchor (from the symbol index or a scan), then
// extension element by element through the p-neighbour CSR, level by level so that
// each element's test is evaluated column-wise over all partial matches at once.
#include <algorithm>
#include <numeric>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "pattern/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/pattern/compiled.hpp"

namespace topocoll::pattern {

namespace {

using detail::CompiledElement;
using detail::CompiledRule;

constexpr std::size_t batch_rows = 512;

/// Which of `cells` pass element `el`'s tests (value-field symbol, record type,
/// test expression), evaluated in batches.
void filter(const CompiledElement& el, int element, int elements, const detail::Binding& b, const CompiledRule& rule,
            std::vector<Index>& cells, std::vector<std::uint8_t>& pass) {
  pass.assign(cells.size(), el.never ? 0 : 1);
  if (el.never || cells.empty()) return;
  if (el.symbol >= 0) {
    const Column& value = *b.columns[static_cast<std::size_t>(rule.value_slot)];
    auto ids = value.values<const std::int32_t>();
    for (std::size_t r = 0; r < cells.size(); ++r) {
      const auto c = static_cast<std::size_t>(cells[r]);
      pass[r] = pass[r] && value.present(c) && ids[c] == b.symbol_ids[static_cast<std::size_t>(el.symbol)];
    }
  }
  for (const auto& [slot, type] : el.type_fields) {
    const Column& col = *b.columns[static_cast<std::size_t>(slot)];
    if (col.all_present()) continue;
    for (std::size_t r = 0; r < cells.size(); ++r) pass[r] = pass[r] && col.present(static_cast<std::size_t>(cells[r]));
  }
  if (!el.test) return;
  std::vector<const Index*> columns(static_cast<std::size_t>(elements), nullptr);
  for (std::size_t start = 0; start < cells.size(); start += batch_rows) {
    const std::size_t rows = std::min(batch_rows, cells.size() - start);
    columns[static_cast<std::size_t>(element)] = cells.data() + start;
    detail::Evaluator ev(b, rows, columns);
    const detail::Reg& v = ev.eval(el.test);
    for (std::size_t r = 0; r < rows; ++r) pass[start + r] = pass[start + r] && ev.ok[r] && v.i[r] != 0;
  }
}

/// Partial matches as a column per element (one row per partial match).
struct Partial {
  std::vector<std::vector<Index>> at;  // at[k][row]: the cell of element k (first cell of a run)
  std::vector<std::vector<Index>> runs;  // for repeated elements: the run's cells per row
  std::size_t rows = 0;
};

}  // namespace

MatchSet CompiledTransformation::match(Complex& complex, std::size_t r, std::span<const std::uint8_t> consumed,
                                       const std::map<std::string, Value>& params, int threads) const {
  const CompiledRule& rule = *rules_.at(r);
  const Transformation& t = source_;
  const detail::Binding b = detail::bind(*program_, complex, params, t.n, t.p);
  const auto E = static_cast<int>(rule.elements.size());
  const View& view = *b.view;
  const Csr& neighbors = view.neighbors(t.n, t.p);
  const auto ncells = static_cast<std::size_t>(view.count(t.n));
  auto free_cell = [&](Index c) { return consumed.empty() || !consumed[static_cast<std::size_t>(c)]; };

  // The anchor: among symbol-tested elements, the one whose symbol fewest cells
  // hold; otherwise the best-ranked element, over every cell.
  int anchor = rule.anchor_order.front();
  std::vector<Index> candidates;
  bool indexed = false;
  std::size_t best = std::numeric_limits<std::size_t>::max();
  if (rule.value_slot >= 0) {
    Column& value = *b.columns[static_cast<std::size_t>(rule.value_slot)];
    const SymbolIndex& index = value.symbol_index();
    for (int k : rule.anchor_order) {
      const auto& el = rule.elements[static_cast<std::size_t>(k)];
      if (el.symbol < 0) continue;
      const std::size_t holders = index.count(b.symbol_ids[static_cast<std::size_t>(el.symbol)]);
      if (holders < best) {
        best = holders;
        anchor = k;
      }
    }
    if (best != std::numeric_limits<std::size_t>::max()) {
      auto cells = index.cells(b.symbol_ids[static_cast<std::size_t>(rule.elements[static_cast<std::size_t>(anchor)].symbol)]);
      candidates.assign(cells.begin(), cells.end());
      std::sort(candidates.begin(), candidates.end());  // order-independent results
      indexed = true;
    }
  }
  if (!indexed) {
    candidates.resize(ncells);
    std::iota(candidates.begin(), candidates.end(), Index{0});
  }

  // Blocks of anchor candidates are matched independently and joined in order.
  const std::size_t block = std::max<std::size_t>(topocoll::detail::parallel_block, 1);
  const std::size_t blocks = (candidates.size() + block - 1) / block;
  std::vector<MatchSet> found(std::max<std::size_t>(blocks, 1));
  auto work = [&](std::size_t bi) {
    const std::size_t lo = bi * block, hi = std::min(candidates.size(), lo + block);
    std::vector<Index> cells;
    for (std::size_t i = lo; i < hi; ++i)
      if (free_cell(candidates[i])) cells.push_back(candidates[i]);
    std::vector<std::uint8_t> pass;
    filter(rule.elements[static_cast<std::size_t>(anchor)], anchor, E, b, rule, cells, pass);
    Partial part;
    part.at.assign(static_cast<std::size_t>(E), {});
    part.runs.assign(static_cast<std::size_t>(E), {});
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (pass[i]) part.at[static_cast<std::size_t>(anchor)].push_back(cells[i]);
    part.rows = part.at[static_cast<std::size_t>(anchor)].size();
    // Runs of repeated elements are stored flat per row: run_cells[k][row] lists.
    std::vector<std::vector<std::vector<Index>>> run_cells(static_cast<std::size_t>(E));
    // The cells already used by row `row` (a path never revisits a cell).
    auto used = [&](std::size_t row, Index c) {
      for (int k = 0; k < E; ++k) {
        const auto& col = part.at[static_cast<std::size_t>(k)];
        if (!col.empty() && col[row] == c) return true;
        const auto& runs = run_cells[static_cast<std::size_t>(k)];
        if (!runs.empty())
          for (Index x : runs[row])
            if (x == c) return true;
      }
      return false;
    };
    // Extend to the right of the anchor, then to the left.
    std::vector<int> order;
    for (int k = anchor + 1; k < E; ++k) order.push_back(k);
    for (int k = anchor - 1; k >= 0; --k) order.push_back(k);
    for (int k : order) {
      const bool right = k > anchor;
      const int from = right ? k - 1 : k + 1;
      const CompiledElement& el = rule.elements[static_cast<std::size_t>(k)];
      // The cell the new element must neighbour: the end of the adjacent element.
      auto end_of = [&](std::size_t row) {
        const auto& runs = run_cells[static_cast<std::size_t>(from)];
        if (!runs.empty() && !runs[row].empty()) return right ? runs[row].back() : runs[row].front();
        return part.at[static_cast<std::size_t>(from)][row];
      };
      Partial next;
      next.at.assign(static_cast<std::size_t>(E), {});
      std::vector<std::vector<std::vector<Index>>> next_runs(static_cast<std::size_t>(E));
      std::vector<std::size_t> parent;
      if (!el.repeated()) {
        std::vector<Index> cand;
        std::vector<std::size_t> owner;
        for (std::size_t row = 0; row < part.rows; ++row)
          for (Index c : neighbors.row(static_cast<std::size_t>(end_of(row))))
            if (free_cell(c) && !used(row, c)) {
              cand.push_back(c);
              owner.push_back(row);
            }
        std::vector<std::uint8_t> ok;
        filter(el, k, E, b, rule, cand, ok);
        for (std::size_t i = 0; i < cand.size(); ++i)
          if (ok[i]) {
            parent.push_back(owner[i]);
            next.at[static_cast<std::size_t>(k)].push_back(cand[i]);
          }
      } else {
        // A run: greedily the smallest-id unvisited neighbour that passes.
        for (std::size_t row = 0; row < part.rows; ++row) {
          std::vector<Index> run;
          Index at = end_of(row);
          while (static_cast<int>(run.size()) < el.max_repeat) {
            std::vector<Index> cand;
            for (Index c : neighbors.row(static_cast<std::size_t>(at)))
              if (free_cell(c) && !used(row, c) && std::find(run.begin(), run.end(), c) == run.end()) cand.push_back(c);
            std::vector<std::uint8_t> ok;
            filter(el, k, E, b, rule, cand, ok);
            auto pick = std::find(ok.begin(), ok.end(), 1);
            if (pick == ok.end()) break;
            at = cand[static_cast<std::size_t>(pick - ok.begin())];
            run.push_back(at);
          }
          if (static_cast<int>(run.size()) < el.min_repeat) continue;
          parent.push_back(row);
          next.at[static_cast<std::size_t>(k)].push_back(run.empty() ? end_of(row) : run.front());
          if (next_runs[static_cast<std::size_t>(k)].empty()) next_runs[static_cast<std::size_t>(k)].reserve(part.rows);
          next_runs[static_cast<std::size_t>(k)].push_back(std::move(run));
        }
      }
      // Carry the other elements' cells and runs to the surviving rows.
      for (int j = 0; j < E; ++j) {
        if (j == k) continue;
        const auto& col = part.at[static_cast<std::size_t>(j)];
        if (!col.empty())
          for (std::size_t x : parent) next.at[static_cast<std::size_t>(j)].push_back(col[x]);
        const auto& runs = run_cells[static_cast<std::size_t>(j)];
        if (!runs.empty())
          for (std::size_t x : parent) next_runs[static_cast<std::size_t>(j)].push_back(runs[x]);
      }
      next.rows = parent.size();
      part = std::move(next);
      run_cells = std::move(next_runs);
      if (part.rows == 0) break;
    }
    // The guard, over complete matches.
    std::vector<std::uint8_t> keep(part.rows, 1);
    if (rule.guard && part.rows > 0) {
      std::vector<const Index*> cols(static_cast<std::size_t>(E));
      for (std::size_t start = 0; start < part.rows; start += batch_rows) {
        const std::size_t rows = std::min(batch_rows, part.rows - start);
        for (int k = 0; k < E; ++k) cols[static_cast<std::size_t>(k)] = part.at[static_cast<std::size_t>(k)].data() + start;
        detail::Evaluator ev(b, rows, cols);
        const detail::Reg& v = ev.eval(rule.guard);
        for (std::size_t row = 0; row < rows; ++row) keep[start + row] = ev.ok[row] && v.i[row] != 0;
      }
    }
    MatchSet& out = found[bi];
    out.elements = E;
    for (std::size_t row = 0; row < part.rows; ++row) {
      if (!keep[row]) continue;
      std::vector<Index> path;
      std::vector<std::int64_t> bounds;
      for (int k = 0; k < E; ++k) {
        bounds.push_back(static_cast<std::int64_t>(out.cells.size() + path.size()));
        const auto& runs = run_cells[static_cast<std::size_t>(k)];
        if (rule.elements[static_cast<std::size_t>(k)].repeated()) {
          if (!runs.empty()) path.insert(path.end(), runs[row].begin(), runs[row].end());
        } else {
          path.push_back(part.at[static_cast<std::size_t>(k)][row]);
        }
      }
      bounds.push_back(static_cast<std::int64_t>(out.cells.size() + path.size()));
      out.cells.insert(out.cells.end(), path.begin(), path.end());
      out.offsets.push_back(static_cast<std::int64_t>(out.cells.size()));
      out.bounds.insert(out.bounds.end(), bounds.begin(), bounds.end());
    }
  };
  if (rule.guard_function) threads = 1;  // user code: not assumed thread-safe
  topocoll::detail::parallel_items(blocks, threads, work);
  MatchSet all;
  all.elements = E;
  for (const MatchSet& m : found) all.append(m);
  if (rule.guard_function) {
    MatchSet kept;
    kept.elements = E;
    for (std::size_t m = 0; m < all.size(); ++m) {
      auto cells = all.match(m);
      std::vector<CellId> ids(cells.begin(), cells.end());
      if (!rule.guard_function(complex, ids)) continue;
      const auto base = static_cast<std::int64_t>(kept.cells.size()) - all.offsets[m];
      kept.cells.insert(kept.cells.end(), cells.begin(), cells.end());
      kept.offsets.push_back(static_cast<std::int64_t>(kept.cells.size()));
      for (int k = 0; k <= E; ++k) kept.bounds.push_back(all.bounds[m * static_cast<std::size_t>(E + 1) + static_cast<std::size_t>(k)] + base);
    }
    return kept;
  }
  return all;
}

}  // namespace topocoll::pattern
