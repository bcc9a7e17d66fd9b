#pragma once
// The view after cells were identified (sewing), derived from the view before it
// instead of walking the combinatorial map again.
#include <array>
#include <memory>
#include <vector>

#include "topocoll/view/view.hpp"

namespace topocoll::detail {

/// The view of a complex whose cells `old` described, after an identification that
/// created and removed nothing: `old_to_new[d][x]` is the new id of old d-cell x
/// (merged cells share it; survivors keep their order). Rows are remapped and made
/// canonical again (an identified 2-cell of a 3-complex is seen from the lower of
/// its two 3-cells). Returns null where the derivation does not apply (a 1-complex,
/// a 3-cell glued to itself); the caller then snapshots the map.
std::unique_ptr<View> view_after_identification(const View& old, const Renumbering& old_to_new,
                                                const Counts& counts, std::uint64_t version);

}  // namespace topocoll::detail
