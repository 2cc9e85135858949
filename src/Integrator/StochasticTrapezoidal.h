#pragma once
// StochasticTrapezoidal: the stochastic trapezoidal (predictor–corrector) scheme of Brownian
// dynamics with hydrodynamic interactions over any Mobility — the scheme of RigidMultiblobsWall's
// Update_Bodies_Trap (Sprinkle, Balboa Usabiaga, Patankar & Donev, J. Chem. Phys. 147, 244103
// (2017); Sprinkle et al., Soft Matter 16, 7982 (2020); Hashemi et al., J. Chem. Phys. 158, 154101
// (2023) Sec. V C; shared/papers/notes/dp-stokes-reading-guide.md §6), without lubrication.
// It integrates the same Itô SDE as BrownianHydrodynamics (Euler–Maruyama),
//     dq = [u∞(q) + M(q) F(q) + kT ∇·M(q)] dt + sqrt(2 kT) M^{1/2}(q) dW,
// with one step q → q_new (M^{1/2}W the solver's sample of covariance M, Mobility.h):
//  1. F = F(q) (forces and torques of the interactors);
//  2. ν = sqrt(2 kT/dt) M^{1/2}(q) W            (Mobility::sampleSqrtMobility, seed, step);
//     D = RFD estimate of ∇·M(q), E[D] = ∇·M(q)  (Mobility::addDivergence at q, same seed, step);
//  3. predictor v_p = M(q) F(q) + ν,  q* = q + dt (u∞(q) + v_p);
//  4. corrector at q*: F* = F(q*), v_c = M(q*) F* + ν + 2 kT D   (the same ν; D evaluated at q);
//  5. q_new = q + dt [ (u∞(q) + u∞(q*))/2 + (v_p + v_c)/2 ].
// Orientations (solvers with torques) likewise, by quaternions from the rotation vectors
// dt Ω_p, dt (Ω_p + Ω_c)/2 about the start orientation, Ω including the solver's rotational noise
// and 2 kT times the rotational drift Σ_j ∂_{r_j}·M^{ΩF}_{ij} in the corrector, and the imposed
// flow's vorticity −γ̇/2 ẑ. With kT = 0 the scheme is Heun's method (explicit trapezoidal rule),
// second order for dq/dt = u∞ + M F; the noise and the divergence are then skipped.
//
// Weak consistency (first order) with the Itô SDE. Write b(q) = u∞ + M F, σ = sqrt(2 kT) M^{1/2}(q),
// ΔW = sqrt(dt) W, so that dt ν = σ ΔW and q* − q = dt b + σ ΔW. Then
//     q_new − q = (dt/2) [b(q) + b(q*)] + σ ΔW + kT dt D,
// and, expanding b(q*) = b + ∇b·(q* − q) + O(|q* − q|²) with E[q* − q] = O(dt), E|q* − q|² = O(dt):
//     E[q_new − q] = dt [b + kT ∇·M] + O(dt²),
//     E[(q_new − q)(q_new − q)ᵀ] = σσᵀ dt + O(dt²) = 2 kT M dt + O(dt²),
// (the cross term dt ∇b·σΔW (σΔW)ᵀ is O(dt²), odd moments of ΔW vanish, and D has O(1) variance
// independent of ΔW, contributing O(dt²) to the second moment); higher moments are O(dt²). These
// are the conditions for weak first order (Milstein–Tretyakov). Why the drift enters only in the
// corrector, with weight 2: the noise is the same ν = M^{1/2}(q) W in both stages (never re-sampled
// at q*), so, unlike the midpoint or Fixman schemes where M^{1/2} or M is re-evaluated at a
// noise-displaced configuration, the scheme generates no ∇·M of its own (b(q*) enters with the
// weight dt/2, and its part correlated with the noise, (dt/2) ∇b·σΔW, has zero mean). The whole kT ∇·M must
// therefore be supplied, and the trapezoidal average (v_p + v_c)/2 halves whatever is put in v_c:
// 2 kT D in v_c is kT D in the step. Putting kT D in both stages would be equally consistent (the
// predictor's kT D moves q* by O(dt) and so changes the step only at O(dt²)); the corrector-only
// choice of Update_Bodies_Trap (its D_M = 2 kT/δ [M(q + δW/2) − M(q − δW/2)] W added to the
// corrector's right-hand side) keeps the predictor the deterministic Heun predictor plus noise,
// so that the RFD's O(1)-variance random term does not perturb the configuration q* at which the
// forces and M are re-evaluated. The RFD is evaluated at q (where the noise is sampled), once.
// Shear (Lees–Edwards boxes, as BrownianHydrodynamics): u∞ = γ̇ y ê_x evaluated with y unwrapped
// (y* = y + dt v_p,y, so that a crossing of the y face does not jump u∞); q* and q_new are wrapped
// into the box at the end of the step, and the interactors and the mobility see that box (strain
// advanced by γ̇ dt) for the corrector's evaluation at q* (interactors are then notified twice per
// step). Both evaluations see the time at the start of the step.
//
// Walls. If the predictor (or the final) position of a particle lies beyond a wall of the box
// (z < zBottom, z > zTop; the Update_Bodies_Trap rejection "any z < 0"), or is not finite, the
// step is rejected: the positions, images and orientations are restored to the start of the step,
// the step count and time do not advance, and InvalidArgument is thrown naming the particle (id),
// the stage, its z and the wall, so that the caller may reduce dt and continue. (A sphere that
// merely overlaps a wall, centre inside, is not rejected: WallRepulsion pushes it back.)
//
// Cost per step: two force evaluations, two setConfiguration, one sampleSqrtMobility, two apply,
// and one addDivergence (for DP-FCM: two extra solves) — about twice Euler–Maruyama's mobility
// products, for a deterministic part of second order and a larger stable dt near stiff walls.
// After a step, ParticleData::velocities() (angularVelocities()) hold the step's mean velocity
// (v_p + v_c)/2, noise and drift included, the imposed flow excluded.
#include <memory>
#include <type_traits>
#include <utility>

#include "Integrator/Integrator.h"
#include "Interactor/Mobility.h"
#include "utils/Buffer.h"
#include "utils/Vector.h"

namespace stokesian {

class StochasticTrapezoidal : public Integrator {
 public:
  using Parameters = DynamicsParameters;  // the viscosity is handed to the mobility solver
  StochasticTrapezoidal(ParticleData& particles, std::shared_ptr<Mobility> mobility, const Parameters& parameters);
  template <class M, class = std::enable_if_t<std::is_base_of_v<Mobility, std::decay_t<M>>>>
  StochasticTrapezoidal(ParticleData& particles, M&& mobility, const Parameters& parameters)
      : StochasticTrapezoidal(particles, std::make_shared<std::decay_t<M>>(std::forward<M>(mobility)), parameters) {}

  // One step; throws InvalidArgument (configuration restored) if a predicted position leaves the walls.
  void forwardTime() override;
  Mobility& mobility() { return *mobility_; }

 private:
  // Restores the start of the step and throws, naming the first particle beyond a wall.
  [[noreturn]] void reject(const char* stage, const SimulationState& start);

  std::shared_ptr<Mobility> mobility_;
  DeviceBuffer<Real3> startPosition_;
  DeviceBuffer<Int3> startImage_;
  DeviceBuffer<Quaternion> startOrientation_;
  DeviceBuffer<Real3> noise_, angularNoise_;          // M^{1/2}(q) W, unit scaling
  DeviceBuffer<Real3> predictor_, angularPredictor_;  // v_p, Ω_p
  DeviceBuffer<Real3> drift_, angularDrift_;          // D (∇·M estimate at q)
};

}  // namespace stokesian
