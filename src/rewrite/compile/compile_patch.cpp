// Compiling patches: clauses resolved and checked, expressions compiled.
#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "core/check.hpp"
#include "rewrite/compile/compiled_patch_data.hpp"
#include "rewrite/compile/expr_compiler.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"

namespace topocoll::rewrite {

PatchOp merge(std::string a, std::string b) {
  PatchOp op;
  op.kind = PatchOp::Kind::merge;
  op.cells = {std::move(a), std::move(b)};
  return op;
}

PatchOp split_edge(std::string edge, std::string vertex, std::string new_edge) {
  PatchOp op;
  op.kind = PatchOp::Kind::split_edge;
  op.cells = {std::move(edge)};
  op.creates = std::move(vertex);
  op.creates2 = std::move(new_edge);
  return op;
}

PatchOp split_face(std::string face, std::string from, std::string to, std::string edge,
                   std::string new_face) {
  PatchOp op;
  op.kind = PatchOp::Kind::split_face;
  op.cells = {std::move(face), std::move(from), std::move(to)};
  op.creates = std::move(edge);
  op.creates2 = std::move(new_face);
  return op;
}

PatchOp split_volume(std::string volume, std::vector<std::string> loop, std::string face,
                     std::string new_volume) {
  PatchOp op;
  op.kind = PatchOp::Kind::split_volume;
  op.cells = {std::move(volume)};
  op.cells.insert(op.cells.end(), loop.begin(), loop.end());
  op.creates = std::move(face);
  op.creates2 = std::move(new_volume);
  return op;
}

PatchOp remove_cell(std::string cell) {
  PatchOp op;
  op.kind = PatchOp::Kind::remove;
  op.cells = {std::move(cell)};
  return op;
}

PatchOp contract(std::string edge) {
  PatchOp op;
  op.kind = PatchOp::Kind::contract;
  op.cells = {std::move(edge)};
  return op;
}

PatchOp set_values(std::string cell, std::vector<std::pair<std::string, Expr>> values) {
  PatchOp op;
  op.kind = PatchOp::Kind::set;
  op.values.emplace_back(cell, std::move(values));
  op.cells = {std::move(cell)};
  return op;
}

PatchOp partition(std::string face, std::vector<std::vector<std::string>> polygons,
                  std::vector<std::string> pieces, std::string inner) {
  PatchOp op;
  op.kind = PatchOp::Kind::partition;
  op.cells = {std::move(face)};
  op.polygons = std::move(polygons);
  op.pieces = std::move(pieces);
  op.creates = std::move(inner);
  return op;
}

PatchOp with_values(PatchOp op, std::vector<std::pair<std::string, Expr>> values) {
  TC_REQUIRE(!op.creates.empty(), ValueError, "with_values: the operation creates no named cell");
  op.values.emplace_back(op.creates, std::move(values));
  return op;
}

namespace {

const char* op_name(PatchOp::Kind k) {
  switch (k) {
    case PatchOp::Kind::merge:
      return "merge";
    case PatchOp::Kind::split_edge:
      return "split_edge";
    case PatchOp::Kind::split_face:
      return "split_face";
    case PatchOp::Kind::split_volume:
      return "split_volume";
    case PatchOp::Kind::remove:
      return "remove";
    case PatchOp::Kind::contract:
      return "contract";
    case PatchOp::Kind::set:
      return "set";
    case PatchOp::Kind::partition:
      return "partition";
  }
  return "?";
}

/// Compiles one patch into `data`, checking everything before the complex gains the
/// fields the patch's values create.
class PatchCompiler {
 public:
  PatchCompiler(const Patch& p, Complex& complex, detail::CompiledPatchData& data)
      : p_(p), complex_(complex), d_(data), D_(complex.dimension()), what_("patch '" + p.name + "'") {}

  void run() {
    d_.dimension = D_;
    TC_REQUIRE(!p_.clauses.empty(), ValueError, what_ << ": no clause");
    TC_REQUIRE(std::isfinite(p_.rate) && p_.rate >= 0, ValueError,
               what_ << ": rate " << p_.rate << " must be finite and >= 0");
    index_clauses();
    for (std::size_t k = 0; k < p_.clauses.size(); ++k) d_.clauses.push_back(compile_clause(k));
    const detail::CompileContext context = expression_context();
    detail::ExprCompiler compiler(d_.program, complex_, context);
    compile_tests(compiler);
    compile_relations();
    for (std::size_t i = 0; i < p_.rhs.size(); ++i) compile_operation(i, compiler);
    // Only now that everything checked: the fields the values create (absent until written).
    for (const auto& [dim, field] : to_add_) complex_.fields(dim).add(field.first, field.second, false);
  }

 private:
  [[noreturn]] void fail(const std::string& where, const std::string& why) const {
    TC_FAIL(ValueError, what_ << ", " << where << ": " << why);
  }

  int clause_dim(int clause) const { return p_.clauses[static_cast<std::size_t>(clause)].dim; }

  void index_clauses() {
    for (std::size_t k = 0; k < p_.clauses.size(); ++k) {
      const Clause& c = p_.clauses[k];
      const std::string where = "clause " + std::to_string(k) + (c.name.empty() ? "" : " '" + c.name + "'");
      if (c.name.empty()) fail(where, "a clause needs a name");
      check_identifier(c.name, "clause name");
      if (index_.count(c.name)) fail(where, "the name '" + c.name + "' is bound twice");
      if (c.dim < 0 || c.dim > D_)
        fail(where, "dim = " + std::to_string(c.dim) + " is not a dimension of this " + std::to_string(D_) +
                        "-complex");
      index_[c.name] = static_cast<int>(k);
    }
  }

  int clause_of(const std::string& name, const std::string& where) const {
    auto it = index_.find(name);
    if (it == index_.end()) {
      std::string all;
      for (const auto& c : p_.clauses) all += (all.empty() ? "" : ", ") + c.name;
      TC_FAIL(KeyError, what_ << ", " << where << ": '" << name
                              << "' is not bound by any clause (clauses: " << all << ")");
    }
    return it->second;
  }

  detail::PatchClause compile_clause(std::size_t k) {
    const Clause& c = p_.clauses[k];
    const std::string where = "clause '" + c.name + "'";
    detail::PatchClause pc;
    pc.name = c.name;
    pc.dim = c.dim;
    pc.keep = c.keep;
    pc.on_boundary = c.on_boundary;
    if (!c.faces.empty()) compile_faces(k, where, pc);
    if (!c.vertices.empty()) compile_vertices(k, where, pc);
    if (!c.cofaces.empty()) {
      if (c.dim == D_)
        fail(where,
             "a " + std::to_string(D_) + "-cell has no cofaces in a " + std::to_string(D_) + "-complex");
      pc.cofaces_set = listed(k, where, c.cofaces, c.dim + 1, "cofaces");
    }
    if (!c.record_type.empty()) compile_record_type(c, where, pc);
    return pc;
  }

  /// The clauses a list of clause k names, each checked to be a `dim`-cell.
  std::vector<int> listed(std::size_t k, const std::string& where, const std::vector<std::string>& names,
                          int dim, const char* list) const {
    const Clause& c = p_.clauses[k];
    std::vector<int> out;
    for (const auto& n : names) {
      const int j = clause_of(n, where + ", " + list);
      if (clause_dim(j) != dim)
        fail(where, "'" + n + "' in its " + list + " is a " + std::to_string(clause_dim(j)) +
                        "-cell clause; the " + list + " of a " + std::to_string(c.dim) + "-cell are " +
                        std::to_string(dim) + "-cells");
      if (j == static_cast<int>(k)) fail(where, "lists itself in its " + std::string(list));
      if (std::count(out.begin(), out.end(), j)) fail(where, "'" + n + "' is listed twice in its " + list);
      out.push_back(j);
    }
    return out;
  }

  void compile_faces(std::size_t k, const std::string& where, detail::PatchClause& pc) const {
    const Clause& c = p_.clauses[k];
    if (c.dim == 0) fail(where, "a vertex has no faces");
    const auto faces = listed(k, where, c.faces, c.dim - 1, "faces");
    if (c.dim == 1) {
      if (faces.size() != 2)
        fail(where, "an edge has 2 faces (its vertices), not " + std::to_string(faces.size()));
      pc.ordered = faces;
      pc.ordered_dim = 0;
    } else if (c.dim == 2) {
      if (faces.size() < 2) fail(where, "a 2-cell lists at least 2 edges");
      pc.ordered = faces;
      pc.ordered_dim = 1;
    } else {
      pc.faces_set = faces;
    }
  }

  void compile_vertices(std::size_t k, const std::string& where, detail::PatchClause& pc) const {
    const Clause& c = p_.clauses[k];
    if (c.dim != 2) fail(where, "vertices lists are for 2-cells (an edge lists its vertices as faces)");
    const auto vs = listed(k, where, c.vertices, 0, "vertices");
    if (vs.size() < 2) fail(where, "a 2-cell lists at least 2 vertices");
    if (!pc.ordered.empty()) {
      if (vs.size() != pc.ordered.size())
        fail(where, "lists " + std::to_string(vs.size()) + " vertices and " +
                        std::to_string(pc.ordered.size()) +
                        " edges; around a 2-cell they alternate, so there are as many");
      pc.ordered2 = pc.ordered;
    }
    pc.ordered = vs;
    pc.ordered_dim = 0;
  }

  void compile_record_type(const Clause& c, const std::string& where, detail::PatchClause& pc) {
    const RecordType* type = complex_.values().record_types().find(c.record_type);
    TC_REQUIRE(type, KeyError, what_ << ", " << where << ": unknown record type '" << c.record_type << "'");
    for (const auto& [f, ft] : type->fields) {
      const Column* col = complex_.fields(c.dim).find(f);
      if (!col || col->type() != ft)
        pc.never = true;
      else
        pc.type_fields.emplace_back(d_.program.slot(c.dim, f), ft);
    }
  }

  /// Element k of the expressions is clause k, with its dimension.
  detail::CompileContext expression_context() const {
    detail::CompileContext context;
    context.element_word = "clause";
    context.guard_word = "the patch's predicate";
    context.what = what_;
    context.parameters = &p_.parameters;
    for (const Clause& c : p_.clauses) {
      context.dims.push_back(c.dim);
      context.repeated.push_back(0);
    }
    return context;
  }

  void compile_tests(detail::ExprCompiler& compiler) {
    for (std::size_t k = 0; k < p_.clauses.size(); ++k) {
      const Clause& c = p_.clauses[k];
      if (!c.test) continue;
      detail::ExprCompiler::Scope scope{"clause '" + c.name + "', test", static_cast<int>(k), -1};
      d_.clauses[k].test = compiler.compile(c.test, scope);
      TC_REQUIRE(d_.clauses[k].test->type == FieldType::boolean(), TypeError,
                 what_ << ", clause '" << c.name << "': the test is a " << d_.clauses[k].test->type.name()
                       << ", not a bool");
    }
    if (p_.predicate) {
      detail::ExprCompiler::Scope scope{"predicate", -1, -1};
      d_.predicate = compiler.compile(p_.predicate, scope);
      TC_REQUIRE(d_.predicate->type == FieldType::boolean(), TypeError,
                 what_ << ": the predicate is a " << d_.predicate->type.name() << ", not a bool");
    }
    d_.predicate_function = p_.predicate_function;
  }

  void compile_relations() {
    for (const Incidence& in : p_.incidences) {
      const std::string where = "'" + in.lower + " < " + in.upper + "'";
      const int a = clause_of(in.lower, where), b = clause_of(in.upper, where);
      const int da = clause_dim(a), db = clause_dim(b);
      if (da >= db)
        fail(where, "'" + in.lower + "' is a " + std::to_string(da) + "-cell and '" + in.upper + "' a " +
                        std::to_string(db) + "-cell: a < b needs a of a lower dimension than b");
      d_.relations.push_back({detail::PatchRelation::Kind::incident, a, b, 0});
    }
    // Lists are incidences too.
    for (std::size_t k = 0; k < d_.clauses.size(); ++k) {
      const auto& c = d_.clauses[k];
      for (const auto* list : {&c.ordered, &c.ordered2, &c.faces_set})
        for (int j : *list)
          d_.relations.push_back({detail::PatchRelation::Kind::incident, j, static_cast<int>(k), 0});
      for (int j : c.cofaces_set)
        d_.relations.push_back({detail::PatchRelation::Kind::incident, static_cast<int>(k), j, 0});
    }
    for (const Near& n : p_.near) {
      const std::string where = "near(" + n.a + ", " + n.b + ")";
      TC_REQUIRE(std::isfinite(n.radius) && n.radius > 0, ValueError,
                 what_ << ", " << where << ": the radius " << n.radius << " must be finite and > 0");
      TC_REQUIRE(complex_.embedding_dimension() > 0, ValueError,
                 what_ << ", " << where << ": the complex has no vertex positions");
      d_.relations.push_back(
          {detail::PatchRelation::Kind::near, clause_of(n.a, where), clause_of(n.b, where), n.radius});
    }
  }

  // The right-hand side.

  detail::Operand operand(const std::string& name, const std::string& where) const {
    if (auto it = created_.find(name); it != created_.end()) return -1 - it->second;
    return clause_of(name, where);
  }

  int dim_of(detail::Operand o) const {
    return o >= 0 ? d_.clauses[static_cast<std::size_t>(o)].dim
                  : d_.created[static_cast<std::size_t>(-1 - o)].second;
  }

  int create(const std::string& name, int dim, const std::string& where) {
    if (name.empty()) return -1;
    check_identifier(name, "created cell name");
    if (index_.count(name) || created_.count(name)) fail(where, "'" + name + "' is already bound");
    created_[name] = static_cast<int>(d_.created.size());
    d_.created.emplace_back(name, dim);
    return static_cast<int>(d_.created.size()) - 1;
  }

  void compile_operation(std::size_t i, detail::ExprCompiler& compiler) {
    const PatchOp& op = p_.rhs[i];
    const std::string where = "operation " + std::to_string(i + 1) + " (" + op_name(op.kind) + ")";
    detail::CompiledOp co;
    co.kind = op.kind;
    for (const auto& name : op.cells) co.operands.push_back(operand(name, where));
    check_operands(op, co, where);
    compile_values(op, where, compiler);
    d_.ops.push_back(std::move(co));
  }

  void need_operands(const detail::CompiledOp& co, std::size_t n, const std::string& where) const {
    if (co.operands.size() != n)
      fail(where, "takes " + std::to_string(n) + " cells, not " + std::to_string(co.operands.size()));
  }

  void need_dim(const PatchOp& op, const detail::CompiledOp& co, std::size_t at, int dim,
                const std::string& where) const {
    if (dim_of(co.operands[at]) != dim)
      fail(where, "'" + op.cells[at] + "' is a " + std::to_string(dim_of(co.operands[at])) + "-cell, and " +
                      op_name(op.kind) + " needs a " + std::to_string(dim) + "-cell there");
  }

  /// Checks the cells operation `op` takes and names the cells it creates.
  void check_operands(const PatchOp& op, detail::CompiledOp& co, const std::string& where) {
    switch (op.kind) {
      case PatchOp::Kind::merge:
        check_merge(op, co, where);
        break;
      case PatchOp::Kind::split_edge:
        need_operands(co, 1, where);
        need_dim(op, co, 0, 1, where);
        co.creates = create(op.creates, 0, where);
        co.creates2 = create(op.creates2, 1, where);
        break;
      case PatchOp::Kind::split_face:
        need_operands(co, 3, where);
        need_dim(op, co, 0, 2, where);
        need_dim(op, co, 1, 0, where);
        need_dim(op, co, 2, 0, where);
        if (co.operands[1] == co.operands[2]) fail(where, "an edge from a vertex to itself");
        co.creates = create(op.creates, 1, where);
        co.creates2 = create(op.creates2, 2, where);
        break;
      case PatchOp::Kind::split_volume:
        if (D_ != 3) fail(where, "needs a 3-complex");
        if (co.operands.size() < 4) fail(where, "needs a 3-cell and a loop of at least 3 vertices");
        need_dim(op, co, 0, 3, where);
        for (std::size_t k = 1; k < co.operands.size(); ++k) need_dim(op, co, k, 0, where);
        co.creates = create(op.creates, 2, where);
        co.creates2 = create(op.creates2, 3, where);
        break;
      case PatchOp::Kind::remove:
        need_operands(co, 1, where);
        break;
      case PatchOp::Kind::contract:
        need_operands(co, 1, where);
        need_dim(op, co, 0, 1, where);
        break;
      case PatchOp::Kind::set:
        need_operands(co, 1, where);
        break;
      case PatchOp::Kind::partition:
        check_partition(op, co, where);
        break;
    }
  }

  void check_merge(const PatchOp& op, const detail::CompiledOp& co, const std::string& where) const {
    need_operands(co, 2, where);
    need_dim(op, co, 0, D_ - 1, where);
    need_dim(op, co, 1, D_ - 1, where);
    for (int s = 0; s < 2; ++s)
      if (co.operands[static_cast<std::size_t>(s)] < 0)
        fail(where, "merges cells that the pattern matched, not cells the right-hand side made");
    const auto& a = d_.clauses[static_cast<std::size_t>(co.operands[0])];
    const auto& b = d_.clauses[static_cast<std::size_t>(co.operands[1])];
    if (a.ordered.empty() || b.ordered.empty() || (D_ == 3 && (a.ordered_dim != 0 || b.ordered_dim != 0)))
      fail(where, "list the vertices of both cells (they are paired position by position)");
    if (a.ordered.size() != b.ordered.size())
      fail(where, "'" + a.name + "' lists " + std::to_string(a.ordered.size()) + " vertices and '" + b.name +
                      "' " + std::to_string(b.ordered.size()) +
                      ": cells of different sizes cannot be merged");
    if (!a.on_boundary || !b.on_boundary)
      fail(where, "merged cells must be on the boundary (mark their clauses on_boundary)");
  }

  void check_partition(const PatchOp& op, detail::CompiledOp& co, const std::string& where) {
    need_operands(co, 1, where);
    need_dim(op, co, 0, 2, where);
    if (op.polygons.empty()) fail(where, "no polygon");
    if (!op.pieces.empty() && op.pieces.size() != op.polygons.size())
      fail(where, std::to_string(op.pieces.size()) + " piece names for " +
                      std::to_string(op.polygons.size()) + " polygons");
    co.creates = create(op.creates, 0, where);
    for (std::size_t q = 0; q < op.polygons.size(); ++q) {
      const auto& poly = op.polygons[q];
      if (poly.size() < 3)
        fail(where, "polygon " + std::to_string(q) + " has " + std::to_string(poly.size()) +
                        " vertices (at least 3)");
      std::vector<detail::Operand> vs;
      for (const auto& name : poly) {
        const detail::Operand o = operand(name, where + ", polygon " + std::to_string(q));
        if (dim_of(o) != 0) fail(where, "polygon " + std::to_string(q) + ": '" + name + "' is not a vertex");
        if (std::count(vs.begin(), vs.end(), o))
          fail(where, "polygon " + std::to_string(q) + " visits '" + name + "' twice");
        vs.push_back(o);
      }
      co.polygons.push_back(std::move(vs));
      co.pieces.push_back(op.pieces.empty() ? -1 : create(op.pieces[q], 2, where));
    }
  }

  void compile_values(const PatchOp& op, const std::string& where, detail::ExprCompiler& compiler) {
    for (const auto& [target, fields] : op.values) {
      const std::string vw = where + ", values of '" + target + "'";
      detail::PatchAssignment pa;
      pa.target = operand(target, vw);
      pa.dim = dim_of(pa.target);
      for (const auto& [field, e] : fields) {
        check_identifier(field, "field");
        detail::ExprCompiler::Scope scope{vw + ", field " + field, -1, -1};
        const detail::Node* value = compiler.compile(e, scope);
        const FieldType type = value_field_type(pa.dim, field, value->type, vw);
        pa.fields.push_back({field, d_.program.slot(pa.dim, field), type, value});
      }
      d_.values.push_back(std::move(pa));
    }
  }

  /// The type of the field a value of `value_type` is written to: the existing
  /// column's (an int64 value promotes to a float64 field), or the value's, recorded
  /// to be created.
  FieldType value_field_type(int dim, const std::string& field, FieldType value_type, const std::string& vw) {
    if (const Column* existing = complex_.fields(dim).find(field)) {
      const bool promote = existing->type() == FieldType::float64() && value_type == FieldType::int64();
      TC_REQUIRE(existing->type() == value_type || promote, TypeError,
                 what_ << ", " << vw << ": field '" << field << "' is a " << existing->type().name()
                       << ", and the value a " << value_type.name());
      return existing->type();
    }
    auto prior = std::find_if(to_add_.begin(), to_add_.end(),
                              [&](const auto& x) { return x.first == dim && x.second.first == field; });
    if (prior == to_add_.end())
      to_add_.push_back({dim, {field, value_type}});
    else
      TC_REQUIRE(prior->second.second == value_type, TypeError,
                 what_ << ", " << vw << ": field '" << field << "' is made a " << prior->second.second.name()
                       << " and here a " << value_type.name());
    return value_type;
  }

  const Patch& p_;
  Complex& complex_;
  detail::CompiledPatchData& d_;
  const int D_;
  const std::string what_;
  std::map<std::string, int> index_;    // clause name -> clause index
  std::map<std::string, int> created_;  // created cell name -> created index
  std::vector<std::pair<int, std::pair<std::string, FieldType>>> to_add_;  // fields the values create
};

}  // namespace

CompiledPatch::CompiledPatch(const Patch& p, Complex& complex)
    : source_(p), data_(std::make_unique<detail::CompiledPatchData>()) {
  PatchCompiler(p, complex, *data_).run();
}

CompiledPatch::~CompiledPatch() = default;
CompiledPatch::CompiledPatch(CompiledPatch&&) noexcept = default;
CompiledPatch& CompiledPatch::operator=(CompiledPatch&&) noexcept = default;

std::string CompiledPatch::explain(Complex& complex) const {
  std::ostringstream out;
  out << "patch '" << source_.name << "': " << source_.clauses.size() << " clauses\n";
  std::vector<std::string> names;
  for (const Clause& c : source_.clauses) names.push_back(c.name);
  for (const Clause& c : source_.clauses) {
    out << "  " << (c.keep ? "~" : "") << c.name << ": dim " << c.dim;
    if (!c.record_type.empty()) out << ", :" << c.record_type;
    if (c.on_boundary) out << ", on the boundary";
    auto list = [&](const char* what, const std::vector<std::string>& v) {
      if (v.empty()) return;
      out << ", (";
      for (std::size_t i = 0; i < v.size(); ++i) out << (i ? "," : "") << v[i];
      out << ") in " << what;
    };
    list("faces", c.faces);
    list("vertices", c.vertices);
    list("cofaces", c.cofaces);
    if (c.test) out << ", test " << to_string(c.test, names);
    out << "\n";
  }
  for (const Near& n : source_.near) out << "  near(" << n.a << ", " << n.b << ", " << n.radius << ")\n";
  if (source_.predicate) out << "  predicate: " << to_string(source_.predicate, names) << "\n";
  if (source_.predicate_function) out << "  predicate: a function, called per match on one thread\n";
  std::vector<std::string> plan;
  const detail::Binding b = detail::bind(data_->program, complex, {}, -1, -1);
  detail::match_patch(*data_, b, complex, 1, &plan);
  out << "  plan (for the complex as it is now):\n";
  for (const auto& line : plan) out << "    " << line << "\n";
  out << "  right-hand side:\n";
  for (const PatchOp& op : source_.rhs) {
    out << "    " << op_name(op.kind) << "(";
    for (std::size_t i = 0; i < op.cells.size(); ++i) out << (i ? ", " : "") << op.cells[i];
    out << ")";
    if (!op.creates.empty()) out << " -> " << op.creates;
    if (!op.creates2.empty()) out << ", " << op.creates2;
    for (const auto& [target, fields] : op.values) {
      out << " with " << target << " = {";
      for (std::size_t i = 0; i < fields.size(); ++i)
        out << (i ? ", " : "") << fields[i].first << " = " << to_string(fields[i].second, names);
      out << "}";
    }
    out << "\n";
  }
  return out.str();
}

PatchMatches CompiledPatch::match(Complex& complex, const std::map<std::string, Value>& params,
                                  int threads) const {
  const detail::Binding b = detail::bind(data_->program, complex, params, -1, -1);
  return detail::match_patch(*data_, b, complex, threads);
}

}  // namespace topocoll::rewrite
