#include "utils/BlockIncompleteCholesky.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>

#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/KrylovVectors.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

// ---- Dense 6x6 blocks (row-major doubles) -------------------------------------------------------

// c -= a bᵀ
SK_HD void subtractProductTransposed(const double* a, const double* b, double* c) {
  for (int r = 0; r < 6; ++r)
    for (int col = 0; col < 6; ++col) {
      double sum = 0;
      for (int k = 0; k < 6; ++k) sum += a[6 * r + k] * b[6 * col + k];
      c[6 * r + col] -= sum;
    }
}

// out = a lᵀ for the lower triangular l; with l = (L_jj)⁻¹ this is L_ij = B L_jj⁻ᵀ.
SK_HD void multiplyByLowerTransposed(const double* a, const double* l, double* out) {
  for (int r = 0; r < 6; ++r)
    for (int col = 0; col < 6; ++col) {
      double sum = 0;
      for (int k = 0; k <= col; ++k) sum += a[6 * r + k] * l[6 * col + k];
      out[6 * r + col] = sum;
    }
}

// Where a 6x6 Cholesky broke down (component < 0: it did not).
struct PivotFailure {
  int component;
  double pivot;
};

// In place: s (symmetric, lower part read) -> its lower Cholesky factor. A pivot d with
// d <= tolerance·|reference_c| (reference: the diagonal before any updates) is a breakdown.
SK_HD PivotFailure cholesky6(double* s, const double* reference, double tolerance) {
  for (int c = 0; c < 6; ++c) {
    double d = s[7 * c];
    for (int k = 0; k < c; ++k) d -= s[6 * c + k] * s[6 * c + k];
    if (!(d > tolerance * fabs(reference[c]))) return {c, d};
    const double root = sqrt(d);
    s[7 * c] = root;
    for (int r = c + 1; r < 6; ++r) {
      double v = s[6 * r + c];
      for (int k = 0; k < c; ++k) v -= s[6 * r + k] * s[6 * c + k];
      s[6 * r + c] = v / root;
    }
    for (int col = c + 1; col < 6; ++col) s[6 * c + col] = 0;
  }
  return {-1, 0};
}

// out = l⁻¹ for the lower triangular l with a positive diagonal (forward substitution on I).
SK_HD void invertLower6(const double* l, double* out) {
  for (int col = 0; col < 6; ++col)
    for (int r = 0; r < 6; ++r) {
      if (r < col) {
        out[6 * r + col] = 0;
        continue;
      }
      double v = r == col ? 1.0 : 0.0;
      for (int k = col; k < r; ++k) v -= l[6 * r + k] * out[6 * k + col];
      out[6 * r + col] = v / l[7 * r];
    }
}

// ---- Factorisation kernels (device) -------------------------------------------------------------

// B_ii + σI of RCM row `row` into d (36) and its diagonal into reference (6), scaled by `scale`.
SK_HD void shiftedDiagonal(const double* values, const int* diagonalSource, int row, double identityShift, double scale,
                           double* d, double* reference) {
  const double* a = values + 36 * std::int64_t(diagonalSource[row]);
  for (int e = 0; e < 36; ++e) d[e] = scale * a[e];
  for (int c = 0; c < 6; ++c) {
    d[7 * c] += scale * identityShift;
    reference[c] = d[7 * c];
  }
}

// Per row: the component of a failed pivot (-1: none) and the pivot.
struct FailureRecord {
  int* component;
  double* pivot;
  SK_HD void write(int row, const PivotFailure& f) const {
    component[row] = f.component;
    pivot[row] = f.pivot;
  }
};

// Per RCM row: is B_ii + σI positive definite on its own?
struct DiagonalDefiniteness {
  const double* values;
  const int* diagonalSource;
  double identityShift, tolerance;
  FailureRecord failure;
  SK_HD void operator()(int row) const {
    double d[36], reference[6];
    shiftedDiagonal(values, diagonalSource, row, identityShift, 1.0, d, reference);
    failure.write(row, cholesky6(d, reference, tolerance));
  }
};

struct CopyLowerBlocks {  // L_ij starts as B_ij (the input block lowerSource[p])
  const double* values;
  const int* lowerSource;
  double* lower;
  SK_HD void operator()(int p) const {
    for (int e = 0; e < 36; ++e) lower[36 * std::int64_t(p) + e] = values[36 * std::int64_t(lowerSource[p]) + e];
  }
};

// The rows of one forward level of Ã = B + σI + α blockdiag(B + σI) (up-looking IC(0), see the
// header): row i needs only rows j < i of its pattern, all on earlier levels.
struct FactorLevel {
  const int* levelRows;
  const int* rowStart;
  const int* column;
  const double* values;
  const int* diagonalSource;
  double identityShift, alpha, tolerance;
  double* lower;
  double* diagonalInverse;
  FailureRecord failure;

  SK_HD void operator()(int t) const {
    const int row = levelRows[t];
    for (int p = rowStart[row]; p < rowStart[row + 1]; ++p) {
      const int j = column[p];
      double b[36];
      for (int e = 0; e < 36; ++e) b[e] = lower[36 * std::int64_t(p) + e];
      // Σ_{k<j} L_ik L_jkᵀ over the common pattern: merge row `row` (before p) with row j.
      int q = rowStart[j];
      for (int m = rowStart[row]; m < p && q < rowStart[j + 1];) {
        if (column[m] < column[q]) ++m;
        else if (column[q] < column[m]) ++q;
        else subtractProductTransposed(lower + 36 * std::int64_t(m++), lower + 36 * std::int64_t(q++), b);
      }
      multiplyByLowerTransposed(b, diagonalInverse + 36 * std::int64_t(j), lower + 36 * std::int64_t(p));
    }
    double s[36], reference[6];
    shiftedDiagonal(values, diagonalSource, row, identityShift, 1 + alpha, s, reference);
    for (int p = rowStart[row]; p < rowStart[row + 1]; ++p)
      subtractProductTransposed(lower + 36 * std::int64_t(p), lower + 36 * std::int64_t(p), s);
    const PivotFailure f = cholesky6(s, reference, tolerance);
    failure.write(row, f);
    if (f.component < 0) invertLower6(s, diagonalInverse + 36 * std::int64_t(row));
  }
};

struct FirstFailedRow {  // row if its pivot failed, else `none`
  const int* failedComponent;
  int none;
  SK_HD int operator()(int row) const { return failedComponent[row] >= 0 ? row : none; }
};

void validatePattern(int rows, const std::vector<int>& rowStart, const std::vector<int>& column) {
  require(rowStart.size() == std::size_t(rows) + 1 && rowStart[0] == 0,
          "BlockIncompleteCholesky: rowStart must have rows + 1 entries starting at 0");
  for (int i = 0; i < rows; ++i) {
    require(rowStart[i + 1] >= rowStart[i], "BlockIncompleteCholesky: rowStart decreases at block row ", i);
    bool diagonal = false;
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const int j = column[k];
      require(j >= 0 && j < rows, "BlockIncompleteCholesky: block row ", i, " has column ", j, " outside [0, ", rows, ")");
      require(k == rowStart[i] || column[k - 1] < j, "BlockIncompleteCholesky: the columns of block row ", i,
              " are not strictly ascending");
      diagonal = diagonal || j == i;
      const auto begin = column.begin() + rowStart[j], end = column.begin() + rowStart[j + 1];
      require(std::binary_search(begin, end, i), "BlockIncompleteCholesky: the pattern is not symmetric: block (", i, ", ",
              j, ") is stored, (", j, ", ", i, ") is not");
    }
    require(diagonal, "BlockIncompleteCholesky: block row ", i, " has no diagonal block");
  }
}

// ---- Level-scheduled triangular solves (device) ------------------------------------------------

// Forward solve of L y = P r for the rows of one level: y_I = L_II⁻¹ (r_{P(I)} - Σ_{J<I} L_IJ y_J).
struct ForwardLevel {
  const int* levelRows;
  const int* order;
  const int* rowStart;
  const int* column;
  const double* blocks;
  const double* diagonalInverse;
  const double* r;
  double* y;

  SK_HD void operator()(int t) const {
    const int row = levelRows[t];
    double s[6];
    for (int c = 0; c < 6; ++c) s[c] = r[6 * std::int64_t(order[row]) + c];
    for (int k = rowStart[row]; k < rowStart[row + 1]; ++k) {
      const double* b = blocks + 36 * std::int64_t(k);
      const double* yj = y + 6 * std::int64_t(column[k]);
      for (int a = 0; a < 6; ++a)
        for (int c = 0; c < 6; ++c) s[a] -= b[6 * a + c] * yj[c];
    }
    const double* d = diagonalInverse + 36 * std::int64_t(row);
    for (int a = 0; a < 6; ++a) {
      double sum = 0;
      for (int c = 0; c <= a; ++c) sum += d[6 * a + c] * s[c];
      y[6 * std::int64_t(row) + a] = sum;
    }
  }
};

// Backward solve of Lᵀ w = y, z = Pᵀ w, for the rows of one level: w_I = L_II⁻ᵀ (y_I - Σ_{J>I}
// L_JIᵀ w_J), w_J read from z at P(J).
struct BackwardLevel {
  const int* levelRows;
  const int* order;
  const int* rowStart;   // of Lᵀ's strict upper triangle
  const int* column;
  const int* lowerBlock;  // index of L_JI among the lower blocks
  const double* blocks;
  const double* diagonalInverse;
  const double* y;
  double* z;

  SK_HD void operator()(int t) const {
    const int row = levelRows[t];
    double s[6];
    for (int c = 0; c < 6; ++c) s[c] = y[6 * std::int64_t(row) + c];
    for (int k = rowStart[row]; k < rowStart[row + 1]; ++k) {
      const double* b = blocks + 36 * std::int64_t(lowerBlock[k]);
      const double* wj = z + 6 * std::int64_t(order[column[k]]);
      for (int a = 0; a < 6; ++a)
        for (int c = 0; c < 6; ++c) s[a] -= b[6 * c + a] * wj[c];
    }
    const double* d = diagonalInverse + 36 * std::int64_t(row);
    for (int a = 0; a < 6; ++a) {
      double sum = 0;
      for (int c = a; c < 6; ++c) sum += d[6 * c + a] * s[c];
      z[6 * std::int64_t(order[row]) + a] = sum;
    }
  }
};

// Rows grouped by level (counting sort): rows of level l are list[start[l] .. start[l + 1]).
void groupByLevel(const std::vector<int>& level, std::vector<int>& start, std::vector<int>& list) {
  const int levels = level.empty() ? 0 : 1 + *std::max_element(level.begin(), level.end());
  start.assign(levels + 1, 0);
  for (int l : level) ++start[l + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> next(start.begin(), start.end() - 1);
  list.resize(level.size());
  for (std::size_t i = 0; i < level.size(); ++i) list[next[level[i]]++] = int(i);
}

}  // namespace

std::vector<int> reverseCuthillMcKee(int rows, const std::vector<int>& rowStart, const std::vector<int>& column) {
  std::vector<int> degree(rows, 0);
  for (int i = 0; i < rows; ++i)
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) degree[i] += column[k] != i;
  // Breadth-first levels from root within its component (stamp-marked, no O(rows) resets): the
  // nodes in visiting order and the eccentricity of root.
  std::vector<int> stamp(rows, -1), depth(rows, 0), queue;
  int currentStamp = 0;
  auto breadthFirst = [&](int root) {
    ++currentStamp;
    queue.assign(1, root);
    stamp[root] = currentStamp;
    depth[root] = 0;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int v = queue[head];
      for (int k = rowStart[v]; k < rowStart[v + 1]; ++k) {
        const int j = column[k];
        if (stamp[j] == currentStamp) continue;
        stamp[j] = currentStamp;
        depth[j] = depth[v] + 1;
        queue.push_back(j);
      }
    }
    return depth[queue.back()];
  };
  std::vector<int> byDegree(rows);
  std::iota(byDegree.begin(), byDegree.end(), 0);
  std::stable_sort(byDegree.begin(), byDegree.end(), [&](int a, int b) { return degree[a] < degree[b]; });
  std::vector<char> placed(rows, 0);
  std::vector<int> order, neighbours;
  order.reserve(rows);
  for (int seed : byDegree) {
    if (placed[seed]) continue;
    // George–Liu pseudo-peripheral node: move to a least-degree node of the last level while
    // that increases the eccentricity.
    int root = seed, eccentricity = breadthFirst(seed);
    for (;;) {
      int candidate = queue.back();
      for (int v : queue)
        if (depth[v] == eccentricity && degree[v] < degree[candidate]) candidate = v;
      const int e = breadthFirst(candidate);
      if (e <= eccentricity) break;
      root = candidate, eccentricity = e;
    }
    // Cuthill–McKee from root: neighbours of each visited node by increasing degree.
    const std::size_t first = order.size();
    order.push_back(root);
    placed[root] = 1;
    for (std::size_t head = first; head < order.size(); ++head) {
      const int v = order[head];
      neighbours.clear();
      for (int k = rowStart[v]; k < rowStart[v + 1]; ++k)
        if (!placed[column[k]]) neighbours.push_back(column[k]);
      std::sort(neighbours.begin(), neighbours.end(),
                [&](int a, int b) { return degree[a] != degree[b] ? degree[a] < degree[b] : a < b; });
      for (int j : neighbours) placed[j] = 1, order.push_back(j);
    }
  }
  std::reverse(order.begin(), order.end());
  return order;
}

std::vector<int> multicolourOrder(int rows, const std::vector<int>& rowStart, const std::vector<int>& column,
                                  std::vector<int>* colourOfRow) {
  std::vector<int> colour(rows, -1), usedBy;  // usedBy[c] = the last row that saw colour c taken
  int count = 0;
  // Rows visited in RCM order (and kept in it within a colour): measured against the input order,
  // the same 14 colours for 100 spheres at φ = 0.4, but IC0 closer to RCM's (CG to 1e-4: 7
  // iterations against 8; SEASD N = 300, φ = 0.45: 365 inner iterations per step against 515, RCM
  // IC0 367), since neighbours that RCM keeps close share colours in a banded pattern.
  const std::vector<int> visit = reverseCuthillMcKee(rows, rowStart, column);
  for (int i : visit) {
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const int c = colour[column[k]];
      if (c >= 0) usedBy[c] = i;
    }
    int c = 0;
    while (c < count && usedBy[c] == i) ++c;
    if (c == count) usedBy.push_back(-1), ++count;
    colour[i] = c;
  }
  std::vector<int> order(visit);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return colour[a] < colour[b]; });
  if (colourOfRow) *colourOfRow = colour;
  return order;
}

int blockBandwidth(int rows, const std::vector<int>& rowStart, const std::vector<int>& column, const std::vector<int>& order) {
  std::vector<int> position(rows);
  if (order.empty())
    std::iota(position.begin(), position.end(), 0);
  else
    for (int p = 0; p < rows; ++p) position[order[p]] = p;
  int bandwidth = 0;
  for (int i = 0; i < rows; ++i)
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) bandwidth = std::max(bandwidth, std::abs(position[i] - position[column[k]]));
  return bandwidth;
}

BlockIncompleteCholesky::BlockIncompleteCholesky(const Parameters& parameters, const Stream& stream)
    : parameters_(parameters), stream_(&stream) {
  const Parameters& p = parameters_;
  require(p.firstShift > 0 && std::isfinite(p.firstShift), "BlockIncompleteCholesky: firstShift must be > 0, got ",
          p.firstShift);
  require(p.shiftGrowth > 1 && std::isfinite(p.shiftGrowth), "BlockIncompleteCholesky: shiftGrowth must be > 1, got ",
          p.shiftGrowth);
  require(p.maxShift >= p.firstShift && std::isfinite(p.maxShift), "BlockIncompleteCholesky: maxShift must be >= firstShift (",
          p.firstShift, "), got ", p.maxShift);
  require(p.ordering == Ordering::reverseCuthillMcKee || p.ordering == Ordering::multicolour,
          "BlockIncompleteCholesky: unknown ordering ", int(p.ordering));
  require(p.pivotTolerance >= 0 && p.pivotTolerance < 1, "BlockIncompleteCholesky: pivotTolerance must be in [0, 1), got ",
          p.pivotTolerance);
}
BlockIncompleteCholesky::BlockIncompleteCholesky(const Parameters& parameters)
    : BlockIncompleteCholesky(parameters, Stream::null()) {}
BlockIncompleteCholesky::BlockIncompleteCholesky() : BlockIncompleteCholesky(Parameters{}, Stream::null()) {}
BlockIncompleteCholesky::~BlockIncompleteCholesky() = default;
BlockIncompleteCholesky::BlockIncompleteCholesky(BlockIncompleteCholesky&&) noexcept = default;
BlockIncompleteCholesky& BlockIncompleteCholesky::operator=(BlockIncompleteCholesky&&) noexcept = default;

const BlockIncompleteCholesky::Factorization& BlockIncompleteCholesky::factorize(const BlockSparseMatrix6View& a,
                                                                                 double identityShift) {
  require(a.rows >= 0, "BlockIncompleteCholesky: negative number of block rows ", a.rows);
  require(std::isfinite(identityShift), "BlockIncompleteCholesky: identityShift must be finite, got ", identityShift);
  const int n = a.rows;
  stream_->synchronize();
  std::vector<int> rowStart(std::size_t(n) + 1, 0);
  if (n > 0) memory::copyToHost(rowStart.data(), a.rowStart, rowStart.size() * sizeof(int));
  const int nnz = rowStart[n];
  std::vector<int> column(nnz);
  if (nnz > 0) memory::copyToHost(column.data(), a.column, column.size() * sizeof(int));
  validatePattern(n, rowStart, column);
  ready_ = false;

  // (1) Symbolic: RCM, and the strict lower triangle in the new numbering (columns ascending), each
  // block remembered by its index in the input.
  std::vector<int> order = parameters_.ordering == Ordering::multicolour ? multicolourOrder(n, rowStart, column)
                                                                         : reverseCuthillMcKee(n, rowStart, column);
  std::vector<int> position(n);
  for (int p = 0; p < n; ++p) position[order[p]] = p;
  std::vector<int> lowerRowStart(std::size_t(n) + 1, 0), lowerColumn, lowerSource, diagonalSource(n);
  std::vector<std::pair<int, int>> entries;
  for (int row = 0; row < n; ++row) {
    const int i = order[row];
    entries.clear();
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const int col = position[column[k]];
      if (col < row) entries.emplace_back(col, k);
      if (col == row) diagonalSource[row] = k;
    }
    std::sort(entries.begin(), entries.end());
    for (const auto& [col, k] : entries) lowerColumn.push_back(col), lowerSource.push_back(k);
    lowerRowStart[row + 1] = int(lowerColumn.size());
  }
  const std::size_t lowerCount = lowerColumn.size();

  // (3) Levels (the numeric factorisation runs by forward levels too: row i of IC(0) needs the
  // finished rows j < i of its pattern, exactly as the forward solve does), and Lᵀ's rows (the
  // transpose of the lower pattern, rows ascending within each).
  std::vector<int> forwardLevel(n, 0), backwardLevel(n, 0);
  for (int row = 0; row < n; ++row)
    for (int p = lowerRowStart[row]; p < lowerRowStart[row + 1]; ++p)
      forwardLevel[row] = std::max(forwardLevel[row], forwardLevel[lowerColumn[p]] + 1);
  std::vector<int> upperRowStart(std::size_t(n) + 1, 0), upperColumn(lowerCount), upperBlock(lowerCount);
  for (std::size_t p = 0; p < lowerCount; ++p) ++upperRowStart[lowerColumn[p] + 1];
  std::partial_sum(upperRowStart.begin(), upperRowStart.end(), upperRowStart.begin());
  {
    std::vector<int> next(upperRowStart.begin(), upperRowStart.end() - 1);
    for (int row = 0; row < n; ++row)
      for (int p = lowerRowStart[row]; p < lowerRowStart[row + 1]; ++p) {
        const int slot = next[lowerColumn[p]]++;
        upperColumn[slot] = row;
        upperBlock[slot] = p;
      }
  }
  for (int row = n - 1; row >= 0; --row)
    for (int k = upperRowStart[row]; k < upperRowStart[row + 1]; ++k)
      backwardLevel[row] = std::max(backwardLevel[row], backwardLevel[upperColumn[k]] + 1);
  std::vector<int> forwardRows, backwardRows;
  groupByLevel(forwardLevel, forwardLevelStart_, forwardRows);
  groupByLevel(backwardLevel, backwardLevelStart_, backwardRows);

  rows_ = n;
  order_ = std::move(order);
  orderDevice_.copyFromHost(order_);
  lowerRowStart_.copyFromHost(lowerRowStart);
  lowerColumn_.copyFromHost(lowerColumn);
  upperRowStart_.copyFromHost(upperRowStart);
  upperColumn_.copyFromHost(upperColumn);
  upperBlock_.copyFromHost(upperBlock);
  forwardRows_.copyFromHost(forwardRows);
  backwardRows_.copyFromHost(backwardRows);
  lowerSource_.copyFromHost(lowerSource);
  diagonalSource_.copyFromHost(diagonalSource);
  lowerBlocks_.resize(36 * lowerCount);
  diagonalInverse_.resize(36 * std::size_t(n));
  work_.resize(6 * std::size_t(n));
  failedComponent_.resize(std::size_t(n));
  failedPivot_.resize(std::size_t(n));
  const FailureRecord failure{failedComponent_.data(), failedPivot_.data()};
  const Stream& stream = *stream_;
  const double tolerance = parameters_.pivotTolerance;
  // The first failed row (RCM position) and its failure, or -1: rows depending on a failed one
  // may fail in turn, but they come later in the RCM order, so the first is the genuine one.
  auto firstFailure = [&](PivotFailure& which) {
    const int row =
        algorithms::transformReduce(n, FirstFailedRow{failedComponent_.data(), n}, n, algorithms::Minimum{}, stream);
    if (row == n) return -1;
    memory::copyToHost(&which.component, failedComponent_.data() + row, sizeof(int));
    memory::copyToHost(&which.pivot, failedPivot_.data() + row, sizeof(double));
    return row;
  };

  // (2) Numeric. The diagonal blocks B_ii + σI must be positive definite on their own (else A is
  // not SPD and no shift can rescue the factorisation).
  PivotFailure which{};
  parallelFor(n, DiagonalDefiniteness{a.values, diagonalSource_.data(), identityShift, tolerance, failure}, stream);
  if (const int row = firstFailure(which); row >= 0)
    throw InvalidArgument(detail::concat("BlockIncompleteCholesky: the matrix is not positive definite: the diagonal block of "
                                         "block row ", order_[row], " (plus ", identityShift, " I) has the pivot ", which.pivot,
                                         " at component ", which.component, ", so no shift can make IC0 exist"));

  // Block IC(0) of Ã = B + σI + α blockdiag(B + σI), level by level; α = 0 first, then growing.
  Factorization f;
  f.bandwidth = blockBandwidth(n, rowStart, column, order_);
  f.lowerBlocks = (long long)lowerCount;
  f.forwardLevels = int(forwardLevelStart_.size()) - 1;
  f.backwardLevels = int(backwardLevelStart_.size()) - 1;
  for (double alpha = 0;;) {
    ++f.attempts;
    f.shift = alpha;
    parallelFor(int(lowerCount), CopyLowerBlocks{a.values, lowerSource_.data(), lowerBlocks_.data()}, stream);
    for (std::size_t l = 0; l + 1 < forwardLevelStart_.size(); ++l) {
      const int start = forwardLevelStart_[l];
      parallelFor(forwardLevelStart_[l + 1] - start,
                  FactorLevel{forwardRows_.data() + start, lowerRowStart_.data(), lowerColumn_.data(), a.values,
                              diagonalSource_.data(), identityShift, alpha, tolerance, lowerBlocks_.data(),
                              diagonalInverse_.data(), failure},
                  stream);
    }
    const int failedRow = firstFailure(which);
    if (failedRow < 0) break;
    const double next = alpha == 0 ? parameters_.firstShift : alpha * parameters_.shiftGrowth;
    if (next > parameters_.maxShift)
      throw ConvergenceError(detail::concat("BlockIncompleteCholesky: IC0 breaks down with the shift lambda_IC = ", alpha,
                                            " and maxShift = ", parameters_.maxShift, " allows no larger one (", f.attempts,
                                            " attempts): block row ", order_[failedRow], " (RCM position ", failedRow,
                                            ") has the pivot ", which.pivot, " at component ", which.component));
    alpha = next;
  }
  factorization_ = f;
  ready_ = true;
  return factorization_;
}

void BlockIncompleteCholesky::apply(const double* r, double* z) {
  require(ready_, "BlockIncompleteCholesky: apply() before a successful factorize()");
  const Stream& stream = *stream_;
  for (std::size_t l = 0; l + 1 < forwardLevelStart_.size(); ++l) {
    const int start = forwardLevelStart_[l];
    parallelFor(forwardLevelStart_[l + 1] - start,
                ForwardLevel{forwardRows_.data() + start, orderDevice_.data(), lowerRowStart_.data(), lowerColumn_.data(),
                             lowerBlocks_.data(), diagonalInverse_.data(), r, work_.data()},
                stream);
  }
  for (std::size_t l = 0; l + 1 < backwardLevelStart_.size(); ++l) {
    const int start = backwardLevelStart_[l];
    parallelFor(backwardLevelStart_[l + 1] - start,
                BackwardLevel{backwardRows_.data() + start, orderDevice_.data(), upperRowStart_.data(), upperColumn_.data(),
                              upperBlock_.data(), lowerBlocks_.data(), diagonalInverse_.data(), work_.data(), z},
                stream);
  }
}

}  // namespace stokesian
