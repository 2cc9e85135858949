#include "io/InitialConfigurations.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/Box.h"
#include "utils/Error.h"

namespace stokesian {

namespace {
struct LatticeShape {
  int nx, ny, nz;
  real spacing;
};

LatticeShape latticeShape(const Box& box, int n) {
  require(n > 0, "cubicLattice: number of points must be positive, got ", n);
  require(box.isPeriodic(0), "cubicLattice: needs a box periodic in x");
  const Real3 L = box.lengths();
  const real Ly = box.isPeriodic(1) ? L.y : L.x, Lz = box.isPeriodic(2) ? L.z : L.x;
  // Largest spacing h with floor(Lx/h) floor(Ly/h) floor(Lz/h) >= n: shrink from the volume guess.
  real h = std::cbrt(L.x * Ly * Lz / n);
  auto fits = [&](real s) {
    return double(std::floor(L.x / s)) * std::floor(Ly / s) * std::floor(Lz / s) >= n;
  };
  while (!fits(h)) h *= real(0.999);
  return {int(L.x / h), int(Ly / h), int(Lz / h), h};
}
}  // namespace

real cubicLatticeSpacing(const Box& box, int n) { return latticeShape(box, n).spacing; }

std::vector<Real3> cubicLattice(const Box& box, int n, real jitter, std::uint64_t seed) {
  const LatticeShape s = latticeShape(box, n);
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<real> offset(-jitter, jitter);
  std::vector<Real3> r;
  r.reserve(n);
  const Real3 centre{(s.nx - 1) * s.spacing / 2, (s.ny - 1) * s.spacing / 2, (s.nz - 1) * s.spacing / 2};
  for (int k = 0; k < s.nz && int(r.size()) < n; ++k)
    for (int j = 0; j < s.ny && int(r.size()) < n; ++j)
      for (int i = 0; i < s.nx && int(r.size()) < n; ++i)
        r.push_back(Real3{i * s.spacing, j * s.spacing, k * s.spacing} - centre +
                    Real3{offset(gen), offset(gen), offset(gen)});
  return r;
}

std::vector<Real3> squareLayer(const Box& box, int n, real zLow, real zHigh, real jitter, std::uint64_t seed) {
  require(n > 0, "squareLayer: number of points must be positive, got ", n);
  require(box.isPeriodic(0) && box.isPeriodic(1), "squareLayer: needs a box periodic in x and y, got ", box.describe());
  require(std::isfinite(zLow) && std::isfinite(zHigh) && zLow <= zHigh, "squareLayer: height range [", zLow, ", ",
          zHigh, "] is empty or not finite");
  require(jitter >= 0 && std::isfinite(jitter), "squareLayer: jitter must be finite and >= 0, got ", jitter);
  const Real3 L = box.lengths();
  const int columns = int(std::ceil(std::sqrt(double(n) * L.x / L.y)));
  const int rows = (n + columns - 1) / columns;
  const double hx = double(L.x) / columns, hy = double(L.y) / rows;
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<real> offset(-jitter, jitter), height(zLow, zHigh);
  std::vector<Real3> r;
  r.reserve(n);
  for (int k = 0; k < n; ++k) {
    const double x = (k % columns + 0.5) * hx - L.x / 2, y = (k / columns + 0.5) * hy - L.y / 2;
    const real dx = offset(gen), dy = offset(gen);
    r.push_back(Real3{real(x) + dx, real(y) + dy, height(gen)});
  }
  return r;
}

}  // namespace stokesian
