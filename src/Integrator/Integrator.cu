#include "Integrator/Integrator.h"

#include <cmath>

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"

namespace stokesian {

SimulationState initialStateOf(const DynamicsParameters& p) {
  SimulationState s;
  s.box = p.box;
  s.timeStep = p.timeStep;
  s.temperature = p.temperature;
  s.viscosity = p.viscosity;
  s.shearRate = p.shearRate;
  return s;
}

Integrator::Integrator(ParticleData& particles, const SimulationState& initialState)
    : particles_(particles), state_(initialState) {
  validateState(state_);
  particles_.requireInside(state_.box);
  particles_.wrapIntoBox(state_.box);
}

void Integrator::validateState(const SimulationState& s) const {
  require(s.timeStep > 0 && std::isfinite(s.timeStep), "time step dt must be positive and finite, got ", s.timeStep);
  require(s.temperature >= 0 && std::isfinite(s.temperature), "temperature kT must be >= 0 and finite, got ",
          s.temperature);
  require(s.viscosity > 0 && std::isfinite(s.viscosity), "viscosity must be positive and finite, got ", s.viscosity);
  require(std::isfinite(s.shearRate), "shear rate must be finite, got ", s.shearRate);
  require(s.shearRate == 0 || s.box.isSheared(), "a shear rate of ", s.shearRate,
          " needs a Lees–Edwards box (Box::periodic(...).sheared(strain))");
}

void Integrator::add(std::shared_ptr<Interactor> interactor) {
  require(interactor != nullptr, "Integrator::add: null interactor");
  interactor->stateChanged(state_);
  interactors_.push_back(std::move(interactor));
}

void Integrator::changeState(const SimulationState& state) {
  validateState(state);
  state_ = state;
  for (auto& interactor : interactors_) interactor->stateChanged(state_);
}

void Integrator::setBox(const Box& box) {
  SimulationState s = state_;
  s.box = box;
  particles_.requireInside(box);
  changeState(s);
  particles_.wrapIntoBox(box);
}
void Integrator::setTimeStep(real dt) { SimulationState s = state_; s.timeStep = dt; changeState(s); }
void Integrator::setTemperature(real kT) { SimulationState s = state_; s.temperature = kT; changeState(s); }
void Integrator::setViscosity(real eta) { SimulationState s = state_; s.viscosity = eta; changeState(s); }

void Integrator::resumeAt(std::int64_t completedSteps, double time, real strain) {
  require(completedSteps >= 0, "Integrator::resumeAt: the step count must be >= 0, got ", completedSteps);
  require(std::isfinite(time) && time >= 0, "Integrator::resumeAt: the time must be finite and >= 0, got ", time);
  require(strain == 0 || state_.box.isSheared(), "Integrator::resumeAt: a strain of ", strain,
          " needs a Lees–Edwards box, but this run's box is ", state_.box.describe());
  SimulationState s = state_;
  s.step = completedSteps;
  s.time = time;
  if (s.box.isSheared()) s.box.setStrain(strain);
  changeState(s);
  particles_.wrapIntoBox(s.box);
}

int Integrator::numberOfParticles() const { return particles_.size(); }

Box Integrator::boxAfterStep(int& strainShift) const {
  Box end = state_.box;
  strainShift = state_.shearRate != 0 ? end.setStrain(end.strain() + state_.shearRate * state_.timeStep) : 0;
  return end;
}

void Integrator::completeStep(const Box& endBox) {
  if (state_.shearRate != 0) {
    SimulationState next = state_;
    next.box = endBox;
    changeState(next);
  }
  state_.time += state_.timeStep;
  state_.step += 1;
}

void Integrator::computeInteractions(unsigned computables) {
  const Stream& stream = particles_.system().stream();
  if (computables & ComputeForces) {
    particles_.forces().fillZero(stream);
    particles_.torques().fillZero(stream);
  }
  if (computables & ComputeEnergy) particles_.energies().fillZero(stream);
  if (computables & ComputeVirial) particles_.virials().fillZero(stream);
  for (auto& interactor : interactors_) interactor->sum(state_, computables);
}

double Integrator::totalEnergy() {
  computeInteractions(ComputeEnergy);
  const real* e = particles_.energies().data();
  return algorithms::transformReduce(
      particles_.size(), SK_LAMBDA(int i) { return double(e[i]); }, 0.0,
      SK_LAMBDA(double a, double b) { return a + b; }, particles_.system().stream());
}

Virial Integrator::totalVirial() {
  computeInteractions(ComputeVirial);
  const std::vector<Virial> w = particles_.getVirials();
  double sum[6] = {0, 0, 0, 0, 0, 0};
  for (const Virial& v : w) {
    sum[0] += v.xx; sum[1] += v.yy; sum[2] += v.zz; sum[3] += v.xy; sum[4] += v.xz; sum[5] += v.yz;
  }
  return {real(sum[0]), real(sum[1]), real(sum[2]), real(sum[3]), real(sum[4]), real(sum[5])};
}

}  // namespace stokesian
