#pragma once
// FarFieldBrownianForce: the far-field Brownian force and stresslet of Stokesian dynamics (SEASD,
// Wang & Brady, J. Comput. Phys. 2016, Sec. 4.3, Eq. (73) with the square root of erratum E4):
//     [F^{B,ff}; ΔS^B] = sqrt(2kT/Δt) 𝔐^(-1/2) Ψ,   Ψ ~ N(0, I_11N),
// of covariance (2kT/Δt) 𝔐⁻¹ (Eqs. (70)-(71)), for any GrandMobility 𝔐 (GrandMobility.h: 11N
// vectors [F 3N | T 3N | S 5N], moments in 𝔐's convention, exerted ON the fluid; as the force is a
// zero-mean Gaussian, flipping the sign of all of it changes no statistics).
//
// Scaling. The blocks of 𝔐 carry different units (1/(ηa), 1/(ηa³)), so the square root is taken of
// the dimensionless
//     A = D^(-1/2) 𝔐 D^(-1/2),   D = diag(1/(6πηa_i) I₃, 1/(8πηa_i³) I₃, 3/(20πηa_i³) I₅),
// D the isolated-sphere self mobilities (selfBlocksFTS of GrandMobilityFTS.h; A → I as the spheres
// separate), and
//     y = sqrt(2kT/Δt) D^(-1/2) A^(-1/2) Ψ.
// B = D^(-1/2) A^(-1/2) is not the symmetric 𝔐^(-1/2), but B Bᵀ = D^(-1/2) A⁻¹ D^(-1/2) = 𝔐⁻¹, so
// y has the covariance Eq. (73) asks for (only the covariance is physical).
//
// A^(-1/2) Ψ, chosen by Parameters::method:
//  * Lanczos (default): the Krylov method of utils/Lanczos.h (Parameters::inverse), one 𝔐 product
//    per iteration, stopped at the relative change lanczosTolerance. Usually far cheaper.
//  * IVP: the paper's initial-value problem, Eqs. (74)-(76) (utils/InverseSqrtIVP.h), Δτ = 0.1 and
//    inner tolerance 0.02 by default (Secs. 4.3, 6.2.1). Its error is the O(Δτ²) discretisation
//    plus the inexact inner solves; for well-conditioned A the latter dominates, about twice the
//    inner tolerance (test_far_field_brownian_force: 4e-2 at 0.02, the Δτ part 6e-5).
//  * A diagonal 𝔐 (GrandMobility::diagonalEntries(): MeanFieldGrandMobility, SEASD-nf, Sec. 4.4)
//    needs no Krylov method: y_k = sqrt(2kT/Δt) Ψ_k / sqrt(𝔐_kk) exactly, with no iteration and no product.
//
// Noise. Ψ of the sphere with id p (ParticleData ids: the same numbers whatever the storage order)
// is the first 11 of the 12 normals of three normal4() draws of
//     Philox(seed, step, p, RandomPurpose::FarFieldBrownian)           (utils/Philox.h)
// in the order F(3), T(3), S(5), so that Ψ is independent of any other noise drawn with the same
// (seed, step). With amplitude 0 (kT = 0) the outputs are zero and nothing is solved.
//
// Errors: InvalidArgument (naming the value) for a mobility of another N, viscosity <= 0, kT < 0,
// Δt <= 0, a negative or non-finite amplitude, a Ψ of the wrong size, bad parameters (the solvers'
// checks, at construction); ConvergenceError from the solvers, Lanczos' included when 𝔐 is not
// positive definite.
#include <cstdint>
#include <memory>

#include "utils/Buffer.h"
#include "utils/InverseSqrtIVP.h"
#include "utils/Lanczos.h"
#include "utils/Philox.h"
#include "utils/Vector.h"

namespace stokesian {

class GrandMobility;
class ParticleData;

class FarFieldBrownianForce {
 public:
  enum class Method { Lanczos, IVP };
  struct Parameters {
    Method method = Method::Lanczos;
    real lanczosTolerance = real(1e-3);  // Lanczos stopping rule (relative change of the iterate)
    int lanczosMaxIterations = 100;      // ConvergenceError beyond
    InverseSqrtIVP::Parameters ivp;      // Δτ = 0.1, inner tolerance 0.02
  };
  struct Result {
    bool diagonal = false;  // the elementwise path of a diagonal 𝔐 was taken
    int iterations = 0;     // Lanczos iterations, or IVP Δτ steps
    int matvecs = 0;        // products with 𝔐
  };
  static constexpr RandomPurpose noisePurpose = RandomPurpose::FarFieldBrownian;

  // Validates the parameters (InvalidArgument naming the field and value) and allocates for the
  // particles' N; work is queued on the particles' system stream.
  FarFieldBrownianForce(ParticleData& particles, const Parameters& parameters);
  explicit FarFieldBrownianForce(ParticleData& particles) : FarFieldBrownianForce(particles, Parameters{}) {}
  ~FarFieldBrownianForce();
  FarFieldBrownianForce(FarFieldBrownianForce&&) noexcept;

  // sqrt(2kT/Δt), the amplitude of Eq. (73) (E4); InvalidArgument for kT < 0 or Δt <= 0.
  static double amplitude(double kT, double timeStep);

  // Eq. (73): force and torque (N each) and ΔS^B (5N, 5-vectors of utils/SymmetricTraceless.h)
  // = amplitude 𝔐^(-1/2) Ψ, in storage order, resized; Ψ drawn from (seed, step) as above;
  // amplitude = amplitude(kT, Δt), >= 0 and finite.
  Result compute(GrandMobility& farField, double viscosity, std::uint64_t seed, std::uint64_t step, double amplitude,
                 DeviceBuffer<Real3>& force, DeviceBuffer<Real3>& torque, DeviceBuffer<real>& stresslet);

  // The pieces of compute, for tests and integrators that combine them otherwise:
  // Ψ (11N, segment layout, storage order) of (seed, step);
  void drawNoise(std::uint64_t seed, std::uint64_t step, DeviceBuffer<real>& psi);
  // y = D^(-1/2) A^(-1/2) ψ (both 11N; y resized), the amplitude sqrt(2kT/Δt) left out.
  Result applyInverseSqrtFactor(GrandMobility& farField, double viscosity, const DeviceBuffer<real>& psi,
                                DeviceBuffer<real>& y);

  const Parameters& parameters() const { return parameters_; }

 private:
  ParticleData* particles_;
  Parameters parameters_;
  std::unique_ptr<LanczosSqrt> lanczos_;  // the one of parameters_.method
  std::unique_ptr<InverseSqrtIVP> ivp_;
  DeviceBuffer<real> inverseSqrtSelfMobility_;  // D^(-1/2), 11N
  DeviceBuffer<real> scaledInput_, scaledSolution_, psi_, y_;
};

}  // namespace stokesian
