#include "nf/estimation/parameters.h"

#include "nf/estimation/units.h"

namespace nf::est {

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
