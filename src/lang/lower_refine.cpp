// A patch right-hand side that refines the matched cells: new cells that cut
// matched edges, 2-cells and a 3-cell into parts (subdivision, cell division).
//
// MGS lists the cells that replace the matched ones by their faces; the IR lists map
// operations. The lowering reads the new cells' incidences and recognises, by
// dimension:
//   * a matched edge a-b that is not kept, and a new vertex m with new edges a-m and
//     m-b: split_edge;
//   * a matched 2-cell that is not kept, and the new 2-cells whose vertices lie on its
//     boundary (after the edge splits) or at one new vertex inside it: split_face
//     when there are two parts and one new edge between them, partition otherwise;
//   * a matched 3-cell that is not kept, one new 2-cell inside it (no matched 2-cell
//     holds its vertices) and two new 3-cells: split_volume along that 2-cell's loop.
// Every new cell must be made by one of these, and every matched cell that is not
// kept (~) must be replaced by them: a refinement removes nothing.
#include <algorithm>
#include <map>
#include <set>

#include "lang/lower.hpp"

namespace topocoll::lang::detail {

namespace ir = topocoll::rewrite;

namespace {

using Fields = std::vector<std::pair<std::string, ir::Expr>>;

struct NewCell {
  const ast::FreshCell* ast = nullptr;
  int dim = -1;
  std::vector<std::string> faces;
  std::vector<std::string> cycle;  ///< a 2-cell's vertices around it
  bool made = false;               ///< claimed by an operation
};

class Refinement {
 public:
  Refinement(const ast::PatchRule& r, ir::Patch& p, const RefineContext& cx) : r_(r), p_(p), cx_(cx) {}

  void run() {
    collect_new_cells();
    split_edges();
    split_faces();
    split_volume();
    check_everything_made();
    for (auto& op : sets_) p_.rhs.push_back(std::move(op));
  }

 private:
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(cx_.source, span, cx_.where + ": " + message);
  }

  const ir::Clause* clause(const std::string& name) const {
    for (const auto& c : p_.clauses)
      if (c.name == name) return &c;
    return nullptr;
  }

  int dim_of(const std::string& name) const {
    if (const auto it = new_.find(name); it != new_.end()) return it->second.dim;
    const ir::Clause* c = clause(name);
    return c ? c->dim : -1;
  }

  void collect_new_cells() {
    for (const auto& c : r_.rhs) {
      if (!c.fresh) {
        named_matched(c);
        continue;
      }
      if (new_.contains(c.name) || clause(c.name)) fail(c.span, "'" + c.name + "' is named twice");
      if (c.cofaces && (!c.cofaces->names.empty() || c.cofaces->whole || !c.cofaces->appended.empty()))
        fail(c.span,
             "new cell `" + c.name +
                 ": in a refinement a new cell gives its faces only (its cofaces follow from theirs)");
      NewCell n;
      n.ast = &c;
      if (c.faces) {
        if (!c.faces->appended.empty() || c.faces->whole)
          fail(c.span, "new cell `" + c.name + ": list its faces by name, faces = (a, b, ...)");
        n.faces = c.faces->names;
      }
      order_.push_back(c.name);
      new_.emplace(c.name, std::move(n));
    }
    // Dimensions: given, or one more than the faces'.
    for (const std::string& name : order_) {
      NewCell& n = new_.at(name);
      const ast::FreshCell& c = *n.ast;
      if (c.dim) n.dim = *c.dim;
      for (const auto& f : n.faces)
        if (dim_of(f) < 0 && !new_.contains(f))
          fail(c.span, "new cell `" + name + ": its face '" + f + "' is neither a clause nor a new cell");
    }
    for (bool learnt = true; learnt;) {
      learnt = false;
      for (const std::string& name : order_) {
        NewCell& n = new_.at(name);
        if (n.dim >= 0 || n.faces.empty()) continue;
        if (const int d = dim_of(n.faces.front()); d >= 0) n.dim = d + 1, learnt = true;
      }
    }
    for (const std::string& name : order_) {
      const NewCell& n = new_.at(name);
      if (n.dim < 0 || n.dim > 3)
        fail(n.ast->span, "new cell `" + name + ": give its dimension (dim = ...) or its faces");
      if (n.dim == 0 && !n.faces.empty()) fail(n.ast->span, "new vertex `" + name + " has faces");
      if (n.dim == 1 && n.faces.size() != 2)
        fail(n.ast->span, "new edge `" + name + " lists " + std::to_string(n.faces.size()) +
                              " faces; an edge has its two vertices");
      for (const auto& f : n.faces)
        if (dim_of(f) != n.dim - 1)
          fail(n.ast->span, "new " + std::to_string(n.dim) + "-cell `" + name + ": its face '" + f +
                                "' is a " + std::to_string(dim_of(f)) + "-cell");
    }
    for (const std::string& name : order_) {
      NewCell& n = new_.at(name);
      if (n.dim == 2) n.cycle = loop_of(name, n.faces, n.ast->span);
    }
  }

  /// A matched cell given a value: it stays, with these fields set.
  void named_matched(const ast::FreshCell& c) {
    ir::Clause* k = nullptr;
    for (auto& x : p_.clauses)
      if (x.name == c.name) k = &x;
    if (!k) fail(c.span, "'" + c.name + "' is not a clause of this patch");
    if (c.faces || c.cofaces || c.dim)
      fail(c.span, "a matched cell keeps its incidences; give it only a value");
    k->keep = true;
    sets_.push_back(ir::set_values(c.name, cx_.values(c)));
  }

  /// An edge's two vertices (a matched edge's from its faces or the chains).
  std::vector<std::string> ends_of(const std::string& edge) const {
    if (const auto it = new_.find(edge); it != new_.end()) return it->second.faces;
    const ir::Clause* c = clause(edge);
    if (!c->faces.empty()) return c->faces;
    std::vector<std::string> out;
    for (const auto& inc : r_.incidences)
      if (inc.upper == edge && dim_of(inc.lower) == 0 &&
          std::find(out.begin(), out.end(), inc.lower) == out.end())
        out.push_back(inc.lower);
    return out;
  }

  /// The vertices around a 2-cell from its edges, in their order.
  std::vector<std::string> loop_of(const std::string& name, const std::vector<std::string>& edges,
                                   Span span) const {
    auto broken = [&](const std::string& why) { fail(span, "new 2-cell `" + name + ": " + why); };
    if (edges.size() < 3) broken("it has " + std::to_string(edges.size()) + " edges (at least 3)");
    std::vector<std::vector<std::string>> ends;
    for (const auto& e : edges) {
      ends.push_back(ends_of(e));
      if (ends.back().size() != 2)
        broken("the ends of its edge '" + e + "' are not known (name them in a chain)");
    }
    auto other = [](const std::vector<std::string>& ab, const std::string& v) -> std::string {
      return ab[0] == v ? ab[1] : ab[1] == v ? ab[0] : std::string();
    };
    // Start where the first edge meets the second.
    std::string at = other(ends[1], ends[0][1]).empty() ? ends[0][0] : ends[0][1];
    std::vector<std::string> cycle{other(ends[0], at), at};
    for (std::size_t k = 1; k < edges.size(); ++k) {
      const std::string next = other(ends[k], at);
      if (next.empty()) broken("its edges '" + edges[k - 1] + "' and '" + edges[k] + "' do not meet");
      at = next;
      if (k + 1 < edges.size()) cycle.push_back(at);
    }
    if (at != cycle.front()) broken("its edges do not close a loop");
    std::set<std::string> distinct(cycle.begin(), cycle.end());
    if (distinct.size() != cycle.size()) broken("its loop of edges visits a vertex twice");
    return cycle;
  }

  bool removed(const ir::Clause& c) const { return !c.keep; }

  Span clause_span(const std::string& name) const {
    for (const auto& c : r_.clauses)
      if (c.name == name) return c.span;
    return r_.span;
  }

  static std::string cell_kind(int dim) {
    static const char* const names[] = {"vertex", "edge", "2-cell", "3-cell"};
    return dim >= 0 && dim <= 3 ? names[dim] : "cell";
  }

  // ---- edges ---------------------------------------------------------------

  void split_edges() {
    for (const auto& c : p_.clauses) {
      if (c.dim != 1 || !removed(c)) continue;
      const std::vector<std::string> ab = ends_of(c.name);
      if (ab.size() != 2) continue;
      for (const std::string& m : order_) {
        NewCell& v = new_.at(m);
        if (v.dim != 0 || v.made) continue;
        const std::string h1 = new_edge_between(ab[0], m), h2 = new_edge_between(m, ab[1]);
        if (h1.empty() || h2.empty()) continue;
        v.made = new_.at(h1).made = new_.at(h2).made = true;
        p_.rhs.push_back(ir::with_values(ir::split_edge(c.name, m, h2), cx_.values(*v.ast)));
        same_values({h1, h2}, {c.name, h2}, "the halves of '" + c.name + "'");
        midpoint_[c.name] = m;
        split_.insert(c.name);
        break;
      }
    }
  }

  std::string new_edge_between(const std::string& a, const std::string& b) const {
    for (const std::string& name : order_) {
      const NewCell& n = new_.at(name);
      if (n.dim == 1 && !n.made &&
          ((n.faces[0] == a && n.faces[1] == b) || (n.faces[0] == b && n.faces[1] == a)))
        return name;
    }
    return {};
  }

  /// The parts a split makes cannot be told apart by the operation (which part keeps
  /// the old cell's name depends on the map), so they take one value, set on each.
  void same_values(const std::vector<std::string>& parts, const std::vector<std::string>& targets,
                   const std::string& what) {
    const Fields first = cx_.values(*new_.at(parts.front()).ast);
    for (const std::string& x : parts) {
      const Fields v = cx_.values(*new_.at(x).ast);
      if (text(v) != text(first))
        fail(new_.at(x).ast->span, what +
                                       " take one value (they are made by one split, which does not "
                                       "tell them apart): `" +
                                       parts.front() + " and `" + x + " differ");
    }
    if (!first.empty())
      for (const std::string& t : targets) sets_.push_back(ir::set_values(t, first));
  }

  static std::string text(const Fields& fields) {
    std::string out;
    for (const auto& [n, e] : fields) out += n + "=" + ir::to_string(e) + ";";
    return out;
  }

  // ---- 2-cells -------------------------------------------------------------

  /// A 2-cell's vertices around it after its edges are split.
  std::vector<std::string> boundary_after_splits(const ir::Clause& f) const {
    std::vector<std::string> out;
    if (f.vertices.size() != f.faces.size() || f.faces.empty()) return out;
    for (std::size_t k = 0; k < f.faces.size(); ++k) {
      out.push_back(f.vertices[k]);
      if (const auto it = midpoint_.find(f.faces[k]); it != midpoint_.end()) out.push_back(it->second);
    }
    return out;
  }

  void split_faces() {
    std::map<std::string, std::vector<std::string>> pieces;  // matched 2-cell -> its parts
    std::map<std::string, std::vector<std::string>> boundary;
    for (const auto& c : p_.clauses)
      if (c.dim == 2 && removed(c)) boundary[c.name] = boundary_after_splits(c);
    for (const std::string& name : order_) {
      const NewCell& n = new_.at(name);
      if (n.dim != 2) continue;
      std::vector<std::string> owners;
      for (const auto& [f, around] : boundary) {
        bool inside = !around.empty();
        int inner = 0;
        for (const auto& v : n.cycle)
          if (std::find(around.begin(), around.end(), v) == around.end()) {
            const auto it = new_.find(v);
            if (it == new_.end() || it->second.made) inside = false;
            ++inner;
          }
        if (inside && inner <= 1) owners.push_back(f);
      }
      if (owners.size() > 1)
        fail(n.ast->span, "new 2-cell `" + name + " could be a part of '" + owners[0] + "' or of '" +
                              owners[1] +
                              "'; name the edges of both in chains so that their vertices are known");
      if (owners.size() == 1) pieces[owners[0]].push_back(name);
    }
    for (const auto& [f, parts] : pieces) {
      const auto& around = boundary.at(f);
      if (around.empty()) {
        const auto* k = clause(f);
        fail(r_.span, "the 2-cell '" + f + "' is cut, so its vertices must be known: list its edges " +
                          (k->faces.empty() ? "((e1, e2, ...) in faces) " : "") +
                          "and give their ends in chains (v1 < e1 > v2 < e2 > ...)");
      }
      cut_face(f, around, parts);
    }
  }

  void cut_face(const std::string& f, const std::vector<std::string>& around,
                const std::vector<std::string>& parts) {
    std::set<std::string> inner;
    for (const auto& part : parts)
      for (const auto& v : new_.at(part).cycle)
        if (std::find(around.begin(), around.end(), v) == around.end()) inner.insert(v);
    if (inner.size() > 1)
      fail(new_.at(parts.front()).ast->span,
           "the parts of '" + f + "' have " + std::to_string(inner.size()) +
               " new vertices inside it; topocoll cuts a 2-cell around one new vertex at most");
    // The new edges inside: every new edge of a part that is not a half of a split edge.
    std::vector<std::string> chords;
    for (const auto& part : parts)
      for (const auto& e : new_.at(part).faces)
        if (new_.contains(e) && !new_.at(e).made &&
            std::find(chords.begin(), chords.end(), e) == chords.end())
          chords.push_back(e);
    for (const auto& part : parts) new_.at(part).made = true;
    for (const auto& e : chords) new_.at(e).made = true;
    split_.insert(f);
    if (parts.size() == 2 && inner.empty() && chords.size() == 1) {
      const std::string& s = chords.front();
      const auto& ab = new_.at(s).faces;
      p_.rhs.push_back(
          ir::with_values(ir::split_face(f, ab[0], ab[1], s, parts[1]), cx_.values(*new_.at(s).ast)));
      same_values(parts, {f, parts[1]}, "the two parts of '" + f + "'");
      return;
    }
    for (const auto& e : chords)
      if (!cx_.values(*new_.at(e).ast).empty())
        fail(new_.at(e).ast->span, "new edge `" + e + " has a value, but it is one of " +
                                       std::to_string(chords.size()) + " edges cutting '" + f +
                                       "', which topocoll makes without naming them; set edge values "
                                       "with a transformation after the patch");
    std::vector<std::vector<std::string>> polygons;
    for (const auto& part : parts) polygons.push_back(new_.at(part).cycle);
    const std::string centre = inner.empty() ? std::string() : *inner.begin();
    ir::PatchOp op = ir::partition(f, polygons, parts, centre);
    if (!centre.empty()) {
      NewCell& c = new_.at(centre);
      c.made = true;
      op = ir::with_values(std::move(op), cx_.values(*c.ast));
    }
    p_.rhs.push_back(std::move(op));
    for (const auto& part : parts)
      if (auto v = cx_.values(*new_.at(part).ast); !v.empty())
        sets_.push_back(ir::set_values(part, std::move(v)));
  }

  // ---- the 3-cell ----------------------------------------------------------

  void split_volume() {
    std::vector<const ir::Clause*> volumes;
    for (const auto& c : p_.clauses)
      if (c.dim == 3 && removed(c)) volumes.push_back(&c);
    std::vector<std::string> walls, parts;
    for (const std::string& name : order_) {
      const NewCell& n = new_.at(name);
      if (n.dim == 2 && !n.made) walls.push_back(name);
      if (n.dim == 3) parts.push_back(name);
    }
    if (volumes.empty()) return;
    const Span at = parts.empty() ? r_.span : new_.at(parts.front()).ast->span;
    if (volumes.size() > 1)
      fail(at, "it cuts " + std::to_string(volumes.size()) + " 3-cells; topocoll cuts one 3-cell per match");
    const std::string& c = volumes.front()->name;
    if (walls.size() != 1 || parts.size() != 2)
      fail(at, "the 3-cell '" + c + "' is cut, into two new 3-cells along one new 2-cell inside it; here " +
                   std::to_string(parts.size()) + " new 3-cells and " + std::to_string(walls.size()) +
                   " new 2-cells that are no part of a matched 2-cell");
    const std::string& wall = walls.front();
    for (const auto& part : parts) {
      const auto& faces = new_.at(part).faces;
      if (std::find(faces.begin(), faces.end(), wall) == faces.end())
        fail(new_.at(part).ast->span, "new 3-cell `" + part + " does not list the new 2-cell `" + wall +
                                          " among its faces (the two parts meet there)");
    }
    for (const auto& e : new_.at(wall).faces)
      if (new_.contains(e) && !new_.at(e).made)
        fail(new_.at(wall).ast->span, "the new 2-cell `" + wall + " inside '" + c +
                                          "' must run along edges that cut its 2-cells; `" + e + " does not");
    p_.rhs.push_back(ir::with_values(ir::split_volume(c, new_.at(wall).cycle, wall, parts[1]),
                                     cx_.values(*new_.at(wall).ast)));
    new_.at(wall).made = new_.at(parts[0]).made = new_.at(parts[1]).made = true;
    same_values(parts, {c, parts[1]}, "the two parts of '" + c + "'");
    split_.insert(c);
  }

  void check_everything_made() const {
    for (const std::string& name : order_) {
      const NewCell& n = new_.at(name);
      if (!n.made)
        fail(n.ast->span, "new " + cell_kind(n.dim) + " `" + name +
                              " is made by no split topocoll recognises: a new vertex between the ends of a "
                              "matched edge (with the two new edges to it), new 2-cells cutting a matched "
                              "2-cell, or two new 3-cells with one new 2-cell between them");
    }
    for (const auto& c : p_.clauses)
      if (removed(c) && !split_.contains(c.name))
        fail(clause_span(c.name),
             "'" + c.name +
                 "' is matched without ~ but no new cells replace it; mark it ~ to keep it (a patch "
                 "that makes new cells removes nothing)");
  }

  const ast::PatchRule& r_;
  ir::Patch& p_;
  const RefineContext& cx_;
  std::map<std::string, NewCell> new_;
  std::vector<std::string> order_;               ///< new cells in the order written
  std::map<std::string, std::string> midpoint_;  ///< split edge -> its new vertex
  std::set<std::string> split_;                  ///< matched cells replaced by parts
  std::vector<ir::PatchOp> sets_;                ///< values, after the splits
};

}  // namespace

void lower_refinement(const ast::PatchRule& r, rewrite::Patch& p, const RefineContext& cx) {
  Refinement(r, p, cx).run();
}

}  // namespace topocoll::lang::detail
