#include "pirfnav/core/descriptor_search.h"

#include <Eigen/Core>

#include "pirfnav/core/checked_range.h"

namespace pirfnav {

void DotBlock(const Descriptor* queries, int nq, const Descriptor* refs,
              int nr, float* out) {
  // Compiled without the sanitizers in their build (checked_range.h): the
  // three ranges are checked here, whole, instead of per packet.
  PIRFNAV_CHECK_RANGE(queries, nq);
  PIRFNAV_CHECK_RANGE(refs, nr);
  PIRFNAV_CHECK_RANGE(out, static_cast<std::size_t>(nq) * nr);
  using RowMajor =
      Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<const RowMajor> q(queries[0].v, nq, kDescriptorLength);
  Eigen::Map<const RowMajor> r(refs[0].v, nr, kDescriptorLength);
  Eigen::Map<Eigen::MatrixXf> dots(out, nq, nr);
  dots.noalias() = q * r.transpose();
}

}  // namespace pirfnav
