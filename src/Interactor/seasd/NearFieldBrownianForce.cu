#include "Interactor/seasd/NearFieldBrownianForce.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace detail {

// One thread per particle i: the sum over the pairs of row i of R^nf of i's 6 rows of L_p psi_p
// (SEASD Eq. (69)-(70) pairwise), scaled by the amplitude. Every pair is evaluated from its
// sphere 1 (smaller id) so that both of its threads compute the same L_p and psi_p; the thread
// of sphere 1 records the pair's statistics.
struct NearFieldBrownianRows {
  lubrication::NearFieldMatrixView matrix;
  lubrication::NearFieldGeometry geometry;
  lubrication::ResistanceTableView table;
  bool subtractFarField;
  double viscosity;
  const int* id;
  std::uint64_t seed, step;
  double amplitude;
  Real3* force;
  Real3* torque;
  int* pairs;
  int* clippedPairs;
  double* mostNegativeRatio;

  SK_HD void operator()(int i) const {
    double rows[6] = {};
    int owned = 0, clipped = 0;
    double ratio = 1;
    for (int k = matrix.rowStart[i]; k < matrix.rowStart[i + 1]; ++k) {
      const int j = matrix.column[k];
      if (j == i) continue;
      const bool first = id[i] < id[j];
      const int one = first ? i : j, two = first ? j : i;
      double s = 0;
      lubrication::Vec3d d{0, 0, 0};
      if (!geometry.pair(one, two, s, d)) continue;  // at the cutoff by rounding: R_p = 0 there
      double R[12][12];
      lubrication::pairForceTorqueResistance(table, subtractFarField, s, geometry.radius[one], geometry.radius[two],
                                             viscosity, d, R);
      double psi[12];
      lubrication::pairNoiseSample(seed, step, id[one], id[two], psi);
      const lubrication::PairNoise noise = lubrication::pairBrownianNoise(R, psi);
      const int offset = first ? 0 : 6;
      for (int a = 0; a < 6; ++a) rows[a] += noise.value[offset + a];
      if (first) {
        ++owned;
        if (noise.smallestEigenvalue < 0) {
          ++clipped;
          ratio = fmin(ratio, noise.smallestEigenvalue / noise.largestEigenvalue);
        }
      }
    }
    force[i] = {real(amplitude * rows[0]), real(amplitude * rows[1]), real(amplitude * rows[2])};
    torque[i] = {real(amplitude * rows[3]), real(amplitude * rows[4]), real(amplitude * rows[5])};
    pairs[i] = owned;
    clippedPairs[i] = clipped;
    mostNegativeRatio[i] = clipped > 0 ? ratio : 0.0;
  }
};

}  // namespace detail

NearFieldBrownianForce::NearFieldBrownianForce(ParticleData& particles) : particles_(&particles) {}

void NearFieldBrownianForce::compute(const NearFieldResistance& nearField, std::uint64_t seed, std::uint64_t step,
                                     double amplitude, DeviceBuffer<Real3>& force, DeviceBuffer<Real3>& torque) {
  ParticleData& p = *particles_;
  const std::size_t n = std::size_t(p.size());
  require(std::isfinite(amplitude) && amplitude >= 0, "NearFieldBrownianForce: amplitude = ", amplitude,
          " must be finite and >= 0");
  require(force.size() == n, "NearFieldBrownianForce: force has ", force.size(), " entries, expected ", n);
  require(torque.size() == n, "NearFieldBrownianForce: torque has ", torque.size(), " entries, expected ", n);
  require(&nearField.particles() == particles_, "NearFieldBrownianForce: the near field belongs to other particles");
  require(nearField.isAssembled(),
          "NearFieldBrownianForce: the near field is not assembled for the particles' current storage order (call "
          "NearFieldResistance::assemble first)");
  pairs_.resize(n);
  clippedPairs_.resize(n);
  mostNegativeRatio_.resize(n);
  parallelFor(p.size(),
              detail::NearFieldBrownianRows{nearField.view(), nearField.geometry(), nearField.tables().view(),
                                            nearField.subtractsFarField(), nearField.viscosity(), p.ids().data(),
                                            seed, step, amplitude, force.data(), torque.data(), pairs_.data(),
                                            clippedPairs_.data(), mostNegativeRatio_.data()},
              p.system().stream());
}

NearFieldBrownianForce::Statistics NearFieldBrownianForce::lastStatistics() const {
  particles_->system().stream().synchronize();
  const std::vector<int> pairs = pairs_.toHost(), clipped = clippedPairs_.toHost();
  const std::vector<double> ratio = mostNegativeRatio_.toHost();
  Statistics out;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    out.pairs += pairs[i];
    out.clippedPairs += clipped[i];
    out.mostNegativeEigenvalueRatio = std::min(out.mostNegativeEigenvalueRatio, ratio[i]);
  }
  return out;
}

}  // namespace stokesian
