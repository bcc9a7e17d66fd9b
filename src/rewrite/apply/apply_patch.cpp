// Applying patches: match, choose non-overlapping matches, evaluate the values on
// the collection as it was, then commit onto the map — the merges of the step as one
// sewing batch, the other operations as one edit — and write the values.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "rewrite/apply/random.hpp"
#include "rewrite/compile/compiled_patch_data.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/apply.hpp"

namespace topocoll {

using rewrite::CompiledPatch;
using rewrite::PatchMatches;
using rewrite::PatchOp;
using rewrite::detail::CompiledPatchData;
using rewrite::detail::Evaluator;
using rewrite::detail::Operand;
using rewrite::detail::Reg;
using rewrite::detail::Store;

namespace {

using topocoll::detail::draw;
using topocoll::detail::mix;
using topocoll::detail::uniform;

/// A staged value: written to the cell `target` of match `match` after the step.
struct Staged {
  std::size_t match;
  Operand target;
  int dim;
  int slot;
  FieldType type;
  double f;
  std::int64_t i;
};

/// The state of one partition (see PatchStepper::partition): the parts the 2-cell
/// is cut into so far, and the polygon vertices by operand.
class FaceCutter {
 public:
  FaceCutter(Editor& ed, const rewrite::detail::CompiledOp& op, std::string where, EditCell face)
      : ed_(ed),
        op_(op),
        where_(std::move(where)),
        pieces_{face},
        boundary_(ed.vertex_ids_of(face)),
        inner_(op.creates >= 0 ? -1 - op.creates : 0) {}

  /// Vertices by operand: the face's own (the inner one is created later).
  template <class Resolve>
  void locate_vertices(Resolve& resolve) {
    for (const auto& poly : op_.polygons)
      for (Operand o : poly) {
        if (op_.creates >= 0 && o == inner_) continue;
        if (vertex_.count(o)) continue;
        vertex_[o] = resolve(o);
        vid_[o] = ed_.id(vertex_[o]);
        TC_REQUIRE(std::count(boundary_.begin(), boundary_.end(), vid_[o]), TopologyError,
                   where_ << ": a polygon's vertex (id " << vid_[o] << ") is not on the 2-cell");
      }
  }

  /// The inner vertex: on a chord between two of its polygon neighbours that are not
  /// adjacent on the 2-cell (a fan of triangles has such a pair too).
  EditCell place_inner_vertex() {
    std::vector<Operand> around;
    for (const auto& poly : op_.polygons)
      for (std::size_t i = 0; i < poly.size(); ++i)
        if (poly[i] == inner_)
          for (Operand o : {poly[(i + poly.size() - 1) % poly.size()], poly[(i + 1) % poly.size()]})
            if (std::find(around.begin(), around.end(), o) == around.end()) around.push_back(o);
    TC_REQUIRE(!around.empty(), ValueError, where_ << ": the inner vertex is in no polygon");
    Operand u = 0, w = 0;
    bool found = false;
    for (std::size_t i = 0; i < around.size() && !found; ++i)
      for (std::size_t j = i + 1; j < around.size() && !found; ++j)
        if (!on_boundary_edge(vid_[around[i]], vid_[around[j]])) {
          u = around[i];
          w = around[j];
          found = true;
        }
    TC_REQUIRE(
        found, TopologyError,
        where_
            << ": the inner vertex's neighbours are pairwise adjacent on the 2-cell; no chord can hold it");
    const EditCell e = split_between(vid_[u], vid_[w], vertex_[u], vertex_[w]);
    const EditCell v = ed_.split_edge(e);
    vertex_[inner_] = v;
    vid_[inner_] = ed_.id(v);
    done_.emplace_back(vid_[u], vid_[inner_]);
    done_.emplace_back(vid_[inner_], vid_[w]);
    return v;
  }

  /// Every side of every polygon that is not a side of the 2-cell becomes a chord.
  void cut_chords() {
    for (const auto& poly : op_.polygons)
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Operand a = poly[i], b = poly[(i + 1) % poly.size()];
        chord(vid_[a], vid_[b], vertex_[a], vertex_[b]);
      }
  }

  /// Names the parts by their polygons; removes those no polygon lists.
  template <class Created>
  void name_parts(Created& created) {
    std::vector<std::uint8_t> listed(pieces_.size(), 0);
    for (std::size_t q = 0; q < op_.polygons.size(); ++q) {
      std::vector<CellId> want;
      for (Operand o : op_.polygons[q]) want.push_back(vid_[o]);
      std::sort(want.begin(), want.end());
      bool matched = false;
      for (std::size_t p = 0; p < pieces_.size() && !matched; ++p) {
        auto ids = ed_.vertex_ids_of(pieces_[p]);
        std::sort(ids.begin(), ids.end());
        if (ids == want) {
          listed[p] = 1;
          matched = true;
          if (op_.pieces[q] >= 0) created(op_.pieces[q], pieces_[p]);
        }
      }
      if (!matched) fail_unmatched(q, want);
    }
    for (std::size_t p = 0; p < pieces_.size(); ++p)
      if (!listed[p]) ed_.remove(pieces_[p]);
  }

 private:
  bool on_boundary_edge(CellId a, CellId b) const {
    for (std::size_t i = 0; i < boundary_.size(); ++i) {
      const CellId x = boundary_[i], y = boundary_[(i + 1) % boundary_.size()];
      if ((x == a && y == b) || (x == b && y == a)) return true;
    }
    return false;
  }

  /// Splits the part that has both vertices by an edge between them.
  EditCell split_between(CellId a, CellId b, EditCell va, EditCell vb) {
    for (std::size_t p = 0; p < pieces_.size(); ++p) {
      const auto ids = ed_.vertex_ids_of(pieces_[p]);
      if (std::count(ids.begin(), ids.end(), a) && std::count(ids.begin(), ids.end(), b)) {
        EditCell part;
        const EditCell e = ed_.split_face(pieces_[p], va, vb, &part);
        pieces_.push_back(part);
        return e;
      }
    }
    TC_FAIL(TopologyError, where_ << ": no part of the 2-cell has both vertices " << a << " and " << b
                                  << " (the polygons do not tile it)");
  }

  void chord(CellId a, CellId b, EditCell va, EditCell vb) {
    if (on_boundary_edge(a, b)) return;
    for (auto [x, y] : done_)
      if ((x == a && y == b) || (x == b && y == a)) return;
    split_between(a, b, va, vb);
    done_.emplace_back(a, b);
  }

  [[noreturn]] void fail_unmatched(std::size_t q, const std::vector<CellId>& want) const {
    std::ostringstream parts;
    for (std::size_t p = 0; p < pieces_.size(); ++p) {
      parts << " (";
      for (CellId v : ed_.vertex_ids_of(pieces_[p])) parts << ' ' << v;
      parts << " )";
    }
    std::ostringstream wanted;
    for (CellId v : want) wanted << ' ' << v;
    TC_FAIL(TopologyError, where_ << ": polygon " << q << " (vertices" << wanted.str()
                                  << ") is not one of the parts its chords cut:" << parts.str());
  }

  Editor& ed_;
  const rewrite::detail::CompiledOp& op_;
  const std::string where_;
  std::vector<EditCell> pieces_;
  const std::vector<CellId> boundary_;
  const Operand inner_;
  std::map<Operand, EditCell> vertex_;
  std::map<Operand, CellId> vid_;
  std::vector<std::pair<CellId, CellId>> done_;  // chords cut (or sides of the inner vertex)
};

class PatchStepper {
 public:
  PatchStepper(Complex& complex, const CompiledPatch& patch, const ApplyOptions& o)
      : c_(complex), p_(patch), d_(patch.data()), o_(o) {}

  std::int64_t step(std::int64_t s, double* time) {
    const rewrite::detail::Binding b = rewrite::detail::bind(d_.program, c_, o_.parameters, -1, -1);
    const PatchMatches all =
        rewrite::detail::match_patch(d_, b, c_, topocoll::detail::thread_count(o_.threads));
    std::vector<std::size_t> chosen;
    switch (o_.strategy) {
      case Strategy::maximal_parallel:
        chosen = maximal(all, s);
        break;
      case Strategy::sequential:
        if (all.size() > 0) chosen = {static_cast<std::size_t>(draw(o_.seed, s, 1) % all.size())};
        break;
      case Strategy::gillespie: {
        const double total = p_.source().rate * static_cast<double>(all.size());
        if (total <= 0) break;
        *time += -std::log(uniform(draw(o_.seed, s, 2))) / total;
        chosen = {static_cast<std::size_t>(draw(o_.seed, s, 4) % all.size())};
        break;
      }
    }
    if (chosen.empty()) return 0;
    const std::vector<Staged> staged = stage(b, all, chosen);
    cap_ = cell_cap();
    commit(all, chosen, staged);
    return static_cast<std::int64_t>(chosen.size());
  }

  /// The renaming of the last commit that changed the topology (see ApplyResult).
  const std::optional<Renaming>& renamed() const { return renamed_; }

 private:
  /// The cells a step may grow the complex to: max_cells, and max_bytes at the bytes
  /// per cell the complex has now.
  CellId cell_cap() const {
    CellId total = 0;
    for (CellId x : c_.counts()) total += x;
    const double per_cell =
        static_cast<double>(c_.memory_bytes()) / static_cast<double>(std::max<CellId>(total, 1));
    const std::size_t bytes = o_.max_bytes > 0 ? o_.max_bytes : default_max_bytes();
    const double from_bytes = static_cast<double>(bytes) / std::max(per_cell, 1.0);
    CellId cap = from_bytes < 9e18 ? static_cast<CellId>(from_bytes) : std::numeric_limits<CellId>::max();
    if (o_.max_cells > 0) cap = std::min(cap, o_.max_cells);
    return cap;
  }

  /// Checked after each match's operations, inside the edit: passing the cap throws,
  /// and the edit puts back what the step had done.
  void check_cap(const Editor& ed) const {
    const CellId now = ed.total_cells();
    TC_REQUIRE(now <= cap_, ResourceError,
               "patch '" << p_.source().name << "': this step would grow the complex past " << cap_
                         << " cells (" << now << " so far; the caps are max_cells = " << o_.max_cells
                         << ", max_bytes = " << (o_.max_bytes > 0 ? o_.max_bytes : default_max_bytes())
                         << "); the complex is left as it was before the step");
  }

  /// A maximal set of matches sharing no cell of a clause that is not kept, greedy
  /// in an order hashed from the seed, the step and each match's cells.
  std::vector<std::size_t> maximal(const PatchMatches& all, std::int64_t s) const {
    const std::size_t K = d_.clauses.size();
    std::vector<std::pair<std::uint64_t, std::size_t>> order(all.size());
    const std::uint64_t base = draw(o_.seed, s, 0x200);
    for (std::size_t m = 0; m < all.size(); ++m) {
      std::uint64_t h = base;
      const auto cells = all.match(m);
      for (std::size_t k = 0; k < K; ++k)
        h = mix(h ^
                (static_cast<std::uint64_t>(cells[k]) * 4 + static_cast<std::uint64_t>(d_.clauses[k].dim)));
      order[m] = {h, m};
    }
    std::sort(order.begin(), order.end());
    std::array<std::vector<std::uint8_t>, 4> used;
    for (int dim = 0; dim <= d_.dimension; ++dim)
      used[static_cast<std::size_t>(dim)].assign(static_cast<std::size_t>(c_.count(dim)), 0);
    std::vector<std::size_t> chosen;
    for (auto [h, m] : order) {
      const auto cells = all.match(m);
      bool free = true;
      for (std::size_t k = 0; k < K && free; ++k)
        if (!d_.clauses[k].keep)
          free = !used[static_cast<std::size_t>(d_.clauses[k].dim)][static_cast<std::size_t>(cells[k])];
      if (!free) continue;
      for (std::size_t k = 0; k < K; ++k)
        if (!d_.clauses[k].keep)
          used[static_cast<std::size_t>(d_.clauses[k].dim)][static_cast<std::size_t>(cells[k])] = 1;
      chosen.push_back(m);
    }
    std::sort(chosen.begin(), chosen.end());
    return chosen;
  }

  /// Every value expression of the chosen matches, on the state before the step.
  std::vector<Staged> stage(const rewrite::detail::Binding& b, const PatchMatches& all,
                            const std::vector<std::size_t>& chosen) const {
    std::vector<Staged> out;
    if (d_.values.empty()) return out;
    const std::size_t K = d_.clauses.size();
    std::vector<std::vector<Index>> cols(K, std::vector<Index>(chosen.size()));
    for (std::size_t r = 0; r < chosen.size(); ++r)
      for (std::size_t k = 0; k < K; ++k) cols[k][r] = all.match(chosen[r])[k];
    std::vector<const Index*> ptrs(K);
    for (std::size_t k = 0; k < K; ++k) ptrs[k] = cols[k].data();
    Evaluator ev(b);
    ev.reset(chosen.size(), ptrs);
    for (const auto& pa : d_.values)
      for (const auto& a : pa.fields) {
        const Reg& v = ev.eval(a.value);
        for (std::size_t r = 0; r < chosen.size(); ++r)
          out.push_back(
              {r, pa.target, pa.dim, a.slot, a.type, v.as_f(r), v.store == Store::i64 ? v.i[r] : 0});
      }
    for (std::size_t r = 0; r < chosen.size(); ++r)
      TC_REQUIRE(ev.ok[r], ValueError,
                 "patch '" << p_.source().name << "': a value of match " << r
                           << " reads a field its cells lack; nothing was changed");
    return out;
  }

  void commit(const PatchMatches& all, const std::vector<std::size_t>& chosen,
              const std::vector<Staged>& staged) {
    renamed_.reset();
    bool merges = false, others = false;
    for (const auto& op : d_.ops) {
      if (op.kind == PatchOp::Kind::merge)
        merges = true;
      else if (op.kind != PatchOp::Kind::set)
        others = true;
    }
    std::optional<Renaming> renamed;
    // Two edits in one step: only their snapshot makes the step atomic.
    std::unique_ptr<Complex> saved;
    if (merges && others) saved = std::make_unique<Complex>(c_.copy());
    try {
      // Clause cells of each chosen match, followed through the edits.
      std::vector<std::vector<Index>> cell(chosen.size());
      for (std::size_t r = 0; r < chosen.size(); ++r) {
        const auto m = all.match(chosen[r]);
        cell[r].assign(m.begin(), m.end());
      }
      if (merges) renamed = sew_merges(cell);
      std::vector<std::vector<CellId>> made(chosen.size(), std::vector<CellId>(d_.created.size(), -1));
      if (others) {
        const Renaming step = edit_matches(cell, made);
        renamed = renamed ? renamed->then(step) : step;
      }
      write_values(staged, cell, made);
      renamed_ = std::move(renamed);
    } catch (...) {
      if (saved) c_ = std::move(*saved);
      throw;
    }
  }

  /// Sews the merged cells of every match in one edit; the clause cells follow.
  Renaming sew_merges(std::vector<std::vector<Index>>& cell) {
    const std::size_t K = d_.clauses.size();
    std::vector<SewPair> pairs;
    for (std::size_t r = 0; r < cell.size(); ++r)
      for (const auto& op : d_.ops) {
        if (op.kind != PatchOp::Kind::merge) continue;
        const auto& a = d_.clauses[static_cast<std::size_t>(op.operands[0])];
        const auto& b = d_.clauses[static_cast<std::size_t>(op.operands[1])];
        pairs.push_back({cell[r][static_cast<std::size_t>(op.operands[0])],
                         cell[r][static_cast<std::size_t>(op.operands[1])],
                         cell[r][static_cast<std::size_t>(a.ordered[0])],
                         cell[r][static_cast<std::size_t>(b.ordered[0])]});
      }
    Renaming renaming = c_.sew(pairs);
    for (auto& row : cell)
      for (std::size_t k = 0; k < K; ++k) row[k] = renaming(d_.clauses[k].dim, row[k]);
    return renaming;
  }

  /// Runs the other operations of every match in one edit; the clause cells and the
  /// created ones follow.
  Renaming edit_matches(std::vector<std::vector<Index>>& cell, std::vector<std::vector<CellId>>& made) {
    Renaming renaming = c_.edit([&](Editor& ed) { run_all_ops(ed, cell, made); });
    const std::size_t K = d_.clauses.size();
    for (std::size_t r = 0; r < cell.size(); ++r) {
      for (std::size_t k = 0; k < K; ++k)
        if (cell[r][k] >= 0) cell[r][k] = renaming(d_.clauses[k].dim, cell[r][k]);
      for (std::size_t x = 0; x < d_.created.size(); ++x)
        if (made[r][x] >= 0) made[r][x] = renaming(d_.created[x].second, static_cast<Index>(made[r][x]));
    }
    return renaming;
  }

  // Cells are followed through the edit by handles taken before any operation (a
  // split may give the new id to either part; a later match's operations may
  // renumber an earlier match's cells), and read back as ids once all ran.
  void run_all_ops(Editor& ed, std::vector<std::vector<Index>>& cell,
                   std::vector<std::vector<CellId>>& made) const {
    const std::size_t K = d_.clauses.size();
    std::vector<std::vector<EditCell>> clause_h(cell.size()), made_h(cell.size());
    for (std::size_t r = 0; r < cell.size(); ++r) {
      clause_h[r].resize(K);
      made_h[r].resize(d_.created.size());
      for (std::size_t k = 0; k < K; ++k)
        if (cell[r][k] >= 0) clause_h[r][k] = ed.cell(d_.clauses[k].dim, cell[r][k]);
    }
    for (std::size_t r = 0; r < cell.size(); ++r) {
      run_ops(ed, clause_h[r], made_h[r]);
      check_cap(ed);
    }
    for (std::size_t r = 0; r < cell.size(); ++r) {
      for (std::size_t k = 0; k < K; ++k) cell[r][k] = ed.alive(clause_h[r][k]) ? ed.id(clause_h[r][k]) : -1;
      for (std::size_t x = 0; x < d_.created.size(); ++x)
        made[r][x] = ed.alive(made_h[r][x]) ? ed.id(made_h[r][x]) : -1;
    }
  }

  /// The values, on the cells as they are now.
  void write_values(const std::vector<Staged>& staged, const std::vector<std::vector<Index>>& cell,
                    const std::vector<std::vector<CellId>>& made) {
    for (const Staged& v : staged) {
      const CellId id = v.target >= 0 ? cell[v.match][static_cast<std::size_t>(v.target)]
                                      : made[v.match][static_cast<std::size_t>(-1 - v.target)];
      if (id < 0) continue;  // removed by the patch
      Column& col = c_.fields(v.dim).get(name_of(v.slot));
      write(col, static_cast<std::size_t>(id), v);
    }
  }

  const std::string& name_of(int slot) const {
    return d_.program.slots[static_cast<std::size_t>(slot)].second;
  }

  static void write(Column& col, std::size_t row, const Staged& v) {
    switch (col.type().kind()) {
      case FieldKind::float64: {
        const double x = v.type == FieldType::float64() ? v.f : static_cast<double>(v.i);
        std::memcpy(col.row_bytes(row), &x, 8);
        break;
      }
      case FieldKind::int64:
      case FieldKind::cell:
        std::memcpy(col.row_bytes(row), &v.i, 8);
        break;
      case FieldKind::boolean:
        *col.row_bytes(row) = std::byte(v.i ? 1 : 0);
        break;
      case FieldKind::symbol:
        col.write_symbol(row, static_cast<std::int32_t>(v.i));
        return;
      case FieldKind::vector:
        return;
    }
    col.set_present(row, true);
  }

  /// The operations of one match (merges done before), in order.
  void run_ops(Editor& ed, const std::vector<EditCell>& clause, std::vector<EditCell>& handles) const {
    auto resolve = [&](Operand o) -> EditCell {
      if (o >= 0) {
        const EditCell h = clause[static_cast<std::size_t>(o)];
        TC_REQUIRE(ed.alive(h), TopologyError,
                   "patch '" << p_.source().name << "': clause '"
                             << d_.clauses[static_cast<std::size_t>(o)].name
                             << "' was merged away or removed before this operation");
        return h;
      }
      return handles[static_cast<std::size_t>(-1 - o)];
    };
    auto created = [&](int index, EditCell h) {
      if (index >= 0) handles[static_cast<std::size_t>(index)] = h;
    };
    for (const auto& op : d_.ops) {
      switch (op.kind) {
        case PatchOp::Kind::merge:
        case PatchOp::Kind::set:
          break;
        case PatchOp::Kind::split_edge: {
          EditCell half;
          const EditCell v = ed.split_edge(resolve(op.operands[0]), &half);
          created(op.creates, v);
          created(op.creates2, half);
          break;
        }
        case PatchOp::Kind::split_face: {
          EditCell part;
          const EditCell e =
              ed.split_face(resolve(op.operands[0]), resolve(op.operands[1]), resolve(op.operands[2]), &part);
          created(op.creates, e);
          created(op.creates2, part);
          break;
        }
        case PatchOp::Kind::split_volume: {
          std::vector<EditCell> loop;
          for (std::size_t k = 1; k < op.operands.size(); ++k) loop.push_back(resolve(op.operands[k]));
          EditCell part;
          const EditCell f = ed.split_volume(resolve(op.operands[0]), loop, &part);
          created(op.creates, f);
          created(op.creates2, part);
          break;
        }
        case PatchOp::Kind::remove:
          ed.remove(resolve(op.operands[0]));
          break;
        case PatchOp::Kind::contract:
          ed.contract(resolve(op.operands[0]));
          break;
        case PatchOp::Kind::partition:
          partition(ed, op, resolve, created);
          break;
      }
    }
  }

  /// Cuts a 2-cell into polygons by chords between its vertices, splitting one chord
  /// at the new inner vertex if there is one; removes the parts no polygon lists.
  template <class Resolve, class Created>
  void partition(Editor& ed, const rewrite::detail::CompiledOp& op, Resolve& resolve,
                 Created& created) const {
    FaceCutter cut(ed, op, "patch '" + p_.source().name + "', partition", resolve(op.operands[0]));
    cut.locate_vertices(resolve);
    if (op.creates >= 0) created(op.creates, cut.place_inner_vertex());
    cut.cut_chords();
    cut.name_parts(created);
  }

  Complex& c_;
  const CompiledPatch& p_;
  const CompiledPatchData& d_;
  const ApplyOptions& o_;
  std::optional<Renaming> renamed_;
  CellId cap_ = std::numeric_limits<CellId>::max();
};

}  // namespace

std::size_t default_max_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::numeric_limits<std::size_t>::max();
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 2;
}

ApplyResult apply(Complex& complex, const CompiledPatch& patch, const ApplyOptions& o) {
  TC_REQUIRE(o.max_cells >= 0, ValueError, "apply: max_cells = " << o.max_cells << " must be >= 0");
  TC_REQUIRE(o.iterations >= 0, ValueError, "apply: iterations = " << o.iterations << " must be >= 0");
  TC_REQUIRE(o.every >= 1, ValueError, "apply: every = " << o.every << " must be >= 1");
  TC_REQUIRE(o.threads >= 0, ValueError, "apply: threads = " << o.threads << " must be >= 0");
  TC_REQUIRE(complex.dimension() == patch.data().dimension, ValueError,
             "apply: patch '" << patch.source().name << "' was compiled for a " << patch.data().dimension
                              << "-complex; this one has dimension " << complex.dimension());
  ApplyResult result;
  result.applied.assign(1, 0);
  PatchStepper stepper(complex, patch, o);
  for (std::int64_t k = 0; k < o.iterations; ++k) {
    const std::int64_t n = stepper.step(o.first_step + k, &result.time);
    result.applied[0] += n;
    if (n > 0 && stepper.renamed()) result.renamed = stepper.renamed();
    ++result.steps;
    result.fixpoint = n == 0;
    if (result.fixpoint && !o.until_fixpoint) result.steps = o.iterations;
    const bool last = result.fixpoint || k + 1 == o.iterations;
    if (o.progress && (result.steps % o.every == 0 || last)) o.progress(result.steps);
    if (result.fixpoint) break;
  }
  return result;
}

}  // namespace topocoll
