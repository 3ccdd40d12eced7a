#include "pirfnav/core/descriptor_search.h"

#include <Eigen/Core>

namespace pirfnav {

void DotBlock(const Descriptor* queries, int nq, const Descriptor* refs,
              int nr, float* out) {
  using RowMajor =
      Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<const RowMajor> q(queries[0].v, nq, kDescriptorLength);
  Eigen::Map<const RowMajor> r(refs[0].v, nr, kDescriptorLength);
  Eigen::Map<Eigen::MatrixXf> dots(out, nq, nr);
  dots.noalias() = q * r.transpose();
}

}  // namespace pirfnav
