// BlockIncompleteCholesky (utils/BlockIncompleteCholesky.h), the SEASD inner preconditioner (Sec. 4.1:
// IC0 after reverse Cuthill–McKee [74]): RCM gives a permutation that recovers a scrambled band and
// narrows a scrambled lattice; IC0 is the exact Cholesky factor (so the preconditioner the exact
// inverse) for block-tridiagonal and tree patterns; on general patterns (a random SPD lattice matrix
// and the actual R̃ = R^nf_FU + 6πηa I of a φ = 0.4 periodic suspension) it cuts the preconditioned CG
// iterations of block-Jacobi; breakdown of plain IC0 is cured by the diagonal shift λ_IC and
// reported; matrices that are not positive definite, or a shift budget too small, fail naming the
// block row and the pivot.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "Interactor/lubrication/NearFieldResistance.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "io/InitialConfigurations.h"
#include "utils/BlockIncompleteCholesky.h"
#include "utils/Buffer.h"
#include "utils/Error.h"
#include "ErrorTesting.h"

using namespace stokesian;

namespace {

using Edges = std::vector<std::pair<int, int>>;

// A host block-CSR pattern (diagonal included, symmetric) from undirected edges.
struct Pattern {
  int rows = 0;
  std::vector<int> rowStart, column;
};
Pattern patternOf(int rows, const Edges& edges) {
  std::vector<std::set<int>> adjacency(rows);
  for (int i = 0; i < rows; ++i) adjacency[i].insert(i);
  for (auto [i, j] : edges) adjacency[i].insert(j), adjacency[j].insert(i);
  Pattern p{rows, {0}, {}};
  for (const auto& row : adjacency) {
    p.column.insert(p.column.end(), row.begin(), row.end());
    p.rowStart.push_back(int(p.column.size()));
  }
  return p;
}

bool isPermutation(const std::vector<int>& order, int rows) {
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> identity(rows);
  std::iota(identity.begin(), identity.end(), 0);
  return sorted == identity;
}

Edges relabelled(const Edges& edges, const std::vector<int>& label) {
  Edges out;
  for (auto [i, j] : edges) out.emplace_back(label[i], label[j]);
  return out;
}

std::vector<int> randomPermutation(int rows, unsigned seed) {
  std::vector<int> p(rows);
  std::iota(p.begin(), p.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

// Nearest-neighbour edges of an nx x ny x nz lattice, lexicographic (x fastest) numbering.
Edges latticeEdges(int nx, int ny, int nz) {
  Edges e;
  auto id = [&](int x, int y, int z) { return x + nx * (y + ny * z); };
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        if (x + 1 < nx) e.emplace_back(id(x, y, z), id(x + 1, y, z));
        if (y + 1 < ny) e.emplace_back(id(x, y, z), id(x, y + 1, z));
        if (z + 1 < nz) e.emplace_back(id(x, y, z), id(x, y, z + 1));
      }
  return e;
}

// A dense 6n x 6n SPD matrix with the block pattern of `edges`: per edge a random rank-6 PSD
// 12x12 coupling (C Cᵀ, C 12x6 Gaussian times `coupling`, the pair-additive structure of R^nf)
// and `diagonal`·I, so the off-diagonal blocks are as strong as `coupling`² / `diagonal`.
Eigen::MatrixXd randomSPD(int n, const Edges& edges, double coupling, double diagonal, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd A = diagonal * Eigen::MatrixXd::Identity(6 * n, 6 * n);
  for (auto [i, j] : edges) {
    Eigen::MatrixXd C(12, 6);
    for (int r = 0; r < 12; ++r)
      for (int c = 0; c < 6; ++c) C(r, c) = coupling * g(rng);
    const Eigen::MatrixXd P = C * C.transpose();
    const int at[2] = {6 * i, 6 * j};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) A.block(at[a], at[b], 6, 6) += P.block(6 * a, 6 * b, 6, 6);
  }
  return A;
}

// The blocks of dense A on a pattern, on the device, as BlockIncompleteCholesky takes them.
struct DeviceMatrix {
  int rows;
  DeviceBuffer<int> rowStart, column;
  DeviceBuffer<double> values;
  DeviceMatrix(const Pattern& p, const Eigen::MatrixXd& A) : rows(p.rows), rowStart(p.rowStart), column(p.column) {
    std::vector<double> v;
    for (int i = 0; i < p.rows; ++i)
      for (int k = p.rowStart[i]; k < p.rowStart[i + 1]; ++k)
        for (int a = 0; a < 6; ++a)
          for (int b = 0; b < 6; ++b) v.push_back(A(6 * i + a, 6 * p.column[k] + b));
    values.copyFromHost(v);
  }
  BlockSparseMatrix6View view() const { return {rows, rowStart.data(), column.data(), values.data()}; }
};

Eigen::VectorXd applyOnDevice(BlockIncompleteCholesky& ic, const Eigen::VectorXd& r) {
  DeviceBuffer<double> in(std::vector<double>(r.data(), r.data() + r.size())), out(std::size_t(r.size()));
  ic.apply(in.data(), out.data());
  const std::vector<double> z = out.toHost();
  return Eigen::Map<const Eigen::VectorXd>(z.data(), Eigen::Index(z.size()));
}

Eigen::VectorXd gaussian(int size, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::VectorXd v(size);
  for (int k = 0; k < size; ++k) v(k) = g(rng);
  return v;
}

using LinearMap = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

// Preconditioned conjugate gradients in double from x = 0: iterations to ||b - Ax|| < tolerance ||b||
// (-1 if not within maxIterations).
int preconditionedCG(const LinearMap& A, const LinearMap& preconditioner, const Eigen::VectorXd& b, double tolerance,
                     int maxIterations, Eigen::VectorXd& x) {
  x = Eigen::VectorXd::Zero(b.size());
  Eigen::VectorXd r = b, z = preconditioner(r), p = z;
  double rz = r.dot(z);
  for (int it = 1; it <= maxIterations; ++it) {
    const Eigen::VectorXd q = A(p);
    const double alpha = rz / p.dot(q);
    x += alpha * p;
    r -= alpha * q;
    if (r.norm() < tolerance * b.norm()) return it;
    z = preconditioner(r);
    const double rzNext = r.dot(z);
    p = z + (rzNext / rz) * p;
    rz = rzNext;
  }
  return -1;
}

// Block-Jacobi of a dense matrix: its 6x6 diagonal blocks inverted.
LinearMap blockJacobi(const Eigen::MatrixXd& A) {
  const int n = int(A.rows()) / 6;
  std::vector<Eigen::MatrixXd> inverse;
  for (int i = 0; i < n; ++i) inverse.push_back(A.block(6 * i, 6 * i, 6, 6).inverse());
  return [inverse, n](const Eigen::VectorXd& r) {
    Eigen::VectorXd z(r.size());
    for (int i = 0; i < n; ++i) z.segment(6 * i, 6) = inverse[i] * r.segment(6 * i, 6);
    return z;
  };
}

// The scalar 4-cycle S (S_ii = 1, S_01 = S_12 = S_23 = c, S_30 = -c: one "frustrated" sign) as
// 6x6 blocks S_ij I, congruence-transformed by random block-diagonal D (dense blocks; block IC0
// and its breakdown are invariant under block-diagonal congruence). Eigenvalues of S: 1 ± c√2, so
// SPD for c < 1/√2. RCM orders the cycle 2, 3, 1, 0: eliminating 2 first drops the fill (1, 3), and
// the last pivot of IC0 is 1 - 2c²/(1 - c²) (for any signs), negative for c > 1/√3: plain IC0
// breaks down for c in (0.577, 0.707) though the matrix is SPD; the shift rescales c to c/(1 + α).
Eigen::MatrixXd frustratedCycle(double c, unsigned seed) {
  Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
  S(0, 1) = S(1, 0) = S(1, 2) = S(2, 1) = S(2, 3) = S(3, 2) = c;
  S(3, 0) = S(0, 3) = -c;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(24, 24);
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) D(6 * i + a, 6 * i + b) = (a == b ? 1.0 : 0.0) + 0.3 * g(rng);
  Eigen::MatrixXd A(24, 24);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) A.block(6 * i, 6 * j, 6, 6) = S(i, j) * Eigen::MatrixXd::Identity(6, 6);
  return D.transpose() * A * D;
}
const Edges cycleEdges{{0, 1}, {1, 2}, {2, 3}, {3, 0}};

double elapsedMilliseconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}


// SEASD's inner matrix R̃ = R^nf_FU + λI, λ = 6πηa, of n hard spheres of radius 1 at volume
// fraction phi in a periodic box (η = 1): the assembled near field and R̃ as a dense matrix.
struct InnerMatrix {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles;
  NearFieldResistance near;
  double lambda;
  lubrication::NearFieldMatrixHost host;
  Eigen::MatrixXd dense;
  InnerMatrix(int n, double phi) : particles(system, n), near(particles), lambda(6 * pi) {
    const Box box = Box::periodic(real(std::cbrt(n * 4 * pi / 3 / phi)));
    const std::vector<real> radii(n, real(1));
    particles.setPositions(randomHardSpheres(box, radii, 12));
    particles.setRadii(radii);
    near.assemble(box, 1);
    host = near.toHost();
    dense = lambda * Eigen::MatrixXd::Identity(6 * n, 6 * n);
    for (int i = 0; i < n; ++i)
      for (int k = host.rowStart[i]; k < host.rowStart[i + 1]; ++k)
        for (int r = 0; r < 6; ++r)
          for (int c = 0; c < 6; ++c) dense(6 * i + r, 6 * host.column[k] + c) += host.fu[36 * std::size_t(k) + 6 * r + c];
  }
  BlockSparseMatrix6View view() const {
    const lubrication::NearFieldMatrixView v = near.view();
    return {particles.size(), v.rowStart, v.column, v.fu};
  }
};

}  // namespace

// RCM on a scrambled band (each block coupled to the next three) recovers bandwidth 3; on a
// scrambled 3D lattice it returns to the natural lexicographic band (nx·ny) or below; disconnected
// graphs (several components, isolated blocks) still give a permutation.
TEST(BlockIncompleteCholesky, ReverseCuthillMcKeeRecoversNarrowBands) {
  const int n = 60;
  Edges band;
  for (int i = 0; i < n; ++i)
    for (int d = 1; d <= 3 && i + d < n; ++d) band.emplace_back(i, i + d);
  const Pattern natural = patternOf(n, band);
  const Pattern scrambled = patternOf(n, relabelled(band, randomPermutation(n, 3)));
  const std::vector<int> order = reverseCuthillMcKee(n, scrambled.rowStart, scrambled.column);
  ASSERT_TRUE(isPermutation(order, n));
  const int bNatural = blockBandwidth(n, natural.rowStart, natural.column);
  const int bScrambled = blockBandwidth(n, scrambled.rowStart, scrambled.column);
  const int bRCM = blockBandwidth(n, scrambled.rowStart, scrambled.column, order);
  std::printf("[ RCM      ] band of 3, %d blocks: natural %d, scrambled %d, RCM %d\n", n, bNatural, bScrambled, bRCM);
  EXPECT_EQ(bNatural, 3);
  EXPECT_LE(bRCM, bNatural);
  EXPECT_GT(bScrambled, 10 * bRCM);

  const int nx = 5, ny = 6, nz = 7, m = nx * ny * nz;
  const Edges lattice = latticeEdges(nx, ny, nz);
  const Pattern lex = patternOf(m, lattice), mixed = patternOf(m, relabelled(lattice, randomPermutation(m, 5)));
  const std::vector<int> latticeOrder = reverseCuthillMcKee(m, mixed.rowStart, mixed.column);
  ASSERT_TRUE(isPermutation(latticeOrder, m));
  const int lNatural = blockBandwidth(m, lex.rowStart, lex.column);
  const int lScrambled = blockBandwidth(m, mixed.rowStart, mixed.column);
  const int lRCM = blockBandwidth(m, mixed.rowStart, mixed.column, latticeOrder);
  std::printf("[ RCM      ] %dx%dx%d lattice: natural %d, scrambled %d, RCM %d\n", nx, ny, nz, lNatural, lScrambled, lRCM);
  EXPECT_EQ(lNatural, nx * ny);
  EXPECT_LE(lRCM, lNatural);
  EXPECT_GT(lScrambled, 4 * lRCM);

  // Two bands and three isolated blocks, interleaved.
  Edges pieces;
  for (int i = 0; i + 2 < 20; i += 2) pieces.emplace_back(i, i + 2), pieces.emplace_back(i + 1, i + 3);
  const Pattern split = patternOf(23, pieces);
  EXPECT_TRUE(isPermutation(reverseCuthillMcKee(23, split.rowStart, split.column), 23));
  EXPECT_TRUE(reverseCuthillMcKee(0, {0}, {}).empty());
}

// Block-tridiagonal and tree patterns have no fill in the RCM order (a path stays a path; in a tree
// reversed breadth-first order eliminates every block after its children): IC0 is the exact
// Cholesky factor and (L Lᵀ)⁻¹ r the dense solve, to rounding. Also in place (r = z).
TEST(BlockIncompleteCholesky, IsExactForTridiagonalAndTreePatterns) {
  std::mt19937 rng(7);
  Edges path, tree;
  const int n = 40;
  for (int i = 0; i + 1 < n; ++i) path.emplace_back(i, i + 1);
  for (int i = 1; i < n; ++i) tree.emplace_back(i, std::uniform_int_distribution<int>(0, i - 1)(rng));
  // Scramble the path so that RCM has work to do.
  const Edges scrambledPath = relabelled(path, randomPermutation(n, 11));
  int seed = 1;
  for (const Edges* edges : std::vector<const Edges*>{&scrambledPath, &tree}) {
    const Pattern p = patternOf(n, *edges);
    // Strong coupling (off-diagonal blocks comparable to the diagonal): any dropped fill would show.
    const Eigen::MatrixXd A = randomSPD(n, *edges, 1.0, 0.1, seed++);
    const DeviceMatrix device(p, A);
    for (double shift : {0.0, 2.5}) {
      BlockIncompleteCholesky ic;
      const BlockIncompleteCholesky::Factorization& f = ic.factorize(device.view(), shift);
      EXPECT_EQ(f.shift, 0);
      EXPECT_EQ(f.attempts, 1);
      const Eigen::MatrixXd shifted = A + shift * Eigen::MatrixXd::Identity(6 * n, 6 * n);
      const Eigen::VectorXd r = gaussian(6 * n, 3);
      const Eigen::VectorXd want = shifted.llt().solve(r);
      const double error = (applyOnDevice(ic, r) - want).norm() / want.norm();
      // In place.
      DeviceBuffer<double> v(std::vector<double>(r.data(), r.data() + r.size()));
      ic.apply(v.data(), v.data());
      const std::vector<double> vh = v.toHost();
      const double inPlace = (Eigen::Map<const Eigen::VectorXd>(vh.data(), 6 * n) - want).norm() / want.norm();
      std::printf("[ IC0      ] %s, %d blocks, identity shift %.1f: levels %d/%d, |z - A^-1 r|/|A^-1 r| = %.1e "
                  "(in place %.1e)\n",
                  edges == &tree ? "tree" : "tridiagonal", n, shift, f.forwardLevels, f.backwardLevels, error, inPlace);
      EXPECT_LT(error, 1e-11);
      EXPECT_LT(inPlace, 1e-11);
    }
  }
}

// A general pattern (a 3D lattice with strong random couplings, and the actual R̃ = R^nf_FU + λI,
// λ = 6πηa, of 100 hard spheres at φ = 0.4 in a periodic box): preconditioned CG in double needs
// clearly fewer iterations with IC0 than with block-Jacobi, at the inner tolerance of SEASD's
// production runs (1e-4) and at 1e-8.
TEST(BlockIncompleteCholesky, CutsIterationsAgainstBlockJacobi) {
  const int nx = 6, ny = 6, nz = 6, m = nx * ny * nz;
  const Edges lattice = relabelled(latticeEdges(nx, ny, nz), randomPermutation(m, 9));
  const Pattern p = patternOf(m, lattice);
  const Eigen::MatrixXd A = randomSPD(m, lattice, 1.0, 0.5, 4);
  const DeviceMatrix device(p, A);
  BlockIncompleteCholesky ic;
  const BlockIncompleteCholesky::Factorization f = ic.factorize(device.view());
  const LinearMap matvec = [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(A * x); };
  const LinearMap incomplete = [&](const Eigen::VectorXd& r) { return applyOnDevice(ic, r); };
  const Eigen::VectorXd b = gaussian(6 * m, 1);
  Eigen::VectorXd x;
  for (double tolerance : {1e-4, 1e-8}) {
    const int jacobi = preconditionedCG(matvec, blockJacobi(A), b, tolerance, 2000, x);
    const int cholesky = preconditionedCG(matvec, incomplete, b, tolerance, 2000, x);
    std::printf("[ IC0      ] random SPD lattice %d blocks (shift %g, levels %d/%d): CG iterations to %.0e: block-Jacobi "
                "%d, IC0 %d\n",
                m, f.shift, f.forwardLevels, f.backwardLevels, tolerance, jacobi, cholesky);
    ASSERT_GT(jacobi, 0);
    ASSERT_GT(cholesky, 0);
    EXPECT_LT(cholesky, 0.7 * jacobi);
  }

  // The actual inner matrix of SEASD.
  const int n = 100;
  const double phi = 0.4;
  const InnerMatrix inner(n, phi);
  const lubrication::NearFieldMatrixHost& h = inner.host;
  const Eigen::MatrixXd& R = inner.dense;
  BlockIncompleteCholesky nearIC;
  const auto start = std::chrono::steady_clock::now();
  const BlockIncompleteCholesky::Factorization nf = nearIC.factorize(inner.view(), inner.lambda);
  const double factorMs = elapsedMilliseconds(start);
  const Pattern nearPattern{n, h.rowStart, h.column};
  const LinearMap nearMatvec = [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(R * x); };
  const LinearMap nearIncomplete = [&](const Eigen::VectorXd& r) { return applyOnDevice(nearIC, r); };
  const Eigen::VectorXd bn = gaussian(6 * n, 2);
  for (double tolerance : {1e-4, 1e-8}) {
    const int jacobi = preconditionedCG(nearMatvec, blockJacobi(R), bn, tolerance, 5000, x);
    const int cholesky = preconditionedCG(nearMatvec, nearIncomplete, bn, tolerance, 5000, x);
    std::printf("[ IC0      ] R^nf + 6 pi eta a I, N = %d at phi = %.2f (%lld off-diagonal blocks in L, bandwidth %d of "
                "natural %d, shift %g, levels %d/%d, factorised in %.1f ms): CG iterations to %.0e: block-Jacobi %d, IC0 %d\n",
                n, phi, nf.lowerBlocks, nf.bandwidth, blockBandwidth(n, nearPattern.rowStart, nearPattern.column), nf.shift,
                nf.forwardLevels, nf.backwardLevels, factorMs, tolerance, jacobi, cholesky);
    ASSERT_GT(jacobi, 0);
    ASSERT_GT(cholesky, 0);
    EXPECT_LT(cholesky, jacobi);
  }
}

// The multicolour order: a proper colouring (no stored off-diagonal block joins two rows of one
// colour, rows grouped by colour), a triangular solve in it has at most as many levels as colours,
// and IC0 in that order still beats block-Jacobi on SEASD's inner matrix (100 hard spheres at
// φ = 0.4; printed beside IC0 in RCM order, which drops less fill).
TEST(BlockIncompleteCholesky, MulticolourOrderHasFewLevelsAndStillCutsIterations) {
  const int n = 100;
  const double phi = 0.4;
  const InnerMatrix inner(n, phi);
  const lubrication::NearFieldMatrixHost& h = inner.host;
  const Eigen::MatrixXd& R = inner.dense;
  std::vector<int> colour;
  const std::vector<int> order = multicolourOrder(n, h.rowStart, h.column, &colour);
  ASSERT_EQ(int(colour.size()), n);
  const int colours = 1 + *std::max_element(colour.begin(), colour.end());
  ASSERT_GT(colours, 1);
  std::vector<int> sorted(order);
  std::sort(sorted.begin(), sorted.end());
  for (int q = 0; q < n; ++q) ASSERT_EQ(sorted[q], q) << "not a permutation";
  // A proper colouring (coupled rows differ), the order grouped by colour.
  for (int i = 0; i < n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k)
      if (h.column[k] != i) EXPECT_NE(colour[i], colour[h.column[k]]) << "rows " << i << ", " << h.column[k];
  for (int q = 1; q < n; ++q) EXPECT_LE(colour[order[q - 1]], colour[order[q]]) << "rows not grouped by colour";
  BlockIncompleteCholesky::Parameters mp;
  mp.ordering = BlockIncompleteCholesky::Ordering::multicolour;
  BlockIncompleteCholesky multicolour(mp), rcm;
  const BlockIncompleteCholesky::Factorization fm = multicolour.factorize(inner.view(), inner.lambda);
  const BlockIncompleteCholesky::Factorization fr = rcm.factorize(inner.view(), inner.lambda);
  EXPECT_LE(fm.forwardLevels, colours);
  EXPECT_LE(fm.backwardLevels, colours);
  EXPECT_LT(fm.forwardLevels, fr.forwardLevels);
  const LinearMap matvec = [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(R * x); };
  const LinearMap withMulticolour = [&](const Eigen::VectorXd& r) { return applyOnDevice(multicolour, r); };
  const LinearMap withRcm = [&](const Eigen::VectorXd& r) { return applyOnDevice(rcm, r); };
  const Eigen::VectorXd b = gaussian(6 * n, 2);
  Eigen::VectorXd x;
  for (double tolerance : {1e-4, 1e-8}) {
    const int jacobi = preconditionedCG(matvec, blockJacobi(R), b, tolerance, 5000, x);
    const int coloured = preconditionedCG(matvec, withMulticolour, b, tolerance, 5000, x);
    const int banded = preconditionedCG(matvec, withRcm, b, tolerance, 5000, x);
    std::printf("[ IC0      ] R^nf + 6 pi eta a I, N = %d at phi = %.2f: %d colours, levels %d/%d (RCM %d/%d); CG "
                "iterations to %.0e: block-Jacobi %d, IC0 multicolour %d (shift %g), IC0 RCM %d\n",
                n, phi, colours, fm.forwardLevels, fm.backwardLevels, fr.forwardLevels, fr.backwardLevels, tolerance,
                jacobi, coloured, fm.shift, banded);
    ASSERT_GT(jacobi, 0);
    ASSERT_GT(coloured, 0);
    EXPECT_LT(coloured, jacobi);
  }
}

// The frustrated 4-cycle (SPD, c = 0.65): plain IC0 breaks down at the last pivot; the shifted
// factorisation of A + λ_IC blockdiag(A) succeeds and reports λ_IC (> c√3 - 1 ≈ 0.126 by the
// analysis above), and CG with it converges to the solution.
TEST(BlockIncompleteCholesky, ShiftsAfterBreakdownAndReportsTheShift) {
  const double c = 0.65;
  const Eigen::MatrixXd A = frustratedCycle(c, 5);
  ASSERT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues().minCoeff(), 0);
  const DeviceMatrix device(patternOf(4, cycleEdges), A);
  BlockIncompleteCholesky ic;
  const BlockIncompleteCholesky::Factorization f = ic.factorize(device.view());
  std::printf("[ IC0      ] frustrated cycle c = %.2f: %d attempts, shift lambda_IC = %g\n", c, f.attempts, f.shift);
  EXPECT_GT(f.attempts, 1);
  EXPECT_GT(f.shift, c * std::sqrt(3.0) - 1);
  const Eigen::VectorXd b = gaussian(24, 8);
  Eigen::VectorXd x;
  const int iterations = preconditionedCG([&](const Eigen::VectorXd& v) { return Eigen::VectorXd(A * v); },
                                          [&](const Eigen::VectorXd& r) { return applyOnDevice(ic, r); }, b, 1e-10, 100, x);
  EXPECT_GT(iterations, 0);
  EXPECT_LT((x - A.llt().solve(b)).norm() / x.norm(), 1e-8);

  // Weakly coupled (c = 0.3): plain IC0 exists, no shift.
  const DeviceMatrix easy(patternOf(4, cycleEdges), frustratedCycle(0.3, 5));
  EXPECT_EQ(ic.factorize(easy.view()).shift, 0);
  EXPECT_EQ(ic.factorization().attempts, 1);
}

// Hopeless cases fail loudly, naming the block row and the pivot: a diagonal block that is not
// positive definite (no shift helps: InvalidArgument, before any retry), and a breakdown that the
// allowed shifts (maxShift) cannot cure (ConvergenceError). Bad patterns and parameters are
// InvalidArgument.
TEST(BlockIncompleteCholesky, FailsLoudlyWhenNoShiftHelps) {
  const int n = 5;
  Edges path;
  for (int i = 0; i + 1 < n; ++i) path.emplace_back(i, i + 1);
  Eigen::MatrixXd A = randomSPD(n, path, 0.3, 1.0, 2);
  A(6 * 3 + 4, 6 * 3 + 4) = -2;  // block row 3 indefinite
  const DeviceMatrix indefinite(patternOf(n, path), A);
  BlockIncompleteCholesky ic;
  const std::string m = stokesian::testing::messageOf([&] { ic.factorize(indefinite.view()); });
  std::printf("[ IC0      ] %s\n", m.c_str());
  EXPECT_NE(m.find("block row 3"), std::string::npos) << m;
  EXPECT_NE(m.find("pivot"), std::string::npos) << m;
  EXPECT_NE(m.find("component 4"), std::string::npos) << m;

  BlockIncompleteCholesky::Parameters small;
  small.maxShift = 0.05;
  BlockIncompleteCholesky limited(small);
  const DeviceMatrix cycle(patternOf(4, cycleEdges), frustratedCycle(0.65, 5));
  try {
    limited.factorize(cycle.view());
    ADD_FAILURE() << "no ConvergenceError";
  } catch (const ConvergenceError& e) {
    const std::string what = e.what();
    std::printf("[ IC0      ] %s\n", what.c_str());
    EXPECT_NE(what.find("block row"), std::string::npos) << what;
    EXPECT_NE(what.find("pivot"), std::string::npos) << what;
    EXPECT_NE(what.find("lambda_IC"), std::string::npos) << what;
  }

  // Bad patterns: asymmetric, a missing diagonal block.
  Pattern asymmetric = patternOf(3, {{0, 1}});
  asymmetric.column = {0, 1, 1, 2};  // row 1 lacks (1, 0)
  asymmetric.rowStart = {0, 2, 3, 4};
  const DeviceMatrix bad(asymmetric, Eigen::MatrixXd::Identity(18, 18));
  EXPECT_NE(stokesian::testing::messageOf([&] { ic.factorize(bad.view()); }).find("not symmetric"), std::string::npos);
  Pattern noDiagonal{2, {0, 1, 2}, {1, 0}};
  const DeviceMatrix bad2(noDiagonal, Eigen::MatrixXd::Identity(12, 12));
  EXPECT_NE(stokesian::testing::messageOf([&] { ic.factorize(bad2.view()); }).find("no diagonal block"), std::string::npos);
  BlockIncompleteCholesky::Parameters wrong;
  wrong.shiftGrowth = 1;
  EXPECT_THROW(BlockIncompleteCholesky{wrong}, InvalidArgument);
  wrong = {};
  wrong.firstShift = 0;
  EXPECT_THROW(BlockIncompleteCholesky{wrong}, InvalidArgument);
}
