// The scheduler: match (in parallel), choose the matches to rewrite, evaluate
// every replacement on the collection as it was (in parallel), then write.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "core/scratch.hpp"
#include "rewrite/apply/random.hpp"
#include "rewrite/compile/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/apply.hpp"

namespace topocoll {

using rewrite::CompiledTransformation;
using rewrite::MatchSet;
using rewrite::Replacement;
using rewrite::detail::CompiledRule;
using rewrite::detail::Evaluator;
using rewrite::detail::Reg;
using rewrite::detail::Store;

std::string_view name(Strategy s) {
  switch (s) {
    case Strategy::maximal_parallel:
      return "maximal_parallel";
    case Strategy::sequential:
      return "sequential";
    case Strategy::gillespie:
      return "gillespie";
  }
  return "?";
}

const std::vector<Strategy>& all_strategies() {
  static const std::vector<Strategy> all{Strategy::maximal_parallel, Strategy::sequential,
                                         Strategy::gillespie};
  return all;
}

Strategy parse_strategy(std::string_view text) {
  for (Strategy s : all_strategies())
    if (name(s) == text) return s;
  TC_FAIL(ValueError, "unknown strategy '" << text << "' (maximal_parallel, sequential, gillespie)");
}

namespace {

using topocoll::detail::draw;
using topocoll::detail::mix;
using topocoll::detail::uniform;

constexpr std::size_t batch_rows = 512;

/// The cells consumed by the matches chosen so far in a step. The mask is kept per
/// thread across steps and cleared through the list of marked cells, so a step that
/// rewrites k cells costs O(k), not O(cells): the token moves in O(1).
class Consumed {
 public:
  explicit Consumed(std::size_t cells) : mask_(in_use() ? own_ : shared()) {
    // A function right-hand side may apply a transformation itself: it gets its own mask.
    if (&mask_ != &own_) in_use() = true;
    if (mask_.size() < cells) mask_.resize(cells, 0);
    size_ = cells;
  }
  ~Consumed() {
    for (Index c : marked_) mask_[static_cast<std::size_t>(c)] = 0;
    if (&mask_ != &own_) in_use() = false;
  }
  Consumed(const Consumed&) = delete;
  Consumed& operator=(const Consumed&) = delete;
  bool operator[](Index c) const { return mask_[static_cast<std::size_t>(c)] != 0; }
  void take(Index c) {
    mask_[static_cast<std::size_t>(c)] = 1;
    marked_.push_back(c);
  }
  std::span<const std::uint8_t> span() const { return {mask_.data(), size_}; }

 private:
  static std::vector<std::uint8_t>& shared() {
    thread_local std::vector<std::uint8_t> mask;
    return mask;
  }
  static bool& in_use() {
    thread_local bool used = false;
    return used;
  }
  std::vector<std::uint8_t> own_;
  std::vector<std::uint8_t>& mask_;
  std::size_t size_ = 0;
  std::vector<Index> marked_;
};

/// The matches of a rule chosen for rewriting: all of them, or a list.
struct Chosen {
  bool all = false;
  std::vector<std::size_t> list;
  std::size_t size(const MatchSet& ms) const { return all ? ms.size() : list.size(); }
  std::size_t operator()(std::size_t i) const { return all ? i : list[i]; }
};

/// Values computed for one assignment, written at the end of the step.
struct Pending {
  int slot = -1;
  std::span<const Index> cells;  // the written cells (into a MatchSet or `owned`)
  std::vector<Index> owned;
  Store store = Store::f64;
  topocoll::detail::Scratch<double> f;  // values per cell, of the evaluator's storage
  topocoll::detail::Scratch<std::int64_t> i;
};

class Stepper {
 public:
  Stepper(Complex& complex, const CompiledTransformation& t, const ApplyOptions& o)
      : c_(complex), t_(t), o_(o), n_(t.source().n), threads_(topocoll::detail::thread_count(o.threads)) {}

  /// One step; returns the matches rewritten per rule.
  std::vector<std::int64_t> step(std::int64_t s, double* time) {
    std::vector<std::int64_t> applied(t_.rules(), 0);
    recycle();
    pending_.clear();
    records_.clear();
    copies_.clear();
    cleared_.clear();
    made_absent_.clear();
    binding_ = rewrite::detail::bind(t_.program(), c_, o_.parameters, n_, t_.source().p);
    item_terms_.clear();
    auto match = [&](std::size_t r, std::span<const std::uint8_t> consumed) {
      return rewrite::detail::match_rule(t_.rule(r), binding_, c_, consumed, threads_);
    };
    switch (o_.strategy) {
      case Strategy::maximal_parallel: {
        Consumed consumed(static_cast<std::size_t>(c_.count(n_)));
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          sets_.push_back(std::make_unique<MatchSet>(match(r, consumed.span())));
          const MatchSet& ms = *sets_.back();
          Chosen chosen = select(ms, r, s, consumed, r + 1 < t_.rules());
          stage(r, ms, chosen);
          applied[r] = static_cast<std::int64_t>(chosen.size(ms));
        }
        break;
      }
      case Strategy::sequential:
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          sets_.push_back(std::make_unique<MatchSet>(match(r, {})));
          const MatchSet& ms = *sets_.back();
          if (ms.size() == 0) continue;
          stage(r, ms, Chosen{false, {static_cast<std::size_t>(draw(o_.seed, s, 1) % ms.size())}});
          applied[r] = 1;
          break;
        }
        break;
      case Strategy::gillespie: {
        std::vector<double> propensity;
        double total = 0;
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          sets_.push_back(std::make_unique<MatchSet>(match(r, {})));
          propensity.push_back(t_.rule(r).rate * static_cast<double>(sets_.back()->size()));
          total += propensity.back();
        }
        if (total <= 0) break;
        *time += -std::log(uniform(draw(o_.seed, s, 2))) / total;
        double pick = uniform(draw(o_.seed, s, 3)) * total;
        std::size_t r = 0;
        while (r + 1 < sets_.size() && (pick >= propensity[r] || propensity[r] == 0)) pick -= propensity[r++];
        const MatchSet& ms = *sets_[r];
        stage(r, ms, Chosen{false, {static_cast<std::size_t>(draw(o_.seed, s, 4) % ms.size())}});
        applied[r] = 1;
        break;
      }
    }
    commit();
    return applied;
  }

 private:
  /// A maximal set of non-overlapping matches, greedy in an order hashed from the
  /// seed, the step and each match's cells. Marks their cells consumed when later
  /// rules will look.
  Chosen select(const MatchSet& ms, std::size_t r, std::int64_t s, Consumed& consumed, bool later_rules) {
    Chosen chosen;
    if (ms.size() == 0) return chosen;
    if (t_.rule(r).single()) {  // one cell per match, one match per cell: all of them
      chosen.all = true;
      if (later_rules)
        for (Index cell : ms.all_cells()) consumed.take(cell);
      return chosen;
    }
    std::vector<std::pair<std::uint64_t, std::size_t>> order(ms.size());
    const std::uint64_t base = draw(o_.seed, s, 0x100 + r);
    for (std::size_t m = 0; m < ms.size(); ++m) {
      std::uint64_t h = base;
      for (Index cell : ms.match(m)) h = mix(h ^ static_cast<std::uint64_t>(cell));
      order[m] = {h, m};
    }
    std::sort(order.begin(), order.end());
    for (auto [h, m] : order) {
      auto cells = ms.match(m);
      if (std::any_of(cells.begin(), cells.end(), [&](Index c) { return consumed[c]; })) continue;
      for (Index cell : cells) consumed.take(cell);
      chosen.list.push_back(m);
    }
    std::sort(chosen.list.begin(), chosen.list.end());
    return chosen;
  }

  /// Evaluates the replacements of the chosen matches of rule r, for commit().
  void stage(std::size_t r, const MatchSet& ms, const Chosen& chosen) {
    const CompiledRule& rule = t_.rule(r);
    const auto E = static_cast<std::size_t>(ms.elements);
    const std::size_t count = chosen.size(ms);
    if (count == 0) return;
    if (rule.function) {
      stage_function(rule, ms, chosen);
      return;
    }
    for (std::size_t k = 0; k < E; ++k) {
      const auto& rep = rule.replacements[k];
      if (rep.kind == Replacement::Kind::keep) continue;
      // One row per cell of element k in every chosen match; the other elements'
      // columns give their (single) cell, or nothing for a repeated one.
      std::vector<std::vector<Index>> rows(E);
      std::span<const Index> target;
      if (chosen.all && E == 1) {
        target = ms.all_cells();
      } else {
        for (std::size_t i = 0; i < count; ++i) {
          const std::size_t m = chosen(i);
          for (Index cell : ms.element(m, static_cast<int>(k)))
            for (std::size_t j = 0; j < E; ++j) {
              const auto span = ms.element(m, static_cast<int>(j));
              rows[j].push_back(j == k ? cell : span.size() == 1 ? span[0] : -1);
            }
        }
        target = rows[k];
      }
      if (rep.kind == Replacement::Kind::copy) {
        const auto source = static_cast<std::size_t>(rep.source);
        for (std::size_t row = 0; row < target.size(); ++row)
          copies_.emplace_back(target[row], rows[source].empty() ? target[row] : rows[source][row]);
        continue;
      }
      if (rep.kind == Replacement::Kind::record) {
        std::vector<int> slots;
        for (const auto& a : rep.assignments) slots.push_back(a.slot);
        for (Index cell : target) cleared_.emplace_back(cell, slots);
      }
      evaluate(rule, k, rows, target);
      if (!rep.absent_slots.empty())
        for (Index cell : target) made_absent_.emplace_back(cell, &rep.absent_slots);
    }
  }

  /// The assignments of element k's replacement over the rows, in parallel.
  void evaluate(const CompiledRule& rule, std::size_t k, std::vector<std::vector<Index>>& rows,
                std::span<const Index> target) {
    const auto& rep = rule.replacements[k];
    const std::size_t count = target.size();
    const std::size_t first = pending_.size();
    for (const auto& a : rep.assignments) {
      Pending p;
      p.slot = a.slot;
      if (rows[k].empty())
        p.cells = target;  // a view of the MatchSet, which outlives the commit
      else {
        p.owned.assign(target.begin(), target.end());
        p.cells = p.owned;
      }
      p.store = a.value->store;
      if (p.store == Store::f64)
        p.f.at_least(count);
      else
        p.i.at_least(count);
      pending_.push_back(std::move(p));
    }
    share_item_terms(rep, count);
    const std::size_t E = rows.size();
    std::vector<std::size_t> failed(topocoll::detail::chunks(count, threads_), count);
    topocoll::detail::parallel_chunks(
        count, threads_, [&](std::size_t chunk, std::size_t lo, std::size_t hi) {
          Evaluator ev(binding_);
          std::vector<const Index*> cols(E, nullptr);
          for (std::size_t start = lo; start < hi; start += batch_rows) {
            const std::size_t n = std::min(batch_rows, hi - start);
            for (std::size_t j = 0; j < E; ++j)
              cols[j] = j == k ? target.data() + start : rows[j].empty() ? nullptr : rows[j].data() + start;
            ev.reset(n, cols);
            for (std::size_t a = 0; a < rep.assignments.size(); ++a) {
              const Reg& v = ev.eval(rep.assignments[a].value);
              Pending& p = pending_[first + a];
              if (p.store == Store::f64)
                std::copy(v.f.begin(), v.f.begin() + static_cast<std::ptrdiff_t>(n),
                          p.f.vector().data() + start);
              else
                std::copy(v.i.begin(), v.i.begin() + static_cast<std::ptrdiff_t>(n),
                          p.i.vector().data() + start);
            }
            for (std::size_t row = 0; row < n && failed[chunk] == count; ++row)
              if (!ev.ok[row]) failed[chunk] = start + row;
          }
        });
    const std::size_t bad = *std::min_element(failed.begin(), failed.end());
    TC_REQUIRE(bad == count, ValueError,
               "transformation '"
                   << t_.source().name << "', rule '" << rule.name << "', replacement of element " << k
                   << ": cell " << target[bad]
                   << " (or a cell it reads) lacks a field the replacement reads; nothing was written");
  }

  /// Folds whose terms read only the visited cells are evaluated once per cell when
  /// the rows visit most cells anyway (Life: each cell is a neighbour of 8 rows).
  void share_item_terms(const rewrite::detail::CompiledReplacement& rep, std::size_t rows) {
    std::vector<const rewrite::detail::Node*> roots;
    for (const auto& a : rep.assignments) roots.push_back(a.value);
    for (const auto* fold : rewrite::detail::item_only_folds(roots)) {
      const auto id = static_cast<std::size_t>(fold->id);
      if (id < binding_.item_terms.size() && binding_.item_terms[id]) continue;
      if (4 * rows < static_cast<std::size_t>(c_.count(fold->item_dim))) continue;
      item_terms_.push_back(std::make_unique<rewrite::detail::ItemTerms>(
          rewrite::detail::evaluate_item_terms(binding_, fold, threads_)));
      binding_.item_terms.resize(binding_.nodes, nullptr);
      binding_.item_terms[id] = item_terms_.back().get();
    }
  }

  void stage_function(const CompiledRule& rule, const MatchSet& ms, const Chosen& chosen) {
    for (std::size_t i = 0; i < chosen.size(ms); ++i) {
      auto cells = ms.match(chosen(i));
      std::vector<CellId> ids(cells.begin(), cells.end());
      std::vector<Record> out = rule.function(c_, ids);
      TC_REQUIRE(out.size() == ids.size(), ValueError,
                 "transformation '" << t_.source().name << "', rule '" << rule.name
                                    << "': the function returned " << out.size() << " values for a match of "
                                    << ids.size() << " cells");
      // Types are checked now, so that a bad value leaves the collection unchanged.
      for (const Record& record : out)
        for (const auto& [field, value] : record) {
          check_identifier(field, "field");
          const Column* col = c_.fields(n_).find(field);
          TC_REQUIRE(!col || col->type() == type_of(value), TypeError,
                     "transformation '" << t_.source().name << "', rule '" << rule.name
                                        << "': the function gives field '" << field << "' a "
                                        << type_of(value).name() << " value; it is a " << col->type().name());
        }
      for (std::size_t x = 0; x < ids.size(); ++x) records_.emplace_back(cells[x], std::move(out[x]));
    }
  }

  /// The last step's big buffers go back to the pool for the next.
  void recycle() {
    for (auto& set : sets_) topocoll::detail::ScratchPool<Index>::give(std::move(set->cells));
    sets_.clear();
  }

 public:
  ~Stepper() { recycle(); }

 private:
  void write(const Pending& p) {
    Column& col = *binding_.columns[static_cast<std::size_t>(p.slot)];
    const std::size_t count = p.cells.size();
    const FieldKind kind = col.type().kind();
    if (kind == FieldKind::symbol) {  // keeps the symbol index valid
      const std::int64_t* ids = p.i.vector().data();
      for (std::size_t r = 0; r < count; ++r)
        col.write_symbol(static_cast<std::size_t>(p.cells[r]), static_cast<std::int32_t>(ids[r]));
      return;
    }
    // Every row written (the cells of one step's writes are distinct): the column
    // is present everywhere and drops its mask, which later steps need not check.
    if (count == col.rows()) col.set_all_present();
    const Column::RawRows raw = col.raw_rows();
    const double* pf = p.f.vector().data();
    const std::int64_t* pi = p.i.vector().data();
    const Index* cells = p.cells.data();
    topocoll::detail::parallel_chunks(count, threads_, [&](std::size_t, std::size_t lo, std::size_t hi) {
      // Consecutive cells (a rule every cell passes): a plain copy.
      const bool consecutive = hi > lo && std::adjacent_find(cells + lo, cells + hi, [](Index x, Index y) {
                                            return y != x + 1;
                                          }) == cells + hi;
      switch (kind) {
        case FieldKind::float64: {
          auto* out = reinterpret_cast<double*>(raw.values);
          if (p.store == Store::f64 && consecutive)
            std::copy(pf + lo, pf + hi, out + cells[lo]);
          else if (p.store == Store::f64)
            for (std::size_t r = lo; r < hi; ++r) out[cells[r]] = pf[r];
          else
            for (std::size_t r = lo; r < hi; ++r) out[cells[r]] = static_cast<double>(pi[r]);
          break;
        }
        case FieldKind::int64:
        case FieldKind::cell: {
          auto* out = reinterpret_cast<std::int64_t*>(raw.values);
          for (std::size_t r = lo; r < hi; ++r) out[cells[r]] = pi[r];
          break;
        }
        case FieldKind::boolean: {
          auto* out = reinterpret_cast<std::uint8_t*>(raw.values);
          for (std::size_t r = lo; r < hi; ++r) out[cells[r]] = pi[r] != 0;
          break;
        }
        default:
          break;
      }
      if (raw.present)
        for (std::size_t r = lo; r < hi; ++r) raw.present[cells[r]] = 1;
    });
  }

  void commit() {
    // Copies read the values as they were, before anything is written.
    std::vector<Record> copied;
    for (auto [dst, src] : copies_) copied.push_back(c_.values().record(n_, src));
    // A record replacement: the fields it does not assign go absent.
    for (const auto& [cell, slots] : cleared_)
      for (const auto& col : c_.fields(n_).columns()) {
        const bool assigned = std::any_of(slots.begin(), slots.end(), [&](int s) {
          return binding_.columns[static_cast<std::size_t>(s)] == col.get();
        });
        if (assigned) continue;
        if (col->type().kind() == FieldKind::symbol)
          col->write_symbol(static_cast<std::size_t>(cell), 0, false);
        else
          col->set_present(static_cast<std::size_t>(cell), false);
      }
    for (const Pending& p : pending_) write(p);
    for (const auto& [cell, slots] : made_absent_)
      for (int slot : *slots) {
        Column* col = binding_.columns[static_cast<std::size_t>(slot)];
        if (col->type().kind() == FieldKind::symbol)
          col->write_symbol(static_cast<std::size_t>(cell), 0, false);
        else
          col->set_present(static_cast<std::size_t>(cell), false);
      }
    for (std::size_t k = 0; k < copies_.size(); ++k) c_.values().replace(n_, copies_[k].first, copied[k]);
    for (const auto& [cell, record] : records_) c_.values().fuse(n_, cell, record);
  }

  Complex& c_;
  const CompiledTransformation& t_;
  const ApplyOptions& o_;
  int n_;
  int threads_;
  rewrite::detail::Binding binding_;
  std::vector<std::unique_ptr<MatchSet>> sets_;  // alive until the commit: Pending views them
  std::vector<Pending> pending_;
  std::vector<std::unique_ptr<rewrite::detail::ItemTerms>> item_terms_;  // for this step's binding
  std::vector<std::pair<Index, Record>> records_;
  std::vector<std::pair<Index, Index>> copies_;
  std::vector<std::pair<Index, std::vector<int>>> cleared_;
  std::vector<std::pair<Index, const std::vector<int>*>> made_absent_;  // <undef> written
};

}  // namespace

ApplyResult apply(Complex& complex, const CompiledTransformation& t, const ApplyOptions& o) {
  TC_REQUIRE(o.iterations >= 0, ValueError, "apply: iterations = " << o.iterations << " must be >= 0");
  TC_REQUIRE(o.every >= 1, ValueError, "apply: every = " << o.every << " must be >= 1");
  TC_REQUIRE(o.threads >= 0, ValueError, "apply: threads = " << o.threads << " must be >= 0");
  const int n = t.source().n;
  TC_REQUIRE(n <= complex.dimension(), ValueError,
             "apply: transformation '" << t.source().name << "' is on " << n
                                       << "-cells; this complex has dimension " << complex.dimension());
  for (const auto& [field, type] : t.created_fields())
    if (!complex.fields(n).contains(field)) complex.fields(n).add(field, type, false);
  ApplyResult result;
  result.applied.assign(t.rules(), 0);
  Stepper stepper(complex, t, o);
  for (std::int64_t k = 0; k < o.iterations; ++k) {
    const std::vector<std::int64_t> applied = stepper.step(o.first_step + k, &result.time);
    std::int64_t total = 0;
    for (std::size_t r = 0; r < applied.size(); ++r) {
      result.applied[r] += applied[r];
      total += applied[r];
    }
    ++result.steps;
    result.fixpoint = total == 0;
    if (result.fixpoint && !o.until_fixpoint) {
      // Nothing matches, so the remaining steps would change nothing (matching does
      // not depend on the seed): they count as taken.
      result.steps = o.iterations;
    }
    const bool last = result.fixpoint || k + 1 == o.iterations;
    if (o.progress && (result.steps % o.every == 0 || last)) o.progress(result.steps);
    if (result.fixpoint) break;
  }
  return result;
}

Loop& Loop::add(const rewrite::CompiledTransformation& t, ApplyOptions options, std::int64_t period) {
  TC_REQUIRE(period >= 1, ValueError, "Loop::add: period = " << period << " must be >= 1");
  entries_.push_back({&t, nullptr, std::move(options), period, {}});
  return *this;
}

Loop& Loop::add(const rewrite::CompiledPatch& p, ApplyOptions options, std::int64_t period) {
  TC_REQUIRE(period >= 1, ValueError, "Loop::add: period = " << period << " must be >= 1");
  entries_.push_back({nullptr, &p, std::move(options), period, {}});
  return *this;
}

Loop& Loop::add(std::function<void(Complex&, std::int64_t)> action, std::int64_t period) {
  TC_REQUIRE(period >= 1, ValueError, "Loop::add: period = " << period << " must be >= 1");
  TC_REQUIRE(static_cast<bool>(action), ValueError, "Loop::add: an empty action");
  entries_.push_back({nullptr, nullptr, {}, period, std::move(action)});
  return *this;
}

std::vector<std::int64_t> Loop::run(std::int64_t steps) {
  TC_REQUIRE(steps >= 0, ValueError, "Loop::run: steps = " << steps << " must be >= 0");
  std::vector<std::int64_t> applied(entries_.size(), 0);
  for (std::int64_t s = 0; s < steps; ++s, ++step_) {
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      Entry& entry = entries_[e];
      if (step_ % entry.period != 0) continue;
      if (entry.action) {
        entry.action(complex_, step_);
        continue;
      }
      ApplyOptions o = entry.options;
      o.iterations = 1;
      o.first_step = step_;
      o.until_fixpoint = false;
      const ApplyResult r =
          entry.patch ? apply(complex_, *entry.patch, o) : apply(complex_, *entry.transformation, o);
      for (std::int64_t x : r.applied) applied[e] += x;
      time_ += r.time;
    }
  }
  return applied;
}

}  // namespace topocoll
