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

namespace {

// Positions in double while packing: float rounding (≈ 1e-7 of the box) must not decide overlaps.
struct Point {
  double x[3];
};

// Periodic cells of edge >= `reach` over the primary cell [-L/2, L/2)³ (one cell along an axis
// shorter than three reaches: then that axis is searched whole, the minimum image doing the rest).
class HardSphereCells {
 public:
  HardSphereCells(const double L[3], double reach) {
    for (int d = 0; d < 3; ++d) {
      length_[d] = L[d];
      count_[d] = int(std::floor(length_[d] / reach));
      if (count_[d] < 3) count_[d] = 1;
    }
    cells_.assign(std::size_t(count_[0]) * count_[1] * count_[2], {});
  }
  int cellOf(const Point& r) const {
    int c[3];
    for (int d = 0; d < 3; ++d) {
      c[d] = int(std::floor((r.x[d] / length_[d] + 0.5) * count_[d]));
      c[d] = std::min(std::max(c[d], 0), count_[d] - 1);
    }
    return (c[2] * count_[1] + c[1]) * count_[0] + c[0];
  }
  void insert(int i, const Point& r) { cells_[cellOf(r)].push_back(i); }
  void remove(int i, const Point& r) {
    std::vector<int>& c = cells_[cellOf(r)];
    c.erase(std::find(c.begin(), c.end(), i));
  }
  void rebuild(const std::vector<Point>& r) {
    for (auto& c : cells_) c.clear();
    for (int i = 0; i < int(r.size()); ++i) insert(i, r[i]);
  }
  // Calls f(j) for every sphere in the cells around position r (each once).
  template <class F>
  void forNeighbours(const Point& r, F&& f) const {
    const int c = cellOf(r);
    const int c0[3] = {c % count_[0], (c / count_[0]) % count_[1], c / (count_[0] * count_[1])};
    const int lo[3] = {count_[0] == 1 ? 0 : -1, count_[1] == 1 ? 0 : -1, count_[2] == 1 ? 0 : -1};
    for (int dz = lo[2]; dz <= -lo[2]; ++dz)
      for (int dy = lo[1]; dy <= -lo[1]; ++dy)
        for (int dx = lo[0]; dx <= -lo[0]; ++dx) {
          const int x = (c0[0] + dx + count_[0]) % count_[0], y = (c0[1] + dy + count_[1]) % count_[1],
                    z = (c0[2] + dz + count_[2]) % count_[2];
          for (int j : cells_[(z * count_[1] + y) * count_[0] + x]) f(j);
        }
  }
  // Minimum-image displacement a - b, and a wrapped into the primary cell.
  Point difference(const Point& a, const Point& b) const {
    Point d;
    for (int k = 0; k < 3; ++k) d.x[k] = a.x[k] - b.x[k] - length_[k] * std::rint((a.x[k] - b.x[k]) / length_[k]);
    return d;
  }
  Point wrapped(Point a) const {
    for (int k = 0; k < 3; ++k) a.x[k] -= length_[k] * std::floor(a.x[k] / length_[k] + 0.5);
    return a;
  }

 private:
  double length_[3];
  int count_[3];
  std::vector<std::vector<int>> cells_;
};

double norm(const Point& d) { return std::sqrt(d.x[0] * d.x[0] + d.x[1] * d.x[1] + d.x[2] * d.x[2]); }

}  // namespace

double largeNumberFraction(double sizeRatio, double largeVolumeFraction) {
  const double l3 = sizeRatio * sizeRatio * sizeRatio;
  return (largeVolumeFraction / l3) / ((1 - largeVolumeFraction) + largeVolumeFraction / l3);
}

BidisperseSuspension bidisperseSuspension(int n, double phi, double sizeRatio, double largeVolumeFraction,
                                          real smallRadius) {
  require(n > 0, "bidisperseSuspension: number of spheres ", n, " (must be positive)");
  require(phi > 0 && phi < 0.74, "bidisperseSuspension: volume fraction ", phi, " (must be in (0, 0.74))");
  require(sizeRatio >= 1 && std::isfinite(sizeRatio), "bidisperseSuspension: size ratio ", sizeRatio,
          " (large/small, must be >= 1)");
  require(largeVolumeFraction >= 0 && largeVolumeFraction < 1, "bidisperseSuspension: large-sphere volume fraction ",
          largeVolumeFraction, " (y2, must be in [0, 1))");
  require(smallRadius > 0, "bidisperseSuspension: small radius ", smallRadius, " (must be positive)");
  const double x2 = largeNumberFraction(sizeRatio, largeVolumeFraction);
  BidisperseSuspension s;
  s.large = sizeRatio == 1 ? 0 : int(std::lround(n * x2));
  double volume = 0;
  for (int i = 0; i < n; ++i) {
    const bool large = i < s.large;
    s.radii.push_back(large ? real(sizeRatio * smallRadius) : smallRadius);
    s.types.push_back(large ? 1 : 0);
    volume += 4.0 / 3 * M_PI * std::pow(double(s.radii.back()), 3);
  }
  s.boxLength = real(std::cbrt(volume / phi));
  return s;
}

TiledSuspension tiledBidisperseHardSpheres(int n, double phi, double sizeRatio, double largeVolumeFraction,
                                           std::uint64_t seed, int monteCarloSweeps, double contactFactor,
                                           int cellSize) {
  require(n > 0, "tiledBidisperseHardSpheres: number of spheres ", n, " (must be positive)");
  require(cellSize > 0, "tiledBidisperseHardSpheres: cell size ", cellSize, " (must be positive)");
  const int k = std::max(1, int(std::ceil(std::cbrt(double(n) / cellSize) - 1e-9)));
  const long copies = long(k) * k * k;
  const int m = std::max(1, int(std::lround(double(n) / copies)));
  const BidisperseSuspension cell = bidisperseSuspension(m, phi, sizeRatio, largeVolumeFraction);
  const std::vector<Real3> x = randomHardSpheres(Box::periodic(cell.boxLength), cell.radii, seed, monteCarloSweeps,
                                                 contactFactor);
  TiledSuspension t;
  t.copiesPerAxis = k;
  t.suspension.large = int(copies * cell.large);
  const double L = double(cell.boxLength), big = k * L;
  t.suspension.boxLength = real(big);
  for (int cz = 0; cz < k; ++cz)
    for (int cy = 0; cy < k; ++cy)
      for (int cx = 0; cx < k; ++cx)
        for (int i = 0; i < m; ++i) {
          // the cell's point shifted by (cx, cy, cz) cells, re-centred on the big box [-big/2, big/2)
          const double p[3] = {double(x[i].x) + (cx + 0.5) * L - 0.5 * big, double(x[i].y) + (cy + 0.5) * L - 0.5 * big,
                               double(x[i].z) + (cz + 0.5) * L - 0.5 * big};
          t.positions.push_back({real(p[0]), real(p[1]), real(p[2])});
          t.suspension.radii.push_back(cell.radii[i]);
          t.suspension.types.push_back(cell.types[i]);
        }
  return t;
}

std::vector<Real3> randomHardSpheres(const Box& box, const std::vector<real>& radii, std::uint64_t seed,
                                     int monteCarloSweeps, double contactFactor) {
  const int n = int(radii.size());
  require(n > 0, "randomHardSpheres: no radii given");
  require(box.isPeriodic(0) && box.isPeriodic(1) && box.isPeriodic(2) && box.strain() == 0,
          "randomHardSpheres: needs an unstrained box periodic along x, y and z, got ", box.describe());
  require(monteCarloSweeps >= 0, "randomHardSpheres: monteCarloSweeps = ", monteCarloSweeps, " (must be >= 0)");
  require(contactFactor >= 1 && std::isfinite(contactFactor), "randomHardSpheres: contactFactor = ", contactFactor,
          " (must be >= 1)");
  double aMax = 0, volume = 0;
  for (real a : radii) {
    require(a > 0 && std::isfinite(a), "randomHardSpheres: radius ", a, " (must be positive)");
    aMax = std::max(aMax, double(a) * contactFactor);
    volume += 4.0 / 3 * M_PI * std::pow(double(a) * contactFactor, 3);
  }
  const Real3 L = box.lengths();
  const double phi = volume / (double(L.x) * L.y * L.z);
  require(phi <= 0.62, "randomHardSpheres: volume fraction ", phi,
          " of the excluded-volume spheres is above 0.62 (near random close packing)");
  require(2 * aMax < 0.5 * std::min({double(L.x), double(L.y), double(L.z)}),
          "randomHardSpheres: the largest sphere (diameter ", 2 * aMax, ") does not fit half the box ", box.describe());

  // Contacts are kept a relative 1e-6 apart, so that rounding the result to float cannot overlap.
  const double separation = contactFactor * (1 + 1e-6);
  const double length[3] = {L.x, L.y, L.z};
  HardSphereCells cells(length, 2 * aMax * (1 + 1e-6));
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::vector<Point> r(n);
  for (Point& x : r)
    for (int k = 0; k < 3; ++k) x.x[k] = unit(gen) * length[k];

  // Hard-sphere Monte Carlo at the current scale: `sweeps` sweeps of N trial displacements.
  double stepSize = 0.1 * aMax / contactFactor;
  const auto monteCarlo = [&](int sweeps, double scale) {
    cells.rebuild(r);
    for (int sweep = 0; sweep < sweeps; ++sweep) {
      int accepted = 0;
      for (int trial = 0; trial < n; ++trial) {
        const int i = int(gen() % std::uint64_t(n));
        Point moved = r[i];
        for (int k = 0; k < 3; ++k) moved.x[k] += 2 * stepSize * unit(gen);
        moved = cells.wrapped(moved);
        bool overlap = false;
        cells.forNeighbours(moved, [&](int j) {
          if (j == i || overlap) return;
          overlap = norm(cells.difference(moved, r[j])) < scale * separation * (double(radii[i]) + radii[j]);
        });
        if (overlap) continue;
        cells.remove(i, r[i]);
        r[i] = moved;
        cells.insert(i, r[i]);
        ++accepted;
      }
      // Keep the acceptance near 40%.
      stepSize = std::min(stepSize * (accepted > 0.4 * n ? 1.1 : 0.9), 0.5 * aMax);
    }
  };

  // Growth: scale s from a dilute start (volume fraction ≤ 0.1) to 1, relaxing overlaps each time.
  double scale = std::min(1.0, std::cbrt(0.1 / phi));
  const int growthSteps = 40, growthMonteCarloSweeps = 5;
  const double growth = std::pow(1 / scale, 1.0 / growthSteps);
  std::vector<Point> push(n);
  for (;;) {
    for (int iteration = 0;; ++iteration) {
      cells.rebuild(r);
      std::fill(push.begin(), push.end(), Point{{0, 0, 0}});
      double worst = 0;
      for (int i = 0; i < n; ++i)
        cells.forNeighbours(r[i], [&](int j) {
          if (j <= i) return;
          const Point d = cells.difference(r[i], r[j]);
          const double dist = norm(d);
          const double contact = scale * separation * (double(radii[i]) + radii[j]);
          if (dist >= contact) return;
          worst = std::max(worst, (contact - dist) / contact);
          // Each sphere moves half the overlap (1% more, so that pairs do not stop at contact).
          const double half = 0.505 * (contact - dist);
          for (int k = 0; k < 3; ++k) {
            const double u = dist > 0 ? d.x[k] / dist : (k == 0 ? 1.0 : 0.0);
            push[i].x[k] += half * u;
            push[j].x[k] -= half * u;
          }
        });
      if (worst < 1e-9) break;  // far inside the 1e-6 margin kept above contact
      require(iteration < 5000, "randomHardSpheres: overlap relaxation stalled at volume fraction ",
              phi * scale * scale * scale, " (largest relative overlap ", worst, ")");
      for (int i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) r[i].x[k] += push[i].x[k];
        r[i] = cells.wrapped(r[i]);
      }
    }
    if (scale == 1) break;
    // A few sweeps at each density, so that the contacts the relaxation leaves are undone as
    // they form (a relaxation-only packing is a contact network far from equilibrium).
    monteCarlo(growthMonteCarloSweeps, scale);
    scale = std::min(1.0, scale * growth);
  }

  monteCarlo(monteCarloSweeps, 1);
  std::vector<Real3> out(n);
  for (int i = 0; i < n; ++i) out[i] = {real(r[i].x[0]), real(r[i].x[1]), real(r[i].x[2])};
  return out;
}

}  // namespace stokesian
