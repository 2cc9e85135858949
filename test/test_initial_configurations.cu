// Initial configurations: the bidisperse split (SEASD Eq. (1), erratum E1) and random hard spheres
// (no overlaps; the near-contact pair density of an equilibrium hard-sphere fluid).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ErrorTesting.h"
#include "core/Box.h"
#include "io/InitialConfigurations.h"
#include "utils/Backend.h"

using namespace stokesian;

// λ = 2, y₂ = 0.5: x₂ = 1/9 (guide §1), the box holds exactly φ.
TEST(InitialConfigurations, BidisperseSplitFollowsTheVolumeShare) {
  const BidisperseSuspension s = bidisperseSuspension(900, 0.45, 2, 0.5);
  EXPECT_EQ(s.large, 100);
  double volume = 0, large = 0;
  for (int i = 0; i < 900; ++i) {
    const double v = 4.0 / 3 * pi * std::pow(double(s.radii[i]), 3);
    volume += v;
    if (s.types[i] == 1) {
      large += v;
      EXPECT_EQ(s.radii[i], 2);
    }
  }
  EXPECT_NEAR(volume / std::pow(double(s.boxLength), 3), 0.45, 1e-5);
  EXPECT_NEAR(large / volume, 0.5, 1e-12);
  EXPECT_EQ(bidisperseSuspension(50, 0.2, 1, 0.5).large, 0);  // λ = 1: monodisperse
  EXPECT_NE(stokesian::testing::messageOf([] { bidisperseSuspension(10, 0.8, 2, 0.5); }).find("0.8"), std::string::npos);
}

// φ = 0.45, N = 400: no overlaps, and the number of neighbours per sphere with surface gap below
// h = 0.04a close to the equilibrium value 24 φ g(σ) (h/σ) (1 + h/σ)² of a hard-sphere fluid at
// the Carnahan–Starling contact value g(σ) = (1 − φ/2)/(1 − φ)³, σ = 2a (the shell integral
// 4π n ∫ g r² dr with g ≈ g(σ) across the thin shell). Counting noise for ~200 pairs is ~7%; a
// relaxation-only packing (no Monte Carlo) has about twice as many and fails.
TEST(InitialConfigurations, RandomHardSpheresHaveTheEquilibriumContactDensity) {
  const int n = 400;
  const double phi = 0.45, h = 0.04;
  const BidisperseSuspension s = bidisperseSuspension(n, phi, 1, 0);
  const Box box = Box::periodic(s.boxLength);
  const double g = (1 - phi / 2) / std::pow(1 - phi, 3);
  const double expected = 24 * phi * g * (h / 2) * std::pow(1 + h / 2, 2);
  double nearPerSphere[2];
  for (int sweeps : {0, 1000}) {
    const std::vector<Real3> x = randomHardSpheres(box, s.radii, 11, sweeps);
    int near = 0;
    double closest = 1e300;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const Real3 d = box.minimumImage(x[i] - x[j]);
        const double r = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
        closest = std::min(closest, r);
        if (r - 2 < h) ++near;
      }
    EXPECT_GE(closest, 2 * (1 - 1e-6));
    nearPerSphere[sweeps ? 1 : 0] = 2.0 * near / n;
  }
  EXPECT_NEAR(nearPerSphere[1] / expected, 1, 0.25) << nearPerSphere[1] << " vs " << expected;
  EXPECT_GT(nearPerSphere[0] / expected, 1.4) << "the test cannot tell an unequilibrated packing";
}

TEST(InitialConfigurations, RandomHardSpheresRejectsImpossiblePackings) {
  const BidisperseSuspension s = bidisperseSuspension(100, 0.6, 1, 0);
  const std::string m = stokesian::testing::messageOf([&] {
    randomHardSpheres(Box::periodic(s.boxLength), s.radii, 1, 0, 1.05);  // φ of the cores 0.69
  });
  EXPECT_NE(m.find("above 0.62"), std::string::npos) << m;
  EXPECT_NE(stokesian::testing::messageOf([] { tiledBidisperseHardSpheres(0, 0.3, 2, 0.5, 1); })
                .find("number of spheres 0 (must be positive)"),
            std::string::npos);
  EXPECT_NE(stokesian::testing::messageOf([] { tiledBidisperseHardSpheres(100, 0.3, 2, 0.5, 1, 0, 1, 0); })
                .find("cell size 0 (must be positive)"),
            std::string::npos);
}

// The tiled suspension: k³ copies of one cell, the composition of bidisperseSuspension, no overlaps
// under the big box's minimum image (the seams included), and each copy its cell shifted by whole
// cell lengths (the same point modulo the cell's period).
TEST(InitialConfigurations, TiledHardSpheresRepeatTheCellWithoutOverlaps) {
  const double phi = 0.3, contact = 1.01;
  const TiledSuspension t = tiledBidisperseHardSpheres(400, phi, 2, 0.5, 5, 0, contact, 60);
  ASSERT_EQ(t.copiesPerAxis, 2);  // ⌈∛(400/60)⌉
  const BidisperseSuspension cell = bidisperseSuspension(50, phi, 2, 0.5);
  const int n = int(t.positions.size()), m = 50;
  ASSERT_EQ(n, 8 * m);
  ASSERT_EQ(t.suspension.radii.size(), std::size_t(n));
  EXPECT_EQ(t.suspension.large, 8 * cell.large);
  EXPECT_NEAR(t.suspension.boxLength, 2 * cell.boxLength, 1e-5 * cell.boxLength);
  const Box box = Box::periodic(t.suspension.boxLength), cellBox = Box::periodic(cell.boxLength);
  double worst = 1e300;  // smallest r / (contact (a_i + a_j))
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Real3 d = box.minimumImage(t.positions[i] - t.positions[j]);
      const double r = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
      worst = std::min(worst, r / (contact * (double(t.suspension.radii[i]) + t.suspension.radii[j])));
    }
  EXPECT_GE(worst, 1 - 1e-5);
  for (int c = 1; c < 8; ++c)
    for (int i = 0; i < m; ++i) {
      EXPECT_EQ(t.suspension.radii[c * m + i], cell.radii[i]);
      const Real3 d = cellBox.minimumImage(t.positions[c * m + i] - t.positions[i]);
      EXPECT_LT(std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z), 1e-4) << "copy " << c << ", sphere " << i;
    }
}
