// MeanSquareDisplacement against displacements worked out by hand: particles that cross the
// periodic faces (images), one that crosses the y faces of a sheared box (the Lees–Edwards x
// shift of its image), per-species groups.
#include <gtest/gtest.h>

#include <vector>

#include "stokesian.h"

using namespace stokesian;

TEST(MeanSquareDisplacement, CountsImagesAndSpeciesInAShearedBox) {
  System system{System::Parameters{1, 0, "warning"}};
  ParticleData particles(system, 4);
  particles.setTypes({0, 1, 0, 1});
  const real L = 10, strain = real(0.25);
  Box box = Box::periodic(L).sheared(0);
  particles.setPositions({{real(4.5), 0, 0}, {0, real(4.5), 0}, {1, 1, 1}, {-2, 0, real(-4.5)}});
  const MeanSquareDisplacement msd(particles, box);
  box.setStrain(strain);
  // 0: x +1 across the x face; 1: y +1 across the y face (its image is shifted by strain·L in x);
  // 2: still; 3: z −1 across the z face and x +2.
  particles.setPositions({{real(-4.5), 0, 0}, {0, real(-4.5), 0}, {1, 1, 1}, {0, 0, real(4.5)}});
  particles.setImages({{1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {0, 0, -1}});
  const std::vector<MeanSquareDisplacement::Components> m = msd.measure(particles, box);
  ASSERT_EQ(m.size(), 3u);
  const double shift = strain * L;  // x of particle 1's image
  // type 0: particles 0 (Δ = (1, 0, 0)) and 2 (at rest)
  EXPECT_NEAR(m[1].x, 0.5, 1e-6);
  EXPECT_NEAR(m[1].y, 0, 1e-6);
  EXPECT_NEAR(m[1].z, 0, 1e-6);
  // type 1: particles 1 (Δ = (shift, 1, 0)) and 3 (Δ = (2, 0, −1))
  EXPECT_NEAR(m[2].x, (shift * shift + 4) / 2, 1e-5);
  EXPECT_NEAR(m[2].y, 0.5, 1e-6);
  EXPECT_NEAR(m[2].z, 0.5, 1e-6);
  EXPECT_NEAR(m[0].x, (1 + shift * shift + 4) / 4, 1e-5);
  EXPECT_NEAR(m[0].total(), (1 + shift * shift + 1 + 4 + 1) / 4, 1e-5);
}

TEST(MeanSquareDisplacement, RejectsAnotherParticleNumber) {
  System system{System::Parameters{1, 0, "warning"}};
  ParticleData three(system, 3), four(system, 4);
  const MeanSquareDisplacement msd(three, Box::periodic(10));
  EXPECT_THROW(msd.measure(four, Box::periodic(10)), InvalidArgument);
}
