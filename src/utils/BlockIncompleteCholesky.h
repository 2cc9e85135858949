#pragma once
// BlockIncompleteCholesky: a block IC(0) preconditioner z = (L Lᵀ)⁻¹ r for a symmetric positive
// definite block-sparse matrix A of 6x6 blocks, after a reverse Cuthill–McKee (RCM) reordering of
// its block graph. This is the inner preconditioner of SEASD (Wang & Brady, J. Comput. Phys. 306,
// 443 (2016), Sec. 4.1: "GMRES with an IC0 preconditioner [74]", the particles reordered by RCM
// first, since IC0 of the lubrication matrix may otherwise break down); [74] is Saad, Iterative
// Methods for Sparse Linear Systems (2nd ed., SIAM 2003): IC(0)/ILU(0) Sec. 10.3, RCM Sec. 3.3,
// level scheduling of triangular solves Sec. 11.6, the shifted incomplete factorisation (Manteuffel
// 1980) Sec. 10.8. Nothing here knows what the matrix means.
//
// Input (BlockSparseMatrix6View, device pointers): block CSR with `rows` block rows, rowStart
// (rows + 1), column (ascending within a row, the diagonal block present in every row, the
// pattern symmetric: (i, j) stored iff (j, i) is) and values (36 doubles per block, row-major).
// A is taken to be symmetric: only the blocks below the diagonal in the RCM order (and the
// diagonal ones) are read. NearFieldResistance's FU matrix is of this form.
//
// Factorisation (factorize(a, identityShift), once per matrix):
//  (1) Symbolic, on the HOST: the pattern (rowStart, column: O(nnz) ints, not the values) is
//      copied to the host once per factorisation, i.e. once per assembly of the matrix, and
//      checked; its RCM ordering (the default Parameters::ordering; multicolourOrder, below, is
//      the other: few levels, more iterations) (George–Liu pseudo-peripheral start per connected component,
//      Cuthill–McKee breadth-first search visiting neighbours by increasing degree, the whole
//      order reversed; O(nnz) time) narrows the band, so that the fill IC0 drops is small and IC0
//      less prone to break down [74]; then the lower pattern in that order, its transpose and the
//      levels (3), all uploaded.
//  (2) Numeric, on the DEVICE (level-scheduled, below), in double: block IC(0) of the shifted
//      matrix in the RCM order P (B_ij = A_{P(i)P(j)}),
//          Ã = B + σI + α·blockdiag(B + σI),   σ = identityShift,  α = λ_IC (the IC shift, >= 0):
//      L lower block triangular with the pattern of Ã's lower triangle, L Lᵀ = Ã on that pattern
//      (fill outside it dropped). Row by row ("up-looking", Saad's IKJ order): for j < i in the
//      pattern of row i, in ascending j,
//          L_ij = (Ã_ij - Σ_{k<j} L_ik L_jkᵀ) L_jj⁻ᵀ,  L_ii = chol(Ã_ii - Σ_{j<i} L_ij L_ijᵀ),
//      the sums over k in the patterns of both rows i and j (a merge of two sorted rows), L_ii the
//      dense 6x6 Cholesky factor, kept as (L_ii)⁻¹. Row i needs exactly the finished rows j < i
//      of its pattern, the dependencies of the forward solve, so the factorisation runs level by
//      level of (3), one parallelFor per level, a row per thread: O(Σ_i Σ_{j∈row i} (nnz_i +
//      nnz_j) 6³) flops, a few block products per nonzero block for neighbour-list patterns.
//      The shift α scales the diagonal blocks by (1 + α), i.e. damps the off-diagonal coupling by
//      1/(1 + α) relative to them: α → ∞ tends to block-Jacobi (the diagonal blocks of B + σI),
//      which exists whenever those blocks are positive definite; α = 0 is plain IC0.
//  Breakdown. A pivot d of a 6x6 Cholesky with d <= pivotTolerance · (the same diagonal entry of
//  Ã_ii before the updates) is a breakdown (non-positive to rounding). Plain IC0 (α = 0) is tried
//  first; after a breakdown α = Parameters::firstShift, then α times shiftGrowth, until the
//  factorisation succeeds (factorization().shift reports α, .attempts the tries; each attempt
//  brings one int back to the host: the first failed row). Errors:
//    * the diagonal block B_ii + σI itself not positive definite (no α can help: A is not SPD),
//      checked before the first attempt: InvalidArgument naming the block row (input
//      numbering), the component and the pivot;
//    * still breaking down at the last α of the sequence not above maxShift: ConvergenceError
//      naming that α, the block row (input numbering and RCM position), the component and pivot.
//  Bad patterns (unsorted, missing diagonal, asymmetric, out of range): InvalidArgument.
//  (3) Level scheduling (once per factorisation, Saad Sec. 11.6): row i of the forward solve
//      L y = r waits for the rows j < i of its pattern, so level(i) = 1 + max level(j) (0 without
//      any); rows of one level are independent. The backward solve Lᵀ z = y likewise from the
//      last row up. After RCM the levels are many: 47 for 100 spheres at φ = 0.4, 243 for 1000,
//      395 for 3000 (R^nf's pattern, cutoff s = 4), so each triangular solve is that many kernels.
//
// Application (apply(r, z)): z = (L Lᵀ)⁻¹ r = Pᵀ (L Lᵀ)⁻¹ P r on device vectors of 6·rows doubles
// in the input numbering ([6 entries of block row 0 | block row 1 | ...]); the permutation is
// folded into the triangular solves (no permuted copies). Each level is one parallelFor over its
// rows (utils/Launch.h: a kernel on CUDA, an OpenMP loop on the CPU), a row doing its 6x6 block
// products in double; the number of kernels is forwardLevels + backwardLevels (reported), the
// work ~ two block SpMVs with the lower triangle. r and z may be the same vector. Work is queued
// on the constructor's stream; on return z is queued there.
//
// Memory: the factor (lower triangle blocks, the inverted diagonal factors, the transposed
// pattern, the level lists) and one 6·rows work vector on the device; the matrix itself is read
// only during factorize() (it may change afterwards). One instance serves one host thread at a
// time.
#include <vector>

#include "utils/Buffer.h"
#include "utils/Stream.h"

namespace stokesian {

// A symmetric block-sparse matrix of 6x6 double blocks in block CSR (device pointers; see above).
struct BlockSparseMatrix6View {
  int rows = 0;
  const int* rowStart = nullptr;
  const int* column = nullptr;
  const double* values = nullptr;
};

// The reverse Cuthill–McKee order of the symmetric block graph given by a host block-CSR pattern
// (the diagonal entries are ignored): order[newIndex] = oldIndex, a permutation of [0, rows).
std::vector<int> reverseCuthillMcKee(int rows, const std::vector<int>& rowStart, const std::vector<int>& column);

// A multicolour order of the same graph: a greedy colouring (rows visited in RCM order, each given
// the smallest colour none of its coloured neighbours has), then the rows colour by colour, RCM
// order within a colour. No two rows of one colour are coupled, so a triangular solve in this
// order has at most as many levels as colours (for neighbour-list patterns ~10-30, against the
// hundreds of RCM's), at the price of some more fill dropped by IC0 (Saad, Sec. 12.4 [74]).
// colourOfRow, if given, receives each row's colour (0, 1, ...).
std::vector<int> multicolourOrder(int rows, const std::vector<int>& rowStart, const std::vector<int>& column,
                                  std::vector<int>* colourOfRow = nullptr);

// The block bandwidth max |position(i) - position(j)| over the stored blocks (i, j) of a host
// block-CSR pattern, position the inverse of `order` (the identity when order is empty).
int blockBandwidth(int rows, const std::vector<int>& rowStart, const std::vector<int>& column,
                   const std::vector<int>& order = {});

class BlockIncompleteCholesky {
 public:
  enum class Ordering {
    reverseCuthillMcKee,  // narrow band, little fill dropped; many levels (SEASD's choice)
    multicolour           // levels = colours: few kernels per solve on the GPU, more iterations
  };
  struct Parameters {
    Ordering ordering = Ordering::reverseCuthillMcKee;
    double firstShift = 1e-3;       // α of the first retry after plain IC0 broke down (> 0)
    double shiftGrowth = 4;         // α grows by this factor per further retry (> 1)
    double maxShift = 1e3;          // giving up beyond this α (>= firstShift)
    double pivotTolerance = 1e-12;  // a pivot at most this times its diagonal entry is a breakdown (in [0, 1))
  };
  struct Factorization {        // what the last factorize() did
    double shift = 0;           // α of the factor in use (0: plain IC0)
    int attempts = 0;           // factorisations tried (1: plain IC0 succeeded)
    int bandwidth = 0;          // block bandwidth in the chosen order
    int forwardLevels = 0;      // parallel steps of the forward solve
    int backwardLevels = 0;     // and of the backward solve
    long long lowerBlocks = 0;  // off-diagonal blocks of L
  };

  // Validates the parameters (InvalidArgument naming the field and its value). The stream must
  // outlive the instance; without one, the null stream.
  BlockIncompleteCholesky(const Parameters& parameters, const Stream& stream);
  explicit BlockIncompleteCholesky(const Parameters& parameters);
  BlockIncompleteCholesky();  // default parameters, null stream
  ~BlockIncompleteCholesky();
  BlockIncompleteCholesky(BlockIncompleteCholesky&&) noexcept;
  BlockIncompleteCholesky& operator=(BlockIncompleteCholesky&&) noexcept;
  BlockIncompleteCholesky(const BlockIncompleteCholesky&) = delete;
  BlockIncompleteCholesky& operator=(const BlockIncompleteCholesky&) = delete;

  // Orders and factorises A + identityShift·I (see the top; identityShift may be of either sign).
  // Replaces any previous factor (after a throw there is none: apply() refuses). Synchronises with
  // the stream (the pattern comes to the host; one int per attempt comes back).
  const Factorization& factorize(const BlockSparseMatrix6View& a, double identityShift = 0);
  // z = (L Lᵀ)⁻¹ r (device vectors of 6·rows() doubles, input numbering; r may be z).
  // InvalidArgument without a factor.
  void apply(const double* r, double* z);

  int rows() const { return rows_; }
  const Factorization& factorization() const { return factorization_; }
  const std::vector<int>& ordering() const { return order_; }  // order[newIndex] = oldIndex
  const Parameters& parameters() const { return parameters_; }

 private:
  Parameters parameters_;
  const Stream* stream_;
  int rows_ = 0;
  bool ready_ = false;  // a factor of the last factorize() is in place
  Factorization factorization_;
  std::vector<int> order_;
  std::vector<int> forwardLevelStart_, backwardLevelStart_;  // host: offsets into the level row lists
  DeviceBuffer<int> orderDevice_;
  DeviceBuffer<int> lowerRowStart_, lowerColumn_;            // strict lower triangle of L, RCM numbering
  DeviceBuffer<double> lowerBlocks_;                         // 36 per block, row-major
  DeviceBuffer<int> upperRowStart_, upperColumn_, upperBlock_;  // Lᵀ's rows: the lower block index of L_ji
  DeviceBuffer<double> diagonalInverse_;                     // (L_ii)⁻¹, 36 per row (lower triangular)
  DeviceBuffer<int> forwardRows_, backwardRows_;             // rows grouped by level
  DeviceBuffer<int> lowerSource_, diagonalSource_;           // input block index of each L_ij, L_ii
  DeviceBuffer<int> failedComponent_;                        // per row: the failed pivot's component, or -1
  DeviceBuffer<double> failedPivot_;                         // and the pivot
  DeviceBuffer<double> work_;                                // y of L y = P r (RCM numbering)
};

}  // namespace stokesian
