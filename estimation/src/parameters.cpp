#include "nf/estimation/parameters.h"

#include <cmath>
#include <stdexcept>

#include "nf/core/units.h"

namespace nf::est {

void validateErrorModel(const ImuErrorModel& model, const std::string& who) {
  const std::pair<const char*, double> levels[] = {{"gyro.bias_sigma", model.gyro.bias_sigma},
                                                   {"gyro.arw", model.gyro.arw},
                                                   {"gyro.rrw", model.gyro.rrw},
                                                   {"gyro.markov_sigma", model.gyro.markov_sigma},
                                                   {"accel.bias_sigma", model.accel.bias_sigma},
                                                   {"accel.vrw", model.accel.vrw}};
  for (const auto& [name, value] : levels) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(who + ": " + name + " must be finite and >= 0, got " + std::to_string(value));
    }
  }
  if (model.gyro.markov_sigma > 0.0 && !(model.gyro.markov_tau > 0.0 && std::isfinite(model.gyro.markov_tau))) {
    throw std::invalid_argument(who + ": gyro.markov_tau must be finite and > 0 when markov_sigma > 0");
  }
}

Parameters Parameters::reference() {
  using namespace nf::units;
  Parameters p;
  p.imu.gyro.bias_sigma = 0.10 * kDegPerHour;
  p.imu.gyro.arw = 0.008 * kDegPerRootHour;
  p.imu.gyro.rrw = 0.80 * kDegPerHourPerRootHour;
  p.imu.gyro.markov_sigma = 0.10 * kDegPerHour;
  p.imu.gyro.markov_tau = 60.0;
  p.imu.accel.bias_sigma = 100.0 * kMicroG;
  p.imu.accel.vrw = 20.0 * kMicroGPerRootHz;
  p.site.latitude = degToRad(28.22);
  p.site.height = 0.0;
  p.tuning.init_level_sigma = degToRad(0.1);
  p.tuning.init_heading_sigma = degToRad(1.0);
  p.tuning.init_velocity_sigma = 0.01;
  p.tuning.velocity_meas_sigma = 0.01;
  p.tuning.ext_exact_noise_fraction = 0.05;
  p.schedule.duration = 600.0;
  p.schedule.filter_dt = 0.04;
  p.schedule.rotation_rate = 10.0 * kDegPerSecond;
  p.schedule.flip_time = 300.0;
  p.schedule.flip_duration = 18.0;
  return p;
}

}  // namespace nf::est
