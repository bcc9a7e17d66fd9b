#pragma once
// The compiled form of a transformation's rules (private to the rewrite module).
#include <memory>
#include <string>
#include <vector>

#include "rewrite/compile/program.hpp"
#include "rewrite/eval/evaluator.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"
#include "topocoll/rewrite/transformation.hpp"

namespace topocoll::rewrite::detail {

struct CompiledElement {
  std::string name;
  int symbol = -1;     ///< the symbol slot the value field must equal, or -1 (none)
  bool never = false;  ///< a test that no cell can pass (e.g. an unknown symbol)
  std::vector<std::pair<int, FieldType>> type_fields;  ///< record type: slots that must be present
  const Node* test = nullptr;
  int min_repeat = 1, max_repeat = 1;
  bool repeated() const { return max_repeat != 1 || min_repeat != 1; }
};

struct CompiledReplacement {
  Replacement::Kind kind = Replacement::Kind::keep;
  struct Assignment {
    std::string field;
    int slot = -1;  ///< the target column's slot
    FieldType type = FieldType::float64();
    const Node* value = nullptr;
  };
  std::vector<Assignment> assignments;
  std::vector<std::string> absent;  ///< fields made absent
  std::vector<int> absent_slots;    ///< their slots, for the fields that exist
  int source = -1;
};

struct CompiledRule {
  std::string name;
  std::vector<CompiledElement> elements;
  const Node* guard = nullptr;
  GuardFunction guard_function;
  std::vector<CompiledReplacement> replacements;
  RhsFunction function;
  double rate = 1.0;
  int value_slot = -1;            ///< the value field's column slot (symbol tests), or -1
  std::vector<int> anchor_order;  ///< elements that can anchor, most selective first
  std::vector<std::string> plan;  ///< explain() lines
  bool single() const { return elements.size() == 1 && !elements[0].repeated(); }
};

/// The matches of `rule` on the cells not consumed (see CompiledTransformation::match).
MatchSet match_rule(const CompiledRule& rule, const Binding& binding, Complex& complex,
                    std::span<const std::uint8_t> consumed, int threads);

}  // namespace topocoll::rewrite::detail
