#pragma once
// StokesianDynamicsSolver: the Stokesian-dynamics mobility problem of SEASD (Wang & Brady,
// J. Comput. Phys. 306, 443 (2016), Sec. 4.1, Eqs. (53)-(58); equation numbers are the paper's):
// given the forces and torques the particles exert on the fluid (F^P, the interparticle and
// external ones, since F^H + F^P = 0) and an imposed rate of strain E∞, find the particle
// velocities U - U∞, Ω - Ω∞ and the stresslets S, for the resistance model
//     R = 𝔐⁻¹ + R^nf                                                               (53)
// with 𝔐 any GrandMobility (SpectralEwaldFTS: periodic; DenseGrandMobility: free space) and R^nf
// the pairwise lubrication correction of NearFieldResistance (its FU, FE, SU, SE blocks).
//
// The equations in the library's convention (F, T, S exerted ON the fluid, x = [U - U∞; Ω - Ω∞],
// x_E = -E∞, GrandMobilityFTS.h; the paper's F^H is -F): with the far-field moments F^ff (F and T,
// 6N) and S^ff (5N),
//     R^nf_FU x + F^ff = G,   G = F^P - R^nf_FE x_E                                    (55)
//     [x; x_E] = 𝔐 [F^ff; S^ff]                                                        (56)
// With R̃ = R^nf_FU + λI, F̂ = F^ff - λx and the projection-like P y = [R̃⁻¹ y_FT; 0] of 11N vectors,
// (55) gives x = R̃⁻¹(G - F̂) and F^ff = F̂ + λx, and (56) becomes, for y = [F̂; S^ff],
//     𝔐̃ y = (I - λ𝔐) P [G; 0] + [0; x_E],   𝔐̃ = (I - λ𝔐) P + 𝔐                      (57), (58)
// [derived: the paper's (57)-(58) with F^{H,ff} = -F^ff, F̃^{H,ff} = -F̂, F̃^P = G]. Then
//     x = R̃⁻¹(G - F̂),   S = S^ff + R^nf_SU x + R^nf_SE x_E   (the total stresslet).
// Solution (Sec. 4.1): outer flexible GMRES (utils/GMRES.h) on 𝔐̃, each application of 𝔐̃ one 𝔐
// product and one inner solve with R̃ (GMRES, right-preconditioned by Parameters::innerPreconditioner:
// blockJacobi, the 6x6 diagonal blocks of R̃ inverted; or incompleteCholesky, the paper's choice,
// block IC0 of R̃ after reverse Cuthill–McKee ordering [74], utils/BlockIncompleteCholesky.h,
// factorised once per assembly of the near field (RCM and levels on the host from R̃'s pattern, the
// numbers on the device) and applied by level-scheduled triangular solves); two more inner solves (R̃⁻¹G, and x
// at the end) and one more 𝔐 product (the right-hand side).
// IC0 breakdown (Sec. 4.1: IC0 may break down for strongly anisotropic structure, even after RCM;
// the paper's cures are a larger λ or an IC0 threshold λ_IC): plain IC0 of R̃ is tried first; at a
// non-positive pivot the factor is rebuilt for
//     R̃ + λ_IC blockdiag(R̃)     (R̃'s 6x6 diagonal blocks scaled by 1 + λ_IC),
// λ_IC = incompleteCholeskyShift, then 4, 16, ... times it up to 1e3 (BlockIncompleteCholesky's
// firstShift, shiftGrowth, maxShift); Result::incompleteCholeskyShift reports the λ_IC used. λ_IC
// → ∞ tends to block-Jacobi; λ itself is left alone (it would change the outer problem). A
// breakdown beyond that (or an R̃_ii that is not positive definite) throws (ConvergenceError or
// InvalidArgument naming the block row, i.e. the particle's storage index, and the pivot).
// The inner tolerance is a tenth of the outer one, since 𝔐̃ is applied inexactly; the paper states
// none [gap]. Relaxed inner tolerance (Parameters::relaxInnerTolerance, default): the inner solve
// inside outer Arnoldi step j runs to min(0.1, τ_in / r_j) (never below τ_in), r_j the outer
// relative residual before the step (FlexibleGMRES::matvecResidual), since an error in a late step
// enters the solution scaled by that step's small Krylov coefficient (inexact Krylov methods:
// Bouras & Frayssé 2005, Simoncini & Szyld 2003); the outer true residuals, the right-hand side
// R̃⁻¹G and the final x = R̃⁻¹(G - F̂) keep τ_in, so the stated outer tolerance still holds.
// λ = 6πη a_ref (the paper's choice, [62]), a_ref the smallest radius unless given.
// Outer preconditioner (Sec. 4.2, Eq. (59)): 𝔐̃ approximated block-diagonally, R̃ by its 6x6
// diagonal blocks and 𝔐 by the isolated-sphere self blocks (diag(1/6πηa, 1/8πηa³, 3/20πηa³);
// the paper also adds each sphere's own periodic images, an O(a/L) correction that a
// preconditioner can do without), assembled per sphere by Eq. (58) and inverted exactly (ILU0 of
// a block-diagonal matrix is its exact inverse): an 11x11 block per sphere, here a 6x6 block and
// the scalar 20πηa³/3 on the stresslet, since the isolated 𝔐 does not couple them.
// Pressure moments (optional output; SEASD Sec. 2.3, Eqs. (25)-(31), Sec. 4.1): the scalar s_i,
// the trace of the first moment of the force density sphere i exerts ON the fluid (Eq. (25)'s
// S_i^H; the same "on the fluid" sense as F and S: the full on-fluid first moment is S + (s/3)I, an
// isolated sphere in an expansion E_c would have s = -(16/3)πηa³E_c), for rigid particles:
//     s = 4πa³p'^ff + S^P,nf,   4πa³p'^ff = GrandMobility::pressureMoments [F^ff; T^ff; S^ff],
//                               S^P,nf = NearFieldResistance::applyPressure(x, x_E, x_C = 0).
// The ordering rule (Sec. 2.3, below Eq. (31)): incompressible moments cannot generate compressible
// disturbances, so s is not an unknown of Eq. (57); the far-field part (Eqs. (28), (31)) is
// evaluated from the SOLVED far-field moments (F^ff = F̂ + λx, S^ff), the near-field part (R^exact -
// R^ff of the pair's pressure rows, whose far-field subtraction uses the same free-space p' of
// the two-body F^ff, S^ff) from the solved x and x_E. For two spheres in free space this is the
// exact two-sphere pressure moment (test). Cost: one far-field pressure application
// (SpectralEwaldFTS: one applyWithPressure) and one near-field SpMV.
// Imposed uniform expansion E_c = ∇·v∞ (optional; SEASD Sec. 2.3, for the high-frequency bulk
// viscosity κ_s of Eq. (84)): the rigid spheres cannot expand with the fluid; the only sources fed
// into the incompressible problem are the isolated pressure moments s_iso = -(16/3)πηa³E_c (the
// ordering rule), whose flows Q s_iso (Eq. (27); GrandMobility::sourceFlows, 𝔐_s) act like an
// ambient flow, and the near field couples x_C = -E_c to the forces and stresslets
// (NearFieldResistance::addExpansion, R^nf_FC and R^nf_SC). So, with the other terms as above,
//     G = F^P - R^nf_FE x_E - R^nf_FC x_C,   rhs of (57) minus 𝔐_s s_iso,
//     S = S^ff + R^nf_SU x + R^nf_SE x_E + R^nf_SC x_C,
//     s = s_iso + 4πa³p'^ff + S^P,nf(x, x_E, x_C),
// the velocities relative to the ambient v∞ = (E_c/3)(r - r_0), and the exact two-sphere forces,
// stresslets and pressure moments of the expansion problem come out in free space (test). Cost: one
// more far-field application (the source flows) and two near-field SpMVs.
// For the bulk stress, Eq. (64), and the osmotic pressure, Eq. (85), which are written with the
// stresslet the fluid exerts on the particles, use -S and -s [derived: Batchelor's particle stress
// of an isolated sphere in strain is +(20/3)πηa³E∞ = -S].
// Failures (ConvergenceError naming the solve, iterations and residual) come from the GMRES
// solvers; a singular diagonal block of R̃ or of the preconditioner is an InvalidArgument naming
// the particle.
#include <array>
#include <cstdint>
#include <memory>

#include "utils/Buffer.h"
#include "utils/Vector.h"

namespace stokesian {

class GrandMobility;
class NearFieldResistance;
class ParticleData;
class FlexibleGMRES;
class BlockIncompleteCholesky;

class StokesianDynamicsSolver {
 public:
  enum class InnerPreconditioner {
    blockJacobi,         // (R̃_ii)⁻¹ per sphere
    incompleteCholesky,  // block IC0 of R̃ in RCM order (SEASD Sec. 4.1)
    incompleteCholeskyMulticolour,  // block IC0 in a multicolour order: as many triangular-solve
                                    // levels as colours (utils/BlockIncompleteCholesky.h), for the GPU
  };
  // The default on both backends: IC0 in the multicolour order, measured fastest on each (SEASD,
  // φ = 0.45, Pe = 1; inner iterations and time per step). CPU, 2 cores: N = 300: multicolour 365,
  // 2.21 s; RCM 367, 2.12 s; block-Jacobi 2837, 2.78 s; N = 1000: multicolour 346, 9.8 s; RCM 402,
  // 11.3 s; block-Jacobi 3350, 15.8 s. H100 (tree 304ba0c): N = 100, 300, 1000: multicolour 302,
  // 339, 340 iterations, 0.21, 0.68, 1.08 s; block-Jacobi 1683, 3009, 3328, 0.32, 1.07, 1.58 s
  // (SEASD-nf 0.11, 0.39, 0.59 s against 0.19, 0.61, 0.88 s). IC0 in RCM order is not the CUDA
  // choice: its level-scheduled triangular solves are 2 × (levels) kernels per application,
  // 2 × 50-400 for N = 100-3000 (utils/BlockIncompleteCholesky.h), against 2 × 14 in the
  // multicolour order at N = 100, φ = 0.4.
  static constexpr InnerPreconditioner defaultInnerPreconditioner = InnerPreconditioner::incompleteCholeskyMulticolour;
  struct Parameters {
    double tolerance = 1e-3;      // outer relative residual (the paper's production value)
    double innerTolerance = 0;    // of the near-field solves; 0: tolerance / 10
    double lambda = 0;            // λ of Eq. (58); 0: 6πη a_min
    int restart = 30;             // Krylov dimension of both GMRES
    int maxIterations = 500;      // outer, over all restarts
    int maxInnerIterations = 500; // per inner solve
    bool preconditioned = true;   // the block-diagonal preconditioner of Eq. (59)
    InnerPreconditioner innerPreconditioner = defaultInnerPreconditioner;  // of the R̃ solves
    double incompleteCholeskyShift = 1e-3;  // λ_IC of the first retry after an IC0 breakdown (> 0)
    bool relaxInnerTolerance = true;  // loosen the inner solves as the outer residual falls (see the top)
  };
  using StrainRate = std::array<double, 5>;  // E∞ as a 5-vector (utils/SymmetricTraceless.h)
  struct Result {
    int outerIterations = 0;      // 𝔐̃ applications of the outer GMRES
    int innerIterations = 0;      // of all near-field solves together
    int innerSolves = 0;
    double relativeResidual = 0;  // of the outer solve (true residual)
    double incompleteCholeskyShift = 0;  // λ_IC of the IC0 factor used (0: plain IC0, or block-Jacobi)
  };

  StokesianDynamicsSolver(ParticleData& particles, const Parameters& parameters);
  ~StokesianDynamicsSolver();
  StokesianDynamicsSolver(StokesianDynamicsSolver&&) noexcept;

  // velocity = U - U∞, angularVelocity = Ω - Ω∞, stresslet = S (5N, total) for the forces F^P and
  // torques T^P on the fluid (N each), the imposed E∞ and expansion rate E_c (the same for every
  // sphere; an E_c != 0 needs GrandMobility::hasPressure(), else InvalidArgument), the far field
  // `farField` and near field `nearField` both configured for the particles' current positions,
  // and the viscosity (> 0; λ's default uses it). Outputs are resized. pressureMoment, when
  // given, receives the total pressure moments s (N, see the top); the far field must then have
  // the pressure capability (GrandMobility::hasPressure(), else InvalidArgument naming it).
  Result solve(GrandMobility& farField, const NearFieldResistance& nearField, double viscosity,
               const DeviceBuffer<Real3>& force, const DeviceBuffer<Real3>& torque, const StrainRate& strainRate,
               double expansionRate, DeviceBuffer<Real3>& velocity, DeviceBuffer<Real3>& angularVelocity, DeviceBuffer<real>& stresslet,
               DeviceBuffer<real>* pressureMoment = nullptr);

  const Parameters& parameters() const { return parameters_; }

 private:
  // Per solve: λ, the Krylov solvers and buffers, the diagonal blocks, the IC0 factor when selected.
  void prepare(const NearFieldResistance& nearField, double viscosity, Result& result);
  // x = R̃⁻¹ b on 6N-vectors in segment layout [F | T] (device reals), to the relative residual
  // `tolerance`.
  void solveNearField(const NearFieldResistance& nearField, const real* b, real* x, double tolerance, Result& result);

  ParticleData* particles_;
  Parameters parameters_;
  double lambda_ = 0;
  double innerTolerance_ = 0;  // τ_in: Parameters::innerTolerance, or tolerance / 10 when 0
  std::unique_ptr<FlexibleGMRES> outer_, inner_;
  std::unique_ptr<BlockIncompleteCholesky> incompleteCholesky_;  // when selected
  // Which R̃ the IC0 factor is of: the near field's assembly (NearFieldResistance::assemblyId) and λ
  // (factorised once per assembly, not once per solve).
  struct FactorKey {
    std::uint64_t assembly = 0;
    double lambda = 0;
    bool operator==(const FactorKey& o) const { return assembly == o.assembly && lambda == o.lambda; }
  };
  FactorKey factorKey_;
  double factorShift_ = 0;
  DeviceBuffer<double> nearDiagonalInverse_;   // 36 N: (R̃_ii)⁻¹, row-major
  DeviceBuffer<double> outerBlockInverse_;     // 36 N + N: the 6x6 and stresslet parts of Eq. (59)
  DeviceBuffer<double> uw_, ft_, se_, xE_;     // NearFieldResistance's interleaved double vectors
  DeviceBuffer<double> nearPressure_;          // S^P,nf (N; only when pressure moments are requested)
  DeviceBuffer<double> xC_;                    // -E_c per sphere (N; only with an expansion)
  DeviceBuffer<real> isolatedMoment_, sourceRows_;  // s_iso (N) and 𝔐_s s_iso (11N), likewise
  DeviceBuffer<real> rhs_, y_, work_, work2_, g_;
  DeviceBuffer<int> failed_;                   // per sphere: which diagonal block was singular
};

}  // namespace stokesian
