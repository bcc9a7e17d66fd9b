#include "complex/map_backend_jobs.hpp"

namespace topocoll::detail {

std::unique_ptr<Backend> make_map_backend_3(const IncidenceData& incidence, std::span<const double> xyz) {
  auto backend = std::make_unique<MapBackend<3>>();
  backend->build(incidence, xyz);
  return backend;
}

}  // namespace topocoll::detail
