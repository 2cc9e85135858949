// Stochastic trapezoidal predictor–corrector (see StochasticTrapezoidal.h for the scheme and its
// weak consistency).
#include "Integrator/StochasticTrapezoidal.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

// Predictor: v_p = M F + c ν (stored in place of M F), q* = wrap(q + dt (u∞(q) + v_p)) from the start
// position and image; orientations from Ω_p = M_Ω [F; τ] + c ν_Ω.
struct PredictorStep {
  const Real3* r0;
  const Int3* image0;
  const Quaternion* orientation0;
  Real3* v;                 // in: M F; out: v_p
  Real3* w;                 // in: Ω part; out: Ω_p (rotation only)
  const Real3* noise;       // ν / c, or null
  const Real3* angularNoise;
  real amplitude, dt, shearRate;
  Box box;                  // the box at the end of the step
  int strainShift;
  bool rotation;
  Real3* r;
  Int3* image;
  Quaternion* orientation;
  SK_HD void operator()(int i) const {
    Real3 vp = v[i];
    if (noise) vp += amplitude * noise[i];
    v[i] = vp;
    const Real3 ri = r0[i];
    Int3 n = image0[i];
    r[i] = box.wrapFrom(ri + dt * (Real3{shearRate * ri.y, 0, 0} + vp), n, strainShift);
    image[i] = n;
    if (rotation) {
      Real3 wp = w[i];
      if (angularNoise) wp += amplitude * angularNoise[i];
      w[i] = wp;
      orientation[i] = normalized(rotationQuaternion(dt * (Real3{0, 0, -shearRate / 2} + wp)) * orientation0[i]);
    }
  }
};

// Corrector: v_c = M(q*) F(q*) + c ν + 2 kT D, q_new = wrap(q + dt [ū∞ + (v_p + v_c)/2]) with
// ū∞ = γ̇ (y + dt v_p,y / 2) ê_x (the trapezoidal mean of u∞ at q and the unwrapped q*); the mean
// velocities are left in the velocity arrays.
struct CorrectorStep {
  const Real3* r0;
  const Int3* image0;
  const Quaternion* orientation0;
  const Real3* vp;
  const Real3* wp;
  Real3* v;                 // in: M(q*) F(q*); out: (v_p + v_c)/2
  Real3* w;
  const Real3* noise;
  const Real3* angularNoise;
  const Real3* drift;       // D, or null
  const Real3* angularDrift;
  real amplitude, dt, kT, shearRate;
  Box box;
  int strainShift;
  bool rotation;
  Real3* r;
  Int3* image;
  Quaternion* orientation;
  SK_HD void operator()(int i) const {
    Real3 vc = v[i];
    if (noise) vc += amplitude * noise[i];
    if (drift) vc += (2 * kT) * drift[i];
    const Real3 mean = real(0.5) * (vp[i] + vc);
    v[i] = mean;
    const Real3 ri = r0[i];
    Int3 n = image0[i];
    const Real3 flow{shearRate * (ri.y + real(0.5) * dt * vp[i].y), 0, 0};
    r[i] = box.wrapFrom(ri + dt * (flow + mean), n, strainShift);
    image[i] = n;
    if (rotation) {
      Real3 wc = w[i];
      if (angularNoise) wc += amplitude * angularNoise[i];
      if (angularDrift) wc += (2 * kT) * angularDrift[i];
      const Real3 angularMean = real(0.5) * (wp[i] + wc);
      w[i] = angularMean;
      orientation[i] =
          normalized(rotationQuaternion(dt * (Real3{0, 0, -shearRate / 2} + angularMean)) * orientation0[i]);
    }
  }
};

// The signed distance of the centre to the nearest wall (negative beyond a wall, -big if not finite).
struct WallMargin {
  const Real3* r;
  bool bottom, top;
  real zBottom, zTop, big;
  SK_HD real operator()(int i) const {
    const Real3 ri = r[i];
    if (!(ri.x - ri.x == 0 && ri.y - ri.y == 0 && ri.z - ri.z == 0)) return -big;  // NaN or ±inf
    real m = big;
    if (bottom) m = ri.z - zBottom < m ? ri.z - zBottom : m;
    if (top) m = zTop - ri.z < m ? zTop - ri.z : m;
    return m;
  }
};

bool insideWalls(ParticleData& particles, const Box& box) {
  const real big = real(1e30);
  const real m = algorithms::transformReduce(
      particles.size(),
      WallMargin{particles.positions().data(), box.hasBottomWall(), box.hasTopWall(), box.zBottom(), box.zTop(), big},
      big, algorithms::Minimum{}, particles.system().stream());
  return m >= 0;
}

}  // namespace

StochasticTrapezoidal::StochasticTrapezoidal(ParticleData& particles, std::shared_ptr<Mobility> mobility,
                                             const Parameters& parameters)
    : Integrator(particles, initialStateOf(parameters)), mobility_(std::move(mobility)) {
  require(mobility_ != nullptr, "StochasticTrapezoidal: null mobility");
  mobility_->setConfiguration(particles, state());  // validates the box for the solver now
}

void StochasticTrapezoidal::reject(const char* stage, const SimulationState& start) {
  ParticleData& p = particles();
  // Name the first offending particle (id order) at the rejected configuration, then restore.
  const std::vector<Real3> r = p.getPositions();
  std::string what;
  const Box& box = state().box;
  for (int id = 0; id < p.size() && what.empty(); ++id) {
    const Real3 x = r[id];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
      what = detail::concat("particle ", id, " to a non-finite position (", x.x, ", ", x.y, ", ", x.z, ")");
    else if (box.hasBottomWall() && x.z < box.zBottom())
      what = detail::concat("particle ", id, " to z = ", x.z, ", below the bottom wall at z = ", box.zBottom());
    else if (box.hasTopWall() && x.z > box.zTop())
      what = detail::concat("particle ", id, " to z = ", x.z, ", above the top wall at z = ", box.zTop());
  }
  const Stream& stream = p.system().stream();
  p.positions().copyFrom(startPosition_, stream);
  p.images().copyFrom(startImage_, stream);
  if (mobility_->hasTorques()) p.orientations().copyFrom(startOrientation_, stream);
  if (start.shearRate != 0) changeState(start);  // the corrector may have adopted the end-of-step box
  throw InvalidArgument(detail::concat("StochasticTrapezoidal: step ", start.step, " rejected: the ", stage, " moves ",
                                       what, " (time step ", start.timeStep,
                                       "); the configuration is left at the start of the step: reduce the time "
                                       "step or stiffen the wall repulsion"));
}

void StochasticTrapezoidal::forwardTime() {
  ParticleData& p = particles();
  const SimulationState start = state();  // a copy: the corrector may see the end-of-step box
  const Stream& stream = p.system().stream();
  const bool rotation = mobility_->hasTorques();
  const std::uint64_t seed = p.system().seed(), step = std::uint64_t(start.step);
  const real dt = start.timeStep, kT = start.temperature;
  const bool noisy = kT > 0;
  const real amplitude = noisy ? sqrt(2 * kT / dt) : real(0);

  // 1–2. At q: forces, the noise M^{1/2}(q) W, M(q) F(q), the RFD divergence at q.
  computeInteractions(ComputeForces);
  mobility_->setConfiguration(p, start);
  if (noisy) mobility_->sampleSqrtMobility(seed, step, noise_, rotation ? &angularNoise_ : nullptr);
  mobility_->apply(p.forces(), rotation ? &p.torques() : nullptr, predictor_, rotation ? &angularPredictor_ : nullptr);
  const bool divergence = noisy && mobility_->hasDivergence();
  if (divergence) {
    drift_.resize(p.size());
    drift_.fillZero(stream);
    if (rotation) {
      angularDrift_.resize(p.size());
      angularDrift_.fillZero(stream);
    }
    mobility_->addDivergence(seed, step, drift_, rotation ? &angularDrift_ : nullptr);
  }
  startPosition_.copyFrom(p.positions(), stream);
  startImage_.copyFrom(p.images(), stream);
  if (rotation) startOrientation_.copyFrom(p.orientations(), stream);

  // 3. Predictor q* (wrapped into the end-of-step box).
  int strainShift = 0;
  const Box end = boxAfterStep(strainShift);
  parallelFor(p.size(),
              PredictorStep{startPosition_.data(), startImage_.data(), rotation ? startOrientation_.data() : nullptr,
                            predictor_.data(), rotation ? angularPredictor_.data() : nullptr,
                            noisy ? noise_.data() : nullptr, noisy && rotation ? angularNoise_.data() : nullptr,
                            amplitude, dt, start.shearRate, end, strainShift, rotation, p.positions().data(),
                            p.images().data(), rotation ? p.orientations().data() : nullptr},
              stream);
  if (!insideWalls(p, end)) reject("predictor", start);

  // 4. Corrector at q*: the interactors and the mobility see the end-of-step box.
  if (start.shearRate != 0) {
    SimulationState predicted = start;
    predicted.box = end;
    changeState(predicted);
  }
  computeInteractions(ComputeForces);
  mobility_->setConfiguration(p, state());
  mobility_->apply(p.forces(), rotation ? &p.torques() : nullptr, p.velocities(),
                   rotation ? &p.angularVelocities() : nullptr);

  // 5. q_new from q.
  parallelFor(p.size(),
              CorrectorStep{startPosition_.data(), startImage_.data(), rotation ? startOrientation_.data() : nullptr,
                            predictor_.data(), rotation ? angularPredictor_.data() : nullptr, p.velocities().data(),
                            rotation ? p.angularVelocities().data() : nullptr, noisy ? noise_.data() : nullptr,
                            noisy && rotation ? angularNoise_.data() : nullptr, divergence ? drift_.data() : nullptr,
                            divergence && rotation ? angularDrift_.data() : nullptr, amplitude, dt, kT,
                            start.shearRate, end, strainShift, rotation, p.positions().data(), p.images().data(),
                            rotation ? p.orientations().data() : nullptr},
              stream);
  if (!insideWalls(p, end)) reject("corrector", start);
  completeStep(end);
}

}  // namespace stokesian
