#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "pattern/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/schedule/scheduler.hpp"

namespace topocoll {

using pattern::CompiledTransformation;
using pattern::MatchSet;
using pattern::Replacement;
using pattern::detail::CompiledRule;

std::string_view name(Strategy s) {
  switch (s) {
    case Strategy::maximal_parallel: return "maximal_parallel";
    case Strategy::sequential: return "sequential";
    case Strategy::gillespie: return "gillespie";
  }
  return "?";
}

Strategy parse_strategy(std::string_view text) {
  for (Strategy s : {Strategy::maximal_parallel, Strategy::sequential, Strategy::gillespie})
    if (name(s) == text) return s;
  TC_FAIL(ValueError, "unknown strategy '" << text << "' (maximal_parallel, sequential, gillespie)");
}

namespace {

/// splitmix64: a counter-based stream, so random choices depend on (seed, step,
/// purpose) only, never on threads or enumeration order.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
std::uint64_t draw(std::uint64_t seed, std::int64_t step, std::uint64_t purpose) {
  return mix(mix(mix(seed) ^ static_cast<std::uint64_t>(step)) ^ purpose);
}
double uniform(std::uint64_t bits) { return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)

/// Writes staged during a step and made at its end, so that every replacement
/// reads the collection as it was before the step.
struct Writes {
  struct Value_ {
    Index cell;
    double f;
    std::int64_t i;
  };
  std::vector<std::vector<Value_>> by_slot;      // per column slot
  std::vector<Index> cleared;                    // cells whose value becomes exactly their record
  std::vector<std::pair<Index, std::vector<std::size_t>>> kept;  // for cleared: the slots assigned
  std::vector<std::pair<Index, Index>> copies;   // (destination, source)
  std::vector<std::pair<Index, Record>> records;  // from functions: fused into the cell
};

class Stepper {
 public:
  Stepper(Complex& complex, const CompiledTransformation& t, const ApplyOptions& o)
      : c_(complex), t_(t), o_(o), n_(t.source().n), threads_(detail::thread_count(o.threads)) {
    consumed_.assign(static_cast<std::size_t>(complex.count(n_)), 0);
  }

  /// One step; returns the matches rewritten per rule.
  std::vector<std::int64_t> step(std::int64_t s, double* time) {
    std::vector<std::int64_t> applied(t_.rules(), 0);
    writes_ = Writes{};
    writes_.by_slot.assign(t_.program().slots.size(), {});
    binding_ = pattern::detail::bind(t_.program(), c_, o_.parameters, n_, t_.source().p);
    switch (o_.strategy) {
      case Strategy::maximal_parallel:
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          MatchSet ms = t_.match(c_, r, consumed_, o_.parameters, threads_);
          std::vector<std::size_t> chosen = select(ms, r, s);
          for (std::size_t m : chosen)
            for (Index cell : ms.match(m)) take(cell);
          stage(r, ms, chosen);
          applied[r] = static_cast<std::int64_t>(chosen.size());
        }
        break;
      case Strategy::sequential:
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          MatchSet ms = t_.match(c_, r, {}, o_.parameters, threads_);
          if (ms.size() == 0) continue;
          const std::size_t m = static_cast<std::size_t>(draw(o_.seed, s, 1) % ms.size());
          stage(r, ms, {m});
          applied[r] = 1;
          break;
        }
        break;
      case Strategy::gillespie: {
        std::vector<MatchSet> all;
        std::vector<double> propensity;
        double total = 0;
        for (std::size_t r = 0; r < t_.rules(); ++r) {
          all.push_back(t_.match(c_, r, {}, o_.parameters, threads_));
          propensity.push_back(t_.rule(r).rate * static_cast<double>(all.back().size()));
          total += propensity.back();
        }
        if (total <= 0) break;
        *time += -std::log(uniform(draw(o_.seed, s, 2))) / total;
        double pick = uniform(draw(o_.seed, s, 3)) * total;
        std::size_t r = 0;
        while (r + 1 < all.size() && (pick >= propensity[r] || propensity[r] == 0)) pick -= propensity[r++];
        const std::size_t m = static_cast<std::size_t>(draw(o_.seed, s, 4) % all[r].size());
        stage(r, all[r], {m});
        applied[r] = 1;
        break;
      }
    }
    commit();
    for (Index cell : touched_) consumed_[static_cast<std::size_t>(cell)] = 0;
    touched_.clear();
    return applied;
  }

 private:
  void take(Index cell) {
    consumed_[static_cast<std::size_t>(cell)] = 1;
    touched_.push_back(cell);
  }

  /// A maximal set of non-overlapping matches, greedy by seeded priority.
  std::vector<std::size_t> select(const MatchSet& ms, std::size_t r, std::int64_t s) {
    std::vector<std::size_t> chosen;
    if (ms.size() == 0) return chosen;
    if (t_.rule(r).single()) {  // one cell per match, one match per cell
      chosen.resize(ms.size());
      std::iota(chosen.begin(), chosen.end(), std::size_t{0});
      return chosen;
    }
    std::vector<std::pair<std::uint64_t, std::size_t>> order(ms.size());
    for (std::size_t m = 0; m < ms.size(); ++m) {
      std::uint64_t h = draw(o_.seed, s, 0x100 + r);
      for (Index cell : ms.match(m)) h = mix(h ^ static_cast<std::uint64_t>(cell));
      order[m] = {h, m};
    }
    std::sort(order.begin(), order.end());
    std::vector<Index> local;
    for (auto [h, m] : order) {
      auto cells = ms.match(m);
      bool free = true;
      for (Index cell : cells) free = free && !consumed_[static_cast<std::size_t>(cell)];
      if (!free) continue;
      for (Index cell : cells) take(cell);
      chosen.push_back(m);
    }
    // take() marked them; the caller marks again harmlessly.
    std::sort(chosen.begin(), chosen.end());
    return chosen;
  }

  /// Evaluates the replacements of the chosen matches of rule r into writes_.
  void stage(std::size_t r, const MatchSet& ms, const std::vector<std::size_t>& chosen) {
    const CompiledRule& rule = t_.rule(r);
    const auto E = static_cast<std::size_t>(ms.elements);
    if (rule.function) {
      for (std::size_t m : chosen) {
        auto cells = ms.match(m);
        std::vector<CellId> ids(cells.begin(), cells.end());
        std::vector<Record> out = rule.function(c_, ids);
        TC_REQUIRE(out.size() == ids.size(), ValueError,
                   "transformation '" << t_.source().name << "', rule '" << rule.name << "': the function returned "
                                      << out.size() << " values for a match of " << ids.size() << " cells");
        for (std::size_t i = 0; i < ids.size(); ++i) writes_.records.emplace_back(cells[i], std::move(out[i]));
      }
      return;
    }
    for (std::size_t k = 0; k < E; ++k) {
      const auto& rep = rule.replacements[k];
      if (rep.kind == Replacement::Kind::keep) continue;
      // One row per cell of element k in every chosen match.
      std::vector<std::vector<Index>> rows(E);
      for (std::size_t m : chosen) {
        const std::int64_t* bounds = ms.bounds.data() + m * (E + 1);
        for (std::int64_t x = bounds[k]; x < bounds[k + 1]; ++x) {
          for (std::size_t j = 0; j < E; ++j) {
            const bool plain = bounds[j + 1] - bounds[j] == 1;
            rows[j].push_back(j == k ? ms.cells[static_cast<std::size_t>(x)]
                                     : plain ? ms.cells[static_cast<std::size_t>(bounds[j])] : -1);
          }
        }
      }
      const std::size_t count = rows[k].size();
      if (rep.kind == Replacement::Kind::copy) {
        for (std::size_t row = 0; row < count; ++row)
          writes_.copies.emplace_back(rows[k][row], rows[static_cast<std::size_t>(rep.source)][row]);
        continue;
      }
      if (rep.kind == Replacement::Kind::record) {
        std::vector<std::size_t> slots;
        for (const auto& a : rep.assignments) slots.push_back(static_cast<std::size_t>(a.slot));
        for (std::size_t row = 0; row < count; ++row) writes_.kept.emplace_back(rows[k][row], slots);
      }
      std::vector<const Index*> cols(E);
      constexpr std::size_t batch = 512;
      for (std::size_t start = 0; start < count; start += batch) {
        const std::size_t n = std::min(batch, count - start);
        for (std::size_t j = 0; j < E; ++j) cols[j] = rows[j].data() + start;
        pattern::detail::Evaluator ev(binding_, n, cols);
        for (const auto& a : rep.assignments) {
          const pattern::detail::Reg& v = ev.eval(a.value);
          auto& out = writes_.by_slot[static_cast<std::size_t>(a.slot)];
          for (std::size_t row = 0; row < n; ++row)
            out.push_back({cols[k][row], v.as_f(row), v.store == pattern::detail::Store::i64 ? v.i[row] : 0});
        }
        for (std::size_t row = 0; row < n; ++row)
          TC_REQUIRE(ev.ok[row], ValueError,
                     "transformation '" << t_.source().name << "', rule '" << rule.name << "', replacement of element "
                                        << k << ": cell " << cols[k][row]
                                        << " (or a cell it reads) lacks a field the replacement reads");
      }
    }
  }

  void write(Column& col, Index cell, double f, std::int64_t i) {
    const auto row = static_cast<std::size_t>(cell);
    std::byte* p = col.row_bytes(row);
    switch (col.type().kind()) {
      case FieldKind::float64: std::memcpy(p, &f, 8); break;
      case FieldKind::int64:
      case FieldKind::cell: std::memcpy(p, &i, 8); break;
      case FieldKind::boolean: *p = std::byte(i ? 1 : 0); break;
      case FieldKind::symbol: col.write_symbol(row, static_cast<std::int32_t>(i)); return;
      case FieldKind::vector: return;
    }
    col.set_present(row, true);
  }

  void commit() {
    FieldTable& table = c_.fields(n_);
    // Copies read the old values first.
    std::vector<Record> copied;
    for (auto [dst, src] : writes_.copies) copied.push_back(c_.values().record(n_, src));
    for (const auto& [cell, keep] : writes_.kept) {
      // The value becomes exactly the record: every field not assigned goes absent.
      for (std::size_t s = 0; s < t_.program().slots.size(); ++s) (void)s;
      for (const auto& col : table.columns()) {
        bool assigned = false;
        for (std::size_t slot : keep) assigned = assigned || binding_.columns[slot] == col.get();
        if (assigned) continue;
        if (col->type().kind() == FieldKind::symbol) col->write_symbol(static_cast<std::size_t>(cell), 0, false);
        else col->set_present(static_cast<std::size_t>(cell), false);
      }
    }
    for (std::size_t slot = 0; slot < writes_.by_slot.size(); ++slot) {
      if (writes_.by_slot[slot].empty()) continue;
      Column& col = *binding_.columns[slot];
      for (const auto& w : writes_.by_slot[slot]) write(col, w.cell, w.f, w.i);
    }
    for (std::size_t k = 0; k < writes_.copies.size(); ++k)
      c_.values().replace(n_, writes_.copies[k].first, copied[k]);
    for (const auto& [cell, record] : writes_.records) c_.values().fuse(n_, cell, record);
  }

  Complex& c_;
  const CompiledTransformation& t_;
  const ApplyOptions& o_;
  int n_;
  int threads_;
  std::vector<std::uint8_t> consumed_;
  std::vector<Index> touched_;
  Writes writes_;
  pattern::detail::Binding binding_;
};

}  // namespace

ApplyResult apply(Complex& complex, const CompiledTransformation& t, const ApplyOptions& o) {
  TC_REQUIRE(o.iterations >= 0, ValueError, "apply: iterations = " << o.iterations << " must be >= 0");
  TC_REQUIRE(o.every >= 1, ValueError, "apply: every = " << o.every << " must be >= 1");
  TC_REQUIRE(o.threads >= 0, ValueError, "apply: threads = " << o.threads << " must be >= 0");
  const int n = t.source().n;
  TC_REQUIRE(n <= complex.dimension(), ValueError,
             "apply: transformation '" << t.source().name << "' is on " << n << "-cells; this complex has dimension "
                                       << complex.dimension());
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
    if (o.progress && (result.steps % o.every == 0 || result.fixpoint)) o.progress(result.steps);
    if (result.fixpoint) break;
  }
  return result;
}

Loop& Loop::add(const pattern::CompiledTransformation& t, ApplyOptions options, std::int64_t period) {
  TC_REQUIRE(period >= 1, ValueError, "Loop::add: period = " << period << " must be >= 1");
  entries_.push_back({&t, std::move(options), period, {}});
  return *this;
}

Loop& Loop::add(std::function<void(Complex&, std::int64_t)> action, std::int64_t period) {
  TC_REQUIRE(period >= 1, ValueError, "Loop::add: period = " << period << " must be >= 1");
  TC_REQUIRE(static_cast<bool>(action), ValueError, "Loop::add: an empty action");
  entries_.push_back({nullptr, {}, period, std::move(action)});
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
      const ApplyResult r = apply(complex_, *entry.transformation, o);
      for (std::int64_t x : r.applied) applied[e] += x;
      time_ += r.time;
    }
  }
  return applied;
}

}  // namespace topocoll
