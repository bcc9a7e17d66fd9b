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

}  // namespace

CompiledPatch::CompiledPatch(const Patch& p, Complex& complex)
    : source_(p), data_(std::make_unique<detail::CompiledPatchData>()) {
  detail::CompiledPatchData& d = *data_;
  const int D = complex.dimension();
  d.dimension = D;
  const std::string what = "patch '" + p.name + "'";
  auto fail = [&](const std::string& where, const std::string& why) -> void {
    TC_FAIL(ValueError, what << ", " << where << ": " << why);
  };
  TC_REQUIRE(!p.clauses.empty(), ValueError, what << ": no clause");
  TC_REQUIRE(std::isfinite(p.rate) && p.rate >= 0, ValueError,
             what << ": rate " << p.rate << " must be finite and >= 0");

  // Names.
  std::map<std::string, int> index;
  for (std::size_t k = 0; k < p.clauses.size(); ++k) {
    const Clause& c = p.clauses[k];
    const std::string where = "clause " + std::to_string(k) + (c.name.empty() ? "" : " '" + c.name + "'");
    if (c.name.empty()) fail(where, "a clause needs a name");
    check_identifier(c.name, "clause name");
    if (index.count(c.name)) fail(where, "the name '" + c.name + "' is bound twice");
    if (c.dim < 0 || c.dim > D)
      fail(where, "dim = " + std::to_string(c.dim) + " is not a dimension of this " + std::to_string(D) +
                      "-complex");
    index[c.name] = static_cast<int>(k);
  }
  auto clause_of = [&](const std::string& name, const std::string& where) {
    auto it = index.find(name);
    if (it == index.end()) {
      std::string all;
      for (const auto& c : p.clauses) all += (all.empty() ? "" : ", ") + c.name;
      TC_FAIL(KeyError, what << ", " << where << ": '" << name
                             << "' is not bound by any clause (clauses: " << all << ")");
    }
    return it->second;
  };

  // Clauses, their lists and record types.
  for (std::size_t k = 0; k < p.clauses.size(); ++k) {
    const Clause& c = p.clauses[k];
    const std::string where = "clause '" + c.name + "'";
    detail::PatchClause pc;
    pc.name = c.name;
    pc.dim = c.dim;
    pc.keep = c.keep;
    pc.on_boundary = c.on_boundary;
    auto listed = [&](const std::vector<std::string>& names, int dim, const char* list) {
      std::vector<int> out;
      for (const auto& n : names) {
        const int j = clause_of(n, where + ", " + list);
        if (p.clauses[static_cast<std::size_t>(j)].dim != dim)
          fail(where, "'" + n + "' in its " + list + " is a " +
                          std::to_string(p.clauses[static_cast<std::size_t>(j)].dim) + "-cell clause; the " +
                          list + " of a " + std::to_string(c.dim) + "-cell are " + std::to_string(dim) +
                          "-cells");
        if (j == static_cast<int>(k)) fail(where, "lists itself in its " + std::string(list));
        if (std::count(out.begin(), out.end(), j)) fail(where, "'" + n + "' is listed twice in its " + list);
        out.push_back(j);
      }
      return out;
    };
    if (!c.faces.empty()) {
      if (c.dim == 0) fail(where, "a vertex has no faces");
      const auto faces = listed(c.faces, c.dim - 1, "faces");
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
    if (!c.vertices.empty()) {
      if (c.dim != 2) fail(where, "vertices lists are for 2-cells (an edge lists its vertices as faces)");
      const auto vs = listed(c.vertices, 0, "vertices");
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
    if (!c.cofaces.empty()) {
      if (c.dim == D)
        fail(where, "a " + std::to_string(D) + "-cell has no cofaces in a " + std::to_string(D) + "-complex");
      pc.cofaces_set = listed(c.cofaces, c.dim + 1, "cofaces");
    }
    if (!c.record_type.empty()) {
      const RecordType* type = complex.values().record_types().find(c.record_type);
      TC_REQUIRE(type, KeyError, what << ", " << where << ": unknown record type '" << c.record_type << "'");
      for (const auto& [f, ft] : type->fields) {
        const Column* col = complex.fields(c.dim).find(f);
        if (!col || col->type() != ft)
          pc.never = true;
        else
          pc.type_fields.emplace_back(d.program.slot(c.dim, f), ft);
      }
    }
    d.clauses.push_back(std::move(pc));
  }

  // Expressions: element k is clause k, with its dimension.
  detail::CompileContext context;
  context.element_word = "clause";
  context.guard_word = "the patch's predicate";
  context.what = what;
  context.parameters = &p.parameters;
  for (const Clause& c : p.clauses) {
    context.dims.push_back(c.dim);
    context.repeated.push_back(0);
  }
  detail::ExprCompiler compiler(d.program, complex, context);
  for (std::size_t k = 0; k < p.clauses.size(); ++k) {
    const Clause& c = p.clauses[k];
    if (!c.test) continue;
    detail::ExprCompiler::Scope scope{"clause '" + c.name + "', test", static_cast<int>(k), -1};
    d.clauses[k].test = compiler.compile(c.test, scope);
    TC_REQUIRE(d.clauses[k].test->type == FieldType::boolean(), TypeError,
               what << ", clause '" << c.name << "': the test is a " << d.clauses[k].test->type.name()
                    << ", not a bool");
  }
  if (p.predicate) {
    detail::ExprCompiler::Scope scope{"predicate", -1, -1};
    d.predicate = compiler.compile(p.predicate, scope);
    TC_REQUIRE(d.predicate->type == FieldType::boolean(), TypeError,
               what << ": the predicate is a " << d.predicate->type.name() << ", not a bool");
  }
  d.predicate_function = p.predicate_function;

  // Relations.
  for (const Incidence& in : p.incidences) {
    const std::string where = "'" + in.lower + " < " + in.upper + "'";
    const int a = clause_of(in.lower, where), b = clause_of(in.upper, where);
    const int da = p.clauses[static_cast<std::size_t>(a)].dim,
              db = p.clauses[static_cast<std::size_t>(b)].dim;
    if (da >= db)
      fail(where, "'" + in.lower + "' is a " + std::to_string(da) + "-cell and '" + in.upper + "' a " +
                      std::to_string(db) + "-cell: a < b needs a of a lower dimension than b");
    d.relations.push_back({detail::PatchRelation::Kind::incident, a, b, 0});
  }
  // Lists are incidences too.
  for (std::size_t k = 0; k < d.clauses.size(); ++k) {
    const auto& c = d.clauses[k];
    for (const auto* list : {&c.ordered, &c.ordered2, &c.faces_set})
      for (int j : *list)
        d.relations.push_back({detail::PatchRelation::Kind::incident, j, static_cast<int>(k), 0});
    for (int j : c.cofaces_set)
      d.relations.push_back({detail::PatchRelation::Kind::incident, static_cast<int>(k), j, 0});
  }
  for (const Near& n : p.near) {
    const std::string where = "near(" + n.a + ", " + n.b + ")";
    TC_REQUIRE(std::isfinite(n.radius) && n.radius > 0, ValueError,
               what << ", " << where << ": the radius " << n.radius << " must be finite and > 0");
    TC_REQUIRE(complex.embedding_dimension() > 0, ValueError,
               what << ", " << where << ": the complex has no vertex positions");
    d.relations.push_back(
        {detail::PatchRelation::Kind::near, clause_of(n.a, where), clause_of(n.b, where), n.radius});
  }

  // The right-hand side.
  std::map<std::string, int> created;                                     // name -> created index
  std::vector<std::pair<int, std::pair<std::string, FieldType>>> to_add;  // fields the values create
  auto operand = [&](const std::string& name, const std::string& where) -> detail::Operand {
    if (auto it = created.find(name); it != created.end()) return -1 - it->second;
    return clause_of(name, where);
  };
  auto dim_of = [&](detail::Operand o) {
    return o >= 0 ? d.clauses[static_cast<std::size_t>(o)].dim
                  : d.created[static_cast<std::size_t>(-1 - o)].second;
  };
  auto create = [&](const std::string& name, int dim, const std::string& where) {
    if (name.empty()) return -1;
    check_identifier(name, "created cell name");
    if (index.count(name) || created.count(name)) fail(where, "'" + name + "' is already bound");
    created[name] = static_cast<int>(d.created.size());
    d.created.emplace_back(name, dim);
    return static_cast<int>(d.created.size()) - 1;
  };
  for (std::size_t i = 0; i < p.rhs.size(); ++i) {
    const PatchOp& op = p.rhs[i];
    const std::string where = "operation " + std::to_string(i + 1) + " (" + op_name(op.kind) + ")";
    detail::CompiledOp co;
    co.kind = op.kind;
    for (const auto& name : op.cells) co.operands.push_back(operand(name, where));
    auto need = [&](std::size_t n) {
      if (co.operands.size() != n)
        fail(where, "takes " + std::to_string(n) + " cells, not " + std::to_string(co.operands.size()));
    };
    auto need_dim = [&](std::size_t at, int dim) {
      if (dim_of(co.operands[at]) != dim)
        fail(where, "'" + op.cells[at] + "' is a " + std::to_string(dim_of(co.operands[at])) + "-cell, and " +
                        op_name(op.kind) + " needs a " + std::to_string(dim) + "-cell there");
    };
    switch (op.kind) {
      case PatchOp::Kind::merge: {
        need(2);
        need_dim(0, D - 1);
        need_dim(1, D - 1);
        for (int s = 0; s < 2; ++s)
          if (co.operands[static_cast<std::size_t>(s)] < 0)
            fail(where, "merges cells that the pattern matched, not cells the right-hand side made");
        const auto& a = d.clauses[static_cast<std::size_t>(co.operands[0])];
        const auto& b = d.clauses[static_cast<std::size_t>(co.operands[1])];
        if (a.ordered.empty() || b.ordered.empty() || (D == 3 && (a.ordered_dim != 0 || b.ordered_dim != 0)))
          fail(where, "list the vertices of both cells (they are paired position by position)");
        if (a.ordered.size() != b.ordered.size())
          fail(where, "'" + a.name + "' lists " + std::to_string(a.ordered.size()) + " vertices and '" +
                          b.name + "' " + std::to_string(b.ordered.size()) +
                          ": cells of different sizes cannot be merged");
        if (!a.on_boundary || !b.on_boundary)
          fail(where, "merged cells must be on the boundary (mark their clauses on_boundary)");
        break;
      }
      case PatchOp::Kind::split_edge:
        need(1);
        need_dim(0, 1);
        co.creates = create(op.creates, 0, where);
        co.creates2 = create(op.creates2, 1, where);
        break;
      case PatchOp::Kind::split_face:
        need(3);
        need_dim(0, 2);
        need_dim(1, 0);
        need_dim(2, 0);
        if (co.operands[1] == co.operands[2]) fail(where, "an edge from a vertex to itself");
        co.creates = create(op.creates, 1, where);
        co.creates2 = create(op.creates2, 2, where);
        break;
      case PatchOp::Kind::split_volume:
        if (D != 3) fail(where, "needs a 3-complex");
        if (co.operands.size() < 4) fail(where, "needs a 3-cell and a loop of at least 3 vertices");
        need_dim(0, 3);
        for (std::size_t k = 1; k < co.operands.size(); ++k) need_dim(k, 0);
        co.creates = create(op.creates, 2, where);
        co.creates2 = create(op.creates2, 3, where);
        break;
      case PatchOp::Kind::remove:
        need(1);
        break;
      case PatchOp::Kind::contract:
        need(1);
        need_dim(0, 1);
        break;
      case PatchOp::Kind::set:
        need(1);
        break;
      case PatchOp::Kind::partition: {
        need(1);
        need_dim(0, 2);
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
            if (dim_of(o) != 0)
              fail(where, "polygon " + std::to_string(q) + ": '" + name + "' is not a vertex");
            if (std::count(vs.begin(), vs.end(), o))
              fail(where, "polygon " + std::to_string(q) + " visits '" + name + "' twice");
            vs.push_back(o);
          }
          co.polygons.push_back(std::move(vs));
          co.pieces.push_back(op.pieces.empty() ? -1 : create(op.pieces[q], 2, where));
        }
        break;
      }
    }
    for (const auto& [target, fields] : op.values) {
      const std::string vw = where + ", values of '" + target + "'";
      detail::PatchAssignment pa;
      pa.target = operand(target, vw);
      pa.dim = dim_of(pa.target);
      for (const auto& [field, e] : fields) {
        check_identifier(field, "field");
        detail::ExprCompiler::Scope scope{vw + ", field " + field, -1, -1};
        const detail::Node* value = compiler.compile(e, scope);
        FieldType type = value->type;
        if (const Column* existing = complex.fields(pa.dim).find(field)) {
          const bool promote = existing->type() == FieldType::float64() && value->type == FieldType::int64();
          TC_REQUIRE(existing->type() == value->type || promote, TypeError,
                     what << ", " << vw << ": field '" << field << "' is a " << existing->type().name()
                          << ", and the value a " << value->type.name());
          type = existing->type();
        } else {
          auto prior = std::find_if(to_add.begin(), to_add.end(), [&](const auto& x) {
            return x.first == pa.dim && x.second.first == field;
          });
          if (prior == to_add.end())
            to_add.push_back({pa.dim, {field, type}});
          else
            TC_REQUIRE(prior->second.second == type, TypeError,
                       what << ", " << vw << ": field '" << field << "' is made a "
                            << prior->second.second.name() << " and here a " << type.name());
        }
        pa.fields.push_back({field, d.program.slot(pa.dim, field), type, value});
      }
      d.values.push_back(std::move(pa));
    }
    d.ops.push_back(std::move(co));
  }
  // Only now that everything checked: the fields the values create (absent until written).
  for (const auto& [dim, field] : to_add) complex.fields(dim).add(field.first, field.second, false);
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
