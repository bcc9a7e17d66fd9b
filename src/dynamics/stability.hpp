#pragma once
// The bound on a spring network's stiffest mode that the stability table
// (stable_dt) reads: what a NumericalError and Mechanics::stiffest_mode report.
#include "dynamics/forces.hpp"
#include "topocoll/dynamics/integrators.hpp"
#include "topocoll/dynamics/springs.hpp"

namespace topocoll::detail {

/// Gershgorin's bound on the eigenvalues of M^-1 K, vertex by vertex. Cost: O(springs + vertices).
StiffestMode stiffest_mode(const SpringNetwork& net, const SpringModel& model, const MassRef& mass);

}  // namespace topocoll::detail
