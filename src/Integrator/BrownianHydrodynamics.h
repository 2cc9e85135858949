#pragma once
// Euler–Maruyama Brownian dynamics with hydrodynamic interactions, over any Mobility:
//   dr = [u∞(r) + M F + kT ∇·M] dt + sqrt(2 kT dt) M^{1/2} W,
// with M F + sqrt(2 kT/dt) M^{1/2} W + kT ∇·M from one Mobility::applyWithNoiseAndDrift call,
// and, for solvers with torques, the rotational analogue
//   dθ = [Ω∞ + (M [F; τ])_Ω + kT Σ_j ∂_{r_j}·M^{ΩF}_{ij}] dt + sqrt(2 kT dt) (M^{1/2} W)_Ω
// (rotation vector dθ applied by quaternion; for spheres M does not depend on orientation, so the
// rotational Itô drift is that sum alone), where M^{1/2} W is the solver's sample of
// covariance M (Mobility.h's unit-scaling convention) and ∇·M its divergence (zero for RPY in
// free space and in periodic boxes). StochasticTrapezoidal.h is the predictor–corrector
// alternative (second order in the deterministic part).
#include <memory>
#include <type_traits>
#include <utility>

#include "Integrator/Integrator.h"
#include "Interactor/Mobility.h"

namespace stokesian {

class BrownianHydrodynamics : public Integrator {
 public:
  using Parameters = DynamicsParameters;  // the viscosity is handed to the mobility solver
  BrownianHydrodynamics(ParticleData& particles, std::shared_ptr<Mobility> mobility, const Parameters& parameters);
  template <class M, class = std::enable_if_t<std::is_base_of_v<Mobility, std::decay_t<M>>>>
  BrownianHydrodynamics(ParticleData& particles, M&& mobility, const Parameters& parameters)
      : BrownianHydrodynamics(particles, std::make_shared<std::decay_t<M>>(std::forward<M>(mobility)), parameters) {}

  void forwardTime() override;
  Mobility& mobility() { return *mobility_; }

 private:
  std::shared_ptr<Mobility> mobility_;
};

}  // namespace stokesian
