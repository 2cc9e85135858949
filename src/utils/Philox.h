#pragma once
// Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror & Shaw, "Parallel random
// numbers: as easy as 1, 2, 3", SC'11). A draw is a pure function of
//     key     = the 64-bit seed,
//     counter = (index, purpose << 16 | draw, step low 32 bits, step high 32 bits),
// so host and device, and any launch order, give the same numbers: the CPU and CUDA backends
// draw identical noise (bit-identical raw words; normals equal to the last ulp of log/sin/cos).
//   index   — particle index or grid cell;
//   purpose — separates independent consumers within one step (translation noise, rotation
//             noise, a random finite difference, ...): see RandomPurpose;
//   draw    — advanced by each call on one generator (65536 blocks of 4 words per index).
#include <cstdint>

#include "utils/Backend.h"

namespace stokesian {

// Independent streams used by the library within one time step.
enum class RandomPurpose : std::uint32_t {
  Test = 0,
  BrownianTranslation = 1,
  BrownianRotation = 2,
  MobilityNoise = 3,        // the W of Mobility::sampleSqrtMobility
  PSEWaveNoise = 4,         // PSEMobility's wave-space white noise, keyed by Fourier mode
  MobilityDivergence = 5,   // the random displacement of random finite differences (∇·M)
  NearFieldBrownian = 6,    // SEASD's pairwise F^{B,nf}, keyed by pair (NearFieldBrownianForce)
  FarFieldBrownian = 7,     // SEASD's Ψ of Eq. (73), keyed by particle id (FarFieldBrownianForce)
  FirstUserPurpose = 1024,
};

struct Uint4 {
  std::uint32_t x, y, z, w;
};

// One Philox4x32-10 block (the bijection of the SC'11 paper, 10 rounds).
SK_INLINE Uint4 philox4x32_10(Uint4 counter, std::uint32_t key0, std::uint32_t key1) {
  constexpr std::uint32_t M0 = 0xD2511F53u, M1 = 0xCD9E8D57u;
  constexpr std::uint32_t W0 = 0x9E3779B9u, W1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    const std::uint64_t p0 = std::uint64_t(M0) * counter.x;
    const std::uint64_t p1 = std::uint64_t(M1) * counter.z;
    counter = {std::uint32_t(p1 >> 32) ^ counter.y ^ key0, std::uint32_t(p1),
               std::uint32_t(p0 >> 32) ^ counter.w ^ key1, std::uint32_t(p0)};
    key0 += W0;
    key1 += W1;
  }
  return counter;
}

struct Real4 {
  real x, y, z, w;
};

class Philox {
 public:
  SK_HD Philox(std::uint64_t seed, std::uint64_t step, std::uint32_t index,
               RandomPurpose purpose = RandomPurpose::Test)
      : key0_(std::uint32_t(seed)), key1_(std::uint32_t(seed >> 32)),
        counter_{index, std::uint32_t(purpose) << 16, std::uint32_t(step), std::uint32_t(step >> 32)} {}

  // The next four raw 32-bit words.
  SK_HD Uint4 next() {
    const Uint4 r = philox4x32_10(counter_, key0_, key1_);
    counter_.y += 1;
    return r;
  }
  // Four uniform variates in the open interval (0, 1).
  SK_HD Real4 uniform4() {
    const Uint4 u = next();
    return {toOpenUnit(u.x), toOpenUnit(u.y), toOpenUnit(u.z), toOpenUnit(u.w)};
  }
  // Four independent standard normal variates (Box–Muller on two pairs of uniforms).
  SK_HD Real4 normal4() {
    const Real4 u = uniform4();
    constexpr real twoPi = real(6.283185307179586);
    const real r0 = sqrt(-2 * log(u.x)), r1 = sqrt(-2 * log(u.z));
    return {r0 * cos(twoPi * u.y), r0 * sin(twoPi * u.y), r1 * cos(twoPi * u.w), r1 * sin(twoPi * u.w)};
  }

 private:
  // (k + 1/2) / 2^b from the top b bits k: never 0 nor 1, so log() is finite. k + 1/2 must be
  // exact in `real`, so b = 23 for float (24 significant bits) and b = 32 for double; with b = 24
  // a float k = 2^24 - 1 rounded k + 1/2 up to 2^24, i.e. returned exactly 1.
  SK_HD static real toOpenUnit(std::uint32_t bits) {
    if constexpr (sizeof(real) == 4) return (real(bits >> 9) + real(0.5)) * real(1.1920928955078125e-07);
    else return (real(bits) + real(0.5)) * real(2.3283064365386963e-10);
  }
  std::uint32_t key0_, key1_;
  Uint4 counter_;
};

}  // namespace stokesian
