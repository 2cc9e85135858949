#pragma once
// DoublyPeriodicFCMMobility: the translational mobility of the doubly periodic force coupling
// method (DP-FCM) of Hashemi, Peláez, Natesh, Sprinkle, Maxian, Gan & Donev, J. Chem. Phys. 158,
// 154101 (2023) (equation numbers below are the paper's; see also
// shared/papers/notes/dp-stokes-reading-guide.md), for monodisperse blobs of hydrodynamic radius
// R_h in a box periodic in x, y and, in z, open (no wall), above a bottom wall, or in a slit:
//     U = M F = J L S F                                                          (1), (2), (7), (10)
// S spreads the forces with the exponential-of-semicircle (ES) kernel (53)–(54) and, next to a
// wall, its negative mirror image (9) (dpstokes/ChebyshevSpreading.h); L is the grid Stokes solve
// of DoublyPeriodicStokesSolver (Sec. III); J interpolates with the Clenshaw–Curtis weights in z,
// so that J = Sᵀ W is the exact adjoint of S in the grid inner product.
//
// Kernel and grid (Sec. III E, Table II; constants of the authors' GridAndKernelConfig.py, reading
// guide §3). The blob radius is the particles' radius and is NOT changed; the grid follows it:
//  1. m (support in grid cells per axis) from `tolerance`, the requested loss of translational
//     invariance %error/100 = 4σ(R_h)/R_h of Eq. (57): the smallest m of Table II whose value is
//     ≤ tolerance (m = 4: 3.7e-3, m = 5: 5e-4, m = 6: 2e-4; a tolerance below 2e-4 is refused), or
//     `support` if given. Table II gives (β/m, R_h/h) = (1.785, 1.2047), (1.886, 1.3437), (1.714, 1.5539).
//  2. h = R_h/(R_h/h)_table, then n_a = the 2^a 3^b 5^c 7^d (≥ m) nearest to L_a/h in ratio, so that
//     the actual spacing h_a = L_a/n_a is the FFT-friendly one closest to h (the β re-tuning below
//     degrades translational invariance: m = 4 re-tuned to β/m = 1.62 has ~3x the variance of the
//     table's 1.785, measured in test_dp_fcm_mobility). To keep R_h, β is re-tuned per axis so that
//     R_h = m h_a c(β_a) (Eq. (56)), c the authors' degree-10 fit of the monopole c(β), scaled by
//     the constant that makes it reproduce the table's R_h/h at the table's β (the fit is within 0.2%
//     there): c(β_a) = c_table h/h_a. This is the paper's own procedure (Table III: "β is re-tuned
//     to keep R_h"). β_a must stay in the fit's range [4, 18]. z uses the kernel of x (α_z = α_x).
//  3. z extent: slit: the walls. Bottom wall: from the wall up to the highest particle plus
//     `heightMargin` α (the authors' open-top rule, fac = 1.5, guide §2.5), open: the same margin
//     below the lowest and above the highest particle (kernels must never cross an open boundary,
//     footnote 44). The extent is kept while every kernel fits (particles within α of an open
//     boundary trigger a rebuild at setConfiguration, logged).
//  4. nz − 1 = the smallest 2^a 3^b 5^c 7^d ≥ π / arcsin(h_x/(ζ H/2)), ζ = zResolution (default 1:
//     Chebyshev midplane spacing ≤ h;
//     the rule of GridAndKernelConfig.py, which reproduces Table III's nz = 19 and 26).
// All choices are logged (info) and returned by chosen().
//
// Open geometry and net force. The grid solver's k = 0 convention û(0, z) = −(1/2η)∫|z − z'| f̂ dz'
// (DoublyPeriodicStokesSolver.h) fixes the ill-posed net-force response (the paper: DP "nowall"
// is valid for zero net force) only up to a constant, and with it M is not positive definite
// (−|z − z'| is not a positive kernel). apply() adds the constant C/(2η Lx Ly) Σ_j F_j,∥ to every
// tangential velocity, C = the grid height H: the k = 0 kernel becomes (H − |z − z'|)/(2η Lx Ly),
// a triangle function on |z − z'| ≤ H, positive definite (its transform is sinc² ≥ 0), so M is SPD.
// With zero net force nothing changes. C changes (and M with it, by a uniform velocity) when the
// grid is rebuilt.
//
// Brownian sample: √M W by LanczosSqrt (utils/Lanczos.h) with apply() as the matvec, W ~ N(0, I)
// from Philox RandomPurpose::MobilityNoise keyed on (seed, step, particle id): covariance M, unit
// scaling (Mobility.h). M is SPD up to the solver's discretisation (symmetry to ~1e-5 measured).
// Diagonal scaling (Parameters::scaleLanczosBySelfMobility, on by default): Lanczos runs on
//     M̃ = D^(-1/2) M D^(-1/2)   and the sample is   D^(1/2) sqrt(M̃) W,
// whose covariance D^(1/2) M̃ D^(1/2) = M is exact for any positive diagonal D; D only decides how
// fast Lanczos converges (Ando et al. 2012 converge with the condition number, and near a wall the
// self mobility alone spans a factor 4 in μ⊥ between heights R_h and 4 R_h). D holds each
// particle's Rotne–Prager–Blake self mobility at its height (Swan & Brady, Phys. Fluids 19, 113306
// (2007); the references of test_dp_fcm_mobility): with s = R_h / h (h ≥ R_h clamped),
//     μ∥ = μ0 (1 − 9/16 s + 1/8 s³ − 1/16 s⁵),   μ⊥ = μ0 (1 − 9/8 s + 1/2 s³ − 1/8 s⁵),   μ0 = 1/(6πηR_h),
//     rotation: μ∥ʳ = μ0ʳ (1 − 5/16 s³),  μ⊥ʳ = μ0ʳ (1 − 1/8 s³),   μ0ʳ = 1/(8πηR_h³),
// in a slit the product of the two walls' factors (an approximation; any positive D is exact).
// The stopping rule then measures the relative change of sqrt(M̃) W. In benchmark_dpstokes's roller
// layer (N = 8192, heights 1.2–4 R_h, tolerance 1e-3) it saves little: iterations 9 → 8 above a
// wall (w = 4), 8 → 8 with rotations (w = 6), 7 → 7 and 7 → 6 in the slit: there the condition
// number comes from collective modes more than from the heights. At N = 991,232 above a wall
// (w = 4, H100) it is also 9 → 8: the sample takes 335 ms instead of 376, the step 428 instead of
// 468. It costs two scalings per matvec.
// Divergence (Sec. V B, footnote 54, Ref. 35): random finite differences,
//     ∇·M ≈ (1/δ) [M(q + δW/2) − M(q − δW/2)] W,   W ~ N(0, I) (RandomPurpose::MobilityDivergence),
// an unbiased-to-O(δ²) one-sample estimate (two extra solves); δ = 1e-3 R_h in float (the
// difference then keeps ~3 digits of the 6–7 of M·W), 1e-5 R_h in double. In a Brownian step
// (applyWithNoiseAndDrift) the one-sided difference shares M(q) with M·F:
//     M F + c √M W + kT ∇·M ≈ M(q) [F − (kT/δ) W̃] + c √M W + (kT/δ) M(q + δW̃) W̃,
// one extra solve instead of two, and as unbiased: expanding M(q + δW̃) in δ, the expectation
// (1/δ) E[(M(q + δW̃) − M(q)) W̃] is ∇·M + O(δ²), because the O(δ) term is a third moment of the
// Gaussian W̃ and vanishes (the paper's Ref. 35 uses the central form; this one-sided use is derived
// here). Its per-sample spread is the central form's to leading order, (W̃·∇)M W̃.
//
// Rotations (Parameters::torques; hasTorques() then true): [U; Ω] = M [F; τ] with (Eqs. (7), (11), (58))
//     f = Σ_j F_j Δ^W_M(x − r_j) + ½ ∇ × (τ_j Δ^W_D(x − r_j)),   Ω_j = ½ ∫ (∇ × u) Δ^W_D(x − r_j) dx,
// i.e. M = [J; J_Ω] L [S, S_τ]. The curl is taken by derivatives of the ES kernel (the paper's
// second way, Sec. III D, used in its CPU implementation; footnotes 47–48, ChebyshevSpreading.h),
// not by a spectral curl in Fourier–Chebyshev space (the first way, its GPU code): it needs no
// extra FFTs and keeps J_Ω = S_τᵀ W exact on the Clenshaw–Curtis grid, while Chebyshev
// differentiation is skew-adjoint under the Clenshaw–Curtis weights only to the z resolution.
// Kernels: Table I (m_M = m_D, one R_h for both): m = 5 (β_M/m, β_D/m, R_h/h) = (1.3055, 2.2320,
// 1.5598), %error 0.90 / 0.81; m = 6: (1.3267, 2.2160, 1.7305), 0.15 / 0.21 (GridAndKernelConfig.py
// constants). m from `tolerance` against the larger %error/100 (m = 6 when neither qualifies) or
// `support` (5 or 6); steps 2–4 as above, with β_M re-tuned by the monopole c(β) fit and β_D by
// the dipole fit (each scaled to reproduce Table I at the table's β), so both keep R_h.
// sampleSqrtMobility with angularVelocities: a 6N Lanczos sample of the full M (the rotational
// noise from the same Philox stream, words 4–6). addDivergence with rotations: the same two
// displaced solves with W on the translational dofs only, M(q ± δW/2) [W; 0] = [U±; Ω±], give
// both drifts, (U+ − U−)/δ → Σ_j ∂_{r_j}·M^{UF}_{ij} and (Ω+ − Ω−)/δ → Σ_j ∂_{r_j}·M^{ΩF}_{ij} (for
// spheres the orientation derivatives vanish, so that is the whole rotational Itô drift / kT).
// For one sphere above a wall the rotational drift vanishes by symmetry (M^{ΩF}_{az} = 0 about
// the wall normal); it is a pair effect, small (≲ 1e-3/(6πηR) for two spheres at R_h-scale gaps
// above the wall, zero in free space) against the per-sample spread of the estimator (~0.15/(6πηR)),
// so it is checked statistically only loosely and sample by sample against the two solves
// (test_dp_fcm_mobility).
// The open geometry's net-force constant acts on the forces only (the torque density has zero
// net force in the continuum).
#include <memory>
#include <string>

#include "Interactor/Mobility.h"
#include "Interactor/dpstokes/DoublyPeriodicStokesSolver.h"
#include "core/Box.h"
#include "utils/Buffer.h"
#include "utils/Kernels.h"
#include "utils/Lanczos.h"
#include "utils/Vector.h"

namespace stokesian {

struct DipoleKernel;

class DoublyPeriodicFCMMobility : public Mobility {
 public:
  struct Parameters {
    double tolerance = 1e-3;       // translational-invariance error (57) that picks m, ≥ 2e-4
    int support = 0;               // m in {4, 5, 6}; 0: from tolerance
    double heightMargin = 1.5;     // open boundaries this many kernel half-widths α beyond the particles, ≥ 1
    double zResolution = 1;        // Chebyshev midplane spacing h_x / zResolution (step 4), in [1, 8]
    double lanczosTolerance = 1e-3;  // of the Brownian sample
    int maxLanczosIterations = 100;
    bool scaleLanczosBySelfMobility = true;  // Lanczos on D^(-1/2) M D^(-1/2) (see above)
    bool torques = false;          // rotations: Table I dipole kernel, hasTorques() true
  };
  struct Chosen {
    DPGeometry geometry = DPGeometry::open;
    double radius = 0;             // R_h (the particles')
    int support = 0;               // m
    double tableSpacing = 0;       // h = R_h / (R_h/h)_table
    Int3 grid{0, 0, 0};            // nx, ny, nz
    Real3 spacing{0, 0, 0};        // hx, hy, and the midplane Chebyshev spacing
    double betaX = 0, betaY = 0;   // re-tuned β per axis (z uses x)
    bool torques = false;
    double dipoleBetaX = 0, dipoleBetaY = 0;  // re-tuned β_D (torques)
    double alpha = 0;              // kernel half-width m h_x / 2 (z)
    double z0 = 0, height = 0;     // grid z ∈ [z0, z0 + height]
    double tableInvarianceError = 0;  // %error/100 of Table II for m
  };

  DoublyPeriodicFCMMobility() : DoublyPeriodicFCMMobility(Parameters{}) {}
  explicit DoublyPeriodicFCMMobility(const Parameters& parameters);
  ~DoublyPeriodicFCMMobility() override;
  DoublyPeriodicFCMMobility(DoublyPeriodicFCMMobility&&) noexcept;

  std::string name() const override { return "DoublyPeriodicFCMMobility"; }
  bool hasTorques() const override { return parameters_.torques; }
  // Requires a box periodic in x and y only (not sheared), optionally with a bottom wall or both
  // walls (a top wall alone is refused), equal radii, particles inside the walls.
  void setConfiguration(ParticleData& particles, const SimulationState& state) override;
  // velocities = M forces; with torques enabled [U; Ω] = M [F; τ] (torques may be null: zero;
  // angularVelocities null: Ω not computed). Without, torques ignored and Ω untouched.
  void apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques, DeviceBuffer<Real3>& velocities,
             DeviceBuffer<Real3>* angularVelocities) override;
  void sampleSqrtMobility(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                          DeviceBuffer<Real3>* angularVelocities) override;
  bool hasDivergence() const override { return true; }
  // drift += (1/δ)[M(q + δW/2) − M(q − δW/2)] W (one RFD sample, see above); with torques and
  // angularDrift non-null, angularDrift += the Ω rows of the same difference (else ignored).
  void addDivergence(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& drift,
                     DeviceBuffer<Real3>* angularDrift = nullptr) override;
  // M F + noiseAmplitude √M W + driftScale ∇·M with the one-sided RFD sharing M(q) (see above):
  // one M·F, one Lanczos sample, one displaced solve.
  void applyWithNoiseAndDrift(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                              real noiseAmplitude, real driftScale, std::uint64_t seed, std::uint64_t step,
                              DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities) override;
  MobilityReport report() const override { return report_; }

  const Parameters& parameters() const { return parameters_; }
  const Chosen& chosen() const { return chosen_; }
  // The RFD step δ / R_h.
  static double rfdStep();

  // Table II and the c(β) fit (exposed for tests): monopole R_h/h, β/m and %error/100 for m = 4..6.
  struct KernelTableRow {
    int m;
    double betaOverM, radiusOverH, invarianceError;
  };
  static KernelTableRow kernelTable(int m);
  static double monopoleRadiusFactor(double beta);  // c(β) = R_h/(m h), the authors' fit
  // β with c_table · (targetRatio) = c(β): re-tuning for h_table/h_actual = targetRatio.
  static double retunedBeta(int m, double targetRatio);
  // Table I (force and torque, m_M = m_D = m in {5, 6}) and the dipole c_D(β) fit.
  struct TorqueKernelTableRow {
    int m;
    double monopoleBetaOverM, dipoleBetaOverM, radiusOverH, invarianceError;  // error: max of M and D
  };
  static TorqueKernelTableRow torqueKernelTable(int m);
  static double dipoleRadiusFactor(double beta);
  // Re-tuned (β_M, β_D) of Table I row m for h_table/h_actual = targetRatio.
  static double retunedTorqueBeta(int m, double targetRatio, bool dipole);

 private:
  void build(ParticleData& particles, const Box& box, real radius, double zLow, double zHigh);
  void applyAt(const Real3* positions, const Real3* forces, const Real3* torques, Real3* velocities,
               Real3* angularVelocities);

  Parameters parameters_;
  Box box_;
  real viscosity_ = 0;
  bool configured_ = false;
  Chosen chosen_;
  MobilityReport report_;
  std::unique_ptr<DoublyPeriodicStokesSolver> solver_;
  TensorKernel<ESKernel> kernel_{ESKernel(4, 7, 1), ESKernel(4, 7, 1), ESKernel(4, 7, 1)};
  std::unique_ptr<DipoleKernel> dipole_;  // torques only (ChebyshevSpreading.h)
  DeviceBuffer<real> nodeZ_, weights_;
  DeviceBuffer<real> force_, velocity_;  // 3 grids each
  DeviceBuffer<Real3> noise_, shifted_, scratch_, sample_;
  DeviceBuffer<Real3> lanczosScale_, scaledInput_;  // D^(1/2) per dof and the matvec's D^(-1/2) input
  DeviceBuffer<Real3> rfdNoise_, combinedForces_;   // W̃ and F − (kT/δ) W̃ of applyWithNoiseAndDrift
  std::unique_ptr<LanczosSqrt> lanczos_;
};

}  // namespace stokesian
