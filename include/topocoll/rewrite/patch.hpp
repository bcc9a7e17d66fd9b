#pragma once
// Patch transformations (MGS): rules that rewrite the topology itself. A patch's
// pattern is a set of clauses, each naming a cell with constraints (dimension,
// record type, test, the cells on its boundary, incidences with other clauses); its
// right-hand side is a sequence of operations on the matched cells, each one a map
// operation (sewing, insertion, removal, contraction), with the values of the cells
// it makes. The future MGS-syntax compiler translates the paper's
//   patch surgery = { f1:[dim=2, (e11,e12,e13,e14) in faces] ... [P(...)] => ... }
// into this IR.
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "topocoll/rewrite/expr.hpp"
#include "topocoll/rewrite/transformation.hpp"

namespace topocoll::rewrite {

/// One clause: `name:[dim=d, (a, b, ...) in faces, ...]`.
struct Clause {
  std::string name;
  int dim = 0;
  std::string record_type;  ///< the cell's value is of this record type ("": any)
  Expr test;                ///< over this clause's fields (field(k, ...) with k its index); null: none
  /// Its faces, named: for an edge its two vertices (either order); for a 2-cell its
  /// edges around it (any starting edge, either direction); for a 3-cell some of its
  /// 2-cells, each distinct (any order).
  std::vector<std::string> faces;
  /// For a 2-cell: its vertices around it, matching `faces` when both are given
  /// (vertex k is where edge k starts). Any start, either direction otherwise.
  std::vector<std::string> vertices;
  /// Some of its cofaces, each distinct (any order).
  std::vector<std::string> cofaces;
  /// `~name`: matched but left as it is (other matches may share it).
  bool keep = false;
  /// Only cells on the boundary of the complex (as Complex::boundary defines it).
  bool on_boundary = false;
};

/// `a < b`: clause a is incident to clause b, of a higher dimension (a face when
/// the dimensions differ by one). `a > b` is `b < a`.
struct Incidence {
  std::string lower, upper;
};

/// The centroids (the mean of their vertices' positions px, py[, pz]) of two
/// clauses are within `radius`: the planner finds such pairs from the cells sorted by x
/// instead of trying every pair.
struct Near {
  std::string a, b;
  double radius = 0;
};

/// What the right-hand side does, in order, on the matched cells (by clause
/// name) and the cells earlier operations made (by the names they give them).
struct PatchOp {
  enum class Kind : std::uint8_t {
    merge,  ///< identify two boundary (D-1)-cells (sewing), their faces lists paired position by position
    split_edge,    ///< insert a vertex `creates` in edge cells[0]; `creates2` names its new half
    split_face,    ///< insert an edge `creates` from vertex cells[1] to cells[2] across 2-cell cells[0];
                   ///< `creates2` the new part
    split_volume,  ///< insert a 2-cell `creates` in 3-cell cells[0] along the vertex loop cells[1..];
                   ///< `creates2` the new part
    remove,        ///< remove cells[0]
    contract,      ///< contract edge cells[0] (its vertices merge)
    set,           ///< set values of cells[0]
    partition,     ///< cut 2-cell cells[0] into `polygons`; parts not listed are removed
  };
  Kind kind = Kind::set;
  std::vector<std::string> cells;
  std::string creates, creates2;
  /// partition: polygons by their vertices (the 2-cell's own, and at most one new
  /// vertex inside it, named `creates`), and the names of the polygons' 2-cells.
  std::vector<std::vector<std::string>> polygons;
  std::vector<std::string> pieces;
  /// Values: for `set` and `split_*`, fields of the cell made (or set); for `merge`,
  /// fields of the merged cells, by the names of the merged pair's first side
  /// (`{px = (a.px + b.px) / 2}` on vertex a); fields not given merge by policy.
  /// Expressions read the matched clauses (field(k, ...) with k a clause index) as
  /// they were before the patch.
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, Expr>>>> values;
};

struct Patch {
  std::string name = "patch";
  std::vector<Clause> clauses;
  std::vector<Incidence> incidences;
  std::vector<Near> near;
  Expr predicate;                    ///< over any clause's fields; null: none
  GuardFunction predicate_function;  ///< called with the matched cells in clause order
  std::vector<PatchOp> rhs;
  std::map<std::string, Value> parameters;
  double rate = 1.0;
};

// The C++ spelling of patch operations.
PatchOp merge(std::string a, std::string b);
PatchOp split_edge(std::string edge, std::string vertex, std::string new_edge = "");
PatchOp split_face(std::string face, std::string from, std::string to, std::string edge,
                   std::string new_face = "");
PatchOp split_volume(std::string volume, std::vector<std::string> loop, std::string face,
                     std::string new_volume = "");
PatchOp remove_cell(std::string cell);
PatchOp contract(std::string edge);
PatchOp set_values(std::string cell, std::vector<std::pair<std::string, Expr>> values);
/// Cuts 2-cell `face` into polygons of its vertices (and of `inner`, a new vertex
/// inside it, if not empty), named `pieces`; the parts no polygon lists are removed.
PatchOp partition(std::string face, std::vector<std::vector<std::string>> polygons,
                  std::vector<std::string> pieces = {}, std::string inner = "");
/// Gives values to the cell an operation makes (its `creates`).
PatchOp with_values(PatchOp op, std::vector<std::pair<std::string, Expr>> values);

}  // namespace topocoll::rewrite
