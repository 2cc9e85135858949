#include "Interactor/seasd/FarFieldBrownianForce.h"

#include <cmath>

#include "Interactor/GrandMobility.h"
#include "Interactor/GrandMobilityFTS.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

// The functors take N and the segment offsets of GrandMobility.h, [F 0 | T 3N | S 6N], by hand:
// GrandMobilitySegments is host-only.
struct DrawFarFieldNoise {  // Ψ of sphere i: 11 of the 12 normals of three draws keyed by its id
  std::uint64_t seed, step;
  RandomPurpose purpose;
  const int* id;
  int n;
  real* psi;
  SK_HD void operator()(int i) const {
    Philox rng(seed, step, std::uint32_t(id[i]), purpose);
    const Real4 a = rng.normal4(), b = rng.normal4(), c = rng.normal4();
    real* f = psi + 3 * i;
    real* t = psi + 3 * n + 3 * i;
    real* s = psi + 6 * n + 5 * i;
    f[0] = a.x, f[1] = a.y, f[2] = a.z;
    t[0] = a.w, t[1] = b.x, t[2] = b.y;
    s[0] = b.z, s[1] = b.w, s[2] = c.x, s[3] = c.y, s[4] = c.z;
  }
};

struct InverseSqrtSelfMobility {  // D^(-1/2) of sphere i, D its isolated self blocks (selfBlocksFTS)
  const real* radius;
  double viscosity;
  int n;
  real* out;
  SK_HD void operator()(int i) const {
    const auto self = grandmobility::selfBlocksFTS<double>(double(radius[i]), viscosity);
    for (int c = 0; c < 3; ++c) {
      out[3 * i + c] = real(1 / sqrt(self.uf[c][c]));
      out[3 * n + 3 * i + c] = real(1 / sqrt(self.wt[c][c]));
    }
    for (int c = 0; c < 5; ++c) out[6 * n + 5 * i + c] = real(1 / sqrt(self.es[c][c]));
  }
};

struct ElementwiseProduct {  // out = scale ∘ in (out may be in)
  const real* scale;
  const real* in;
  real* out;
  SK_HD void operator()(int k) const { out[k] = scale[k] * in[k]; }
};

struct DivideBySqrt {  // out = in / sqrt(diagonal): 𝔐^(-1/2) of a diagonal 𝔐
  const real* diagonal;
  const real* in;
  real* out;
  SK_HD void operator()(int k) const { out[k] = in[k] / sqrt(diagonal[k]); }
};

struct ScatterMoments {  // [F; T; ΔS] = amplitude y, from the segment layout to the output arrays
  real amplitude;
  const real* y;
  int n;
  Real3* force;
  Real3* torque;
  real* stresslet;
  SK_HD void operator()(int i) const {
    const real* f = y + 3 * i;
    const real* t = y + 3 * n + 3 * i;
    force[i] = {amplitude * f[0], amplitude * f[1], amplitude * f[2]};
    torque[i] = {amplitude * t[0], amplitude * t[1], amplitude * t[2]};
    for (int c = 0; c < 5; ++c) stresslet[5 * i + c] = amplitude * y[6 * n + 5 * i + c];
  }
};

void checkMobility(const GrandMobility& farField, int n, double viscosity) {
  require(farField.numberOfSpheres() == n, "FarFieldBrownianForce: the far-field mobility has ",
          farField.numberOfSpheres(), " spheres, the particles ", n);
  require(viscosity > 0, "FarFieldBrownianForce: viscosity ", viscosity, " must be positive");
}

}  // namespace

FarFieldBrownianForce::FarFieldBrownianForce(ParticleData& particles, const Parameters& parameters)
    : particles_(&particles), parameters_(parameters) {
  const int size = GrandMobilitySegments{particles.size()}.size();
  require(size > 0, "FarFieldBrownianForce: no particles");
  const Stream& stream = particles.system().stream();
  if (parameters.method == Method::Lanczos) {
    LanczosSqrt::Parameters lp;
    lp.tolerance = parameters.lanczosTolerance;
    lp.maxIterations = parameters.lanczosMaxIterations;
    lp.inverse = true;
    lanczos_ = std::make_unique<LanczosSqrt>(size, lp, stream);
  } else {
    require(parameters.method == Method::IVP, "FarFieldBrownianForce: unknown method ", int(parameters.method));
    ivp_ = std::make_unique<InverseSqrtIVP>(size, parameters.ivp, stream);
  }
  inverseSqrtSelfMobility_.resize(size);
  scaledInput_.resize(size);
  scaledSolution_.resize(size);
  psi_.resize(size);
  y_.resize(size);
}

FarFieldBrownianForce::~FarFieldBrownianForce() = default;
FarFieldBrownianForce::FarFieldBrownianForce(FarFieldBrownianForce&&) noexcept = default;

void FarFieldBrownianForce::drawNoise(std::uint64_t seed, std::uint64_t step, DeviceBuffer<real>& psi) {
  const GrandMobilitySegments segments{particles_->size()};
  psi.resize(segments.size());
  parallelFor(segments.n, DrawFarFieldNoise{seed, step, noisePurpose, particles_->ids().data(), segments.n, psi.data()},
              particles_->system().stream());
}

FarFieldBrownianForce::Result FarFieldBrownianForce::applyInverseSqrtFactor(GrandMobility& farField, double viscosity,
                                                                            const DeviceBuffer<real>& psi,
                                                                            DeviceBuffer<real>& y) {
  const GrandMobilitySegments segments{particles_->size()};
  const int size = segments.size();
  checkMobility(farField, segments.n, viscosity);
  require(int(psi.size()) == size, "FarFieldBrownianForce: the noise has ", psi.size(), " entries, 11N = ", size);
  y.resize(size);
  const Stream& stream = particles_->system().stream();
  Result result;
  if (const real* diagonal = farField.diagonalEntries()) {
    parallelFor(size, DivideBySqrt{diagonal, psi.data(), y.data()}, stream);
    result.diagonal = true;
    return result;
  }
  parallelFor(segments.n, InverseSqrtSelfMobility{particles_->radii().data(), viscosity, segments.n,
                                                  inverseSqrtSelfMobility_.data()}, stream);
  const real* scale = inverseSqrtSelfMobility_.data();
  real* scaledInput = scaledInput_.data();
  // A = D^(-1/2) 𝔐 D^(-1/2), dimensionless and O(1).
  const auto scaledMobility = [&farField, &stream, scale, scaledInput, size](const real* in, real* out) {
    parallelFor(size, ElementwiseProduct{scale, in, scaledInput}, stream);
    farField.applySegments(scaledInput, out);
    parallelFor(size, ElementwiseProduct{scale, out, out}, stream);
  };
  if (lanczos_) {
    const LanczosSqrt::Result lanczos = lanczos_->compute(scaledMobility, psi.data(), scaledSolution_.data());
    result.iterations = result.matvecs = lanczos.iterations;
  } else {
    const InverseSqrtIVP::Result ivp = ivp_->compute(scaledMobility, psi.data(), scaledSolution_.data());
    result.iterations = ivp.steps;
    result.matvecs = ivp.matvecs;
  }
  parallelFor(size, ElementwiseProduct{scale, scaledSolution_.data(), y.data()}, stream);
  return result;
}

double FarFieldBrownianForce::amplitude(double kT, double timeStep) {
  require(kT >= 0, "FarFieldBrownianForce: kT ", kT, " must be non-negative");
  require(timeStep > 0, "FarFieldBrownianForce: time step ", timeStep, " must be positive");
  return std::sqrt(2 * kT / timeStep);  // Eq. (73) with erratum E4
}

FarFieldBrownianForce::Result FarFieldBrownianForce::compute(GrandMobility& farField, double viscosity,
                                                             std::uint64_t seed, std::uint64_t step, double amplitude,
                                                             DeviceBuffer<Real3>& force, DeviceBuffer<Real3>& torque,
                                                             DeviceBuffer<real>& stresslet) {
  const GrandMobilitySegments segments{particles_->size()};
  checkMobility(farField, segments.n, viscosity);
  require(amplitude >= 0 && std::isfinite(amplitude), "FarFieldBrownianForce: amplitude ", amplitude,
          " must be finite and non-negative");
  const Stream& stream = particles_->system().stream();
  force.resize(segments.n);
  torque.resize(segments.n);
  stresslet.resize(5 * std::size_t(segments.n));
  if (amplitude == 0) {
    force.fillZero(stream);
    torque.fillZero(stream);
    stresslet.fillZero(stream);
    return {};
  }
  drawNoise(seed, step, psi_);
  const Result result = applyInverseSqrtFactor(farField, viscosity, psi_, y_);
  parallelFor(segments.n,
              ScatterMoments{real(amplitude), y_.data(), segments.n, force.data(), torque.data(), stresslet.data()},
              stream);
  return result;
}

}  // namespace stokesian
