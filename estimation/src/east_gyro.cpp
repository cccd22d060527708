#include "nf/estimation/east_gyro.h"

namespace nf::est {

std::vector<double> uncompensatedEastRate(const std::vector<ImuSample>& samples, const Eigen::Matrix3d& c_b_n) {
  std::vector<double> out;
  out.reserve(samples.size());
  const Eigen::RowVector3d east_row = c_b_n.row(1);
  for (const ImuSample& s : samples) out.push_back(east_row.dot(s.dtheta) / s.dt);
  return out;
}

void CompensatedEastGyro::add(const ImuSample& sample, double previous_table_angle, const Eigen::Matrix3d& c_before,
                              const Eigen::Matrix3d& c_after, const Eigen::Vector3d& drift) {
  if (sample.t <= skip_s_) return;
  const Eigen::Vector3d body =
      sample.dtheta - drift * sample.dt - (sample.table_angle - previous_table_angle) * Eigen::Vector3d::UnitZ();
  const Eigen::RowVector3d east_row = 0.5 * (c_before.row(1) + c_after.row(1));
  east_rate_.push_back(east_row.dot(body) / sample.dt);
}

}  // namespace nf::est
