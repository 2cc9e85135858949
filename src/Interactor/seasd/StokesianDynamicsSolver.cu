#include "Interactor/seasd/StokesianDynamicsSolver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "Interactor/GrandMobility.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/BlockIncompleteCholesky.h"
#include "utils/Error.h"
#include "utils/GMRES.h"
#include "utils/Launch.h"
#include "utils/Log.h"

namespace stokesian {

namespace {

// In-place Gauss–Jordan inverse of the 6x6 row-major a with partial pivoting; false when a pivot
// vanishes relative to the matrix scale (singular to rounding).
SK_HD bool invert6(double* a) {
  double scale = 0;
  for (int k = 0; k < 36; ++k) scale = fmax(scale, fabs(a[k]));
  int column[6];
  for (int k = 0; k < 6; ++k) {
    int p = k;
    for (int r = k + 1; r < 6; ++r)
      if (fabs(a[r * 6 + k]) > fabs(a[p * 6 + k])) p = r;
    if (!(fabs(a[p * 6 + k]) > 1e-14 * scale)) return false;
    column[k] = p;
    if (p != k)
      for (int c = 0; c < 6; ++c) {
        const double t = a[k * 6 + c];
        a[k * 6 + c] = a[p * 6 + c];
        a[p * 6 + c] = t;
      }
    const double inverse = 1 / a[k * 6 + k];
    a[k * 6 + k] = 1;
    for (int c = 0; c < 6; ++c) a[k * 6 + c] *= inverse;
    for (int r = 0; r < 6; ++r) {
      if (r == k) continue;
      const double f = a[r * 6 + k];
      a[r * 6 + k] = 0;
      for (int c = 0; c < 6; ++c) a[r * 6 + c] -= f * a[k * 6 + c];
    }
  }
  // Undo the row swaps as column swaps, last first.
  for (int k = 5; k >= 0; --k)
    if (column[k] != k)
      for (int r = 0; r < 6; ++r) {
        const double t = a[r * 6 + k];
        a[r * 6 + k] = a[r * 6 + column[k]];
        a[r * 6 + column[k]] = t;
      }
  return true;
}

// Per sphere: (R̃_ii)⁻¹ = (R^nf_FU,ii + λI)⁻¹ and the block of the approximate 𝔐̃ of Eq. (59),
// (I - λm) (R̃_ii)⁻¹ + m with m = diag(1/6πηa I, 1/8πηa³ I), inverted; its stresslet part 20πηa³/3.
// failed[i] = 1 (near-field block) or 2 (preconditioner block) when singular, else 0.
struct DiagonalBlocks {
  lubrication::NearFieldMatrixView m;
  const real* radius;
  double lambda, eta;
  double* nearInverse;
  double* outerInverse;
  int* failed;

  SK_HD void operator()(int i) const {
    double r[36] = {};
    for (int k = m.rowStart[i]; k < m.rowStart[i + 1]; ++k)
      if (m.column[k] == i)
        for (int e = 0; e < 36; ++e) r[e] = m.fu[std::int64_t(k) * 36 + e];
    for (int d = 0; d < 6; ++d) r[7 * d] += lambda;
    failed[i] = 0;
    if (!invert6(r)) {
      failed[i] = 1;
      return;
    }
    for (int e = 0; e < 36; ++e) nearInverse[36 * std::int64_t(i) + e] = r[e];
    const double a = radius[i];
    const double mt = 1 / (6 * pi * eta * a), mr = 1 / (8 * pi * eta * a * a * a);
    double b[36];
    for (int row = 0; row < 6; ++row) {
      const double mobility = row < 3 ? mt : mr;
      for (int c = 0; c < 6; ++c) b[row * 6 + c] = (1 - lambda * mobility) * r[row * 6 + c] + (row == c ? mobility : 0);
    }
    if (!invert6(b)) {
      failed[i] = 2;
      return;
    }
    for (int e = 0; e < 36; ++e) outerInverse[36 * std::int64_t(i) + e] = b[e];
  }
};

// The 6 force-torque (or velocity) entries of sphere i in segment layout [F (3N) | T (3N)].
SK_HD int ftIndex(int n, int i, int c) { return c < 3 ? 3 * i + c : 3 * n + 3 * i + (c - 3); }

struct SegmentsToInterleaved {  // out[6i + c] = in[ftIndex(i, c)], real -> double
  const real* in;
  double* out;
  int n;
  SK_HD void operator()(int i) const {
    for (int c = 0; c < 6; ++c) out[6 * std::int64_t(i) + c] = double(in[ftIndex(n, i, c)]);
  }
};

// out[ftIndex(i, c)] = sign·in[6i + c] + shift·x[ftIndex(i, c)] (x may be null), double -> real.
struct InterleavedToSegments {
  const double* in;
  const real* x;
  double sign, shift;
  real* out;
  int n;
  SK_HD void operator()(int i) const {
    for (int c = 0; c < 6; ++c) {
      const int s = ftIndex(n, i, c);
      out[s] = real(sign * in[6 * std::int64_t(i) + c] + (x ? shift * double(x[s]) : 0.0));
    }
  }
};

// out = blocks_i · in per sphere on the [F | T] segments (6x6 blocks, row-major), and, when
// stressletScale is non-null, out_S = stressletScale_i in_S on the stresslet segment.
struct BlockDiagonalApply {
  const double* blocks;
  const double* stressletScale;
  const real* in;
  real* out;
  int n;
  SK_HD void operator()(int i) const {
    double v[6];
    for (int c = 0; c < 6; ++c) v[c] = in[ftIndex(n, i, c)];
    for (int row = 0; row < 6; ++row) {
      double sum = 0;
      for (int c = 0; c < 6; ++c) sum += blocks[36 * std::int64_t(i) + 6 * row + c] * v[c];
      out[ftIndex(n, i, row)] = real(sum);
    }
    if (stressletScale)
      for (int c = 0; c < 5; ++c) out[6 * n + 5 * i + c] = real(stressletScale[i] * double(in[6 * n + 5 * i + c]));
  }
};

struct StressletDiagonal {  // s_i = 20πηa³/3, the inverse of the isolated 3/(20πηa³)
  const real* radius;
  double eta;
  double* scale;
  SK_HD void operator()(int i) const {
    const double a = radius[i];
    scale[i] = 20 * pi * eta * a * a * a / 3;
  }
};

struct UniformStrain {  // x_E = -E∞ on every sphere (5 doubles each)
  double e0, e1, e2, e3, e4;
  double* xE;
  SK_HD void operator()(int i) const {
    double* x = xE + 5 * std::int64_t(i);
    x[0] = -e0, x[1] = -e1, x[2] = -e2, x[3] = -e3, x[4] = -e4;
  }
};

// G = F^P - R^nf_FE x_E in segment layout, from the forces, torques and R_FE x_E (interleaved).
struct ForcingG {
  const Real3* force;
  const Real3* torque;
  const double* feTimesXE;
  real* g;
  int n;
  SK_HD void operator()(int i) const {
    const double f[6] = {force[i].x, force[i].y, force[i].z, torque[i].x, torque[i].y, torque[i].z};
    for (int c = 0; c < 6; ++c) g[ftIndex(n, i, c)] = real(f[c] - feTimesXE[6 * std::int64_t(i) + c]);
  }
};

// The right-hand side of Eq. (57) from z = R̃⁻¹G (in [F | T]) and Mz = 𝔐 [z; 0]:
// rhs = [z; 0] - λ Mz + [0; x_E] - q, q = 𝔐_s s_iso the source flows of an imposed expansion
// (null: none).
struct RightHandSide {
  const real* z;
  const real* mz;
  const double* xE;
  const real* sourceRows;
  double lambda;
  real* rhs;
  int n;
  SK_HD void operator()(int k) const {
    const double zk = k < 6 * n ? double(z[k]) : 0.0;
    const double e = k < 6 * n ? 0.0 : xE[k - 6 * n];
    const double q = sourceRows ? double(sourceRows[k]) : 0.0;
    rhs[k] = real(zk - lambda * double(mz[k]) + e - q);
  }
};

// x_C = -E_c on every sphere, and the isolated pressure moments s_iso = (16/3)πηa³ x_C (Eq. (28)'s
// first term, on the fluid).
struct UniformExpansion {
  double expansionRate, eta;
  const real* radius;
  double* xC;
  real* isolatedMoment;
  SK_HD void operator()(int i) const {
    const double a = radius[i];
    xC[i] = -expansionRate;
    isolatedMoment[i] = real(-16.0 / 3 * pi * eta * a * a * a * expansionRate);
  }
};

struct ShiftedCopy {  // w = y - λ [z; 0] on 11N (z on the first 6N; λ of either sign)
  const real* y;
  const real* z;
  real lambda;
  real* w;
  int n;
  SK_HD void operator()(int k) const { w[k] = k < 6 * n ? y[k] - lambda * z[k] : y[k]; }
};

struct Difference {  // d = a - b on the first 6N entries
  const real* a;
  const real* b;
  real* d;
  SK_HD void operator()(int k) const { d[k] = a[k] - b[k]; }
};

struct Outputs {  // velocities from x, stresslets S^ff + the near-field part
  const real* x;
  const real* y;
  const double* nearStresslet;
  Real3* velocity;
  Real3* angularVelocity;
  real* stresslet;
  int n;
  SK_HD void operator()(int i) const {
    velocity[i] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
    angularVelocity[i] = {x[3 * n + 3 * i], x[3 * n + 3 * i + 1], x[3 * n + 3 * i + 2]};
    for (int c = 0; c < 5; ++c)
      stresslet[5 * i + c] = real(double(y[6 * n + 5 * i + c]) + nearStresslet[5 * std::int64_t(i) + c]);
  }
};

struct AddNearFieldPressure {  // s = 4πa³p'^ff + S^P,nf (+ s_iso when given)
  const double* nearPressure;
  const real* isolatedMoment;
  real* pressureMoment;
  SK_HD void operator()(int i) const {
    const double iso = isolatedMoment ? double(isolatedMoment[i]) : 0.0;
    pressureMoment[i] = real(double(pressureMoment[i]) + nearPressure[i] + iso);
  }
};

struct FirstFailure {  // i where failed[i] != 0, else `none`
  const int* failed;
  int none;
  SK_HD int operator()(int i) const { return failed[i] != 0 ? i : none; }
};

}  // namespace

StokesianDynamicsSolver::StokesianDynamicsSolver(ParticleData& particles, const Parameters& parameters)
    : particles_(&particles), parameters_(parameters) {
  const Parameters& p = parameters_;
  require(p.tolerance > 0 && p.tolerance < 1, "StokesianDynamicsSolver: tolerance must be in (0, 1), got ", p.tolerance);
  require(p.innerTolerance >= 0 && p.innerTolerance < 1,
          "StokesianDynamicsSolver: innerTolerance must be in [0, 1) (0: tolerance / 10), got ", p.innerTolerance);
  require(p.lambda >= 0 && std::isfinite(p.lambda), "StokesianDynamicsSolver: lambda must be >= 0 (0: 6 pi eta a_min), got ",
          p.lambda);
  // The inner solves run at a tenth of the outer tolerance by default; GMRES cannot go below 10 ε.
  const double floor = 10 * double(std::numeric_limits<real>::epsilon());
  innerTolerance_ = p.innerTolerance > 0 ? p.innerTolerance : p.tolerance / 10;
  require(p.tolerance >= floor && innerTolerance_ >= floor, "StokesianDynamicsSolver: tolerance ", p.tolerance,
          " (inner tolerance ", innerTolerance_, ") is impossible in ", sizeof(real) == 4 ? "float" : "double",
          ": both must be at least ", floor);
  require(p.restart >= 1, "StokesianDynamicsSolver: restart must be >= 1, got ", p.restart);
  require(p.maxIterations >= 1 && p.maxInnerIterations >= 1, "StokesianDynamicsSolver: iteration limits must be >= 1, got ",
          p.maxIterations, " and ", p.maxInnerIterations);
  const bool incomplete = p.innerPreconditioner == InnerPreconditioner::incompleteCholesky ||
                          p.innerPreconditioner == InnerPreconditioner::incompleteCholeskyMulticolour;
  require(p.innerPreconditioner == InnerPreconditioner::blockJacobi || incomplete,
          "StokesianDynamicsSolver: unknown innerPreconditioner ", int(p.innerPreconditioner));
  if (incomplete) {
    require(p.incompleteCholeskyShift > 0 && p.incompleteCholeskyShift <= 1e3,
            "StokesianDynamicsSolver: incompleteCholeskyShift must be in (0, 1e3], got ", p.incompleteCholeskyShift);
    BlockIncompleteCholesky::Parameters ic;
    ic.firstShift = p.incompleteCholeskyShift;
    if (p.innerPreconditioner == InnerPreconditioner::incompleteCholeskyMulticolour)
      ic.ordering = BlockIncompleteCholesky::Ordering::multicolour;
    incompleteCholesky_ = std::make_unique<BlockIncompleteCholesky>(ic, particles.system().stream());
  }
}

StokesianDynamicsSolver::~StokesianDynamicsSolver() = default;
StokesianDynamicsSolver::StokesianDynamicsSolver(StokesianDynamicsSolver&&) noexcept = default;

void StokesianDynamicsSolver::prepare(const NearFieldResistance& nearField, double viscosity, Result& result) {
  ParticleData& p = *particles_;
  const int n = p.size();
  const Stream& stream = p.system().stream();
  lambda_ = parameters_.lambda > 0 ? parameters_.lambda : 6 * pi * viscosity * double(p.minRadius());
  if (!outer_ || outer_->size() != 11 * n) {
    FlexibleGMRES::Parameters op;
    op.tolerance = real(parameters_.tolerance);
    op.restart = parameters_.restart;
    op.maxIterations = parameters_.maxIterations;
    outer_ = std::make_unique<FlexibleGMRES>(11 * n, op, stream);
    FlexibleGMRES::Parameters ip = op;
    ip.tolerance = real(innerTolerance_);
    ip.maxIterations = parameters_.maxInnerIterations;
    inner_ = std::make_unique<FlexibleGMRES>(6 * n, ip, stream);
    nearDiagonalInverse_.resize(36 * std::size_t(n));
    outerBlockInverse_.resize(37 * std::size_t(n));
    uw_.resize(6 * std::size_t(n)), ft_.resize(6 * std::size_t(n));
    se_.resize(5 * std::size_t(n)), xE_.resize(5 * std::size_t(n));
    rhs_.resize(11 * std::size_t(n)), y_.resize(11 * std::size_t(n)), work_.resize(11 * std::size_t(n));
    work2_.resize(11 * std::size_t(n)), g_.resize(6 * std::size_t(n));
  }
  failed_.resize(std::size_t(n));
  parallelFor(n,
              DiagonalBlocks{nearField.view(), p.radii().data(), lambda_, viscosity, nearDiagonalInverse_.data(),
                             outerBlockInverse_.data(), failed_.data()},
              stream);
  parallelFor(n, StressletDiagonal{p.radii().data(), viscosity, outerBlockInverse_.data() + 36 * std::size_t(n)}, stream);
  const int i = algorithms::transformReduce(n, FirstFailure{failed_.data(), n}, n, algorithms::Minimum{}, stream);
  if (i < n) {
    const int kind = failed_.toHost()[i];
    require(false, "StokesianDynamicsSolver: the ", kind == 1 ? "near-field block R^nf_ii + lambda I" : "preconditioner block",
            " of particle ", p.ids().toHost()[i], " is singular (lambda = ", lambda_, ")");
  }
  const FactorKey key{nearField.assemblyId(), lambda_};
  if (incompleteCholesky_ && !(key == factorKey_)) {
    // The factor of this configuration's R̃ = R^nf_FU + λI (its block rows are the storage order),
    // kept while the same assembly is solved again (SEASD's deterministic and first Brownian
    // solves share X⁰).
    const lubrication::NearFieldMatrixView m = nearField.view();
    const BlockSparseMatrix6View fu{n, m.rowStart, m.column, m.fu};
    try {
      result.incompleteCholeskyShift = incompleteCholesky_->factorize(fu, lambda_).shift;
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(detail::concat("StokesianDynamicsSolver: R^nf_FU + lambda I (lambda = ", lambda_,
                                           "; block row = particle storage index): ", e.what()));
    } catch (const ConvergenceError& e) {
      throw ConvergenceError(detail::concat("StokesianDynamicsSolver: R^nf_FU + lambda I (lambda = ", lambda_,
                                            "; block row = particle storage index): ", e.what()));
    }
    if (result.incompleteCholeskyShift > 0)
      log(LogLevel::Debug, "StokesianDynamicsSolver: IC0 of R^nf_FU + lambda I broke down; factorised with lambda_IC = ",
          result.incompleteCholeskyShift);
    factorKey_ = key;
    factorShift_ = result.incompleteCholeskyShift;
  } else if (incompleteCholesky_) {
    result.incompleteCholeskyShift = factorShift_;
  }
}

void StokesianDynamicsSolver::solveNearField(const NearFieldResistance& nearField, const real* b, real* x,
                                             double tolerance, Result& result) {
  const int n = particles_->size();
  const Stream& stream = particles_->system().stream();
  const FlexibleGMRES::Operator matvec = [&, n](const real* in, real* out) {
    parallelFor(n, SegmentsToInterleaved{in, uw_.data(), n}, stream);
    nearField.apply(uw_.data(), nullptr, ft_.data(), nullptr);
    parallelFor(n, InterleavedToSegments{ft_.data(), in, 1.0, lambda_, out, n}, stream);
  };
  FlexibleGMRES::Operator preconditioner;
  if (incompleteCholesky_)
    // uw_ and ft_ are free here: the matvec, which also uses them, runs after the preconditioner.
    preconditioner = [&, n](const real* in, real* out) {
      parallelFor(n, SegmentsToInterleaved{in, uw_.data(), n}, stream);
      incompleteCholesky_->apply(uw_.data(), ft_.data());
      parallelFor(n, InterleavedToSegments{ft_.data(), nullptr, 1.0, 0.0, out, n}, stream);
    };
  else
    preconditioner = [&, n](const real* in, real* out) {
      parallelFor(n, BlockDiagonalApply{nearDiagonalInverse_.data(), nullptr, in, out, n}, stream);
    };
  inner_->setTolerance(real(tolerance));
  const FlexibleGMRES::Result r = inner_->solve(matvec, preconditioner, b, x);
  result.innerIterations += r.iterations;
  result.innerSolves += 1;
}

StokesianDynamicsSolver::Result StokesianDynamicsSolver::solve(GrandMobility& farField, const NearFieldResistance& nearField,
                                                               double viscosity, const DeviceBuffer<Real3>& force,
                                                               const DeviceBuffer<Real3>& torque, const StrainRate& strainRate,
                                                               double expansionRate, DeviceBuffer<Real3>& velocity,
                                                               DeviceBuffer<Real3>& angularVelocity,
                                                               DeviceBuffer<real>& stresslet,
                                                               DeviceBuffer<real>* pressureMoment) {
  ParticleData& p = *particles_;
  const int n = p.size();
  require(std::isfinite(viscosity) && viscosity > 0, "StokesianDynamicsSolver: viscosity must be positive, got ", viscosity);
  require(farField.numberOfSpheres() == n, "StokesianDynamicsSolver: the far field has ", farField.numberOfSpheres(),
          " spheres, the particles ", n);
  require(force.size() == std::size_t(n) && torque.size() == std::size_t(n), "StokesianDynamicsSolver: ", force.size(),
          " forces and ", torque.size(), " torques for ", n, " particles");
  require(!pressureMoment || farField.hasPressure(), "StokesianDynamicsSolver: pressure moments requested, but the far field ",
          farField.name(), " has none (GrandMobility::hasPressure() is false; SpectralEwaldFTS needs Parameters::pressure)");
  require(std::isfinite(expansionRate), "StokesianDynamicsSolver: expansionRate must be finite, got ", expansionRate);
  const bool expansion = expansionRate != 0;
  require(!expansion || farField.hasPressure(), "StokesianDynamicsSolver: an expansion rate (", expansionRate,
          ") needs the far field's pressure-moment sources, but ", farField.name(),
          " has none (GrandMobility::hasPressure() is false; SpectralEwaldFTS needs Parameters::pressure)");
  const Stream& stream = p.system().stream();
  Result result;
  prepare(nearField, viscosity, result);

  // G = F^P - R^nf_FE x_E - R^nf_FC x_C, and R^nf_SE x_E + R^nf_SC x_C for the stresslet at the end.
  parallelFor(n, UniformStrain{strainRate[0], strainRate[1], strainRate[2], strainRate[3], strainRate[4], xE_.data()},
              stream);
  nearField.apply(nullptr, xE_.data(), ft_.data(), se_.data());
  if (expansion) {
    xC_.resize(std::size_t(n)), isolatedMoment_.resize(std::size_t(n)), sourceRows_.resize(11 * std::size_t(n));
    parallelFor(n, UniformExpansion{expansionRate, viscosity, p.radii().data(), xC_.data(), isolatedMoment_.data()},
                stream);
    nearField.addExpansion(xC_.data(), ft_.data(), se_.data());
    farField.sourceFlows(isolatedMoment_.data(), sourceRows_.data());
  }
  parallelFor(n, ForcingG{force.data(), torque.data(), ft_.data(), g_.data(), n}, stream);

  // Right-hand side of Eq. (57): z = R̃⁻¹G, rhs = [z; 0] - λ 𝔐[z; 0] + [0; x_E] - 𝔐_s s_iso (with
  // an expansion, the sources' flows enter like the ambient strain: [x; x_E] = 𝔐[F^ff; S^ff] + 𝔐_s s_iso).
  work_.fillZero(stream);
  solveNearField(nearField, g_.data(), work_.data(), innerTolerance_, result);
  farField.applySegments(work_.data(), work2_.data());
  parallelFor(11 * n,
              RightHandSide{work_.data(), work2_.data(), xE_.data(), expansion ? sourceRows_.data() : nullptr, lambda_,
                            rhs_.data(), n},
              stream);

  // Outer solve of Eq. (57): 𝔐̃ y = 𝔐 (y - λ[R̃⁻¹y_FT; 0]) + [R̃⁻¹y_FT; 0]   (Eq. (58)).
  // (work_ holds z = R̃⁻¹y_FT, work2_ the shifted y.)
  // (The relaxed inner tolerance, see the header: τ_in for the true residuals, where r = 1.)
  const bool relax = parameters_.relaxInnerTolerance;
  const FlexibleGMRES::Operator operatorM = [&, n, relax](const real* in, real* out) {
    const double r = outer_->matvecResidual();
    const double tolerance = relax ? std::max(innerTolerance_, std::min(0.1, innerTolerance_ / r)) : innerTolerance_;
    solveNearField(nearField, in, work_.data(), tolerance, result);
    parallelFor(11 * n, ShiftedCopy{in, work_.data(), real(lambda_), work2_.data(), n}, stream);
    farField.applySegments(work2_.data(), out);
    algorithms::addScaled(out, work_.data(), real(1), 6 * n, stream);
  };
  FlexibleGMRES::Operator preconditioner;
  if (parameters_.preconditioned)
    preconditioner = [&, n](const real* in, real* out) {
      parallelFor(n,
                  BlockDiagonalApply{outerBlockInverse_.data(), outerBlockInverse_.data() + 36 * std::size_t(n), in, out, n},
                  stream);
    };
  const FlexibleGMRES::Result r = outer_->solve(operatorM, preconditioner, rhs_.data(), y_.data());
  result.outerIterations = r.iterations;
  result.relativeResidual = r.relativeResidual;

  // x = R̃⁻¹(G - F̂), S = S^ff + R^nf_SU x + R^nf_SE x_E.
  parallelFor(6 * n, Difference{g_.data(), y_.data(), work2_.data()}, stream);
  work_.fillZero(stream);
  solveNearField(nearField, work2_.data(), work_.data(), innerTolerance_, result);
  parallelFor(n, SegmentsToInterleaved{work_.data(), uw_.data(), n}, stream);
  nearField.apply(uw_.data(), xE_.data(), ft_.data(), se_.data());
  if (expansion) nearField.addExpansion(xC_.data(), ft_.data(), se_.data());
  velocity.resize(n), angularVelocity.resize(n), stresslet.resize(5 * std::size_t(n));
  parallelFor(n,
              Outputs{work_.data(), y_.data(), se_.data(), velocity.data(), angularVelocity.data(), stresslet.data(), n},
              stream);
  if (pressureMoment) {
    // The ordering rule (see the header): from the solved far-field moments [F^ff; S^ff] =
    // y + λ[x; 0] (y holds F̂ = F^ff - λx) and the solved x, after the solve, never inside it.
    parallelFor(11 * n, ShiftedCopy{y_.data(), work_.data(), real(-lambda_), work2_.data(), n}, stream);
    pressureMoment->resize(n);
    farField.pressureMoments(work2_.data(), pressureMoment->data());
    nearPressure_.resize(std::size_t(n));
    nearField.applyPressure(uw_.data(), xE_.data(), expansion ? xC_.data() : nullptr, nearPressure_.data());
    parallelFor(n,
                AddNearFieldPressure{nearPressure_.data(), expansion ? isolatedMoment_.data() : nullptr,
                                     pressureMoment->data()},
                stream);
  }
  return result;
}

}  // namespace stokesian
