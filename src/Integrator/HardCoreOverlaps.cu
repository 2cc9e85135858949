#include "Integrator/HardCoreOverlaps.h"

#include <cmath>
#include <limits>

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

constexpr real positionEpsilon = std::numeric_limits<real>::epsilon();

// Half of each core overlap of sphere i with its listed neighbours, summed (the other half moves
// the neighbour in its own row: the full list holds each pair in both rows).
struct OverlapPush {
  NeighbourListView list;
  const Real3* r;
  const real* radius;
  real coreFactor;
  Box box;
  Real3* push;
  SK_HD void operator()(int i) const {
    Real3 p{0, 0, 0};
    const int count = list.numberOf(i);
    for (int k = 0; k < count; ++k) {
      const int j = list.neighbour(i, k);
      const Real3 d = box.minimumImage(r[i] - r[j]);
      const real distance = sqrt(dot(d, d));
      const real contact = coreFactor * (radius[i] + radius[j]);
      if (distance >= contact) continue;
      // Coincident centres: any direction will do; the id-independent choice of +x breaks ties by index.
      const Real3 u = distance > 0 ? d / distance : Real3{real(i < j ? 1 : -1), 0, 0};
      // The margin: a relative 1e-6, and 4 ε |x|∞ (a few units in the last place of the two
      // coordinates): a smaller push would round away at |x| ~ 50 in float (ulp 3.8e-6 > the
      // relative 1e-6 of a contact), and the pair would stay overlapping for ever.
      const real scale = fmax(fmax(fmax(fabs(r[i].x), fabs(r[i].y)), fmax(fabs(r[i].z), fabs(r[j].x))),
                              fmax(fabs(r[j].y), fabs(r[j].z)));
      const real margin = contact * real(1e-6) + 4 * positionEpsilon * scale;
      p += real(0.5) * (contact + margin - distance) * u;
    }
    push[i] = p;
  }
};

struct SquaredPush {
  const Real3* push;
  SK_HD real operator()(int i) const { return dot(push[i], push[i]); }
};

struct ApplyPush {
  const Real3* push;
  Box box;
  Real3* r;
  Int3* image;
  SK_HD void operator()(int i) const {
    Int3 n = image[i];
    r[i] = box.wrap(r[i] + push[i], n);
    image[i] = n;
  }
};

}  // namespace

HardCoreOverlaps::HardCoreOverlaps(ParticleData& particles, const Parameters& parameters)
    : particles_(&particles),
      parameters_(parameters),
      coreFactor_(1 / (1 - parameters.excludedVolume)),
      list_(particles, PairCutoff{real(1 / (1 - parameters.excludedVolume)), 0},
            NeighbourList::Parameters{real(0.1) * particles.maxRadius()}) {
  require(parameters.excludedVolume >= 0 && parameters.excludedVolume < 0.5,
          "HardCoreOverlaps: excludedVolume = ", parameters.excludedVolume, " (delta of SEASD Eq. (89), must be in [0, 0.5))");
  require(parameters.maxSweeps > 0, "HardCoreOverlaps: maxSweeps = ", parameters.maxSweeps, " (must be positive)");
}

int HardCoreOverlaps::resolve(const Box& box) {
  ParticleData& p = *particles_;
  const Stream& stream = p.system().stream();
  push_.resize(p.size());
  for (int sweep = 0; sweep < parameters_.maxSweeps; ++sweep) {
    list_.update(box);
    parallelFor(p.size(),
                OverlapPush{list_.view(), p.positions().data(), p.radii().data(), real(coreFactor_), box, push_.data()},
                stream);
    const real largest =
        algorithms::transformReduce(p.size(), SquaredPush{push_.data()}, real(0), algorithms::Maximum{}, stream);
    if (largest == 0) return sweep;  // no core overlaps
    parallelFor(p.size(), ApplyPush{push_.data(), box, p.positions().data(), p.images().data()}, stream);
  }
  throw InvalidArgument(detail::concat("HardCoreOverlaps: core overlaps remain after ", parameters_.maxSweeps,
                                       " sweeps (excluded volume ", parameters_.excludedVolume,
                                       "): the spheres are packed beyond what the cores allow, or the step is too long"));
}

}  // namespace stokesian
