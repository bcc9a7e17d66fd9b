// The program's slots, and their binding to a complex for one apply.
#include "rewrite/compile/program.hpp"

#include <algorithm>
#include <variant>

#include "core/check.hpp"

namespace topocoll::rewrite::detail {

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

}  // namespace topocoll::rewrite::detail
