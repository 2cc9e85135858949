#pragma once
// Mobility: the one interface every hydrodynamic solver implements (direct RPY, PSE, DP-FCM, ...)
// so that one Brownian-dynamics integrator serves them all.
//
// Conventions (fixed here; UAMMD's mixed noise scaling is the cautionary tale):
//  * velocity = M·F (and Ω = M_ΩF F + M_ΩT T where the solver has rotations);
//  * sampleSqrtMobility() returns a sample u with covariance <u u^T> = M exactly as M — unit
//    scaling; the integrator multiplies by sqrt(2 kT / dt) to get a Brownian velocity;
//  * addDivergence() adds ∇·M (no kT); zero where it vanishes (periodic or free-space RPY); with
//    torques also the rotational drift Σ_j ∂_{r_j}·M^{ΩF}_{ij} (see addDivergence below);
//  * arrays are ParticleData's, in storage order; all work is queued on the System stream.
//  * applyWithNoise() is M·F + c M^{1/2}W in one call, the product of a Brownian step, so that a
//    solver can share work between the two (PSE does both wave-space parts in one grid pass);
//    the default composes apply() and sampleSqrtMobility() and gives exactly their sum;
//  * applyWithNoiseAndDrift() adds driftScale ∇·M to that: the whole Euler–Maruyama velocity,
//    so that a random-finite-difference divergence can share the product M(q)·W with M·F (DP-FCM);
//    the default adds addDivergence()'s estimate.
// A call sequence per step: setConfiguration(), then any number of apply/sample/divergence.
#include <cstdint>
#include <string>

#include "core/SimulationState.h"
#include "utils/Buffer.h"
#include "utils/Vector.h"

namespace stokesian {

class ParticleData;

// What the last operation cost and how accurate it was, for logs and benchmarks.
struct MobilityReport {
  int lanczosIterations = 0;       // of the last sampleSqrtMobility (0: no Krylov solve)
  double lanczosRelativeChange = 0;
  double tolerance = 0;            // the accuracy the solver was asked for
};

class Mobility {
 public:
  Mobility() = default;
  virtual ~Mobility() = default;
  Mobility(Mobility&&) = default;
  Mobility& operator=(Mobility&&) = default;
  virtual std::string name() const = 0;
  virtual bool hasTorques() const = 0;
  // Takes the current positions and radii of `particles` and the box and viscosity of `state`.
  virtual void setConfiguration(ParticleData& particles, const SimulationState& state) = 0;
  // velocities = M forces (+ rotations when hasTorques(): torques and angularVelocities non-null).
  virtual void apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                     DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities) = 0;
  // A sample with covariance M, drawn from Philox keyed on (seed, step).
  virtual void sampleSqrtMobility(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                                  DeviceBuffer<Real3>* angularVelocities) = 0;
  // velocities = M·forces + noiseAmplitude · (the sample sampleSqrtMobility(seed, step) draws), and
  // the angular velocities likewise when hasTorques(); noiseAmplitude = 0 is apply().
  virtual void applyWithNoise(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                              real noiseAmplitude, std::uint64_t seed, std::uint64_t step,
                              DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities);
  // applyWithNoise() plus driftScale times an estimate of ∇·M (and of the rotational drift where
  // hasTorques() and angularVelocities is non-null), keyed on (seed, step) like addDivergence():
  // with driftScale = kT, the Itô velocity of a Brownian step. Only the mean of the drift part is
  // prescribed (its estimator may differ from addDivergence()'s); driftScale = 0, or a solver
  // without divergence, is applyWithNoise().
  virtual void applyWithNoiseAndDrift(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                                      real noiseAmplitude, real driftScale, std::uint64_t seed, std::uint64_t step,
                                      DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities);
  // Adds ∇·M to `drift` (drift_i += Σ_j ∂_{r_j}·M^{UF}_{ij}; the Itô drift of the positions is kT
  // times it). When hasTorques() and angularDrift is non-null, also adds the rotational drift
  // angularDrift_i += Σ_j ∂_{r_j}·M^{ΩF}_{ij}: for spheres M does not depend on the orientations,
  // so this is the whole Itô drift of the orientation (times kT). Solvers without torques ignore
  // angularDrift. Both buffers must hold one entry per particle. Estimators may be random (keyed
  // on seed and step, e.g. random finite differences): then only the mean is ∇·M. The default is
  // for solvers where the divergence vanishes.
  virtual bool hasDivergence() const { return false; }
  virtual void addDivergence(std::uint64_t /*seed*/, std::uint64_t /*step*/, DeviceBuffer<Real3>& /*drift*/,
                             DeviceBuffer<Real3>* /*angularDrift*/ = nullptr) {}
  virtual MobilityReport report() const = 0;

 protected:
  ParticleData* particles_ = nullptr;  // set by setConfiguration

 private:
  DeviceBuffer<Real3> noise_, angularNoise_;  // the default applyWithNoise's sample
  DeviceBuffer<Real3> drift_, angularDrift_;  // the default applyWithNoiseAndDrift's divergence
};

}  // namespace stokesian
