#include "dynamics/stability.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace topocoll::detail {

StiffestMode stiffest_mode(const SpringNetwork& net, const SpringModel& model, const MassRef& mass) {
  const auto n = static_cast<std::size_t>(net.vertices);
  std::vector<double> k(n, 0.0), mu(n, 0.0);
  const SpringClass* classes[2] = {&model.sides, &model.diagonals};
  for (std::size_t c = 0; c < 2; ++c)
    net.classes[c].for_each_spring([&](Index owner, Index other, double, double, Index) {
      for (Index v : {owner, other}) {
        k[static_cast<std::size_t>(v)] += classes[c]->k;
        mu[static_cast<std::size_t>(v)] += classes[c]->mu;
      }
    });
  StiffestMode stiffest;
  for (std::size_t v = 0; v < n; ++v) {
    const double m = mass.of(v);
    const double omega = std::sqrt(2 * k[v] / m);
    if (omega > stiffest.omega) stiffest = {omega, (2 * mu[v] + model.drag) / (2 * m * omega)};
  }
  return stiffest;
}

}  // namespace topocoll::detail
