#include "Interactor/DenseGrandMobility.h"

#include <vector>

#include "Interactor/FreeSpaceFTSMobility.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {
// Segment index (GrandMobility.h) of entry c in [0, 11) of sphere i's interleaved block [3 3 5].
int segmentIndex(int n, int i, int c) {
  if (c < 3) return 3 * i + c;
  if (c < 6) return 3 * n + 3 * i + (c - 3);
  return 6 * n + 5 * i + (c - 6);
}

struct DenseMatVec {  // out_r = Σ_c A_rc in_c (rows of `size` entries), one thread per row, accumulated in double
  const real* matrix;
  const real* in;
  real* out;
  int size;
  SK_HD void operator()(int r) const {
    const real* row = matrix + std::size_t(r) * std::size_t(size);
    double sum = 0;
    for (int c = 0; c < size; ++c) sum += double(row[c]) * double(in[c]);
    out[r] = real(sum);
  }
};
}  // namespace

DenseGrandMobility::DenseGrandMobility(ParticleData& particles, double viscosity) : particles_(&particles) {
  setConfiguration(particles, viscosity);
}

void DenseGrandMobility::setConfiguration(ParticleData& particles, const Box& box, double viscosity) {
  require(!box.isPeriodic(0) && !box.isPeriodic(1) && !box.isPeriodic(2) && !box.hasBottomWall() && !box.hasTopWall(),
          "DenseGrandMobility: the free-space mobility needs an unbounded box, got ", box.describe());
  setConfiguration(particles, viscosity);
}

void DenseGrandMobility::setConfiguration(ParticleData& particles, double viscosity) {
  particles_ = &particles;
  n_ = particles.size();
  const std::vector<Real3> x = particles.positions().toHost();
  const std::vector<real> a = particles.radii().toHost();
  std::vector<Double3> positions(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) positions[i] = {double(x[i].x), double(x[i].y), double(x[i].z)};
  const FreeSpaceFTSMobility free(positions, std::vector<double>(a.begin(), a.end()), viscosity);
  // Particle blocks of 12: rows [U Ω E P], columns [F T S s]. The pressure-moment column s is kept
  // apart (sourceFlows), never inverted on (the ordering rule, GrandMobility.h).
  const std::vector<double> interleaved = free.denseWithPressure();
  constexpr int b = FreeSpaceFTSMobility::pressureBlockSize, pressureRow = b - 1;
  const std::size_t stride = std::size_t(b) * n_;
  const int size = 11 * n_;
  std::vector<real> segmented(std::size_t(size) * std::size_t(size)), pressure(std::size_t(n_) * std::size_t(size)),
      source(std::size_t(size) * std::size_t(n_));
  for (int i = 0; i < n_; ++i) {
    // Eq. (28) with P_i = -(3/4η)p'(x_i):  4πa_i³p'(x_i) = -(16/3)πηa_i³ P_i.
    const double ai = double(a[i]), toMoment = -16.0 / 3 * pi * viscosity * ai * ai * ai;
    for (int j = 0; j < n_; ++j)
      for (int q = 0; q < 11; ++q) {
        const std::size_t column = std::size_t(b) * j + q;
        for (int p = 0; p < 11; ++p)
          segmented[std::size_t(segmentIndex(n_, i, p)) * size + segmentIndex(n_, j, q)] =
              real(interleaved[(std::size_t(b) * i + p) * stride + column]);
        pressure[std::size_t(i) * size + segmentIndex(n_, j, q)] =
            real(toMoment * interleaved[(std::size_t(b) * i + pressureRow) * stride + column]);
      }
    for (int j = 0; j < n_; ++j)
      for (int p = 0; p < 11; ++p)
        source[std::size_t(segmentIndex(n_, i, p)) * n_ + j] =
            real(interleaved[(std::size_t(b) * i + p) * stride + std::size_t(b) * j + pressureRow]);
  }
  matrix_.copyFromHost(segmented);
  pressureMatrix_.copyFromHost(pressure);
  sourceMatrix_.copyFromHost(source);
}

void DenseGrandMobility::applySegments(const real* in, real* out) {
  require(in != out, "DenseGrandMobility::applySegments: input and output must be distinct");
  parallelFor(11 * n_, DenseMatVec{matrix_.data(), in, out, 11 * n_}, particles_->system().stream());
}

void DenseGrandMobility::pressureMoments(const real* in, real* out) {
  require(in != out, "DenseGrandMobility::pressureMoments: input and output must be distinct");
  parallelFor(n_, DenseMatVec{pressureMatrix_.data(), in, out, 11 * n_}, particles_->system().stream());
}

void DenseGrandMobility::sourceFlows(const real* in, real* out) {
  require(in != out, "DenseGrandMobility::sourceFlows: input and output must be distinct");
  parallelFor(11 * n_, DenseMatVec{sourceMatrix_.data(), in, out, n_}, particles_->system().stream());
}

}  // namespace stokesian
