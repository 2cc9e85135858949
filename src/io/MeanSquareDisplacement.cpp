#include "io/MeanSquareDisplacement.h"

#include "core/ParticleData.h"
#include "utils/Error.h"

namespace stokesian {

MeanSquareDisplacement::MeanSquareDisplacement(const ParticleData& particles, const Box& box)
    : origin_(particles.getUnwrappedPositions(box)), type_(particles.getTypes()), groups_(particles.numberOfTypes() + 1) {}

std::vector<MeanSquareDisplacement::Components> MeanSquareDisplacement::measure(const ParticleData& particles,
                                                                                const Box& box) const {
  require(particles.size() == int(origin_.size()), "MeanSquareDisplacement: the origin has ", origin_.size(),
          " particles, these are ", particles.size());
  const std::vector<Real3> now = particles.getUnwrappedPositions(box);
  std::vector<Components> msd(groups_);
  std::vector<int> count(groups_, 0);
  for (std::size_t i = 0; i < now.size(); ++i) {
    const double dx = double(now[i].x) - origin_[i].x, dy = double(now[i].y) - origin_[i].y,
                 dz = double(now[i].z) - origin_[i].z;
    for (int g : {0, type_[i] + 1}) {
      msd[g].x += dx * dx, msd[g].y += dy * dy, msd[g].z += dz * dz;
      ++count[g];
    }
  }
  for (int g = 0; g < groups_; ++g)
    if (count[g] > 0) msd[g].x /= count[g], msd[g].y /= count[g], msd[g].z /= count[g];
  return msd;
}

}  // namespace stokesian
