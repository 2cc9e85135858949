#pragma once
// SpectralEwaldFTS: the periodic far-field grand mobility 𝔐 of SEASD (Wang & Brady, J. Comput.
// Phys. 2016, shared/papers/seasd-wang-brady-jcp2016.txt; equation numbers are the paper's) at
// force-torque-stresslet level, for spheres of any radii in a periodic, optionally Lees–Edwards
// sheared box, matrix-free:
//     [U - U∞; Ω - Ω∞; -E∞] = 𝔐 [F; T; S]
// with the conventions of Interactor/GrandMobilityFTS.h (F, T, S exerted ON the fluid, S and the
// third row as 5-vectors in the orthonormal basis of utils/SymmetricTraceless.h). apply() returns
// the three rows: U (velocity), W (angular velocity) and E (the 5-vector of the third row, i.e.
// -E∞ of Eq. (11)). 𝔐 = 𝔐^R + 𝔐^W is Hasimoto's split, Eqs. (20)-(23), in Beenakker's ξ.
//
// ---- Real space (Sec. 3.3) ---------------------------------------------------------------------
// 𝔐^R: J_R of Eq. (22) summed over ALL lattice images within r_c (Eq. (20): J = J_R + J_W with the
// sum over images p in J_R; p = 0 included for i ≠ j, erratum E5; Eq. (23) is the wave-space rest).
// Every image x_i - x_j + R_n with |x_i - x_j + R_n| < r_c (R_n = n₁a₁ + n₂a₂ + n₃a₃, the lattice
// of core/Box.h, a₂ = (γL_y, L_y, 0) for Lees–Edwards) contributes the 11x11 block
// ewaldRealSpacePairBlocksFTS (Interactor/EwaldRealSpaceFTS.h: the Faxén operators (13)-(15) at i
// and the multipole operators (17) at j applied to J_R) to the (i, j) block; the diagonal is
// ewaldRealSpaceSelfBlocksFTS (the isolated sphere minus the wave-space self term, Eq. (37) and its
// rotational and strain analogues) plus the sphere's own images n ≠ 0 within r_c. Two paths give
// this same matrix:
//  * r_c + skin ≤ half the smallest face spacing (large boxes): at most the minimum image lies
//    within r_c; the pairs come from core/NeighbourList.h with PairCutoff{0, r_c} (O(N)).
//  * otherwise (small boxes, hence few spheres; chosen().imageSum): a direct loop over all j
//    (j = i included) and all images n_d ∈ [-K_d, K_d], K_d = ⌊1/2 + r_c |b̃_d|⌋ (b̃_d the
//    reciprocal vectors over 2π: the fractional coordinate d of a vector r is b̃_d·r, |b̃_d·r| ≤
//    |r||b̃_d|, and the minimum image has |t_d| ≤ 1/2), O(N² Π(2K_d + 1)) distance checks; no
//    neighbour list is built. K_d ≤ maxImageRange (r_c of several box lengths is refused).
// Assembled once per setConfiguration in double (blocks accumulated over images in double, stored
// as `real`) as a symmetric block-CSR matrix, one block row per particle in storage order:
//     rowStart[N + 1], column[nnzb] (ascending, the diagonal always present; the pattern is
//     symmetric, decided for the ordered pair (min(i, j), max(i, j))), blockIndex[nnzb],
//     value[stored blocks x 18 or 121] (below)
// 𝔐^R is symmetric (the (j, i) block is the transpose of the (i, j) block: reciprocity, Eq. (11)
// with S, E in the orthonormal basis; test_ewald_fts checks the blocks), so only the blocks with
// column ≥ row are stored; blockIndex[k] is block k's own stored block for column ≥ row and its
// transpose's otherwise. A stored block is
//  * on the neighbour-list path (one image per pair) in SCALAR FORMS, 18 reals: the 15 scalars of
//    ewaldRealSpacePairScalarsFTS (over 8πη) and d = -r̂, from which the SpMV contracts the tensor
//    forms with the moments directly (GrandMobilityFTS.h: addScalarFormsTimesMoments, and
//    transposedScalars for a lower block); the self block, isotropic, as ya, yc, zm with d = 0;
//  * on the image path (a sum over images has no single d) DENSE, 121 reals (block row-major 11x11:
//    rows [U(3) W(3) E(5)], columns [F(3) T(3) S(5)]).
// The scalar forms take 6.7x less memory than dense blocks and the SpMV, memory-bound, reads that
// much less (about 150 operations per block instead of 121 multiply-adds). Counted per row,
// then filled (the pattern per row; then one thread per block, which computes it if stored and,
// with the pressure option, its pressure block), applied by an SpMV over the pattern that reads
// the lower blocks transposed (on CUDA one warp per block row, or per slice of it at small N).
// Overlapping spheres (r ≤ a_i + a_j for
// any image, a sphere's own images included) are rejected, naming the pair.
//
// ---- Wave space: Spectral Ewald (Secs. 3.1-3.2, Eqs. (39)-(48)) ----------------------------------
// Fractional coordinates t = A⁻¹ r (core/Box.h: s + 1/2 wrapped), k = B q, e^{ik·r} = e^{2πi q·t};
// a grid of M³ nodes t_g = g/M and the Gaussian of Eq. (41), isotropic in t (anisotropic in r
// for a sheared box):
//     h(t) = (α/π)^{3/2} exp(-α ‖t‖*²),   α = 8π²ξ²/θ = 2M²m²/P²  (θ of Eq. (46))
// truncated to the P³ nodes nearest the particle (P odd: centred on the nearest node; the edge
// is at |t| = P/(2M) per axis, where h ∝ e^{-m²/2}). Cartesian derivatives of h(t(r) - t_j) with
// w = A^{-T} Δt (Δt = t - t_j), so that ∇_r = A^{-T}∇_t and (1/4π²)∇_t†B†B∇_t = ∇_r² (Eq. (42)):
//     ∇h = -2α w h,   ∇²h = (4α²|w|² - 2α τ) h,   ∇∇²h = [8α² 𝒢 w - 2α(4α²|w|² - 2ατ) w] h,
// 𝒢 = A^{-T}A^{-1} = Σ_d b̃_d b̃_dᵀ (b̃ = b/2π), τ = tr 𝒢 (for the sheared cube this is Eq. (48)).
//  1. Spread (Eq. (42) extended to T and S: the moments of Eq. (17) with erratum E2):
//        H(t) = Σ_j [ (1 + a_j²∇²/6) F_j  +  ½ ∇ × T_j  -  (1 + a_j²∇²/10) S_j·∇ ] h(t - t_j)
//     (Eq. (38) with δ → h/V); 3 real grids, atomics; one thread per particle (portable) or, on
//     CUDA, one warp per particle (Parameters::warpTransfers, default; gathering alike).
//  2. R2C FFT of the 3 grids (forward sign -1; Ĥ_q = FFT(H)/M³, the trapezoidal rule).
//  3. Ĝ_q = e^{θq²/4ξ²} g₁(Bq)·Ĥ_q / (ηV) (Eq. (43)), g₁ = (1 + k²/4ξ²) e^{-k²/4ξ²}(I - k̂k̂)/k²
//     (Eq. (36)), with q² = q·q the squared integer index (NOT k²), the two exponentials combined
//     into one, q = 0 dropped (Eq. (19)) and, for even M, the Nyquist planes too (their ±q differ;
//     |k| ≥ k_cut there). Hybrid approach (Sec. 3.2, the one SEASD adopts): also
//     Ĝ″_q = -k² Ĝ_q (Eq. (51) with its bracket replaced by Ĥ_q of Eq. (42), without the 1/6,
//     which is applied per receiving sphere, see 4.).
//  4. C2R FFT (6 grids: G and G″ = ∇²G; 3 in the real-space approach) and gather by the
//     trapezoidal rule (Eqs. (44)-(45), (52)), one thread per particle, weight 1/M³:
//        U_i  = Σ_g [G + (a_i²/6) G″] h                      (Faxén (13); hybrid)
//        W_i  = ½ Σ_g G × ∇h                                 (Faxén (14): ½∇×v; first derivatives
//        E_i  = -e_k : Σ_g ∇h ⊗ [G + (a_i²/10) G″]            (Faxén (15))      stay in real space)
//     all at Δt = t_g - t_i. Only the receiver's second (Faxén Laplacian) derivatives are done in
//     wave space, with the radius-dependent 1/6 (U) and 1/10 (E) weights per receiving sphere;
//     the source's are in the spread (real space), as the paper's hybrid approach prescribes.
//     FFTs: 3 forward + 6 inverse (the paper's 4 + 8 include the pressure moment, see below).
//     The real-space approach (Faxen::realSpace, Sec. 3.1/Fig. 2a) gathers with ∇²h and ∇∇²h
//     instead of G″: then gather is exactly the adjoint of spread (J = Sᵀ/M³ on the grid inner
//     product Σ_g; test_spectral_ewald_fts checks it) and the wave-space operator is symmetric.
// Errors: the Gaussian truncation e^{-m²/2} and the quadrature/aliasing e^{-π²P²/2m²} (Lindbo &
// Tornberg), balanced at m = √(πP), where the error ~ e^{-πP/2} (Eq. (79)); they depend on P, m
// only (h does not depend on ξ). The k-space truncation at the Nyquist planes ~ e^{-k_N²/4ξ²},
// k_N = πM/|a_d|max.
//
// ---- Parameters from one tolerance ε (e∞,r of Eq. (78) for U, Ω, E) ------------------------------
// Each is overridable (a nonzero value in Parameters is used as is and validated):
//  * P: the smallest odd P ≥ 5 with C e^{-πP/2} ≤ ε, C = supportErrorPrefactor = 1e4 (Eq. (79) with
//    the prefactor measured on the baseline case, ~7e3; the paper's "P = 13 for 1e-4" follows),
//    plus 2 when that leaves μ_max < 0.1 (below); m = √(πP) (Eq. (79)).
//  * ξ r_c = s = √(-ln(ε/8)) + 1.5 (the real-space scalars decay as e^{-ξ²r²} times polynomials of
//    ξr and (ξa)²);
//  * M: the smallest even 2^a 3^b 5^c 7^d with (i) πM/|a_d| ≥ k_cut = 2ξs for every lattice vector
//    (|a_2| at the largest Lees–Edwards strain |γ| = Lx/2Ly for sheared boxes), (ii) θ ≤ 4π²λ_min
//    (λ_min the smallest eigenvalue of 𝒢, so |k|² ≥ 4π²λ_min q²: the deconvolution never
//    outgrows the kernel), (iii) μ = (Pξ/(Mm))²/λ_min ≤ μ_max = 2(1 - ln(C/ε)/(πP/2)): the
//    Gaussian's aliased modes give e∞,r ≈ C e^{-(πP/2)(1 - μ/2)} [derived; the paper's "for
//    sufficiently large M", cf. its Fig. 5 remark "increase M or P"], and M ≥ P;
//  * r_c (with ξ = s/r_c): the minimum over 48 candidate r_c, geometrically spaced in
//    [max(2, s) a_max, r_max] (so ξ a_max ≤ s/max(2, s) ≤ 1), of the cost model
//        costReal·N·n·(4π/3)r_c³ [+ costImageCheck·N²·Π(2K_d + 1) when r_c + skin > half the box]
//        + costWave·(M³ log₂M³ + N P³)
//    (relative operation-count estimates: pair blocks evaluated, the distance checks of the image
//    loop, FFTs and spreading/gathering). r_max = max(half the box - skin, s/ξ_floor), ξ_floor the
//    ξ below which M sits at its floor max(P, 8) (smaller ξ saves no wave-space work), limited by
//    K_d ≤ maxImageRange (ξ_floor from (i)-(iii) at M = max(P, 8)). In small boxes (baseline:
//    L/a₁ = 23.5, a_max = 2a₁, N = 50) the minimum leaves the minimum-image range: r_c ≈ 30-35
//    (|n_d| ≤ 1-2, ξ a_max ≈ 0.3, M = 18-20, dense 50x50 blocks), and e∞,r ≤ 6e-6 at ε = 1e-3,
//    ≤ 5e-8 at ε = 1e-5 (double; float ≤ 5e-6, its floor) at γ = 0 and 0.5 (test_spectral_ewald_fts:
//    the P rule, measured at ξa₁ = 0.1, M = 64, is conservative at these ξ). With r_c held
//    below half that box, ξ a_max ~ 1: there the wave-space part far exceeds the total, its relative
//    SE error is amplified and the rules' P and M fall short (measured 3x ε, Ω row, at an explicit
//    r_c = 8.5, ξ a_max = 1.06, ε = 1e-3, γ = 0.5; P = 15, M = 128 fix it), which the automatic
//    choice no longer does. An explicit ξ gives r_c = s/ξ, an explicit r_c gives ξ = s/r_c, both
//    explicit are used as given; either is refused (naming r_c and the box) when K_d > maxImageRange.
// Memory: the real-space matrix holds ~N (1 + n (4π/3) r_c³) blocks in its pattern, about half of
// them stored: in float 48 bytes per pattern block on the neighbour-list path (three 4-byte indices
// and half of 18 reals), 254 on the image path (121 reals), plus ~6 bytes per block of neighbour
// list. At φ = 0.45, ε = 1e-3 and the cost model's r_c (13.1 at N = 10⁴, λ = 2, y₂ = 0.5) that is
// 0.28 GB for N = 10⁴ (5.7·10⁶ blocks; measured on the CPU). At N = 10⁶, φ = 0.45, ε = 1e-4 the
// cost model's r_c = 13.4 takes 29.5 GB (measured on an H100); dense blocks on that path had needed
// 61 GB even at r_c's floor: more than an H100 holds.
// The automatic r_c is therefore the cheapest candidate whose estimated matrix fits
// Parameters::maxMatrixBytes (default: 80% of the memory available at the choice — free, plus the
// matrix and grids this object already holds, which a new choice reuses — less the estimated
// memory of that candidate's grids and FFT plans); where no candidate fits, and for explicit ξ or
// r_c beyond it, setConfiguration throws InvalidArgument naming the bytes needed and the budget.
// The choice is logged (info) and returned by chosen().
//
// ---- Pressure moment (Parameters::pressure, default off; SEASD Sec. 2.3) -------------------------
// The 12th row/column of Interactor/GrandMobilityFTS.h (definitions, signs, the ordering rule and the
// documented asymmetry pf_ij = 3 up_ji^T, ps_ij = 3 ep_ji^T there): applyWithPressure takes the scalar
// pressure moments s (N reals, on the fluid) and returns the pressure row P = -E∞ (N reals,
// P_i = 3 s_i/(16πηa_i³) - (3/4η) p'(x_i), Eq. (28)); the U and E rows gain the source field Q s
// (Eqs. (26)-(27)). Off, nothing changes (no extra memory, FFTs or matrix entries). On:
//  * real space: a SEPARATE block set on the same block-CSR pattern (rowStart, column shared), 17
//    entries per block [up(3) ep(5) pf(3) ps(5) pp] from ewaldRealSpacePairBlocksPressure /
//    ewaldRealSpaceSelfBlocksPressure (EwaldRealSpaceFTS.h; ψ_R = erfc(ξr)/r of Eq. (34); the
//    pressure wave-space self terms vanish [derived], so the self block is the isolated pp =
//    3/(16πηa³)), applied by a second SpMV. Why not 12x12 blocks: wp, pt are identically zero and
//    the 11x11 FTS product would otherwise pay 144/121 of the bandwidth whether or not s is used.
//  * wave space: a 4th spread grid Σ_j s_j h(t - t_j) (no source Faxén term: Eq. (27) has none), one
//    more forward FFT, and in step 3 with D = e^{θq²/4ξ²} e^{-k²/4ξ²}/(ηV M³ k²) (ψ̂_W = 4π e^{-k²/4ξ²}/k²):
//        Ĝ += -(i k/4) D ŝ                 (the velocity of s: Q = -∇ψ/(16πη)), added to Ĝ BEFORE
//                                          Ĝ″ = -k²Ĝ, so the hybrid gather applies (1 + a_i²∇²/6) and
//                                          (1 + a_i²∇²/10)sym∇ to it like the real-space blocks;
//        p̂ = (3i/4) D k·Ĥ                  (the pressure row of F, S: Ĥ carries the source operators)
//    one more inverse FFT (p), gathered as P_i = Σ_g p h/M³ (no receiver Faxén term in Eq. (28)).
//    FFTs: 4 forward + 7 inverse (hybrid; 4 + 4 real-space approach). The paper counts 4 + 8; its
//    split of the 8 is [gap]; here Q's velocity shares the G and G″ transforms. Only the pressure
//    products (applyWithPressure, pressureMoments, sourceFlows) pay for them: apply() and
//    applySegments keep the 3 + 6 FTS transforms with the option on (separate FFT plans).
//  * GrandMobility::pressureMoments (for the SD solver, seasd/StokesianDynamicsSolver.h): the
//    interaction pressure moments 4πa_i³p'(x_i) = -(16/3)πηa_i³ P_i of Eq. (28), P the pressure row
//    of [F; T; S] with zero pressure-moment input (the ordering rule); it costs one full
//    applyWithPressure (the U, W, E rows computed and discarded). hasPressure() is
//    Parameters::pressure; without it pressureMoments throws InvalidArgument.
//  * parameters are chosen by the FTS rules (the paper: "the same qualitative error behaviours are
//    found in the pressure moment computations"); test_spectral_ewald_fts measures e∞,r of P.
#include <cstdint>
#include <memory>
#include <string>

#include "Interactor/GrandMobility.h"
#include "core/Box.h"
#include "utils/Buffer.h"
#include "utils/FFT.h"
#include "utils/Vector.h"

namespace stokesian {

class NeighbourList;
class ParticleData;

class SpectralEwaldFTS : public GrandMobility {
 public:
  // How the Faxén/multipole Laplacians of finite size enter (Sec. 3.2). Spreading always has the
  // source's in real space (Eq. (42)); gathering does the receiver's in wave space (hybrid, the
  // SEASD choice) or with ∇²h, ∇∇²h in real space (realSpace, Fig. 2a).
  enum class Faxen { hybrid, realSpace };

  struct Parameters {
    double tolerance = 1e-4;  // requested e∞,r of U, Ω, E (Eq. (78)), in [1e-12, 0.1] ([1e-6, 0.1] in float)
    double xi = 0;            // splitting parameter ξ (1/length); 0: automatic
    double rCut = 0;          // real-space cutoff r_c (length); 0: automatic
    int grid = 0;             // M (grid points per axis); 0: automatic
    int support = 0;          // P (odd, 3..maxSupport, ≤ M); 0: automatic
    double shape = 0;         // m of Eq. (46); 0: √(πP)
    double skin = -1;         // neighbour-list skin; < 0: min(0.2 a_max, 0.05 x half the box); r_c + skin
                              // beyond half the box selects the image sum (see the top)
    Faxen faxen = Faxen::hybrid;
    bool pressure = false;    // the compressible pressure moment (see the top): applyWithPressure
    double maxMatrixBytes = 0;  // memory budget of the real-space matrix; 0: 80% of the memory available
                                // less the grid's when the parameters are chosen (see the top)
    bool warpTransfers = true;  // CUDA: spread and gather with one warp per particle (the tuned path);
                                // false: one thread per particle (the portable path, the CPU's always)
  };
  struct Chosen {
    double xi = 0, rCut = 0, kCut = 0, skin = 0;  // skin 0 on the image-sum path (no neighbour list)
    int grid = 0, support = 0;
    double shape = 0;    // m
    double theta = 0;    // θ of Eq. (46)
    double alpha = 0;    // 8π²ξ²/θ = 2M²m²/P²
    double costReal = 0, costWave = 0;
    bool imageSum = false;           // real space by the direct loop over all j and images (see the top)
    int imageRange[3] = {0, 0, 0};   // K_d at the largest strain (image path; 0 on the neighbour-list path)
    // After setConfiguration: the real-space matrix's blocks (its symmetric pattern), the stored
    // ones (the upper half and the diagonal) and its bytes (see the top).
    long long blocks = 0, storedBlocks = 0;
    double matrixBytes = 0;
  };
  static constexpr int maxSupport = 31;
  // Largest grid M: the M³ nodes of one grid are indexed by int (1290³ < 2³¹ ≤ 1291³).
  static constexpr int maxGrid = 1290;
  // Most blocks in the real-space matrix's pattern (they are indexed by int).
  static constexpr long long maxMatrixBlocks = 2147483647;
  // Prefactor C of e∞,r ≈ C e^{-πP/2} at m = √(πP) (measured, hybrid, see the .cu).
  static constexpr double supportErrorPrefactor = 1e4;
  static constexpr double costReal = 1.0, costWave = 0.25;
  // One distance check of the direct image loop, relative to costReal (one pair block evaluated).
  static constexpr double costImageCheck = 0.05;
  // Largest image index K_d of the direct image loop (r_c up to ~8 face spacings).
  static constexpr int maxImageRange = 8;
  // Grids of this many points (256³) and more fill the GPU one transform at a time: their FFT plans
  // run one transform per execution (FFTDescription::maxBatchPerExecution), so that cuFFT's work
  // area and the C2R input copy stay one grid's size.
  static constexpr double planOneByOne = 256.0 * 256 * 256;

  explicit SpectralEwaldFTS(const Parameters& parameters);
  SpectralEwaldFTS() : SpectralEwaldFTS(Parameters{}) {}
  ~SpectralEwaldFTS() override;
  SpectralEwaldFTS(SpectralEwaldFTS&&) noexcept;

  // Chooses (first call, or when the box lengths, shearing, N or the largest radius change) the
  // parameters, builds the neighbour list, FFT plans and the real-space matrix. The box must be
  // periodic along x, y, z; viscosity > 0; radii > 0; no two spheres may overlap.
  void setConfiguration(ParticleData& particles, const Box& box, double viscosity) override;

  // U, W, E = rows of 𝔐 [F; T; S] (see the top). F, T: N Real3; S: 5N reals (5-vectors); the
  // outputs are resized. Inputs and outputs must be distinct buffers.
  void apply(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
             DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W, DeviceBuffer<real>& E);
  void applyRealSpace(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
                      DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W, DeviceBuffer<real>& E);
  void applyWaveSpace(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
                      DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W, DeviceBuffer<real>& E);

  // GrandMobility: apply() on one 11N vector in segment layout [F | T | S] -> [U | W | E]
  // (Interactor/GrandMobility.h), for the SD solver; after setConfiguration.
  int numberOfSpheres() const override;
  void applySegments(const real* in, real* out) override;
  std::string name() const override { return "SpectralEwaldFTS"; }
  bool hasPressure() const override { return parameters_.pressure; }
  // 4πa_i³p'(x_i) (N reals) from in = [F | T | S] (GrandMobility.h); needs Parameters::pressure.
  void pressureMoments(const real* in, real* out) override;
  // The Q field of the sources `in` (N reals; GrandMobility.h) at the other spheres, with its Faxén
  // operators; needs Parameters::pressure. One applyWithPressure with zero F, T, S (the pressure row
  // computed and discarded).
  void sourceFlows(const real* in, real* out) override;

  // The pressure option (Parameters::pressure; see the top): also the pressure moments Sp (N reals)
  // in, the pressure row P (N reals, -E∞) out; U, W, E as apply() plus the Q field of Sp.
  void applyWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
                         const DeviceBuffer<real>& Sp, DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                         DeviceBuffer<real>& E, DeviceBuffer<real>& P);
  void applyRealSpaceWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                  const DeviceBuffer<real>& S, const DeviceBuffer<real>& Sp, DeviceBuffer<Real3>& U,
                                  DeviceBuffer<Real3>& W, DeviceBuffer<real>& E, DeviceBuffer<real>& P);
  void applyWaveSpaceWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                  const DeviceBuffer<real>& S, const DeviceBuffer<real>& Sp, DeviceBuffer<Real3>& U,
                                  DeviceBuffer<Real3>& W, DeviceBuffer<real>& E, DeviceBuffer<real>& P);

  // The particle-grid transfers alone (after setConfiguration), for tests: spread writes H of
  // step 1 into `grid` (3 M³ reals, component c at c M³, x fastest); gatherRealSpace applies the
  // real-space-approach gather of step 4 to the 3 grids G (no FFT, no wave-space kernel) and is
  // the exact adjoint of spread: Σ_g H·G / M³ = Σ_i (F·U + T·W + S·E).
  void spread(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
              DeviceBuffer<real>& grid);
  void gatherRealSpace(const DeviceBuffer<real>& grid, DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                       DeviceBuffer<real>& E);

  const Parameters& parameters() const { return parameters_; }
  const Chosen& chosen() const { return chosen_; }
  // The rules at the top, for a box, N spheres with largest radius aMax (throws InvalidArgument
  // naming the value when the explicit ones are inconsistent or nothing fits).
  Chosen chooseParameters(const Box& box, int n, double aMax) const;
  // Transforms of the FTS inverse (3 + 6 with the hybrid Faxén terms: 6) and the grid slots the
  // buffers hold (the pressure option's extra transform included).
  int inverseBatch() const;
  int gridSlots() const;
  // Smallest even 2^a 3^b 5^c 7^d ≥ n.
  static int fftFriendlyEvenSize(int n);

 private:
  void checkSizes(const char* who, const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                  const DeviceBuffer<real>& S) const;
  void assembleRealSpace();
  void checkPressure(const char* who, const DeviceBuffer<real>& Sp) const;
  // sp, P: the pressure moments and the pressure row (pressure option), or null
  void realSpace(const Real3* F, const Real3* T, const real* S, Real3* U, Real3* W, real* E, bool add,
                 const real* sp = nullptr, real* P = nullptr);
  void waveSpace(const Real3* F, const Real3* T, const real* S, Real3* U, Real3* W, real* E, bool add,
                 const real* sp = nullptr, real* P = nullptr);

  Parameters parameters_;
  Chosen chosen_;
  ParticleData* particles_ = nullptr;
  Box box_;
  double viscosity_ = 0;
  bool configured_ = false;
  Real3 keyLengths_{0, 0, 0};
  bool keySheared_ = false;
  int keyN_ = -1;
  double keyRadius_ = 0;
  std::unique_ptr<NeighbourList> list_;
  std::unique_ptr<FFTPlan<real>> forwardPlan_, inversePlan_;                  // the FTS transforms
  std::unique_ptr<FFTPlan<real>> forwardPressurePlan_, inversePressurePlan_;  // pressure option: 4 + 7 (hybrid)
  DeviceBuffer<real> grid_;               // 6 M³ reals (H, then G and G″); pressure: 7 (hybrid: H, s; G, G″, p)
  DeviceBuffer<Complex<real>> spectrum_;  // the same number of (M/2+1) M² mode blocks
  DeviceBuffer<int> rowCount_, rowStart_, column_, overlap_;  // rowCount_: counts before a scan
  DeviceBuffer<int> blockRow_;         // the row of each block (the per-block assembly)
  DeviceBuffer<int> storedStart_;      // the first stored block of each row (N + 1)
  DeviceBuffer<int> blockIndex_;       // the stored block of each block (its transpose's for column < row)
  DeviceBuffer<real> blocks_;          // per stored block 18 (scalar forms) or 121 (dense, image path)
  int rowSlices_ = 1;                  // the SpMV's slices per block row (see assembleRealSpace)
  DeviceBuffer<real> slicePartials_;   // the SpMV's 11 partial sums per (row, slice)
  DeviceBuffer<real> pressureBlocks_;  // pressure option: 17 per block of the pattern
  DeviceBuffer<real> discardedRows_;   // pressureMoments: the U, W, E rows it does not return (11N);
                                       // sourceFlows: zero F, T, S (11N) and the discarded P (N)
};

}  // namespace stokesian
