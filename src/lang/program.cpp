#include "topocoll/lang/program.hpp"

#include <fstream>
#include <sstream>

#include "lang/gbf.hpp"
#include "lang/lower.hpp"
#include "lang/parser.hpp"
#include "topocoll/complex/complex.hpp"

namespace topocoll::lang {

using ast::Decl;

Program::Program() = default;
Program::Program(Program&&) noexcept = default;
Program& Program::operator=(Program&&) noexcept = default;
Program::~Program() = default;

const rewrite::Transformation* Program::transformation(std::string_view name) const {
  for (const auto& t : transformations_)
    if (t.name == name) return &t;
  return nullptr;
}

const rewrite::Patch* Program::patch(std::string_view name) const {
  for (const auto& p : patches_)
    if (p.name == name) return &p;
  return nullptr;
}

const GbfType* Program::gbf(std::string_view name) const {
  for (const auto& g : gbfs_)
    if (g.name == name) return &g;
  return nullptr;
}

void Program::declare_record_types(Complex& complex) const {
  for (const RecordType& t : records_)
    if (!complex.values().record_types().find(t.name)) complex.values().record_types().declare(t);
}

std::size_t Program::phrases() const {
  return syntax_->decls.size();
}

std::vector<std::string> Program::names() const {
  std::vector<std::string> out;
  for (const auto& d : syntax_->decls)
    if (!d.name.empty()) out.push_back(d.name);
  return out;
}

namespace {

class Compiler {
 public:
  Compiler(const std::shared_ptr<const Source>& source, const ast::Program& syntax) : syntax_(syntax) {
    scope_.source = source.get();
  }

  void run(std::vector<RecordType>& records, std::vector<StateType>& states,
           std::vector<rewrite::Transformation>& transformations, std::vector<rewrite::Patch>& patches,
           std::map<std::string, Value>& globals, std::vector<GbfType>& gbfs) {
    declare_names();
    for (const Decl& d : syntax_.decls) {
      switch (d.kind) {
        case Decl::Kind::record:
        case Decl::Kind::state: {
          StateType st = record_type(d);
          records_.push_back(std::make_unique<RecordType>(st.type));
          scope_.records[d.name] = records_.back().get();
          for (const auto& [f, type] : st.type.fields)
            if (type.kind() == FieldKind::cell) scope_.cell_fields.insert(f);
          records.push_back(st.type);
          if (d.kind == Decl::Kind::state) {
            scope_.state_fields[d.name] = st.fixed;
            states.push_back(std::move(st));
          }
          break;
        }
        case Decl::Kind::global:
          if (detail::is_constant(d.body, scope_)) {
            const Value v = detail::constant_value(d.body, scope_);
            scope_.constants[d.name] = v;
            globals[d.name] = v;
          } else {
            scope_.constants.erase(d.name);
            globals.erase(d.name);
            scope_.runtime_names.insert(d.name);
          }
          break;
        case Decl::Kind::fun:
          scope_.functions[d.name] = &d;
          break;
        case Decl::Kind::trans:
          transformations.push_back(detail::lower_transformation(d, scope_));
          break;
        case Decl::Kind::patch:
          patches.push_back(detail::lower_patch(d, scope_));
          break;
        case Decl::Kind::gbf:
          scope_.gbfs.push_back(detail::gbf_type(d, *scope_.source));
          gbfs.push_back(scope_.gbfs.back());
          break;
        case Decl::Kind::expr:
          break;
      }
    }
  }

 private:
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(*scope_.source, span, message);
  }

  /// Every declared name is unique (a later declaration would silently hide one a
  /// rule already read).
  void declare_names() {
    std::map<std::string, Span> seen;
    for (const Decl& d : syntax_.decls) {
      if (d.name.empty()) continue;
      const auto it = seen.find(d.name);
      // A global may be bound again (c := T(c);;); other declarations are unique.
      if (it != seen.end() && d.kind == Decl::Kind::global && kinds_[d.name] == Decl::Kind::global) continue;
      if (it != seen.end()) {
        const auto [line, column] = scope_.source->line_column(it->second.begin);
        fail(d.name_span, "'" + d.name + "' is already declared at line " + std::to_string(line) +
                              ", column " + std::to_string(column));
      }
      seen.emplace(d.name, d.name_span);
      kinds_[d.name] = d.kind;
      if (d.kind == Decl::Kind::trans || d.kind == Decl::Kind::patch) scope_.runtime_names.insert(d.name);
    }
  }

  FieldType field_type(const std::string& name, Span span) const {
    // MGS writes `cell` for the seed's edge ends: references to vertices.
    if (name.empty() || name == "float") return FieldType::float64();
    if (name == "cell") return FieldType::cell(0);
    try {
      return FieldType::parse(name);
    } catch (const ValueError&) {
      fail(span, "unknown field type '" + name + "'" +
                     did_you_mean(name, {"float", "int", "bool", "symbol", "cell", "cell0", "cell1", "cell2",
                                         "cell3"}) +
                     " (float, int, bool, symbol, cell = cell0, cell1..cell3, vec2..vec16)");
    }
  }

  StateType record_type(const Decl& d) {
    StateType st;
    st.type.name = d.name;
    auto add = [&](const std::string& f, FieldType t, Span span) {
      for (auto& [g, u] : st.type.fields)
        if (g == f) {
          if (u != t) fail(span, "field '" + f + "' of " + d.name + " is declared with two types");
          return;
        }
      st.type.fields.emplace_back(f, t);
    };
    for (const auto& part : d.parts) {
      if (!part.type.empty()) {
        const auto it = scope_.records.find(part.type);
        if (it == scope_.records.end()) {
          std::vector<std::string> names;
          for (const auto& [n, _] : scope_.records) names.push_back(n);
          fail(part.spans.front(),
               "unknown record type '" + part.type + "'" + did_you_mean(part.type, names));
        }
        for (const auto& [f, t] : it->second->fields) add(f, t, part.spans.front());
        continue;
      }
      for (std::size_t i = 0; i < part.fields.size(); ++i)
        add(part.fields[i].first, field_type(part.fields[i].second, part.spans[i]), part.spans[i]);
      for (const auto& f : part.fixed) {
        const Value v = detail::constant_value(f.value, scope_);
        add(f.name, type_of(v), f.span);
        st.fixed.emplace_back(f.name, v);
      }
    }
    return st;
  }

  const ast::Program& syntax_;
  detail::ProgramScope scope_;
  std::map<std::string, Decl::Kind> kinds_;
  std::vector<std::unique_ptr<RecordType>> records_;
};

}  // namespace

Program compile(std::string text, std::string name) {
  auto source = std::make_shared<const Source>(std::move(name), std::move(text));
  Program p;
  p.source_ = source;
  p.syntax_ = std::make_unique<ast::Program>(parse(source));
  Compiler(source, *p.syntax_)
      .run(p.records_, p.states_, p.transformations_, p.patches_, p.globals_, p.gbfs_);
  return p;
}

Program load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read the MGS program '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError("cannot read the MGS program '" + path + "'");
  return compile(text.str(), path);
}

namespace {

std::string describe_type(const RecordType& t) {
  std::ostringstream out;
  out << "record " << t.name << " = {";
  for (std::size_t i = 0; i < t.fields.size(); ++i)
    out << (i ? ", " : " ") << t.fields[i].first << ":" << t.fields[i].second.name();
  out << " }";
  return out.str();
}

std::string describe_transformation(const rewrite::Transformation& t) {
  std::ostringstream out;
  out << "trans <" << t.n << "," << t.p << "> " << t.name;
  if (!t.parameters.empty()) {
    out << " [";
    bool first = true;
    for (const auto& [n, v] : t.parameters) {
      out << (first ? "" : ", ") << n;
      first = false;
    }
    out << "]";
  }
  out << ": " << t.rules.size() << " rule" << (t.rules.size() == 1 ? "" : "s") << "\n";
  for (std::size_t r = 0; r < t.rules.size(); ++r) {
    const auto& rule = t.rules[r];
    std::vector<std::string> names;
    for (const auto& e : rule.pattern) names.push_back(e.name);
    out << "  rule " << (rule.name.empty() ? std::to_string(r + 1) : rule.name) << ": ";
    for (std::size_t k = 0; k < rule.pattern.size(); ++k) {
      const auto& e = rule.pattern[k];
      out << (k ? ", " : "") << (e.name.empty() ? "_" : e.name);
      if (e.symbol) out << ":'" << *e.symbol;
      if (!e.record_type.empty()) out << ":" << e.record_type;
      if (e.test) out << " / " << rewrite::to_string(e.test, names);
      if (e.max_repeat > 1) out << (e.min_repeat == 0 ? "*" : "+");
    }
    if (rule.guard) out << " / " << rewrite::to_string(rule.guard, names);
    out << " =>\n";
    for (std::size_t k = 0; k < rule.replacement.size(); ++k) {
      const auto& rep = rule.replacement[k];
      out << "    " << (rule.pattern[k].name.empty() ? "_" : rule.pattern[k].name) << ": ";
      switch (rep.kind) {
        case rewrite::Replacement::Kind::keep:
          out << "kept";
          break;
        case rewrite::Replacement::Kind::copy:
          out << "the value of element " << rep.source + 1;
          break;
        case rewrite::Replacement::Kind::fuse:
        case rewrite::Replacement::Kind::record:
          if (rep.assignments.size() == 1 && rep.assignments[0].first.empty()) {  // a bare value
            out << rewrite::to_string(rep.assignments[0].second, names);
            break;
          }
          if (rep.assignments.empty() && rep.absent == std::vector<std::string>{t.value_field}) {
            out << "<undef>";
            break;
          }
          out << (rep.kind == rewrite::Replacement::Kind::fuse ? "+ {" : "{");
          for (std::size_t i = 0; i < rep.assignments.size(); ++i)
            out << (i ? ", " : " ") << rep.assignments[i].first << " = "
                << rewrite::to_string(rep.assignments[i].second, names);
          for (std::size_t i = 0; i < rep.absent.size(); ++i)
            out << (i || !rep.assignments.empty() ? ", " : " ") << rep.absent[i] << " = <undef>";
          out << " }";
          break;
      }
      out << "\n";
    }
  }
  return out.str();
}

std::string describe_patch(const rewrite::Patch& p) {
  std::ostringstream out;
  out << "patch " << p.name << ": " << p.clauses.size() << " clauses, " << p.incidences.size()
      << " incidences\n";
  std::vector<std::string> names;
  for (const auto& c : p.clauses) names.push_back(c.name);
  for (const auto& c : p.clauses) {
    out << "  " << (c.keep ? "~" : "") << c.name << ":[dim=" << c.dim;
    if (!c.faces.empty()) {
      out << ", (";
      for (std::size_t i = 0; i < c.faces.size(); ++i) out << (i ? "," : "") << c.faces[i];
      out << ") in faces";
    }
    if (c.on_boundary) out << ", on the boundary";
    if (c.test) out << ", " << rewrite::to_string(c.test, names);
    out << "]\n";
  }
  if (p.predicate) out << "  [" << rewrite::to_string(p.predicate, names) << "]\n";
  static const char* kinds[] = {"merge",  "split_edge", "split_face", "split_volume",
                                "remove", "contract",   "set",        "partition"};
  for (const auto& op : p.rhs) {
    out << "  => " << kinds[static_cast<int>(op.kind)] << "(";
    for (std::size_t i = 0; i < op.cells.size(); ++i) out << (i ? ", " : "") << op.cells[i];
    out << ")";
    for (const auto& [cell, fields] : op.values) {
      out << " " << cell << " + {";
      for (std::size_t i = 0; i < fields.size(); ++i)
        out << (i ? ", " : " ") << fields[i].first << " = " << rewrite::to_string(fields[i].second, names);
      out << " }";
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace

std::string Program::describe() const {
  std::ostringstream out;
  out << source_->name() << ": " << records_.size() << " record types, " << transformations_.size()
      << " transformations, " << patches_.size() << " patches, " << globals_.size() << " constants\n";
  for (const auto& t : records_) out << describe_type(t) << "\n";
  for (const auto& [n, v] : globals_) {
    out << n << " := ";
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>)
            out << x;
          else if constexpr (std::is_same_v<T, bool>)
            out << (x ? "true" : "false");
          else
            out << "?";
        },
        v);
    out << "\n";
  }
  for (const auto& t : transformations_) out << describe_transformation(t);
  for (const auto& p : patches_) out << describe_patch(p);
  return out.str();
}

}  // namespace topocoll::lang
