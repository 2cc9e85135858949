#include "Interactor/DenseGrandMobility.h"

#include <vector>

#include "Interactor/FreeSpaceFTSMobility.h"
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

struct DenseMatVec {  // out_r = Σ_c A_rc in_c, one thread per row, accumulated in double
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

void DenseGrandMobility::setConfiguration(ParticleData& particles, double viscosity) {
  particles_ = &particles;
  n_ = particles.size();
  const std::vector<Real3> x = particles.positions().toHost();
  const std::vector<real> a = particles.radii().toHost();
  std::vector<Double3> positions(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) positions[i] = {double(x[i].x), double(x[i].y), double(x[i].z)};
  const FreeSpaceFTSMobility free(positions, std::vector<double>(a.begin(), a.end()), viscosity);
  const std::vector<double> interleaved = free.dense();
  const int size = 11 * n_;
  std::vector<real> segmented(std::size_t(size) * std::size_t(size));
  for (int i = 0; i < n_; ++i)
    for (int p = 0; p < 11; ++p)
      for (int j = 0; j < n_; ++j)
        for (int q = 0; q < 11; ++q)
          segmented[std::size_t(segmentIndex(n_, i, p)) * size + segmentIndex(n_, j, q)] =
              real(interleaved[std::size_t(11 * i + p) * size + 11 * j + q]);
  matrix_.copyFromHost(segmented);
}

void DenseGrandMobility::applySegments(const real* in, real* out) {
  require(in != out, "DenseGrandMobility::applySegments: input and output must be distinct");
  parallelFor(11 * n_, DenseMatVec{matrix_.data(), in, out, 11 * n_}, particles_->system().stream());
}

}  // namespace stokesian
