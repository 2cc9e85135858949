#pragma once
// StokesianDynamics: Brownian Stokesian dynamics of polydisperse spheres, SEASD and SEASD-nf
// (Wang & Brady, J. Comput. Phys. 306, 443 (2016), Secs. 4.1–4.4; equation numbers are the
// paper's), under an optional steady simple shear u∞ = γ̇ y e_x in a Lees–Edwards box.
//
// Resistance model R = 𝔐⁻¹ + R^nf (53): 𝔐 a GrandMobility (SpectralEwaldFTS in periodic and
// sheared boxes, DenseGrandMobility for small unbounded systems), R^nf the pairwise lubrication
// of NearFieldResistance; every mobility problem is solved by StokesianDynamicsSolver (Eqs. 54–59).
//
// Displacement (62): ΔX = [U∞ + R_FU⁻¹(R_FE E∞ + F^P)] Δt + kT ∇·R_FU⁻¹ Δt + ΔX^B, ΔX^B = R_FU⁻¹ F^B Δt
// (68), F^B = F^{B,nf} + F^{B,ff} (69) with covariances (2kT/Δt) R^nf_FU (70, NearFieldBrownianForce:
// pairwise) and (2kT/Δt) (𝔐⁻¹)_FU (71, FarFieldBrownianForce: √(2kT/Δt) 𝔐^{-1/2} Ψ, Eq. (73) with
// erratum E4). One step from X⁰ (forces F^P = F^P(X⁰), E∞ from γ̇):
//   1. deterministic solve at X⁰ with the full 𝔐: (F^P, E∞) → U^D, S^D = S^E + S^{P,H};
//   2. Brownian solves with the Brownian far field 𝔐_B (𝔐 for SEASD; SEASD-nf, Sec. 4.4: the
//      diagonal mean-field MeanFieldGrandMobility, so that they need no FFT) for (F^B, E∞ = 0):
//      at X⁰ → U⁰, S⁰, and at the intermediate X' = X⁰ + (Δt/2n) U⁰ → U', S' (the same F^B);
//   3. U^B = U⁰ + n (U' − U⁰), X¹ = X⁰ + Δt [u∞ + U^D + U^B] (u∞ at the mean height of the step),
//      and the Brownian stresslet S^B = n (S' − S⁰).
// With Parameters::excludedVolume δ > 0, X' and X¹ are corrected for overlaps of the hard cores
// b = a/(1 − δ) (Eq. (89); HardCoreOverlaps.h, Heyes & Melrose), so that the hydrodynamic spheres
// never touch; the spheres must then start with non-overlapping cores (they are separated once at
// construction).
// The drift and the Brownian stresslet come from Banchio & Brady's modified midpoint scheme
// (J. Chem. Phys. 118, 10323 (2003), [39]; the paper gives no algorithm, guide §9): with F^B of
// covariance (2kT/Δt) R and ΔX' = (Δt/2n) R⁻¹F^B, ⟨R⁻¹(X')F^B − R⁻¹(X⁰)F^B⟩ = (Δt/2n)(2kT/Δt)
// ∂_k R⁻¹_ij R⁻¹_kl R_lj = (kT/n) ∇·R⁻¹ + O(Δt) [derived], so n(U' − U⁰) supplies kT ∇·R_FU⁻¹
// and, with S(X, F) = R_SU R_FU⁻¹ F, n(S' − S⁰) has mean kT ∇·(R_SU R_FU⁻¹), i.e. minus Eq. (67)'s
// S^B in the paper's hydrodynamic sign (this library's stresslets are exerted ON the fluid, S = −S^H).
// n = Parameters::midpointDivisor: n = 1 is the classic Fixman midpoint; a larger n shortens the
// intermediate step (fewer overlaps at X') at the price of amplifying the solver error by n.
// Splitting the deterministic solve from the Brownian ones keeps S^E free of the zero-mean
// Brownian fluctuation and lets SEASD-nf use the cheap 𝔐_B; ΔS^B of Eq. (73) and S⁰ are zero-mean
// fluctuations and are not added to the averaged stresslets (they would only add variance).
//
// Stresslets of the step (Eqs. 64–67), per particle, in this library's "on the fluid" sign
// (GrandMobilityFTS.h; the paper's S^E, S^B are the negatives): `flow` = S^E + S^{P,H} (the flow
// and the hydrodynamic part of the interparticle stresslet, Eqs. (65)–(66) without −rF^P) and
// `brownian` = the S^B estimate above; with a far field that has pressure moments (hasPressure),
// the traces: `flowPressure`, `brownianPressure` (the pressure moments of the same solves, SEASD
// Sec. 2.3). The interparticle virial −r F^P is the Interactors' virial (ComputeVirial). The
// rheology (Eqs. 84–94) is SuspensionStress's job (io/SuspensionStress.h).
//
// Time and Péclet scaling (77) are the user's: Pe = 6πη a₁³ γ̇ / kT with a₁ the small radius.
#include <cstdint>
#include <memory>
#include <vector>

#include "Integrator/HardCoreOverlaps.h"
#include "Integrator/Integrator.h"
#include "Interactor/GrandMobility.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "Interactor/seasd/FarFieldBrownianForce.h"
#include "Interactor/seasd/MeanFieldDiffusivities.h"
#include "Interactor/seasd/NearFieldBrownianForce.h"
#include "Interactor/seasd/StokesianDynamicsSolver.h"
#include "utils/Buffer.h"

namespace stokesian {

class MeanFieldGrandMobility;

class StokesianDynamics : public Integrator {
 public:
  enum class BrownianModel {
    full,       // SEASD: the Brownian solves and F^{B,ff} use the full far field 𝔐
    meanField,  // SEASD-nf (Sec. 4.4): they use the diagonal mean-field 𝔐 of `meanField`
  };
  struct Parameters : DynamicsParameters {
    BrownianModel brownian = BrownianModel::full;
    // SEASD-nf only: the species' far-field diffusivities by radius (MeanFieldDiffusivities.h);
    // empty: Table 1 (λ = 2, y₂ = 0.5) with a₁ the smallest radius.
    std::vector<seasd::MeanFieldSpecies> meanField;
    // SEASD-nf only: φ at which the fits are evaluated; 0: that of the spheres in the (periodic) box.
    double meanFieldVolumeFraction = 0;
    StokesianDynamicsSolver::Parameters solver;    // all three solves
    NearFieldResistance::Parameters nearField;
    FarFieldBrownianForce::Parameters brownianFarField;
    int midpointDivisor = 1;                       // n of the modified midpoint (>= 1)
    // δ of Eq. (89); > 0: hard cores of radius a/(1 − δ) kept apart by HardCoreOverlaps at the
    // start, at X' and at X¹ (the paper's hard-core model, 5e-4 in Sec. 6.3); 0: none.
    double excludedVolume = 0;
  };
  struct StepReport {
    StokesianDynamicsSolver::Result deterministic, brownianStart, brownianMidpoint;
    FarFieldBrownianForce::Result farFieldNoise;
  };
  struct Stresslets {
    DeviceBuffer<real> flow;               // 5N: S^E + S^{P,H}
    DeviceBuffer<real> brownian;           // 5N: S^B (zero at kT = 0)
    DeviceBuffer<real> flowPressure;       // N (far fields with pressure moments only)
    DeviceBuffer<real> brownianPressure;   // N
  };

  // farField: the far-field 𝔐; it is reconfigured (GrandMobility::setConfiguration) for every
  // configuration the step visits.
  StokesianDynamics(ParticleData& particles, std::shared_ptr<GrandMobility> farField, const Parameters& parameters);
  ~StokesianDynamics() override;

  void forwardTime() override;

  const StepReport& lastStep() const { return report_; }
  const Stresslets& stresslets() const { return stresslets_; }
  // The drift velocity of the last step, n (U' − U⁰) ≈ kT ∇·R_FU⁻¹ (translational and angular;
  // part of the particles' velocities; not set at kT = 0): a diagnostic, and what tests check.
  const DeviceBuffer<Real3>& driftVelocity() const { return drift_; }
  const DeviceBuffer<Real3>& angularDriftVelocity() const { return angularDrift_; }
  const Parameters& parameters() const { return parameters_; }
  GrandMobility& farField() { return *farField_; }
  // For its lastStatistics() (the pairs whose lubrication correction needed clipping).
  const NearFieldBrownianForce& nearFieldBrownianForce() const { return nearBrownian_; }
  // E∞ of the imposed shear as a 5-vector (utils/SymmetricTraceless.h): γ̇/√2 on e3.
  StokesianDynamicsSolver::StrainRate strainRate() const;

 private:
  void configure(const Box& box);        // far field(s) and near field at the current positions
  void brownianSolves(const Box& box);   // step 2; leaves U^B, W^B in brownianVelocity_, _Angular

  Parameters parameters_;
  std::shared_ptr<GrandMobility> farField_;
  std::unique_ptr<MeanFieldGrandMobility> meanFieldFarField_;
  std::unique_ptr<HardCoreOverlaps> cores_;
  NearFieldResistance nearField_;
  StokesianDynamicsSolver solver_;
  NearFieldBrownianForce nearBrownian_;
  FarFieldBrownianForce farBrownian_;
  StepReport report_;
  Stresslets stresslets_;
  DeviceBuffer<Real3> startPosition_, brownianForce_, brownianTorque_, farForce_, farTorque_;
  DeviceBuffer<Real3> drift_, angularDrift_, velocity_, angularVelocity_, brownianVelocity_, brownianAngular_, midVelocity_, midAngular_;
  DeviceBuffer<Int3> startImage_;
  DeviceBuffer<real> farStresslet_, midStresslet_, midPressure_;
};

}  // namespace stokesian
