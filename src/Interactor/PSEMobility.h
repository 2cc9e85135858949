#pragma once
// PSEMobility: the Positively Split Ewald mobility of monodisperse spheres (radius a) in a triply
// periodic box, orthorhombic or Lees–Edwards sheared (Fiore, Balboa Usabiaga, Donev & Swan,
// J. Chem. Phys. 146, 124116 (2017); equation numbers below are the paper's, see also
// shared/papers/notes/pse-reading-guide.md).
//
// M is the periodic RPY tensor of Eq. (8), M_ij = (1/ηV) Σ_{k≠0} e^{ik·(x_i-x_j)} sinc²(ka)
// k⁻² (I - k̂k̂), split positively (Eqs. (9)-(11), Hasimoto's H(k) = (1 + k²/4ξ²) e^{-k²/4ξ²}) into
//  * real space M^(r) (Eq. (10), App. A Eqs. (A1)-(A4)): 6πηa M^(r)_ij = F(r)(I - r̂r̂) + G(r) r̂r̂ for
//    r < r_c (minimum image; r_c ≤ half the box, so one image), and the self block (A4) for i = j.
//    F and G are tabulated at construction/setConfiguration in double on the host (closed forms
//    (A2)-(A3) for r ≥ 0.1a, where they keep ≥ 9 digits; below that, where their 1/r³
//    cancellation loses digits, as F_RPY - F_wave with the smooth wave part (Eqs. (12)-(13) with H in
//    place of 1 - H) by quadrature), stored as reals and linearly interpolated (spacing ≤ a/1000).
//    Applied through a NeighbourList with PairCutoff{0, r_c}, one thread per particle over its row;
//  * wave space M^(w) (Eq. (9)) by Spectral Ewald (Sec. II B 2, guide §5): spread the forces with the
//    Gaussian g of σ = √η_SE/(2ξ) (utils/Spreading.h, GaussianKernel::spectralEwald), R2C FFT (3
//    grids), multiply by B̃(K) = sinc²(Ka) (1 + K²/4ξ²) e^{-(1-η_SE)K²/4ξ²} (I - K̂K̂) / (η K² N_g)
//    (guide §5.2; 1/N_g since neither FFT direction is normalised and J carries h³), K = 0 and the
//    Nyquist planes of even grids excluded, C2R, interpolate with J = h³ Sᵀ. K = 2π Σ_a k_a b_a over
//    the reciprocal vectors of the (sheared) lattice, so Lees–Edwards boxes need nothing else.
//
// Parameters from one tolerance ε (Sec. II C, guide §7), each estimate applied at ε' = ε/8 (the
// estimates' prefactors, measured against the Ewald reference, are 1.5-4): r_c the smallest
// cutoff whose neglected pairs (number density N/V, uncorrelated forces) add an rms error below ε'
// of the self mobility, from the tail integral of the tabulated F, G (realSpaceCutoff; Sec. II C's
// √(-ln ε')/ξ misses a prefactor that grows with ξa), k_cut = 2ξ√(-ln ε'), m from erfc(m/√2) = ε', P from e^{-π²P²/2m²} ≤ ε'/4 (the paper's P ≈ m²/π aliases ~10x
// more than estimated); grid n_a ≥ k_cut |a_a|/π (|a_2| at the largest strain for
// sheared boxes) rounded up to 2^a 3^b 5^c 7^d; σ = P h_max/(2m) (η_SE = (P h_max ξ/m)²), per-axis
// supports P_a = ⌈2mσ/h_a⌉, the grid refined by 5% steps while η_SE > 0.9 (parametersAt(ξ)).
// Automatic ξ (Parameters::xi == 0): the minimum of the cost model of Sec. II C (Eq. (22), with the
// rules above in place of its power laws)
//   cost(ξ) = realCost · N · (4π/3) r_c(ξ)³ · N/V  +  gridCost · G(ξ) log₂ G(ξ)  +  spreadCost · N · P_x P_y P_z(ξ),
// G the grid points, over 41 log-spaced ξa in [0.1, 2] plus the smallest ξ whose r_c + skin fits
// half the box (skin min(0.4a, 0.1 half width) unless given), among the candidates that fit; where
// none in [0.1, 2]/a fits, that smallest fitting ξ. The constants are per neighbour pair within r_c,
// per grid point per log₂ G (R2C + C2R of 3 grids and the Green's-function multiply) and per
// particle per support point (spread + interpolate of 3 components); only their ratios matter,
// realCost = 1. Measured (benchmark_pse: time_real_s / pairs, and a least-squares fit of
// time_wave_s to the two wave terms over N = 4e5 … 4e6, φ = 0.01, 0.1, 0.4, tolerances 1e-3 and
// 1e-4, 17 runs within 25%):
//   CUDA, H100 (float): 7.6 ps per pair, 4.3 ps per grid point·log₂, 20.9 ps per particle·support
//     point, so gridCost = 0.57 and spreadCost = 2.8 (fitted with the block-per-particle spreading;
//     the tiled S and warp J of utils/Spreading.h since cut the spreading time to about 0.55x, which
//     leaves the choice unchanged, see below, and was not refitted);
//   CPU (2 OpenMP threads, float): the earlier operation-count estimates gridCost = spreadCost = 0.5
//     predict the real : wave time ratio to within 1.0-1.5 (N = 4e4, 1e5; φ = 0.1, 0.4), and stay.
// The spreading term does not depend on ξ at a fixed support (P follows from the tolerance alone),
// so it sets the reported cost, not the choice. The real-space term does not count the skin.
// What is minimised is the cost of the workload
// realProductsPerWaveProduct · cost_real + cost_wave: a BD step (BrownianHydrodynamics, through
// applyWithNoise) does one wave-space pass (M·F and the wave-space noise together) and 1 + ~4-5
// real-space products (M·F and the Lanczos iterations of the real-space sample at tolerance 1e-3),
// so the default 5; set 1 for pure M·F use. An explicit ξ (Parameters::xi > 0) overrides and must fit
// (InvalidArgument otherwise). The chosen values and the cost terms are logged (info) and
// available from chosen() (costReal, costWave are filled for explicit ξ too).
//
// Brownian sample (Sec. II B/III, guide): sampleSqrtMobility() = sampleWaveSpace() + sampleRealSpace(),
// two independent Gaussian vectors of covariances M^(w) and M^(r), so the sum has covariance M
// (exactly that of the operator apply() implements, up to the Lanczos tolerance on the real part):
//  * wave space, fluctuating-hydrodynamics style: the DFT ŵ = D w of a real white-noise field w
//    (3 grids, N(0,1) per node and component; D unnormalised, D^H D = N_g) is drawn directly in
//    Fourier space, mode by mode from Philox RandomPurpose::PSEWaveNoise keyed on the mode, with
//    the statistics and the Hermitian symmetry of D w (the pairs of the kx = 0 plane drawn once;
//    the .cu), multiplied by √b(K) (I - K̂K̂) / (N_g h^{3/2}), b(K) = sinc²(Ka)(1 + K²/4ξ²)
//    e^{-(1-η_SE)K²/4ξ²} / (η K²) (the M·F multiplier without its 1/N_g, square-rooted; I - K̂K̂ is
//    a projector, its own root), C2R transformed and interpolated with J = h³ Sᵀ; K = 0 and the
//    Nyquist planes are zeroed as in M·F.
//    Covariance: with u = c J D^H √B D w, <u uᵀ> = c² N_g J D^H B D Jᵀ, while apply() is
//    M^(w) = J D^H (B/N_g) D S = J D^H B D Jᵀ / (h³ N_g); hence c = 1/(N_g h^{3/2}).
//    Cost: one C2R of 3 grids and one interpolation (no spreading, no forward FFT), no iteration;
//    in applyWithNoise (a BD step) nothing at all beyond M·F: the noise is added to the force
//    spectrum, and one C2R and one interpolation give M^(w) F + c √M^(w) w together.
//  * real space: √(M^(r)) W by LanczosSqrt (utils/Lanczos.h) with the real-space product as the
//    matvec, W ~ N(0, I_3N) from Philox RandomPurpose::MobilityNoise keyed on (seed, step, particle
//    id); Lanczos tolerance = the PSE tolerance (at least 20 ε of `real`), at most
//    maxLanczosIterations. report() gives the iterations and last relative change.
// Translational only (hasTorques() false); ∇·M = 0 (periodic, translation invariant).
#include <memory>
#include <string>

#include "Interactor/Mobility.h"
#include "core/Box.h"
#include "utils/Buffer.h"
#include "utils/FFT.h"
#include "utils/Kernels.h"
#include "utils/Lanczos.h"
#include "utils/Vector.h"

namespace stokesian {

class NeighbourList;
struct SpreadingWorkspace;

class PSEMobility : public Mobility {
 public:
  struct Parameters {
    double tolerance = 1e-3;  // requested relative accuracy of M·F, in [1e-8, 0.1]
    double xi = 0;            // Ewald splitting parameter ξ (1/length); 0: minimum of the cost model (above)
    real skin = -1;           // neighbour-list skin; < 0: min(0.4a, room left by r_c in half the box)
    int maxLanczosIterations = 100;  // of the real-space Brownian sample
    double realProductsPerWaveProduct = 5;  // workload weight of the automatic ξ (see above), > 0
  };
  // What setConfiguration chose (for logs, tests, benchmarks).
  struct Chosen {
    double radius = 0, xi = 0, rCut = 0, kCut = 0;
    double m = 0;          // Gaussian truncation in standard deviations
    double sigma = 0;      // Gaussian width √η_SE/(2ξ)
    double etaSE = 0;      // share of e^{-k²/4ξ²} given to spreading (not the viscosity)
    Int3 grid{0, 0, 0};    // FFT grid size
    Int3 support{0, 0, 0}; // kernel support per axis
    double skin = 0;
    int tableSize = 0;     // real-space table entries
    double costReal = 0, costWave = 0;  // the cost model's terms at this ξ: real, and grid + spread
  };
  // Relative cost constants of the automatic ξ (measured per backend, see above).
  static constexpr double realCost = 1.0;                           // per neighbour pair within r_c
  static constexpr double gridCost = backendIsCuda ? 0.57 : 0.5;    // per grid point per log₂ G
  static constexpr double spreadCost = backendIsCuda ? 2.8 : 0.5;   // per particle per support point

  PSEMobility() : PSEMobility(Parameters{}) {}
  explicit PSEMobility(const Parameters& parameters);
  ~PSEMobility() override;
  PSEMobility(PSEMobility&&) noexcept;

  std::string name() const override { return "PSEMobility"; }
  bool hasTorques() const override { return false; }
  // Requires a box periodic along x, y and z, equal radii and r_c + skin within half the box.
  void setConfiguration(ParticleData& particles, const SimulationState& state) override;
  void apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques, DeviceBuffer<Real3>& velocities,
             DeviceBuffer<Real3>* angularVelocities) override;
  // A sample of covariance M: sampleWaveSpace + sampleRealSpace (see above).
  void sampleSqrtMobility(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                          DeviceBuffer<Real3>* angularVelocities) override;
  // M F + c √M W (Mobility.h) with the two wave-space parts in one grid pass (above).
  void applyWithNoise(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques, real noiseAmplitude,
                      std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                      DeviceBuffer<Real3>* angularVelocities) override;
  MobilityReport report() const override { return report_; }

  const Parameters& parameters() const { return parameters_; }
  const Chosen& chosen() const { return chosen_; }

  // The parts separately (velocities overwritten), after setConfiguration.
  void applyRealSpace(const DeviceBuffer<Real3>& forces, DeviceBuffer<Real3>& velocities);
  void applyWaveSpace(const DeviceBuffer<Real3>& forces, DeviceBuffer<Real3>& velocities);
  // The Brownian parts separately (velocities overwritten): covariance M^(w), resp. M^(r). Both draw
  // from (seed, step) with their own RandomPurpose, so for one (seed, step) they are independent and
  // their sum is exactly what sampleSqrtMobility returns.
  void sampleWaveSpace(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities);
  void sampleRealSpace(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities);

  // App. A in double: the dimensionless F, G of (A1) (6πηa M^(r) = F(I - r̂r̂) + G r̂r̂) at r ≥ 0,
  // accurate at all r (r = 0 gives the self value (A4) for both).
  static void realSpaceFunctions(double r, double a, double xi, double& F, double& G);
  // Smallest r_c whose neglected real-space pairs (number density `density`, uncorrelated forces)
  // add an rms velocity error below target times the self mobility (see the .cu).
  static double realSpaceCutoff(double xi, double a, double target, double density);
  // (A4): 6πηa M_ii^(r).
  static double selfTerm(double a, double xi);
  // The error estimates are inverted at tolerance / safetyFactor (see choose()).
  static constexpr double safetyFactor = 8;
  // Smallest 2^a 3^b 5^c 7^d ≥ n.
  static int fftFriendlySize(int n);

 private:
  struct Key {
    Real3 lengths{0, 0, 0};
    bool sheared = false;
    real radius = 0, viscosity = 0;
  };
  void choose(ParticleData& particles, const Box& box, real radius);
  // r_c, k_cut, m, grid, supports, η_SE and the cost terms at splitting parameter ξ (the tolerance
  // rules above; N from particles_). Returns why it failed (empty on success).
  std::string parametersAt(double xi, double skin, const Box& box, double a, Chosen& c) const;
  void realSpace(const Real3* forces, Real3* velocities, bool add);
  // velocities = M^(w) forces (forces may be null: no force term) + noiseAmplitude √M^(w) w(seed, step).
  void waveSpace(const Real3* forces, real noiseAmplitude, std::uint64_t seed, std::uint64_t step,
                 DeviceBuffer<Real3>& velocities);
  void checkForces(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>& velocities) const;
  // The Gaussian of the wave-space split at the chosen width and per-axis support.
  TensorKernel<GaussianKernel> spreadingKernel() const;

  Parameters parameters_;
  Box box_;
  real viscosity_ = 1;
  Key key_;
  bool configured_ = false;
  Chosen chosen_;
  MobilityReport report_;
  std::unique_ptr<NeighbourList> list_;
  std::unique_ptr<FFTPlan<real>> forwardPlan_, inversePlan_;
  double tableSpacing_ = 0;
  DeviceBuffer<real> table_;  // F, G interleaved: table_[2k] = F(k dr), table_[2k+1] = G(k dr)
  DeviceBuffer<real> grid_;   // 3 real grids
  DeviceBuffer<Complex<real>> spectrum_;
  std::unique_ptr<SpreadingWorkspace> spreading_;  // the tiled spreading's scratch (utils/Spreading.h)
  DeviceBuffer<Real3> scratch_, noise_;
  std::unique_ptr<LanczosSqrt> lanczos_;
};

}  // namespace stokesian
