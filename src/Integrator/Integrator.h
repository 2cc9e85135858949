#pragma once
// Integrator: advances ParticleData in time. It owns the SimulationState (box, time, dt, kT, η,
// imposed shear rate) and the Interactors, and is the one mechanism that propagates state
// changes to them (see Interactor.h): every setter below notifies all interactors.
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/ParticleData.h"
#include "core/SimulationState.h"
#include "Interactor/Interactor.h"

namespace stokesian {

class ParticleData;

// What every dynamics integrator is started with; integrators' Parameters extend it, so
// `{box, dt, kT, viscosity}` initialises any of them.
struct DynamicsParameters {
  Box box = Box::open();
  real timeStep = 0;     // required: > 0
  real temperature = 0;  // kT >= 0
  real viscosity = 1;    // η > 0
  real shearRate = 0;    // γ̇ of the imposed flow u∞ = γ̇ y e_x; nonzero needs a Lees–Edwards box
};

// The state at the start of a run.
SimulationState initialStateOf(const DynamicsParameters& p);

class Integrator {
 public:
  Integrator(ParticleData& particles, const SimulationState& initialState);
  virtual ~Integrator() = default;
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // Adds an interactor (validated at once through stateChanged). Returns it for later access.
  template <class I, class = std::enable_if_t<std::is_base_of_v<Interactor, std::decay_t<I>>>>
  std::decay_t<I>& add(I&& interactor) {
    auto owned = std::make_shared<std::decay_t<I>>(std::forward<I>(interactor));
    add(std::shared_ptr<Interactor>(owned));
    return *owned;
  }
  void add(std::shared_ptr<Interactor> interactor);

  // One time step.
  virtual void forwardTime() = 0;

  const SimulationState& state() const { return state_; }
  int numberOfParticles() const;
  void setBox(const Box& box);
  void setTimeStep(real dt);
  void setTemperature(real kT);
  void setViscosity(real eta);
  // Restarts (io/Checkpoint.h): continues the clock of a saved run — its completed steps, time
  // and, in a Lees–Edwards box, strain. The step count keys the Brownian noise (Philox: seed,
  // step, particle), so a run resumed with the same seed draws the noise the uninterrupted run
  // would have drawn. dt, kT, η and γ̇ stay as this integrator was built.
  void resumeAt(std::int64_t completedSteps, double time, real strain);

  // Zeroes forces and torques (and energies/virials when asked) and lets every interactor add
  // its contribution. Public so that observables (energy, stress) can be computed at any time.
  void computeInteractions(unsigned computables = ComputeForces);
  // Σ_i energies after computeInteractions(ComputeEnergy), and the pressure-tensor-free virial sum.
  double totalEnergy();
  Virial totalVirial();

 protected:
  ParticleData& particles() const { return particles_; }
  // The box at the end of this step: under shear the strain advances by γ̇ dt (and wraps);
  // strainShift is Box::setStrain's k, for ParticleData::wrapIntoBox / Box::wrap image counts.
  Box boxAfterStep(int& strainShift) const;
  // Ends a step: adopts `endBox` (notifying the interactors if the strain changed), then
  // time += dt and step += 1 (time needs no notification: interactors read it in sum()).
  void completeStep(const Box& endBox);
  void changeState(const SimulationState& state);

 private:
  void validateState(const SimulationState& state) const;
  ParticleData& particles_;
  SimulationState state_;
  std::vector<std::shared_ptr<Interactor>> interactors_;
};

}  // namespace stokesian
