#pragma once
// Mean-square displacements from an origin configuration, per Cartesian axis, for all particles
// and per species: ⟨Δx²⟩, ⟨Δy²⟩, ⟨Δz²⟩ over group 0 (all) and group t + 1 (type t), from the
// positions unwrapped by their image counts (ParticleData::getUnwrappedPositions). Long-time
// self-diffusivities follow from the slopes, d∞ = ½ d⟨Δy²⟩/dt (SEASD Eq. (95)). In a Lees–Edwards
// box only y (gradient) and z (vorticity) are diffusive: x carries the flow's γ̇ y t.
// Copies N positions to the host per call: use it at a sampling interval.
#include <vector>

#include "utils/Vector.h"

namespace stokesian {

class Box;
class ParticleData;

class MeanSquareDisplacement {
 public:
  struct Components {
    double x = 0, y = 0, z = 0;
    double total() const { return x + y + z; }
  };
  // The origin is the particles' configuration now, in `box`.
  MeanSquareDisplacement(const ParticleData& particles, const Box& box);
  // Per group: 0 all particles, t + 1 the particles of type t (types as at construction).
  std::vector<Components> measure(const ParticleData& particles, const Box& box) const;

 private:
  std::vector<Real3> origin_;
  std::vector<int> type_;
  int groups_;
};

}  // namespace stokesian
