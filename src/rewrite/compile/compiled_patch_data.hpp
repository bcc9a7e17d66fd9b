#pragma once
// The compiled form of patches (private to the rewrite module).
#include <string>
#include <vector>

#include "rewrite/compile/compiled_rule.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"

namespace topocoll::rewrite::detail {

struct PatchClause {
  std::string name;
  int dim = 0;
  bool keep = false;
  bool on_boundary = false;
  bool never = false;                                  ///< a record type the complex cannot hold
  std::vector<std::pair<int, FieldType>> type_fields;  ///< slots that must be present
  const Node* test = nullptr;
  std::vector<int> ordered;    ///< clause indices around it: an edge's vertices, a 2-cell's vertices or edges
  int ordered_dim = -1;        ///< the dimension of `ordered` (0 or 1)
  std::vector<int> ordered2;   ///< a 2-cell's edges when both its vertices and edges are listed
  std::vector<int> faces_set;  ///< some faces of a 3-cell, any order
  std::vector<int> cofaces_set;
};

/// lower is incident to upper (dims differ), or their centroids are within radius.
struct PatchRelation {
  enum class Kind : std::uint8_t { incident, near } kind = Kind::incident;
  int lower = -1, upper = -1;
  double radius = 0;
};

/// A cell named by an operation: a clause (>= 0) or a created cell (-1 - index).
using Operand = int;

struct PatchAssignment {
  Operand target = 0;
  int dim = 0;
  std::vector<CompiledReplacement::Assignment> fields;
};

struct CompiledOp {
  PatchOp::Kind kind = PatchOp::Kind::set;
  std::vector<Operand> operands;
  int creates = -1, creates2 = -1;             ///< created indices
  std::vector<std::vector<Operand>> polygons;  ///< partition
  std::vector<int> pieces;                     ///< partition: created index per polygon (-1: unnamed)
};

struct CompiledPatchData {
  Program program;
  std::vector<PatchClause> clauses;
  std::vector<PatchRelation> relations;
  const Node* predicate = nullptr;
  GuardFunction predicate_function;
  std::vector<CompiledOp> ops;
  std::vector<std::pair<std::string, int>> created;  ///< name and dimension of each created cell
  std::vector<PatchAssignment> values;               ///< evaluated on the state before the step
  int dimension = 0;
};

/// The matches of a compiled patch under a binding (see CompiledPatch::match).
PatchMatches match_patch(const CompiledPatchData& patch, const Binding& binding, Complex& complex,
                         int threads, std::vector<std::string>* plan = nullptr);

}  // namespace topocoll::rewrite::detail
