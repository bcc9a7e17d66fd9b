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

namespace {

/// Compiles the rules of one transformation into the program they share, checking
/// the transformation first.
class RuleCompiler {
 public:
  RuleCompiler(const Transformation& t, Complex& complex, detail::Program& program,
               std::vector<std::pair<std::string, FieldType>>& created)
      : t_(t), complex_(complex), program_(program), created_(created) {
    const int D = complex.dimension();
    TC_REQUIRE(t.n >= 0 && t.n <= D, ValueError,
               "transformation '" << t.name << "': n = " << t.n << " is not a dimension of this " << D
                                  << "-complex");
    TC_REQUIRE(t.p >= 0 && t.p <= D && t.p != t.n, ValueError,
               "transformation '" << t.name << "': the neighbourhood p = " << t.p
                                  << " is invalid for n = " << t.n << " in a " << D
                                  << "-complex (p must be in 0.." << D << " and differ from n)");
    TC_REQUIRE(!t.rules.empty(), ValueError, "transformation '" << t.name << "' has no rule");
    check_identifier(t.value_field, "value field");
    value_column_ = complex.fields(t.n).find(t.value_field);
  }

  std::unique_ptr<detail::CompiledRule> compile(std::size_t r) {
    const Rule& rule = t_.rules[r];
    auto cr = std::make_unique<detail::CompiledRule>();
    cr->name = rule.name.empty() ? "rule " + std::to_string(r + 1) : rule.name;
    const std::string where = rule.name.empty() ? cr->name : "rule '" + cr->name + "'";
    TC_REQUIRE(!rule.pattern.empty(), ValueError,
               "transformation '" << t_.name << "', " << where << ": empty pattern");
    TC_REQUIRE(std::isfinite(rule.rate) && rule.rate >= 0, ValueError,
               "transformation '" << t_.name << "', " << where << ": rate " << rule.rate
                                  << " must be finite and >= 0");
    const detail::CompileContext context = context_of(rule);
    detail::ExprCompiler compiler(program_, complex_, context);
    bool any_plain = false;
    for (std::size_t k = 0; k < rule.pattern.size(); ++k) {
      cr->elements.push_back(compile_element(rule.pattern[k], k, where, *cr, compiler));
      any_plain = any_plain || !cr->elements.back().repeated();
    }
    TC_REQUIRE(
        any_plain, ValueError,
        "transformation '" << t_.name << "', " << where
                           << ": every element is repeated; a pattern needs one plain element to anchor");
    if (rule.guard) {
      detail::ExprCompiler::Scope scope{where + ", guard", -1, -1};
      cr->guard = compiler.compile(rule.guard, scope);
      TC_REQUIRE(cr->guard->type == FieldType::boolean(), TypeError,
                 "transformation '" << t_.name << "', " << where << ": the guard is a "
                                    << cr->guard->type.name() << ", not a bool");
    }
    cr->guard_function = rule.guard_function;
    cr->function = rule.function;
    cr->rate = rule.rate;
    if (!rule.function) {
      TC_REQUIRE(rule.replacement.size() == rule.pattern.size(), ValueError,
                 "transformation '" << t_.name << "', " << where << ": the right-hand side has "
                                    << rule.replacement.size() << " values for a pattern of "
                                    << rule.pattern.size() << " elements");
      for (std::size_t k = 0; k < rule.replacement.size(); ++k)
        cr->replacements.push_back(compile_replacement(rule, k, where, *cr, compiler));
    } else {
      TC_REQUIRE(rule.replacement.empty(), ValueError,
                 "transformation '" << t_.name << "', " << where
                                    << ": a rule has a built-in right-hand side or a "
                                       "function, not both");
    }
    return cr;
  }

 private:
  /// Every element is an n-cell; repeated ones only their own test and replacement read.
  detail::CompileContext context_of(const Rule& rule) const {
    detail::CompileContext context;
    context.what = "transformation '" + t_.name + "'";
    context.parameters = &t_.parameters;
    context.p = t_.p;
    for (const Element& el : rule.pattern) {
      context.dims.push_back(t_.n);
      context.repeated.push_back(el.max_repeat != 1 || el.min_repeat != 1);
    }
    return context;
  }

  detail::CompiledElement compile_element(const Element& el, std::size_t k, const std::string& where,
                                          detail::CompiledRule& cr, detail::ExprCompiler& compiler) {
    detail::CompiledElement ce;
    ce.name = el.name;
    TC_REQUIRE(el.min_repeat >= 0 && el.max_repeat >= std::max(1, el.min_repeat), ValueError,
               "transformation '" << t_.name << "', " << where << ", element " << k << ": repetition "
                                  << el.min_repeat << ".." << el.max_repeat << " is invalid");
    ce.min_repeat = el.min_repeat;
    ce.max_repeat = el.max_repeat;
    if (el.symbol) compile_symbol_test(el, k, where, ce, cr);
    if (!el.record_type.empty()) compile_record_type(el, k, where, ce);
    if (el.test) {
      detail::ExprCompiler::Scope scope{where + ", element " + std::to_string(k), static_cast<int>(k),
                                        static_cast<int>(k)};
      ce.test = compiler.compile(el.test, scope);
      TC_REQUIRE(ce.test->type == FieldType::boolean(), TypeError,
                 "transformation '" << t_.name << "', " << where << ", element " << k << ": the test is a "
                                    << ce.test->type.name() << ", not a bool");
    }
    return ce;
  }

  void compile_symbol_test(const Element& el, std::size_t k, const std::string& where,
                           detail::CompiledElement& ce, detail::CompiledRule& cr) {
    TC_REQUIRE(!value_column_ || value_column_->type() == FieldType::symbol(), TypeError,
               "transformation '" << t_.name << "', " << where << ", element " << k << ": '" << *el.symbol
                                  << " tests the value field '" << t_.value_field << "', which is a "
                                  << value_column_->type().name() << ", not a symbol");
    ce.symbol = program_.symbol_slot(*el.symbol);
    if (!value_column_)
      ce.never = true;
    else
      cr.value_slot = program_.slot(t_.n, t_.value_field);
  }

  void compile_record_type(const Element& el, std::size_t k, const std::string& where,
                           detail::CompiledElement& ce) {
    const RecordType* type = complex_.values().record_types().find(el.record_type);
    TC_REQUIRE(type, KeyError,
               "transformation '" << t_.name << "', " << where << ", element " << k
                                  << ": unknown record type '" << el.record_type << "'");
    for (const auto& [f, ft] : type->fields) {
      const Column* c = complex_.fields(t_.n).find(f);
      if (!c || c->type() != ft)
        ce.never = true;
      else
        ce.type_fields.emplace_back(program_.slot(t_.n, f), ft);
    }
  }

  detail::CompiledReplacement compile_replacement(const Rule& rule, std::size_t k, const std::string& where,
                                                  const detail::CompiledRule& cr,
                                                  detail::ExprCompiler& compiler) {
    const Replacement& rep = rule.replacement[k];
    const std::string rw = where + ", replacement of element " + std::to_string(k);
    detail::CompiledReplacement c;
    c.kind = rep.kind;
    c.absent = rep.absent;
    if (rep.kind == Replacement::Kind::copy) {
      TC_REQUIRE(rep.source >= 0 && static_cast<std::size_t>(rep.source) < rule.pattern.size(), ValueError,
                 "transformation '" << t_.name << "', " << rw << ": copies element " << rep.source
                                    << ", which does not exist");
      TC_REQUIRE(!cr.elements[static_cast<std::size_t>(rep.source)].repeated() && !cr.elements[k].repeated(),
                 ValueError,
                 "transformation '" << t_.name << "', " << rw << ": a repeated element cannot be copied");
      c.source = rep.source;
    }
    for (const auto& [target, e] : rep.assignments) {
      const std::string name = target.empty() ? t_.value_field : target;
      check_identifier(name, "field");
      detail::ExprCompiler::Scope scope{rw + ", field " + name, -1, static_cast<int>(k)};
      const Node* value = compiler.compile(e, scope);
      c.assignments.push_back({name, -1, assigned_type(name, value->type, rw), value});
    }
    return c;
  }

  /// The type of the field `name` a value of `value_type` is written to: the existing
  /// column's (an int64 value promotes to a float64 field), or the value's, recorded
  /// to be created.
  FieldType assigned_type(const std::string& name, FieldType value_type, const std::string& rw) {
    if (const Column* existing = complex_.fields(t_.n).find(name)) {
      const bool promote = existing->type() == FieldType::float64() && value_type == FieldType::int64();
      TC_REQUIRE(existing->type() == value_type || promote, TypeError,
                 "transformation '" << t_.name << "', " << rw << ": field '" << name << "' is a "
                                    << existing->type().name() << ", and the value a " << value_type.name());
      return existing->type();
    }
    auto prior =
        std::find_if(created_.begin(), created_.end(), [&](const auto& x) { return x.first == name; });
    if (prior == created_.end())
      created_.emplace_back(name, value_type);
    else
      TC_REQUIRE(prior->second == value_type, TypeError,
                 "transformation '" << t_.name << "', " << rw << ": field '" << name << "' is created as a "
                                    << prior->second.name() << " and here as a " << value_type.name());
    return value_type;
  }

  const Transformation& t_;
  Complex& complex_;
  detail::Program& program_;
  std::vector<std::pair<std::string, FieldType>>& created_;
  const Column* value_column_ = nullptr;
};

/// Float fields read through the same cell reference are gathered together.
void group_gathered_fields(detail::Program& program) {
  std::map<const Node*, std::vector<Node*>> by_ref;
  for (auto& n : program.nodes)
    if (n->kind == ExprNode::Kind::cell_field && n->store == Store::f64)
      by_ref[n->args[0]].push_back(n.get());
  for (auto& [ref, group] : by_ref)
    if (group.size() > 1)
      for (Node* n : group) n->gather_group.assign(group.begin(), group.end());
}

/// The anchor is, at run time, the element with a symbol test whose symbol the fewest
/// cells hold (from the symbol index); without one, the first element with a test,
/// scanned over every cell.
void order_anchors(detail::CompiledRule& cr) {
  std::vector<std::pair<int, int>> ranked;  // (cost class, element)
  for (std::size_t k = 0; k < cr.elements.size(); ++k) {
    const auto& el = cr.elements[k];
    if (el.repeated()) continue;
    const int cost = el.symbol >= 0 ? 0 : el.test ? 1 : !el.type_fields.empty() ? 2 : 3;
    ranked.emplace_back(cost, static_cast<int>(k));
  }
  std::stable_sort(ranked.begin(), ranked.end());
  for (auto [cost, k] : ranked) cr.anchor_order.push_back(k);
}

/// explain()'s lines of one rule: the plan, from the path's shape to its replacement.
class RulePlanWriter {
 public:
  RulePlanWriter(const Transformation& t, const Rule& rule, detail::CompiledRule& cr)
      : t_(t), rule_(rule), cr_(cr) {
    for (const Element& el : rule.pattern) names_.push_back(el.name);
  }

  void write() {
    std::ostringstream line;
    line << cr_.name << ": <" << t_.n << "," << t_.p << ">-path of " << cr_.elements.size() << " element"
         << (cr_.elements.size() > 1 ? "s" : "");
    cr_.plan.push_back(line.str());
    cr_.plan.push_back(anchor_line());
    if (cr_.elements.size() > 1)
      cr_.plan.push_back("  then: extend right from the anchor, then left, through the " +
                         std::to_string(t_.p) +
                         "-neighbour CSR of the view; never revisit a cell; skip consumed cells");
    for (std::size_t k = 0; k < cr_.elements.size(); ++k) cr_.plan.push_back(element_line(k));
    if (cr_.guard) cr_.plan.push_back("  guard: " + show(rule_.guard));
    if (cr_.guard_function) cr_.plan.push_back("  guard: a function, called per match on one thread");
    if (cr_.function) {
      cr_.plan.push_back("  replacement: a function, called per match on one thread");
    } else {
      cr_.plan.push_back("  replacement (built-in, evaluated column-wise over the batch of matches):");
      for (std::size_t k = 0; k < rule_.replacement.size(); ++k) write_replacement(k);
    }
  }

 private:
  std::string show(const Expr& e) const { return to_string(e, names_); }

  std::string anchor_line() const {
    const int a0 = cr_.anchor_order[0];
    const auto& first = cr_.elements[static_cast<std::size_t>(a0)];
    std::ostringstream anchor;
    if (first.symbol >= 0) {
      anchor << "  anchor: the element with a symbol test whose symbol fewest cells hold, from the symbol "
                "index of "
             << t_.value_field << " (candidates:";
      for (int k : cr_.anchor_order)
        if (cr_.elements[static_cast<std::size_t>(k)].symbol >= 0)
          anchor << " element " << k << " '" << *rule_.pattern[static_cast<std::size_t>(k)].symbol;
      anchor << ")";
    } else {
      anchor << "  anchor: element " << a0 << ", scanning every " << t_.n << "-cell"
             << (first.test ? " with its test " + show(rule_.pattern[static_cast<std::size_t>(a0)].test)
                 : first.type_fields.empty() ? " (a wildcard: every cell is a candidate)"
                                             : " of its record type");
    }
    return anchor.str();
  }

  std::string element_line(std::size_t k) const {
    const Element& el = rule_.pattern[k];
    std::ostringstream e;
    e << "  element " << k << (el.name.empty() ? "" : " (" + el.name + ")") << ":";
    if (el.symbol) e << " '" << *el.symbol;
    if (!el.record_type.empty()) e << " :" << el.record_type;
    if (el.test) e << " test " << show(el.test);
    if (cr_.elements[k].repeated())
      e << " repeated " << el.min_repeat << ".." << el.max_repeat << " (greedy, smallest-id neighbour first)";
    if (el.wildcard() && !cr_.elements[k].repeated()) e << " any cell";
    return e.str();
  }

  /// The replacement of element k, after the lets its shared subexpressions need.
  void write_replacement(std::size_t k) {
    const Replacement& rep = rule_.replacement[k];
    std::ostringstream e;
    const std::string self = names_[k].empty() ? "$" + std::to_string(k) : names_[k];
    e << "    element " << k << " := ";
    switch (rep.kind) {
      case Replacement::Kind::keep:
        e << self;
        break;
      case Replacement::Kind::copy:
        e << (names_[static_cast<std::size_t>(rep.source)].empty()
                  ? "$" + std::to_string(rep.source)
                  : names_[static_cast<std::size_t>(rep.source)]);
        break;
      case Replacement::Kind::fuse:
      case Replacement::Kind::record: {
        ExprPrinter printer(names_);
        for (const auto& a : rep.assignments) printer.share(a.second);
        std::vector<std::string> values;
        for (const auto& a : rep.assignments) values.push_back(printer(a.second));
        for (const auto& [let, value] : printer.lets())
          cr_.plan.push_back("      let " + let + " = " + value);
        if (rep.kind == Replacement::Kind::fuse) e << self << " + ";
        e << "{";
        for (std::size_t i = 0; i < values.size(); ++i) {
          const std::string& target = rep.assignments[i].first;
          e << (i ? ", " : "") << (target.empty() ? t_.value_field : target) << " = " << values[i];
        }
        for (std::size_t i = 0; i < rep.absent.size(); ++i)
          e << (i || !values.empty() ? ", " : "") << rep.absent[i] << " = <undef>";
        e << "}";
        break;
      }
    }
    cr_.plan.push_back(e.str());
  }

  const Transformation& t_;
  const Rule& rule_;
  detail::CompiledRule& cr_;
  std::vector<std::string> names_;
};

}  // namespace

CompiledTransformation::CompiledTransformation(const Transformation& t, Complex& complex)
    : source_(t), program_(std::make_unique<detail::Program>()) {
  RuleCompiler compiler(t, complex, *program_, created_);
  for (std::size_t r = 0; r < t.rules.size(); ++r) rules_.push_back(compiler.compile(r));
  group_gathered_fields(*program_);
  // The fields the replacements create exist from now on (absent on every cell until
  // written), so that transformations compiled after this one can read them.
  for (const auto& [name, type] : created_) complex.fields(t.n).add(name, type, false);
  // Slots of the fields the replacements write.
  for (auto& cr : rules_)
    for (auto& rep : cr->replacements)
      for (auto& a : rep.assignments) a.slot = program_->slot(t.n, a.field);
  for (auto& cr : rules_)
    for (auto& rep : cr->replacements)
      for (const auto& name : rep.absent)
        if (complex.fields(t.n).find(name)) rep.absent_slots.push_back(program_->slot(t.n, name));
  for (std::size_t r = 0; r < rules_.size(); ++r) {
    order_anchors(*rules_[r]);
    RulePlanWriter(t, t.rules[r], *rules_[r]).write();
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
