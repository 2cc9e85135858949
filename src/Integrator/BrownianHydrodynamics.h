#pragma once
// Euler–Maruyama Brownian dynamics with hydrodynamic interactions, over any Mobility:
//   dr = [u∞(r) + M F + kT ∇·M] dt + sqrt(2 kT dt) M^{1/2} W,
// with M F + sqrt(2 kT/dt) M^{1/2} W from one Mobility::applyWithNoise call,
// (and the rotational analogue for solvers with torques), where M^{1/2} W is the solver's sample of
// covariance M (Mobility.h's unit-scaling convention) and ∇·M its divergence (zero for RPY in
// free space and in periodic boxes). Midpoint/trapezoidal schemes for solvers with a
// configuration-dependent divergence will sit beside this one.
#include <memory>
#include <type_traits>
#include <utility>

#include "Integrator/Integrator.h"
#include "Interactor/Mobility.h"
#include "utils/Buffer.h"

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
  DeviceBuffer<Real3> drift_;
};

}  // namespace stokesian
