#include "grainflow/solver/parallel/rank_grain_reduction.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

namespace grainflow::parallel {
namespace {

// inout[i] = in[i] + inout[i] for `len` ExactSums. MPI's buffers need not be aligned for the 128-bit integer,
// so each element is copied out and back.
void add_exact_sums(void* in, void* inout, int* len, MPI_Datatype*) {
  auto* a = static_cast<const unsigned char*>(in);
  auto* b = static_cast<unsigned char*>(inout);
  for (int i = 0; i < *len; ++i) {
    collapse::ExactSum x, y;
    std::memcpy(&x, a + i * sizeof x, sizeof x);
    std::memcpy(&y, b + i * sizeof y, sizeof y);
    collapse::combine(y, x);
    std::memcpy(b + i * sizeof y, &y, sizeof y);
  }
}

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("RankGrainReduction: ") + what + " failed");
}

}  // namespace

RankGrainReduction::RankGrainReduction(MPI_Comm comm) : comm_(comm) {
  check(MPI_Type_contiguous(static_cast<int>(sizeof(collapse::ExactSum)), MPI_BYTE, &sum_type_),
        "MPI_Type_contiguous");
  check(MPI_Type_commit(&sum_type_), "MPI_Type_commit");
  check(MPI_Op_create(&add_exact_sums, 1, &sum_op_), "MPI_Op_create");  // 1: commutative
}

RankGrainReduction::~RankGrainReduction() {
  if (sum_op_ != MPI_OP_NULL) MPI_Op_free(&sum_op_);
  if (sum_type_ != MPI_DATATYPE_NULL) MPI_Type_free(&sum_type_);
}

void RankGrainReduction::max(std::span<double> values) const {
  if (values.empty()) return;
  check(
      MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_MAX, comm_),
      "MPI_Allreduce (max)");
}

void RankGrainReduction::sum(std::span<collapse::ExactSum> values) const {
  if (values.empty()) return;
  check(
      MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), sum_type_, sum_op_, comm_),
      "MPI_Allreduce (exact sums)");
}

}  // namespace grainflow::parallel
