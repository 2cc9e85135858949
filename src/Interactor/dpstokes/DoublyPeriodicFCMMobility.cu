// DP-FCM mobility (see DoublyPeriodicFCMMobility.h; equation numbers of Hashemi et al., J. Chem.
// Phys. 158, 154101 (2023)).
#include "Interactor/dpstokes/DoublyPeriodicFCMMobility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "Interactor/PSEMobility.h"
#include "Interactor/dpstokes/ChebyshevSpreading.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/Launch.h"
#include "utils/Log.h"
#include "utils/Philox.h"

namespace stokesian {

namespace {

// The authors' degree-10 fit of the monopole c(β) = R_h/(m h) (GridAndKernelConfig.py, highest
// degree first; reading guide §3), valid for 4 ≤ β ≤ 18, where it is decreasing.
constexpr double monopoleFit[11] = {1.377360225705533e-14,  -2.780166372816629e-12, 2.448353284693753e-10,
                                    -1.237430413656322e-08, 3.979148502148348e-07,  -8.561766184042201e-06,
                                    1.272679847510219e-04,  -1.354403465648405e-03, 1.097749452611932e-02,
                                    -7.481288697153615e-02, 0.5542048130466118};
// The dipole fit c_D(β) (same source and range; decreasing on [4, 18], checked at 0.01 steps).
constexpr double dipoleFit[11] = {-4.547131634839802e-15, 9.269149081395723e-13, -8.100791156357088e-11,
                                  3.923458768903104e-09,  -1.120891440829999e-07, 1.758862781905333e-06,
                                  -6.91617984068661e-06,  -2.952983095968742e-04, 6.854380595771486e-03,
                                  -7.755569487992697e-02, 0.6862730778816093};
constexpr double betaMin = 4, betaMax = 18;

double evaluateFit(const double (&fit)[11], double beta) {
  double s = 0;
  for (double a : fit) s = s * beta + a;
  return s;
}
// β in [4, 18] with fit(β) = fit(β_table) · ratio (bisection; the fits decrease there).
double retune(const double (&fit)[11], int m, double tableBeta, double ratio) {
  const double target = evaluateFit(fit, tableBeta) * ratio;
  require(target <= evaluateFit(fit, betaMin) && target >= evaluateFit(fit, betaMax),
          "DoublyPeriodicFCMMobility: re-tuning beta for m = ", m, " and h_table/h = ", ratio,
          " leaves the range [4, 18] of the c(beta) fit");
  double lo = betaMin, hi = betaMax;  // fit decreasing: fit(lo) ≥ target ≥ fit(hi)
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (evaluateFit(fit, mid) > target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct ZOf {
  const Real3* r;
  SK_HD real operator()(int i) const { return r[i].z; }
};

// W_i (words 1–3 of the particle's stream) and, with rotations, the rotational W_{N+i} (words 4–6).
struct NormalNoise {
  std::uint64_t seed, step;
  RandomPurpose purpose;
  const int* id;
  Real3* w;
  Real3* rotational;  // nullptr: translational only
  SK_HD void operator()(int i) const {
    Philox rng(seed, step, std::uint32_t(id[i]), purpose);
    const Real4 g = rng.normal4();
    w[i] = {g.x, g.y, g.z};
    if (rotational) {
      const Real4 h = rng.normal4();
      rotational[i] = {g.w, h.x, h.y};
    }
  }
};
// out[i] = in[i] (the Lanczos result's halves to the particle arrays).
struct CopyReal3 {
  const Real3* in;
  Real3* out;
  SK_HD void operator()(int i) const { out[i] = in[i]; }
};

// The diagonal D^(1/2) of the Lanczos scaling (DoublyPeriodicFCMMobility.h): per particle the square
// roots of its Rotne–Prager–Blake self mobilities (Swan & Brady 2007) at its height, (∥, ∥, ⊥), the
// translational ones in `translational`, the rotational ones in `rotational` (nullptr: none). A slit
// multiplies the two walls' factors. Heights below R_h are clamped to R_h, where all four factors
// are still positive (1/2, 1/4, 11/16, 7/8).
struct WallSelfMobility {
  const Real3* r;
  bool bottom, top;
  real zBottom, zTop, radius, mu0, rotationalMu0;
  Real3* translational;
  Real3* rotational;
  SK_HD void operator()(int i) const {
    const real z = r[i].z;
    const real hb = z - zBottom, ht = zTop - z;
    const real sb = bottom ? radius / (hb > radius ? hb : radius) : real(0);
    const real st = top ? radius / (ht > radius ? ht : radius) : real(0);
    const auto parallel = [](real s) { return 1 - real(9.0 / 16) * s + real(1.0 / 8) * s * s * s - real(1.0 / 16) * s * s * s * s * s; };
    const auto normal = [](real s) { return 1 - real(9.0 / 8) * s + real(0.5) * s * s * s - real(1.0 / 8) * s * s * s * s * s; };
    const real tp = sqrt(mu0 * parallel(sb) * parallel(st)), tn = sqrt(mu0 * normal(sb) * normal(st));
    translational[i] = {tp, tp, tn};
    if (rotational) {
      const auto rotParallel = [](real s) { return 1 - real(5.0 / 16) * s * s * s; };
      const auto rotNormal = [](real s) { return 1 - real(1.0 / 8) * s * s * s; };
      const real rp = sqrt(rotationalMu0 * rotParallel(sb) * rotParallel(st));
      const real rn = sqrt(rotationalMu0 * rotNormal(sb) * rotNormal(st));
      rotational[i] = {rp, rp, rn};
    }
  }
};
// out_i = a_i ⊙ s_i (multiply) or a_i ⊘ s_i (divide), componentwise; out may be a.
struct ScaleComponentwise {
  const Real3* a;
  const Real3* s;
  bool divide;
  Real3* out;
  SK_HD void operator()(int i) const {
    const Real3 v = a[i], f = s[i];
    out[i] = divide ? Real3{v.x / f.x, v.y / f.y, v.z / f.z} : Real3{v.x * f.x, v.y * f.y, v.z * f.z};
  }
};

// out_i = r_i + s W_i
struct Displace {
  const Real3* r;
  const Real3* w;
  real s;
  Real3* out;
  SK_HD void operator()(int i) const { out[i] = r[i] + s * w[i]; }
};
// drift_i += c (a_i − b_i)
struct AddScaledDifference {
  const Real3* a;
  const Real3* b;
  real c;
  Real3* drift;
  SK_HD void operator()(int i) const { drift[i] = drift[i] + c * (a[i] - b[i]); }
};

// The 2^a 3^b 5^c 7^d size n ≥ m nearest to `want` in |log(n/want)| (the h closest to the table's:
// the smaller the re-tuning of β, the closer the kernel stays to its optimum; measured: m = 4 with
// β/m re-tuned from 1.785 to 1.62 triples the translational variance, test_dp_fcm_mobility).
int nearestFriendlySize(double want, int m) {
  const int up = PSEMobility::fftFriendlySize(std::max(m, int(std::ceil(want - 1e-9))));
  int down = int(std::floor(want + 1e-9));
  while (down >= m && PSEMobility::fftFriendlySize(down) != down) --down;
  if (down < m || down < 1) return up;
  return std::log(want / down) < std::log(up / want) ? down : up;
}

// Uniform velocity c · (F_net,x, F_net,y, 0) (the open geometry's net-force constant, see the header).
struct Real3Sum {
  SK_HD Real3 operator()(Real3 a, Real3 b) const { return a + b; }
};
struct ForceAt {
  const Real3* f;
  SK_HD Real3 operator()(int i) const { return f[i]; }
};
struct AddUniform {
  Real3 v;
  Real3* u;
  SK_HD void operator()(int i) const { u[i] = u[i] + v; }
};

}  // namespace

// ---- Table II and c(β) ------------------------------------------------------------------------

DoublyPeriodicFCMMobility::KernelTableRow DoublyPeriodicFCMMobility::kernelTable(int m) {
  // Table II (monopole only) with the higher-precision R_h/h of GridAndKernelConfig.py; the last
  // column is the table's %error / 100 (Eq. (57)).
  switch (m) {
    case 4: return {4, 1.785, 1.2047, 0.0037};
    case 5: return {5, 1.886, 1.3437, 0.0005};
    case 6: return {6, 1.714, 1.5539, 0.0002};
  }
  require(false, "DoublyPeriodicFCMMobility: support m = ", m, " must be 4, 5 or 6 (Table II)");
  return {};
}

double DoublyPeriodicFCMMobility::monopoleRadiusFactor(double beta) { return evaluateFit(monopoleFit, beta); }
double DoublyPeriodicFCMMobility::dipoleRadiusFactor(double beta) { return evaluateFit(dipoleFit, beta); }

double DoublyPeriodicFCMMobility::retunedBeta(int m, double targetRatio) {
  return retune(monopoleFit, m, kernelTable(m).betaOverM * m, targetRatio);
}

DoublyPeriodicFCMMobility::TorqueKernelTableRow DoublyPeriodicFCMMobility::torqueKernelTable(int m) {
  // Table I with the higher-precision constants of GridAndKernelConfig.py (guide §3); the error is
  // the larger of the monopole and dipole %error / 100.
  switch (m) {
    case 5: return {5, 1.3055, 2.2320, 1.5598, 0.0090};
    case 6: return {6, 1.3267, 2.2160, 1.7305, 0.0021};
  }
  require(false, "DoublyPeriodicFCMMobility: with torques, support m = ", m, " must be 5 or 6 (Table I)");
  return {};
}

double DoublyPeriodicFCMMobility::retunedTorqueBeta(int m, double targetRatio, bool dipole) {
  const TorqueKernelTableRow row = torqueKernelTable(m);
  return dipole ? retune(dipoleFit, m, row.dipoleBetaOverM * m, targetRatio)
                : retune(monopoleFit, m, row.monopoleBetaOverM * m, targetRatio);
}

double DoublyPeriodicFCMMobility::rfdStep() { return std::is_same_v<real, float> ? 1e-3 : 1e-5; }

// ---- Construction -----------------------------------------------------------------------------

DoublyPeriodicFCMMobility::DoublyPeriodicFCMMobility(const Parameters& p) : parameters_(p) {
  const char* who = "DoublyPeriodicFCMMobility: ";
  require(std::isfinite(p.tolerance) && p.tolerance >= 2e-4 && p.tolerance < 1, who, "tolerance = ", p.tolerance,
          " must be in [2e-4, 1) (the best ES kernel of Table II, m = 6, has %error 0.02)");
  require(p.support == 0 || (p.support >= 4 && p.support <= 6), who, "support m = ", p.support,
          " must be 4, 5, 6 or 0 (automatic)");
  require(std::isfinite(p.heightMargin) && p.heightMargin >= 1, who, "heightMargin = ", p.heightMargin,
          " must be >= 1 (kernels must not cross an open boundary)");
  require(std::isfinite(p.zResolution) && p.zResolution >= 1 && p.zResolution <= 8, who, "zResolution = ",
          p.zResolution, " must be in [1, 8]");
  require(p.lanczosTolerance > 0 && p.lanczosTolerance < 1, who, "lanczosTolerance = ", p.lanczosTolerance,
          " must be in (0, 1)");
  require(p.maxLanczosIterations >= 1, who, "maxLanczosIterations = ", p.maxLanczosIterations, " must be >= 1");
  require(!p.torques || p.support == 0 || p.support == 5 || p.support == 6, who, "with torques, support m = ",
          p.support, " must be 5, 6 or 0 (Table I)");
}
DoublyPeriodicFCMMobility::~DoublyPeriodicFCMMobility() = default;
DoublyPeriodicFCMMobility::DoublyPeriodicFCMMobility(DoublyPeriodicFCMMobility&&) noexcept = default;

// ---- Configuration ----------------------------------------------------------------------------

void DoublyPeriodicFCMMobility::setConfiguration(ParticleData& particles, const SimulationState& state) {
  const char* who = "DoublyPeriodicFCMMobility: ";
  const Box& box = state.box;
  require(box.isPeriodic(0) && box.isPeriodic(1) && !box.isPeriodic(2), who,
          "needs a box periodic in x and y and not in z (Box::periodicXY, optionally .bottomWall or .slit), got ",
          box.describe());
  require(!box.isSheared(), who, "Lees-Edwards (sheared) boxes are not supported, got ", box.describe());
  require(!box.hasTopWall() || box.hasBottomWall(), who,
          "a top wall alone is not supported (use a bottom wall or a slit), got ", box.describe());
  require(std::isfinite(double(state.viscosity)) && state.viscosity > 0, who, "viscosity = ", state.viscosity,
          " must be positive");
  const int n = particles.size();
  require(n > 0, who, "no particles");
  const Stream& stream = particles.system().stream();
  const real amin = particles.minRadius(), amax = particles.maxRadius();
  require(amax - amin <= real(1e-6) * amax, who, "needs equal radii (the grid spacing follows R_h); got radii from ",
          amin, " to ", amax);
  const ZOf z{particles.positions().data()};
  const real zmin = algorithms::transformReduce(n, z, real(std::numeric_limits<real>::max()), algorithms::Minimum{}, stream);
  const real zmax = algorithms::transformReduce(n, z, real(-std::numeric_limits<real>::max()), algorithms::Maximum{}, stream);
  const auto offender = [&](bool below, real limit) {
    const std::vector<Real3> r = particles.getPositions();
    const std::vector<int> ids = particles.ids().toHost();
    for (int i = 0; i < n; ++i)
      if (below ? r[i].z < limit : r[i].z > limit) return ids[i];
    return -1;
  };
  require(std::isfinite(double(zmin)) && std::isfinite(double(zmax)), who, "non-finite particle height");
  if (box.hasBottomWall())
    require(zmin >= box.zBottom(), who, "particle ", offender(true, box.zBottom()), " at z = ", zmin,
            " is below the bottom wall at z = ", box.zBottom());
  if (box.hasTopWall())
    require(zmax <= box.zTop(), who, "particle ", offender(false, box.zTop()), " at z = ", zmax,
            " is above the top wall at z = ", box.zTop());

  const DPGeometry geometry =
      box.hasTopWall() ? DPGeometry::slit : (box.hasBottomWall() ? DPGeometry::bottomWall : DPGeometry::open);
  const Real3 L = box.lengths();
  const bool same = configured_ && particles_ == &particles && chosen_.geometry == geometry &&
                    L.x == box_.lengths().x && L.y == box_.lengths().y && double(amax) == chosen_.radius &&
                    state.viscosity == viscosity_ && box.zBottom() == box_.zBottom() && box.zTop() == box_.zTop();
  // Kernels must not cross an open boundary (footnote 44): keep the grid while they fit.
  const double alpha = chosen_.alpha, top = chosen_.z0 + chosen_.height;
  const bool fits = geometry == DPGeometry::slit ||
                    (zmax + alpha <= top && (geometry == DPGeometry::bottomWall || zmin - alpha >= chosen_.z0));
  viscosity_ = state.viscosity;
  box_ = box;
  particles_ = &particles;
  if (!same || !fits) build(particles, box, amax, zmin, zmax);
  configured_ = true;
}

void DoublyPeriodicFCMMobility::build(ParticleData& particles, const Box& box, real radius, double zLow,
                                      double zHigh) {
  const Parameters& p = parameters_;
  Chosen c;
  c.geometry = box.hasTopWall() ? DPGeometry::slit : (box.hasBottomWall() ? DPGeometry::bottomWall : DPGeometry::open);
  c.radius = radius;
  c.torques = p.torques;
  int m = p.support;
  if (m == 0) {
    m = 6;
    for (int q = 6; q >= (p.torques ? 5 : 4); --q)
      if ((p.torques ? torqueKernelTable(q).invarianceError : kernelTable(q).invarianceError) <= p.tolerance) m = q;
  }
  // Translation only: Table II; with torques: Table I (one R_h/h for monopole and dipole).
  const KernelTableRow row =
      p.torques ? KernelTableRow{m, torqueKernelTable(m).monopoleBetaOverM, torqueKernelTable(m).radiusOverH,
                                 torqueKernelTable(m).invarianceError}
                : kernelTable(m);
  c.support = m;
  c.tableInvarianceError = row.invarianceError;
  c.tableSpacing = radius / row.radiusOverH;
  const Real3 L = box.lengths();
  const int nx = nearestFriendlySize(L.x / c.tableSpacing, m), ny = nearestFriendlySize(L.y / c.tableSpacing, m);
  const double hx = L.x / nx, hy = L.y / ny;
  if (p.torques) {
    c.betaX = retunedTorqueBeta(m, c.tableSpacing / hx, false);
    c.betaY = retunedTorqueBeta(m, c.tableSpacing / hy, false);
    c.dipoleBetaX = retunedTorqueBeta(m, c.tableSpacing / hx, true);
    c.dipoleBetaY = retunedTorqueBeta(m, c.tableSpacing / hy, true);
  } else {
    c.betaX = retunedBeta(m, c.tableSpacing / hx);
    c.betaY = retunedBeta(m, c.tableSpacing / hy);
  }
  c.alpha = 0.5 * m * hx;
  // z extent (header, step 3).
  const double margin = p.heightMargin * c.alpha;
  if (c.geometry == DPGeometry::slit) {
    c.z0 = box.zBottom();
    c.height = box.zTop() - box.zBottom();
  } else if (c.geometry == DPGeometry::bottomWall) {
    c.z0 = box.zBottom();
    c.height = std::max(zHigh - c.z0, 0.0) + margin;
  } else {
    c.z0 = zLow - margin;
    c.height = zHigh - zLow + 2 * margin;
  }
  const double ratio = std::min(1.0, hx / (p.zResolution * 0.5 * c.height));
  const int nz = PSEMobility::fftFriendlySize(std::max(2, int(std::ceil(pi / std::asin(ratio) - 1e-9)))) + 1;
  c.grid = {nx, ny, nz};
  c.spacing = {real(hx), real(hy), real(0.5 * c.height * std::sin(pi / (nz - 1)))};
  chosen_ = c;
  log(LogLevel::Info, "DoublyPeriodicFCMMobility: geometry ", toString(c.geometry), ", R_h = ", c.radius, ", m = ", m,
      " (Table II %error ", 100 * row.invarianceError, "), h_table = R_h/", row.radiusOverH, " = ", c.tableSpacing,
      "; grid ", nx, " x ", ny, " x ", nz, " (h = ", hx, ", ", hy, "; FFT-friendly, <= h_table), beta/m retuned from ",
      row.betaOverM, " to ", c.betaX / m, ", ", c.betaY / m, " to keep R_h; z in [", c.z0, ", ", c.z0 + c.height,
      "], alpha = ", c.alpha,
      c.torques ? "; torques: Table I, dipole beta/m " : "", c.torques ? c.dipoleBetaX / m : 0.0,
      c.torques ? ", " : "", c.torques ? c.dipoleBetaY / m : 0.0);

  kernel_ = {ESKernel(m, real(c.betaX), real(hx)), ESKernel(m, real(c.betaY), real(hy)),
             ESKernel(m, real(c.betaX), real(hx))};
  if (c.torques)
    dipole_ = std::make_unique<DipoleKernel>(DipoleKernel::of(
        {ESKernel(m, real(c.dipoleBetaX), real(hx)), ESKernel(m, real(c.dipoleBetaY), real(hy)),
         ESKernel(m, real(c.dipoleBetaX), real(hx))}));
  std::vector<real> zs(nz), ws(nz);
  const std::vector<double> w = clenshawCurtisWeights(nz, c.height);
  for (int k = 0; k < nz; ++k) {
    zs[k] = real(c.z0 + chebyshevNode(k, nz, c.height));
    ws[k] = real(w[k]);
  }
  nodeZ_.copyFromHost(zs);
  weights_.copyFromHost(ws);
  DoublyPeriodicStokesSolver::Parameters sp;
  sp.nx = nx;
  sp.ny = ny;
  sp.nz = nz;
  sp.Lx = L.x;
  sp.Ly = L.y;
  sp.H = real(c.height);
  sp.viscosity = viscosity_;
  sp.geometry = c.geometry;
  solver_ = std::make_unique<DoublyPeriodicStokesSolver>(sp, particles.system().stream());
  force_.resize(3 * solver_->points());
  velocity_.resize(3 * solver_->points());
}

// ---- Products ----------------------------------------------------------------------------------

void DoublyPeriodicFCMMobility::applyAt(const Real3* positions, const Real3* forces, const Real3* torques,
                                        Real3* velocities, Real3* angularVelocities) {
  const Chosen& c = chosen_;
  const Stream& stream = particles_->system().stream();
  ChebyshevGrid g;
  g.nx = c.grid.x;
  g.ny = c.grid.y;
  g.nz = c.grid.z;
  g.Lx = box_.lengths().x;
  g.Ly = box_.lengths().y;
  g.z0 = real(c.z0);
  g.H = real(c.height);
  g.imageBottom = c.geometry != DPGeometry::open;
  g.imageTop = c.geometry == DPGeometry::slit;
  g.nodeZ = nodeZ_.data();
  g.weights = weights_.data();
  force_.fillZero(stream);
  spreadChebyshev(g, kernel_, positions, forces, particles_->size(), force_.data(), stream);  // S, (7), (9)
  if (torques) spreadTorquesChebyshev(g, *dipole_, positions, torques, particles_->size(), force_.data(), stream);
  solver_->solve(force_.data(), velocity_.data());                                           // L, Sec. III
  interpolateChebyshev(g, kernel_, velocity_.data(), positions, particles_->size(), velocities, stream);  // J, (10)
  if (angularVelocities)  // J_Ω, (11)
    interpolateRotationChebyshev(g, *dipole_, velocity_.data(), positions, particles_->size(), angularVelocities,
                                 stream);
  if (c.geometry == DPGeometry::open) {
    const int n = particles_->size();
    const Real3 net = algorithms::transformReduce(n, ForceAt{forces}, Real3{0, 0, 0}, Real3Sum{}, stream);
    const double s = c.height / (2 * double(viscosity_) * box_.lengths().x * box_.lengths().y);
    parallelFor(n, AddUniform{{real(s * net.x), real(s * net.y), 0}, velocities}, stream);
  }
}

void DoublyPeriodicFCMMobility::apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                                      DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities) {
  require(configured_, "DoublyPeriodicFCMMobility::apply before setConfiguration");
  const int n = particles_->size();
  require(int(forces.size()) == n, "DoublyPeriodicFCMMobility: ", forces.size(), " forces for ", n, " particles");
  require(&forces != &velocities, "DoublyPeriodicFCMMobility: velocities must not be the forces array");
  const bool rot = parameters_.torques;
  if (rot && torques) {
    require(int(torques->size()) == n, "DoublyPeriodicFCMMobility: ", torques->size(), " torques for ", n,
            " particles");
    require(torques != &velocities && torques != angularVelocities,
            "DoublyPeriodicFCMMobility: outputs must not be the torques array");
  }
  if (rot && angularVelocities)
    require(angularVelocities != &forces && angularVelocities != &velocities,
            "DoublyPeriodicFCMMobility: angularVelocities must not alias forces or velocities");
  velocities.resize(n);
  if (rot && angularVelocities) angularVelocities->resize(n);
  applyAt(particles_->positions().data(), forces.data(), rot && torques ? torques->data() : nullptr, velocities.data(),
          rot && angularVelocities ? angularVelocities->data() : nullptr);
}

void DoublyPeriodicFCMMobility::sampleSqrtMobility(std::uint64_t seed, std::uint64_t step,
                                                   DeviceBuffer<Real3>& velocities,
                                                   DeviceBuffer<Real3>* angularVelocities) {
  require(configured_, "DoublyPeriodicFCMMobility::sampleSqrtMobility before setConfiguration");
  require(&velocities != &noise_, "DoublyPeriodicFCMMobility: bad output buffer");
  ParticleData& p = *particles_;
  const int n = p.size();
  const Stream& stream = p.system().stream();
  // With rotations, the 6N sample of [U; Ω] (Krylov vectors [F; τ] → [U; Ω], N Real3 each).
  const bool rot = parameters_.torques && angularVelocities != nullptr;
  require(!rot || (angularVelocities != &velocities && angularVelocities != &noise_),
          "DoublyPeriodicFCMMobility: bad angular-velocity output buffer");
  const int blocks = rot ? 2 : 1;
  if (!lanczos_ || lanczos_->size() != 3 * blocks * n) {
    LanczosSqrt::Parameters lp;
    lp.tolerance = real(std::max(parameters_.lanczosTolerance, 20.0 * std::numeric_limits<real>::epsilon()));
    lp.maxIterations = parameters_.maxLanczosIterations;
    lanczos_ = std::make_unique<LanczosSqrt>(3 * blocks * n, lp, stream);
  }
  noise_.resize(std::size_t(blocks) * n);
  velocities.resize(n);
  parallelFor(n,
              NormalNoise{seed, step, RandomPurpose::MobilityNoise, p.ids().data(), noise_.data(),
                          rot ? noise_.data() + n : nullptr},
              stream);
  const Real3* positions = p.positions().data();
  const int dofs = blocks * n;  // Real3 entries of a Krylov vector
  const bool scaled = parameters_.scaleLanczosBySelfMobility;
  if (scaled) {
    lanczosScale_.resize(dofs);
    scaledInput_.resize(dofs);
    const double a = chosen_.radius, mu0 = 1 / (6 * pi * double(viscosity_) * a);
    parallelFor(n,
                WallSelfMobility{positions, box_.hasBottomWall(), box_.hasTopWall(), real(box_.zBottom()),
                                 real(box_.zTop()), real(a), real(mu0), real(mu0 * 0.75 / (a * a)),
                                 lanczosScale_.data(), rot ? lanczosScale_.data() + n : nullptr},
                stream);
  }
  // Real3 is three contiguous reals: the Krylov vectors alias the particle arrays. Scaled: the
  // matvec is D^(-1/2) M D^(-1/2) (header).
  const auto matvec = [this, positions, rot, n, dofs, scaled, &stream](const real* in, real* out) {
    const Real3* a = reinterpret_cast<const Real3*>(in);
    Real3* b = reinterpret_cast<Real3*>(out);
    if (scaled) {
      parallelFor(dofs, ScaleComponentwise{a, lanczosScale_.data(), true, scaledInput_.data()}, stream);
      a = scaledInput_.data();
    }
    applyAt(positions, a, rot ? a + n : nullptr, b, rot ? b + n : nullptr);
    if (scaled) parallelFor(dofs, ScaleComponentwise{b, lanczosScale_.data(), true, b}, stream);
  };
  Real3* sample = velocities.data();
  if (rot) {
    sample_.resize(2 * std::size_t(n));
    sample = sample_.data();
  }
  const LanczosSqrt::Result r =
      lanczos_->compute(matvec, reinterpret_cast<const real*>(noise_.data()), reinterpret_cast<real*>(sample));
  if (scaled) parallelFor(dofs, ScaleComponentwise{sample, lanczosScale_.data(), false, sample}, stream);
  if (rot) {
    angularVelocities->resize(n);
    parallelFor(n, CopyReal3{sample_.data(), velocities.data()}, stream);
    parallelFor(n, CopyReal3{sample_.data() + n, angularVelocities->data()}, stream);
  }
  report_.lanczosIterations = r.iterations;
  report_.lanczosRelativeChange = r.relativeChange;
  report_.tolerance = parameters_.lanczosTolerance;
}

void DoublyPeriodicFCMMobility::addDivergence(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& drift,
                                              DeviceBuffer<Real3>* angularDrift) {
  require(configured_, "DoublyPeriodicFCMMobility::addDivergence before setConfiguration");
  ParticleData& p = *particles_;
  const int n = p.size();
  require(int(drift.size()) == n, "DoublyPeriodicFCMMobility::addDivergence: drift has ", drift.size(),
          " entries for ", n, " particles");
  const bool rot = parameters_.torques && angularDrift != nullptr;
  if (rot) {
    require(int(angularDrift->size()) == n, "DoublyPeriodicFCMMobility::addDivergence: angularDrift has ",
            angularDrift->size(), " entries for ", n, " particles");
    require(angularDrift != &drift, "DoublyPeriodicFCMMobility::addDivergence: angularDrift must not be drift");
  }
  const Stream& stream = p.system().stream();
  noise_.resize(n);
  shifted_.resize(n);
  scratch_.resize((rot ? 4 : 2) * std::size_t(n));
  parallelFor(n, NormalNoise{seed, step, RandomPurpose::MobilityDivergence, p.ids().data(), noise_.data(), nullptr},
              stream);
  const real delta = real(rfdStep() * chosen_.radius);
  Real3* plus = scratch_.data();
  Real3* minus = scratch_.data() + n;
  Real3* plusAngular = rot ? scratch_.data() + 2 * std::size_t(n) : nullptr;
  Real3* minusAngular = rot ? scratch_.data() + 3 * std::size_t(n) : nullptr;
  // The displaced heights stay within the grid: |δW/2| ≪ the open-boundary margin (≥ α), and a
  // kernel reaching below a wall is folded by its image like any other (φ^W of ChebyshevSpreading.h).
  // The torques are zero: [U; Ω] = M [W; 0], W on the translational dofs only.
  parallelFor(n, Displace{p.positions().data(), noise_.data(), real(0.5) * delta, shifted_.data()}, stream);
  applyAt(shifted_.data(), noise_.data(), nullptr, plus, plusAngular);
  parallelFor(n, Displace{p.positions().data(), noise_.data(), real(-0.5) * delta, shifted_.data()}, stream);
  applyAt(shifted_.data(), noise_.data(), nullptr, minus, minusAngular);
  parallelFor(n, AddScaledDifference{plus, minus, real(1) / delta, drift.data()}, stream);
  if (rot) parallelFor(n, AddScaledDifference{plusAngular, minusAngular, real(1) / delta, angularDrift->data()}, stream);
}

void DoublyPeriodicFCMMobility::applyWithNoiseAndDrift(const DeviceBuffer<Real3>& forces,
                                                       const DeviceBuffer<Real3>* torques, real noiseAmplitude,
                                                       real driftScale, std::uint64_t seed, std::uint64_t step,
                                                       DeviceBuffer<Real3>& velocities,
                                                       DeviceBuffer<Real3>* angularVelocities) {
  if (driftScale == 0) return applyWithNoise(forces, torques, noiseAmplitude, seed, step, velocities, angularVelocities);
  require(configured_, "DoublyPeriodicFCMMobility::applyWithNoiseAndDrift before setConfiguration");
  ParticleData& p = *particles_;
  const int n = p.size();
  require(int(forces.size()) == n, "DoublyPeriodicFCMMobility::applyWithNoiseAndDrift: ", forces.size(),
          " forces for ", n, " particles");
  const Stream& stream = p.system().stream();
  const bool rot = parameters_.torques && angularVelocities != nullptr;
  // W̃ is addDivergence's (RandomPurpose::MobilityDivergence), independent of the sample's W.
  rfdNoise_.resize(n);
  shifted_.resize(n);
  scratch_.resize((rot ? 2 : 1) * std::size_t(n));
  parallelFor(n, NormalNoise{seed, step, RandomPurpose::MobilityDivergence, p.ids().data(), rfdNoise_.data(), nullptr},
              stream);
  const real delta = real(rfdStep() * chosen_.radius), c = driftScale / delta;
  // M(q) [F − (kT/δ) W̃; τ] + noise, then + (kT/δ) M(q + δW̃) [W̃; 0] (header).
  combinedForces_.copyFrom(forces, stream);
  algorithms::addScaled(combinedForces_.data(), rfdNoise_.data(), -c, n, stream);
  applyWithNoise(combinedForces_, torques, noiseAmplitude, seed, step, velocities, angularVelocities);
  Real3* plus = scratch_.data();
  Real3* plusAngular = rot ? scratch_.data() + n : nullptr;
  parallelFor(n, Displace{p.positions().data(), rfdNoise_.data(), delta, shifted_.data()}, stream);
  applyAt(shifted_.data(), rfdNoise_.data(), nullptr, plus, plusAngular);
  algorithms::addScaled(velocities.data(), plus, c, n, stream);
  if (rot) algorithms::addScaled(angularVelocities->data(), plusAngular, c, n, stream);
}

}  // namespace stokesian
