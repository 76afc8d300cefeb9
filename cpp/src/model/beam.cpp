#include "flexarm/model/beam.hpp"

#include "flexarm/core/error.hpp"

namespace flexarm {

void validate(const BeamParameters& beam) {
  detail::require_positive("beam.length", beam.length);
  detail::require_positive("beam.width", beam.width);
  detail::require_positive("beam.thickness", beam.thickness);
  detail::require_positive("beam.youngs_modulus", beam.youngs_modulus);
  detail::require_positive("beam.density", beam.density);
  detail::require_non_negative("beam.hub_inertia", beam.hub_inertia);
  detail::require_non_negative("beam.payload_mass", beam.payload_mass);
  detail::require_non_negative("beam.payload_inertia", beam.payload_inertia);
}

}  // namespace flexarm
