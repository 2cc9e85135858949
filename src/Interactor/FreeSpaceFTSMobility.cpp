#include "Interactor/FreeSpaceFTSMobility.h"

#include <cmath>
#include <cstddef>
#include <utility>

#include "Interactor/GrandMobilityFTS.h"
#include "utils/Error.h"

namespace stokesian {

namespace {

using Blocks = grandmobility::PairBlocksFTS<double>;

// The block coupling source j to receiver i (the self block for i == j).
Blocks blocksOf(const std::vector<Double3>& x, const std::vector<double>& a, double eta, int i, int j) {
  if (i == j) return grandmobility::selfBlocksFTS(a[i], eta);
  return grandmobility::pairBlocksFTS(x[i].x - x[j].x, x[i].y - x[j].y, x[i].z - x[j].z, a[i], a[j], eta);
}

using PressureBlocks = grandmobility::PairBlocksPressure<double>;

PressureBlocks pressureBlocksOf(const std::vector<Double3>& x, const std::vector<double>& a, double eta, int i, int j) {
  if (i == j) return grandmobility::selfBlocksPressure(a[i], eta);
  return grandmobility::pairBlocksPressure(x[i].x - x[j].x, x[i].y - x[j].y, x[i].z - x[j].z, a[i], a[j], eta);
}

bool isFinite(Double3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

FreeSpaceFTSMobility::FreeSpaceFTSMobility(std::vector<Double3> positions, std::vector<double> radii, double viscosity)
    : positions_(std::move(positions)), radii_(std::move(radii)), viscosity_(viscosity) {
  require(std::isfinite(viscosity) && viscosity > 0,
          "FreeSpaceFTSMobility: the viscosity must be positive and finite, got ", viscosity);
  require(radii_.size() == positions_.size(), "FreeSpaceFTSMobility: ", positions_.size(), " positions and ",
          radii_.size(), " radii; give one radius per sphere");
  const int n = size();
  for (int i = 0; i < n; ++i) {
    require(std::isfinite(radii_[i]) && radii_[i] > 0, "FreeSpaceFTSMobility: the radius of sphere ", i,
            " must be positive and finite, got ", radii_[i]);
    const Double3 p = positions_[i];
    require(isFinite(p), "FreeSpaceFTSMobility: the position of sphere ", i, " is not finite: (", p.x, ", ", p.y,
            ", ", p.z, ")");
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Double3 p = positions_[i], q = positions_[j];
      const double distance = std::sqrt((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) + (p.z - q.z) * (p.z - q.z));
      require(distance > radii_[i] + radii_[j], "FreeSpaceFTSMobility: spheres ", i, " and ", j,
              " overlap or touch: distance ", distance, " <= a_", i, " + a_", j, " = ", radii_[i] + radii_[j],
              " (the far-field grand mobility needs |x_i - x_j| > a_i + a_j)");
    }
}

FreeSpaceFTSMobility::Velocities FreeSpaceFTSMobility::apply(const std::vector<Double3>& forces,
                                                              const std::vector<Double3>& torques,
                                                              const std::vector<Stresslet>& stresslets) const {
  const std::size_t n = positions_.size();
  require(forces.size() == n && torques.size() == n && stresslets.size() == n, "FreeSpaceFTSMobility::apply: ",
          n, " spheres but ", forces.size(), " forces, ", torques.size(), " torques and ", stresslets.size(),
          " stresslets; give one of each per sphere");
  Velocities v{std::vector<Double3>(n), std::vector<Double3>(n), std::vector<Stresslet>(n), {}};
  for (int i = 0; i < int(n); ++i) {
    double U[3] = {0, 0, 0}, W[3] = {0, 0, 0}, E[5] = {0, 0, 0, 0, 0};
    for (int j = 0; j < int(n); ++j) {
      const double F[3] = {forces[j].x, forces[j].y, forces[j].z};
      const double L[3] = {torques[j].x, torques[j].y, torques[j].z};
      grandmobility::addBlocksTimesMoments(blocksOf(positions_, radii_, viscosity_, i, j), F, L,
                                           stresslets[j].data(), U, W, E);
    }
    v.U[i] = {U[0], U[1], U[2]};
    v.W[i] = {W[0], W[1], W[2]};
    for (int k = 0; k < 5; ++k) v.E[i][k] = E[k];
  }
  return v;
}

FreeSpaceFTSMobility::Velocities FreeSpaceFTSMobility::applyWithPressure(
    const std::vector<Double3>& forces, const std::vector<Double3>& torques, const std::vector<Stresslet>& stresslets,
    const std::vector<double>& pressureMoments) const {
  const std::size_t n = positions_.size();
  require(pressureMoments.size() == n, "FreeSpaceFTSMobility::applyWithPressure: ", n, " spheres but ",
          pressureMoments.size(), " pressure moments; give one per sphere");
  Velocities v = apply(forces, torques, stresslets);
  v.P.assign(n, 0.0);
  for (int i = 0; i < int(n); ++i) {
    double U[3] = {0, 0, 0}, E[5] = {0, 0, 0, 0, 0}, P = 0;
    for (int j = 0; j < int(n); ++j) {
      const double F[3] = {forces[j].x, forces[j].y, forces[j].z};
      grandmobility::addPressureBlocksTimesMoments(pressureBlocksOf(positions_, radii_, viscosity_, i, j), F,
                                                   stresslets[j].data(), pressureMoments[j], U, E, P);
    }
    v.U[i].x += U[0], v.U[i].y += U[1], v.U[i].z += U[2];
    for (int k = 0; k < 5; ++k) v.E[i][k] += E[k];
    v.P[i] = P;
  }
  return v;
}

std::vector<double> FreeSpaceFTSMobility::denseWithPressure() const {
  const int n = size();
  const std::size_t m11 = std::size_t(blockSize) * n, m = std::size_t(pressureBlockSize) * n;
  const std::vector<double> fts = dense();
  std::vector<double> M(m * m, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double* block = M.data() + std::size_t(pressureBlockSize) * i * m + std::size_t(pressureBlockSize) * j;
      auto at = [&](int row, int column) -> double& { return block[std::size_t(row) * m + column]; };
      for (int p = 0; p < blockSize; ++p)
        for (int q = 0; q < blockSize; ++q)
          at(p, q) = fts[(std::size_t(blockSize) * i + p) * m11 + std::size_t(blockSize) * j + q];
      const PressureBlocks b = pressureBlocksOf(positions_, radii_, viscosity_, i, j);
      for (int p = 0; p < 3; ++p) {
        at(p, 11) = b.up[p];
        at(11, p) = b.pf[p];
      }
      for (int k = 0; k < 5; ++k) {
        at(6 + k, 11) = b.ep[k];
        at(11, 6 + k) = b.ps[k];
      }
      at(11, 11) = b.pp;
    }
  return M;
}

std::vector<double> FreeSpaceFTSMobility::dense() const {
  const int n = size();
  const std::size_t m = std::size_t(blockSize) * n;
  std::vector<double> M(m * m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Blocks b = blocksOf(positions_, radii_, viscosity_, i, j);
      double* block = M.data() + std::size_t(blockSize) * i * m + std::size_t(blockSize) * j;
      auto at = [&](int row, int column) -> double& { return block[std::size_t(row) * m + column]; };
      for (int p = 0; p < 3; ++p) {
        for (int q = 0; q < 3; ++q) {
          at(p, q) = b.uf[p][q];
          at(p, 3 + q) = b.ut[p][q];
          at(3 + p, q) = b.wf[p][q];
          at(3 + p, 3 + q) = b.wt[p][q];
        }
        for (int k = 0; k < 5; ++k) {
          at(p, 6 + k) = b.us[p][k];
          at(3 + p, 6 + k) = b.ws[p][k];
          at(6 + k, p) = b.ef[k][p];
          at(6 + k, 3 + p) = b.et[k][p];
        }
      }
      for (int k = 0; k < 5; ++k)
        for (int l = 0; l < 5; ++l) at(6 + k, 6 + l) = b.es[k][l];
    }
  return M;
}

}  // namespace stokesian
