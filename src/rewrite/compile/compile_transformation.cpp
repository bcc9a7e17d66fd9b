// Compiling a transformation: names resolved, types checked, plans made.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/check.hpp"
#include "rewrite/compile/compiled_rule.hpp"
#include "rewrite/compile/expr_compiler.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll::rewrite {

using detail::Node;
using detail::Store;

Element sym(std::string symbol, std::string name) {
  Element e;
  e.name = std::move(name);
  e.symbol = std::move(symbol);
  return e;
}

Element any(std::string name) {
  Element e;
  e.name = std::move(name);
  return e;
}

Element typed(std::string record_type, std::string name) {
  Element e;
  e.name = std::move(name);
  e.record_type = std::move(record_type);
  return e;
}

Element such_that(Expr test, std::string name) {
  Element e;
  e.name = std::move(name);
  e.test = std::move(test);
  return e;
}

Element repeated(Element e, int min_repeat, int max_repeat) {
  e.min_repeat = min_repeat;
  e.max_repeat = max_repeat;
  return e;
}

Replacement Replacement::value(Expr e) {
  Replacement r;
  r.kind = Kind::fuse;
  r.assignments.emplace_back("", std::move(e));  // "" stands for the value field
  return r;
}

Replacement Replacement::fuse_with(std::vector<std::pair<std::string, Expr>> assignments) {
  Replacement r;
  r.kind = Kind::fuse;
  r.assignments = std::move(assignments);
  return r;
}

Replacement Replacement::new_record(std::vector<std::pair<std::string, Expr>> assignments) {
  Replacement r;
  r.kind = Kind::record;
  r.assignments = std::move(assignments);
  return r;
}

Replacement Replacement::copy_of(int element) {
  Replacement r;
  r.kind = Kind::copy;
  r.source = element;
  return r;
}

namespace detail {

int Program::symbol_slot(const std::string& name) {
  auto it = std::find(symbols.begin(), symbols.end(), name);
  if (it != symbols.end()) return static_cast<int>(it - symbols.begin());
  symbols.push_back(name);
  return static_cast<int>(symbols.size()) - 1;
}

int Program::slot(int dim, const std::string& field) {
  for (std::size_t s = 0; s < slots.size(); ++s)
    if (slots[s].first == dim && slots[s].second == field) return static_cast<int>(s);
  slots.emplace_back(dim, field);
  return static_cast<int>(slots.size()) - 1;
}

Binding bind(const Program& program, Complex& complex, const std::map<std::string, Value>& params, int n,
             int p) {
  Binding b;
  b.n = n;
  b.p = p;
  for (const auto& [dim, field] : program.slots) {
    Column& c = complex.fields(dim).get(field);
    b.columns.push_back(&c);
  }
  for (std::size_t k = 0; k < program.params.size(); ++k) {
    Value v = program.param_defaults[k];
    if (auto it = params.find(program.params[k]); it != params.end()) {
      const Value& given = it->second;
      const bool numeric_ok =
          std::holds_alternative<double>(v) && std::holds_alternative<std::int64_t>(given);
      TC_REQUIRE(type_of(given) == type_of(v) || numeric_ok, TypeError,
                 "parameter " << program.params[k] << ": a " << type_of(given).name() << " value for a "
                              << type_of(v).name() << " parameter");
      v = numeric_ok ? Value(static_cast<double>(std::get<std::int64_t>(given))) : given;
    }
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, double>) {
            b.param_f.push_back(x);
            b.param_i.push_back(0);
          } else if constexpr (std::is_same_v<T, std::int64_t>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x);
          } else if constexpr (std::is_same_v<T, bool>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x ? 1 : 0);
          } else if constexpr (std::is_same_v<T, Symbol>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x.id);
          } else if constexpr (std::is_same_v<T, CellRef>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x.id);
          } else {
            b.param_f.push_back(0);
            b.param_i.push_back(0);
          }
        },
        v);
  }
  for (const auto& [name, value] : params)
    TC_REQUIRE(
        std::find(program.params.begin(), program.params.end(), name) != program.params.end(), KeyError,
        "unknown parameter '" << name << "' (the transformation has: " << [&] {
          std::string all;
          for (const auto& p2 : program.params) all += (all.empty() ? "" : ", ") + p2;
          return all.empty() ? std::string("none") : all;
        }() << ")");
  for (const std::string& s : program.symbols)
    b.symbol_ids.push_back(complex.values().symbols().intern(s).id);
  b.view = complex.view().get();
  b.nodes = program.nodes.size();
  return b;
}

}  // namespace detail

namespace {}  // namespace

CompiledTransformation::CompiledTransformation(const Transformation& t, Complex& complex)
    : source_(t), program_(std::make_unique<detail::Program>()) {
  const int D = complex.dimension();
  TC_REQUIRE(
      t.n >= 0 && t.n <= D, ValueError,
      "transformation '" << t.name << "': n = " << t.n << " is not a dimension of this " << D << "-complex");
  TC_REQUIRE(t.p >= 0 && t.p <= D && t.p != t.n, ValueError,
             "transformation '" << t.name << "': the neighbourhood p = " << t.p
                                << " is invalid for n = " << t.n << " in a " << D
                                << "-complex (p must be in 0.." << D << " and differ from n)");
  TC_REQUIRE(!t.rules.empty(), ValueError, "transformation '" << t.name << "' has no rule");
  check_identifier(t.value_field, "value field");
  const Column* value_column = complex.fields(t.n).find(t.value_field);
  for (std::size_t r = 0; r < t.rules.size(); ++r) {
    const Rule& rule = t.rules[r];
    auto cr = std::make_unique<detail::CompiledRule>();
    cr->name = rule.name.empty() ? "rule " + std::to_string(r + 1) : rule.name;
    const std::string where = rule.name.empty() ? cr->name : "rule '" + cr->name + "'";
    TC_REQUIRE(!rule.pattern.empty(), ValueError,
               "transformation '" << t.name << "', " << where << ": empty pattern");
    TC_REQUIRE(std::isfinite(rule.rate) && rule.rate >= 0, ValueError,
               "transformation '" << t.name << "', " << where << ": rate " << rule.rate
                                  << " must be finite and >= 0");
    detail::CompileContext context;
    context.what = "transformation '" + t.name + "'";
    context.parameters = &t.parameters;
    context.p = t.p;
    for (const Element& el : rule.pattern) {
      context.dims.push_back(t.n);
      context.repeated.push_back(el.max_repeat != 1 || el.min_repeat != 1);
    }
    detail::ExprCompiler compiler(*program_, complex, context);
    bool any_plain = false;
    for (std::size_t k = 0; k < rule.pattern.size(); ++k) {
      const Element& el = rule.pattern[k];
      detail::CompiledElement ce;
      ce.name = el.name;
      TC_REQUIRE(el.min_repeat >= 0 && el.max_repeat >= std::max(1, el.min_repeat), ValueError,
                 "transformation '" << t.name << "', " << where << ", element " << k << ": repetition "
                                    << el.min_repeat << ".." << el.max_repeat << " is invalid");
      ce.min_repeat = el.min_repeat;
      ce.max_repeat = el.max_repeat;
      any_plain = any_plain || !ce.repeated();
      if (el.symbol) {
        TC_REQUIRE(!value_column || value_column->type() == FieldType::symbol(), TypeError,
                   "transformation '" << t.name << "', " << where << ", element " << k << ": '" << *el.symbol
                                      << " tests the value field '" << t.value_field << "', which is a "
                                      << value_column->type().name() << ", not a symbol");
        ce.symbol = program_->symbol_slot(*el.symbol);
        if (!value_column)
          ce.never = true;
        else
          cr->value_slot = program_->slot(t.n, t.value_field);
      }
      if (!el.record_type.empty()) {
        const RecordType* type = complex.values().record_types().find(el.record_type);
        TC_REQUIRE(type, KeyError,
                   "transformation '" << t.name << "', " << where << ", element " << k
                                      << ": unknown record type '" << el.record_type << "'");
        for (const auto& [f, ft] : type->fields) {
          const Column* c = complex.fields(t.n).find(f);
          if (!c || c->type() != ft)
            ce.never = true;
          else
            ce.type_fields.emplace_back(program_->slot(t.n, f), ft);
        }
      }
      if (el.test) {
        detail::ExprCompiler::Scope scope{where + ", element " + std::to_string(k), static_cast<int>(k),
                                          static_cast<int>(k)};
        ce.test = compiler.compile(el.test, scope);
        TC_REQUIRE(ce.test->type == FieldType::boolean(), TypeError,
                   "transformation '" << t.name << "', " << where << ", element " << k << ": the test is a "
                                      << ce.test->type.name() << ", not a bool");
      }
      cr->elements.push_back(std::move(ce));
    }
    TC_REQUIRE(
        any_plain, ValueError,
        "transformation '" << t.name << "', " << where
                           << ": every element is repeated; a pattern needs one plain element to anchor");
    if (rule.guard) {
      detail::ExprCompiler::Scope scope{where + ", guard", -1, -1};
      cr->guard = compiler.compile(rule.guard, scope);
      TC_REQUIRE(cr->guard->type == FieldType::boolean(), TypeError,
                 "transformation '" << t.name << "', " << where << ": the guard is a "
                                    << cr->guard->type.name() << ", not a bool");
    }
    cr->guard_function = rule.guard_function;
    cr->function = rule.function;
    cr->rate = rule.rate;
    if (!rule.function) {
      TC_REQUIRE(rule.replacement.size() == rule.pattern.size(), ValueError,
                 "transformation '" << t.name << "', " << where << ": the right-hand side has "
                                    << rule.replacement.size() << " values for a pattern of "
                                    << rule.pattern.size() << " elements");
      for (std::size_t k = 0; k < rule.replacement.size(); ++k) {
        const Replacement& rep = rule.replacement[k];
        const std::string rw = where + ", replacement of element " + std::to_string(k);
        detail::CompiledReplacement c;
        c.kind = rep.kind;
        if (rep.kind == Replacement::Kind::copy) {
          TC_REQUIRE(rep.source >= 0 && static_cast<std::size_t>(rep.source) < rule.pattern.size(),
                     ValueError,
                     "transformation '" << t.name << "', " << rw << ": copies element " << rep.source
                                        << ", which does not exist");
          TC_REQUIRE(
              !cr->elements[static_cast<std::size_t>(rep.source)].repeated() && !cr->elements[k].repeated(),
              ValueError,
              "transformation '" << t.name << "', " << rw << ": a repeated element cannot be copied");
          c.source = rep.source;
        }
        for (const auto& [target, e] : rep.assignments) {
          const std::string name = target.empty() ? t.value_field : target;
          check_identifier(name, "field");
          detail::ExprCompiler::Scope scope{rw + ", field " + name, -1, static_cast<int>(k)};
          const Node* value = compiler.compile(e, scope);
          FieldType type = value->type;
          if (const Column* existing = complex.fields(t.n).find(name)) {
            const bool promote =
                existing->type() == FieldType::float64() && value->type == FieldType::int64();
            TC_REQUIRE(existing->type() == value->type || promote, TypeError,
                       "transformation '" << t.name << "', " << rw << ": field '" << name << "' is a "
                                          << existing->type().name() << ", and the value a "
                                          << value->type.name());
            type = existing->type();
          } else {
            auto prior = std::find_if(created_.begin(), created_.end(),
                                      [&](const auto& x) { return x.first == name; });
            if (prior == created_.end())
              created_.emplace_back(name, type);
            else
              TC_REQUIRE(prior->second == type, TypeError,
                         "transformation '" << t.name << "', " << rw << ": field '" << name
                                            << "' is created as a " << prior->second.name()
                                            << " and here as a " << type.name());
          }
          c.assignments.push_back({name, -1, type, value});
        }
        cr->replacements.push_back(std::move(c));
      }
    } else {
      TC_REQUIRE(rule.replacement.empty(), ValueError,
                 "transformation '" << t.name << "', " << where
                                    << ": a rule has a built-in right-hand side or a "
                                       "function, not both");
    }
    rules_.push_back(std::move(cr));
  }
  // Float fields read through the same cell reference are gathered together.
  {
    std::map<const Node*, std::vector<Node*>> by_ref;
    for (auto& n : program_->nodes)
      if (n->kind == ExprNode::Kind::cell_field && n->store == Store::f64)
        by_ref[n->args[0]].push_back(n.get());
    for (auto& [ref, group] : by_ref)
      if (group.size() > 1)
        for (Node* n : group) n->gather_group.assign(group.begin(), group.end());
  }
  // The fields the replacements create exist from now on (absent on every cell until
  // written), so that transformations compiled after this one can read them.
  for (const auto& [name, type] : created_) complex.fields(t.n).add(name, type, false);
  // Slots of the fields the replacements write.
  for (auto& cr : rules_)
    for (auto& rep : cr->replacements)
      for (auto& a : rep.assignments) a.slot = program_->slot(t.n, a.field);

  // Plans: the anchor is, at run time, the element with a symbol test whose symbol
  // the fewest cells hold (from the symbol index); without one, the first element
  // with a test, scanned over every cell.
  for (std::size_t r = 0; r < rules_.size(); ++r) {
    detail::CompiledRule& cr = *rules_[r];
    std::vector<std::pair<int, int>> ranked;  // (cost class, element)
    for (std::size_t k = 0; k < cr.elements.size(); ++k) {
      const auto& el = cr.elements[k];
      if (el.repeated()) continue;
      const int cost = el.symbol >= 0 ? 0 : el.test ? 1 : !el.type_fields.empty() ? 2 : 3;
      ranked.emplace_back(cost, static_cast<int>(k));
    }
    std::stable_sort(ranked.begin(), ranked.end());
    for (auto [cost, k] : ranked) cr.anchor_order.push_back(k);
    const Rule& rule = t.rules[r];
    std::vector<std::string> names;
    for (const Element& el : rule.pattern) names.push_back(el.name);
    auto show = [&](const Expr& e) { return to_string(e, names); };
    std::ostringstream line;
    line << cr.name << ": <" << t.n << "," << t.p << ">-path of " << cr.elements.size() << " element"
         << (cr.elements.size() > 1 ? "s" : "");
    cr.plan.push_back(line.str());
    const int a0 = cr.anchor_order[0];
    const auto& first = cr.elements[static_cast<std::size_t>(a0)];
    std::ostringstream anchor;
    if (first.symbol >= 0) {
      anchor << "  anchor: the element with a symbol test whose symbol fewest cells hold, from the symbol "
                "index of "
             << t.value_field << " (candidates:";
      for (int k : cr.anchor_order)
        if (cr.elements[static_cast<std::size_t>(k)].symbol >= 0)
          anchor << " element " << k << " '" << *rule.pattern[static_cast<std::size_t>(k)].symbol;
      anchor << ")";
    } else {
      anchor << "  anchor: element " << a0 << ", scanning every " << t.n << "-cell"
             << (first.test ? " with its test " + show(rule.pattern[static_cast<std::size_t>(a0)].test)
                 : first.type_fields.empty() ? " (a wildcard: every cell is a candidate)"
                                             : " of its record type");
    }
    cr.plan.push_back(anchor.str());
    if (cr.elements.size() > 1)
      cr.plan.push_back("  then: extend right from the anchor, then left, through the " +
                        std::to_string(t.p) +
                        "-neighbour CSR of the view; never revisit a cell; skip consumed cells");
    for (std::size_t k = 0; k < cr.elements.size(); ++k) {
      const Element& el = rule.pattern[k];
      std::ostringstream e;
      e << "  element " << k << (el.name.empty() ? "" : " (" + el.name + ")") << ":";
      if (el.symbol) e << " '" << *el.symbol;
      if (!el.record_type.empty()) e << " :" << el.record_type;
      if (el.test) e << " test " << show(el.test);
      if (cr.elements[k].repeated())
        e << " repeated " << el.min_repeat << ".." << el.max_repeat
          << " (greedy, smallest-id neighbour first)";
      if (el.wildcard() && !cr.elements[k].repeated()) e << " any cell";
      cr.plan.push_back(e.str());
    }
    if (cr.guard) cr.plan.push_back("  guard: " + show(rule.guard));
    if (cr.guard_function) cr.plan.push_back("  guard: a function, called per match on one thread");
    if (cr.function) {
      cr.plan.push_back("  replacement: a function, called per match on one thread");
    } else {
      cr.plan.push_back("  replacement (built-in, evaluated column-wise over the batch of matches):");
      for (std::size_t k = 0; k < rule.replacement.size(); ++k) {
        const Replacement& rep = rule.replacement[k];
        std::ostringstream e;
        const std::string self = names[k].empty() ? "$" + std::to_string(k) : names[k];
        e << "    element " << k << " := ";
        switch (rep.kind) {
          case Replacement::Kind::keep:
            e << self;
            break;
          case Replacement::Kind::copy:
            e << (names[static_cast<std::size_t>(rep.source)].empty()
                      ? "$" + std::to_string(rep.source)
                      : names[static_cast<std::size_t>(rep.source)]);
            break;
          case Replacement::Kind::fuse:
          case Replacement::Kind::record: {
            ExprPrinter printer(names);
            for (const auto& a : rep.assignments) printer.share(a.second);
            std::vector<std::string> values;
            for (const auto& a : rep.assignments) values.push_back(printer(a.second));
            for (const auto& [let, value] : printer.lets())
              cr.plan.push_back("      let " + let + " = " + value);
            if (rep.kind == Replacement::Kind::fuse) e << self << " + ";
            e << "{";
            for (std::size_t i = 0; i < values.size(); ++i) {
              const std::string& target = rep.assignments[i].first;
              e << (i ? ", " : "") << (target.empty() ? t.value_field : target) << " = " << values[i];
            }
            e << "}";
            break;
          }
        }
        cr.plan.push_back(e.str());
      }
    }
  }
}

CompiledTransformation::~CompiledTransformation() = default;
CompiledTransformation::CompiledTransformation(CompiledTransformation&&) noexcept = default;
CompiledTransformation& CompiledTransformation::operator=(CompiledTransformation&&) noexcept = default;

std::size_t CompiledTransformation::rules() const {
  return rules_.size();
}
const detail::CompiledRule& CompiledTransformation::rule(std::size_t r) const {
  return *rules_.at(r);
}

std::string CompiledTransformation::explain() const {
  std::ostringstream out;
  out << "transformation '" << source_.name << "' on " << source_.n << "-cells, " << source_.p
      << "-neighbours; rules tried in order\n";
  for (const auto& cr : rules_)
    for (const auto& line : cr->plan) out << line << "\n";
  return out.str();
}

}  // namespace topocoll::rewrite
