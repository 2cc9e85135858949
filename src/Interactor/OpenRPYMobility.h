#pragma once
// OpenRPYMobility: the Mobility of polydisperse spheres in an unbounded fluid, M the generalised
// Rotne–Prager–Yamakawa tensor applied directly (DirectRPY, O(N²)), the noise sqrt(M)·W by
// Lanczos (utils/Lanczos.h). Exact to the Lanczos tolerance; for small N and as a reference.
// Translational only (hasTorques() is false); ∇·M = 0 for RPY in free space.
#include <memory>

#include "Interactor/DirectRPY.h"
#include "Interactor/Mobility.h"
#include "utils/Lanczos.h"

namespace stokesian {

class OpenRPYMobility : public Mobility {
 public:
  struct Parameters {
    real tolerance = real(1e-3);   // Lanczos relative tolerance of the noise
    int maxLanczosIterations = 100;
  };
  OpenRPYMobility() : OpenRPYMobility(Parameters{}) {}
  explicit OpenRPYMobility(const Parameters& parameters);
  ~OpenRPYMobility() override;
  OpenRPYMobility(OpenRPYMobility&&) noexcept;

  std::string name() const override { return "OpenRPYMobility"; }
  bool hasTorques() const override { return false; }
  void setConfiguration(ParticleData& particles, const SimulationState& state) override;
  void apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques, DeviceBuffer<Real3>& velocities,
             DeviceBuffer<Real3>* angularVelocities) override;
  void sampleSqrtMobility(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                          DeviceBuffer<Real3>* angularVelocities) override;
  MobilityReport report() const override { return report_; }

 private:
  Parameters parameters_;
  DirectRPY rpy_;
  std::unique_ptr<LanczosSqrt> lanczos_;
  DeviceBuffer<Real3> noise_;
  MobilityReport report_;
};

}  // namespace stokesian
