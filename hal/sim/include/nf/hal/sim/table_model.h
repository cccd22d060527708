#pragma once
// Physical model of a rate table's axis for the simulated turntable: rate and acceleration limits,
// an in-position window with a settle time, encoder quantisation, e-stop and faults. It runs on the
// simulation's virtual clock (SimWorld advances it); it knows nothing of Modbus.
#include <cstdint>
#include <vector>

#include "nf/estimation/imu_simulator.h"
#include "nf/hal/turntable.h"

namespace nf::hal::sim {

struct TableDynamics {
  double max_rate = 1.0471975511965976;               ///< [rad/s] (60 deg/s)
  double default_accel = 0.3490658503988659;          ///< [rad/s^2] (20 deg/s^2) until the host writes one
  double max_accel = 1.7453292519943295;              ///< [rad/s^2] (100 deg/s^2): commands above are refused
  double estop_decel = 1.7453292519943295;            ///< [rad/s^2] e-stop braking
  double in_position_window = 1.7453292519943296e-5;  ///< [rad] (0.001 deg)
  double settle_time = 0.5;                           ///< [s] inside the window before in_position is set
  double at_rate_tolerance = 1.7453292519943296e-4;   ///< [rad/s] (0.01 deg/s)
  std::uint32_t encoder_counts_per_rev = 1u << 24;
};

/// One point of the table's true angle; between knots the angle is taken linear (SimWorld asks for
/// knots at most `max_knot_spacing` apart while the table accelerates).
using AngleKnot = est::AnglePoint;

/// The model's own view, in SI (the Modbus server converts to the register map).
struct TableState {
  double time = 0.0;
  double alpha = 0.0;     ///< true angle, unwrapped [rad]
  double rate = 0.0;      ///< true rate [rad/s]
  double position = 0.0;  ///< measured (quantised) angle in [0, 2π) [rad]
  std::uint32_t encoder_counts = 0;
  std::uint16_t flags = 0;
  TurntableFault fault = TurntableFault::kNone;

  bool has(std::uint16_t bit) const { return (flags & bit) != 0; }
};

class TableModel {
 public:
  TableModel(const TableDynamics& dynamics, double initial_angle, double start_time = 0.0);

  // Commands take effect at the model's current time. A command the table refuses in its state
  // (motion while a fault or e-stop is latched) returns false and changes nothing.
  bool commandMove(double target_angle);  ///< absolute, [0, 2π), shorter way round
  bool commandRate(double rate);
  void commandStop();
  void emergencyStop();
  void clearFault();
  bool home();  ///< move to 0 and set the homed flag on arrival
  bool setAccelLimit(double accel);
  /// Decelerate at the e-stop rate and latch `fault` (watchdog, drive fault...).
  void raiseFault(TurntableFault fault);
  /// Freeze the measured angle (a stuck encoder): the table moves, the encoder does not.
  void setEncoderStuck(bool stuck);

  /// Advance the true motion to t1 (>= time()), appending knots in (time(), t1] to `knots` when
  /// given; the last knot is always at t1.
  void advance(double t1, std::vector<AngleKnot>* knots = nullptr, double max_knot_spacing = 1e-3);

  double time() const { return time_; }
  double alpha() const { return alpha_; }
  double rate() const { return rate_; }
  double accelLimit() const { return accel_; }
  TableState state() const;
  /// The state with the motion of an earlier moment (its true angle and rate; the encoder
  /// quantises that angle) and the flags of now: what a controller that samples its encoder when
  /// a request arrives reports (hal/sim_timing.h).
  TableState stateAt(double time, double alpha, double rate) const;
  const TableDynamics& dynamics() const { return dynamics_; }

 private:
  enum class Mode { kIdle, kMove, kRun, kStop };
  void step(double h);  // one control step of at most the knot spacing
  void stepMove(double h, double limit);
  double quantise(double alpha) const;

  TableDynamics dynamics_;
  double time_;
  double alpha_;
  double rate_ = 0.0;
  double accel_;
  Mode mode_ = Mode::kIdle;
  double target_alpha_ = 0.0;  // unwrapped goal of a move
  double target_rate_ = 0.0;
  double in_window_since_ = -1.0;
  bool homing_ = false;
  bool homed_ = false;
  bool estop_ = false;
  bool encoder_stuck_ = false;
  double stuck_position_ = 0.0;
  TurntableFault fault_ = TurntableFault::kNone;
};

}  // namespace nf::hal::sim
