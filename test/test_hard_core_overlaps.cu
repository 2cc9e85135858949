// HardCoreOverlaps (SEASD Eq. (89) hard cores by the Heyes–Melrose correction): after resolve() no
// two cores overlap (checked by an O(N²) host search in double), a single overlapping pair moves
// symmetrically (its centre stays), configurations without overlaps are not touched, slight
// overlaps far from the origin are resolved in float too, and bad parameters are named.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ErrorTesting.h"
#include "Integrator/HardCoreOverlaps.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"

using namespace stokesian;

namespace {

// The smallest r_ij / (b_i + b_j) over all pairs (minimum image), in double.
double smallestCoreGap(const std::vector<Real3>& x, const std::vector<real>& a, const Box& box, double coreFactor) {
  double smallest = 1e300;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const Real3 d = box.minimumImage(x[i] - x[j]);
      const double r = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
      smallest = std::min(smallest, r / (coreFactor * (double(a[i]) + a[j])));
    }
  return smallest;
}

}  // namespace

TEST(HardCoreOverlaps, RemovesEveryOverlapOfADenseRandomSuspension) {
  System system{System::Parameters{5, 0, "warning"}};
  const int n = 300;
  for (const Box& box : {Box::periodic(20), Box::periodic(20).sheared(real(0.3))}) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(-0.5, 0.5);
    std::vector<Real3> x(n);
    std::vector<real> a(n);
    for (int i = 0; i < n; ++i) {
      x[i] = {real(20 * unit(rng)), real(20 * unit(rng)), real(20 * unit(rng))};
      a[i] = i % 3 ? real(1) : real(1.6);  // φ ≈ 0.26 of the cores: many overlaps at random
    }
    ParticleData particles(system, n);
    particles.setRadii(a);
    particles.setPositions(x);
    HardCoreOverlaps cores(particles, HardCoreOverlaps::Parameters{5e-4});
    ASSERT_LT(smallestCoreGap(x, a, box, cores.coreFactor()), 0.5);  // the start overlaps
    const int sweeps = cores.resolve(box);
    EXPECT_GT(sweeps, 0);
    EXPECT_GE(smallestCoreGap(particles.getPositions(), a, box, cores.coreFactor()), 1 - 1e-6) << box.describe();
    EXPECT_EQ(cores.resolve(box), 0);  // nothing left to do
  }
}

TEST(HardCoreOverlaps, PushesAnOverlappingPairApartSymmetrically) {
  System system{System::Parameters{5, 0, "warning"}};
  ParticleData particles(system, 3);
  particles.setRadii({1, 1, 1});
  const std::vector<Real3> start{{0, 0, 0}, {real(1.9), real(0.2), 0}, {real(6), real(6), real(6)}};
  particles.setPositions(start);
  HardCoreOverlaps cores(particles, HardCoreOverlaps::Parameters{0});
  EXPECT_EQ(cores.resolve(Box::open()), 1);
  const std::vector<Real3> x = particles.getPositions();
  const Real3 centre = real(0.5) * (x[0] + x[1]), startCentre = real(0.5) * (start[0] + start[1]);
  EXPECT_NEAR(norm(centre - startCentre), 0, 1e-6);
  EXPECT_NEAR(norm(x[1] - x[0]), 2, 1e-5);
  EXPECT_GE(norm(x[1] - x[0]), 2 * (1 - 1e-6));
  // Along the line of centres: the pair's direction is kept.
  const Real3 before = start[1] - start[0], after = x[1] - x[0];
  EXPECT_NEAR(dot(before, after) / (norm(before) * norm(after)), 1, 1e-6);
  EXPECT_EQ(norm(x[2] - start[2]), 0);  // an isolated sphere is not moved
}

// Far from the origin (|x| ~ 900, where a float's unit in the last place is 6e-5) a slight overlap
// is still removed: the push must not round away (with a relative margin of 1e-6 alone it did in
// float, and this pair stayed overlapping through all 200 sweeps).
TEST(HardCoreOverlaps, ResolvesSlightOverlapsFarFromTheOrigin) {
  System system{System::Parameters{5, 0, "warning"}};
  ParticleData particles(system, 2);
  particles.setRadii({1, 1});
  // r = 1.9999924 in float (found by search): an overlap far below the coordinates' ulp
  particles.setPositions({{900, -900, 900}, {real(901.2034301757812), real(-898.402587890625), 900}});
  const Box box = Box::periodic(2000);
  HardCoreOverlaps cores(particles, HardCoreOverlaps::Parameters{0});
  ASSERT_LT(smallestCoreGap(particles.getPositions(), {1, 1}, box, 1), 1);  // the start overlaps
  EXPECT_GE(cores.resolve(box), 1);
  EXPECT_GE(smallestCoreGap(particles.getPositions(), {1, 1}, box, 1), 1);
  EXPECT_EQ(cores.resolve(box), 0);
}

TEST(HardCoreOverlaps, RejectsBadParameters) {
  System system{System::Parameters{5, 0, "warning"}};
  ParticleData particles(system, 2);
  particles.setRadii(1);
  particles.setPositions({{0, 0, 0}, {3, 0, 0}});
  EXPECT_NE(stokesian::testing::messageOf([&] { HardCoreOverlaps(particles, {0.6}); }).find("excludedVolume = 0.6"),
            std::string::npos);
  EXPECT_NE(stokesian::testing::messageOf([&] { HardCoreOverlaps(particles, {1e-3, 0}); }).find("maxSweeps = 0"),
            std::string::npos);
}
