#pragma once
// The measures of the grains over MPI ranks (collapse/grain_reduction.hpp): each rank gives its owned
// grains, and every rank gets the values of all of them. Maxima by MPI_MAX; the exact sums by a
// commutative MPI operation that adds their integers, so the result is the same bits on any rank count and
// for any order of the ranks' messages.
#include <mpi.h>

#include "grainflow/solver/collapse/grain_reduction.hpp"

namespace grainflow::parallel {

class RankGrainReduction final : public collapse::GrainReduction {
 public:
  // Every rank of `comm` takes part in each call, in the same order. The communicator stays the caller's.
  explicit RankGrainReduction(MPI_Comm comm);
  ~RankGrainReduction() override;
  RankGrainReduction(const RankGrainReduction&) = delete;
  RankGrainReduction& operator=(const RankGrainReduction&) = delete;

  void max(std::span<double> values) const override;
  void sum(std::span<collapse::ExactSum> values) const override;

 private:
  MPI_Comm comm_;
  MPI_Datatype sum_type_ = MPI_DATATYPE_NULL;  // one ExactSum, as bytes
  MPI_Op sum_op_ = MPI_OP_NULL;
};

}  // namespace grainflow::parallel
