#include "sim/batched.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/integrator.hpp"
#include "sim/platform.hpp"
#include "sim/simulator.hpp"

namespace buckrl::sim {

void PrintTo(Fidelity f, std::ostream* os) { *os << to_string(f); }

namespace {

PlantParams lane_plant(int i) {
  PlantParams p;
  p.inductance_h = 1.5e-3 + 0.25e-3 * i;
  p.capacitance_f = 120e-6 + 20e-6 * i;
  p.vin_v = 180.0 + 10.0 * i;
  p.load_resistance_ohm = 15.0 + 5.0 * i;
  return p;
}

double lane_duty(int k, int i) { return 0.5 + 0.08 * std::sin(0.05 * k + i); }

// Reference: each lane on its own scalar integrator, PWM segments of the same duty sequence.
void run_scalar(IntegratorKind kind, Fidelity f, int lanes, int periods,
                std::vector<PlantState>& out, PlantState start = {}, int rk4_substeps = 2) {
  IntegratorOptions o;
  o.rk4_substeps = rk4_substeps;
  auto integ = make_integrator(kind, o);
  out.assign(lanes, start);
  for (int i = 0; i < lanes; ++i) {
    const PlantParams p = lane_plant(i);
    const double T = p.period_s();
    for (int k = 0; k < periods; ++k) {
      const double d = lane_duty(k, i), pw = 100.0;
      if (f == Fidelity::kAveraged) {
        ASSERT_TRUE(integ->advance(p, {d, p.vin_v, pw}, T, out[i]).ok());
      } else {
        ASSERT_TRUE(integ->advance(p, {1.0, p.vin_v, pw}, d * T, out[i]).ok());
        ASSERT_TRUE(integ->advance(p, {0.0, p.vin_v, pw}, (1 - d) * T, out[i]).ok());
      }
    }
  }
}

void run_batched(int lanes, int periods, BatchedBuck& b, PlantState start = {}) {
  for (int i = 0; i < lanes; ++i) {
    b.set_plant(i, lane_plant(i));
    b.set_load_w(i, 100.0);
    b.set_state(i, start.il_a, start.vc_v);
  }
  Eigen::ArrayXd duty(lanes);
  for (int k = 0; k < periods; ++k) {
    for (int i = 0; i < lanes; ++i) duty[i] = lane_duty(k, i);
    b.step(duty);
  }
}

class BatchedFidelity : public ::testing::TestWithParam<Fidelity> {};

/// A plant model and an integrator; each integrator at its training default (rk4 2 steps per
/// interval, taylor5 1).
struct Kernel {
  Fidelity fidelity;
  BatchedIntegrator integrator;
};
void PrintTo(const Kernel& k, std::ostream* os) {
  *os << to_string(k.fidelity) << "/" << to_string(k.integrator);
}
int default_steps(BatchedIntegrator k) { return k == BatchedIntegrator::kRk4 ? 2 : 1; }

class BatchedKernel : public ::testing::TestWithParam<Kernel> {
 protected:
  BatchedBuck make(int lanes) const {
    return BatchedBuck(lanes, GetParam().fidelity, default_steps(GetParam().integrator),
                       GetParam().integrator);
  }
  Fidelity fidelity() const { return GetParam().fidelity; }
};

double max_error(const std::vector<PlantState>& x, const std::vector<PlantState>& ref) {
  double e = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i)
    e = std::max({e, std::fabs(x[i].vc_v - ref[i].vc_v), std::fabs(x[i].il_a - ref[i].il_a)});
  return e;
}

double max_error(const BatchedBuck& b, const std::vector<PlantState>& ref) {
  std::vector<PlantState> x(b.size());
  for (int i = 0; i < b.size(); ++i) x[i] = {b.il_a()[i], b.vc_v()[i], false};
  return max_error(x, ref);
}

// The Taylor step against RK4 with two steps per interval, the kernel's rk4 (built in), on
// the same lanes over 1000 periods of a varying duty from 100 V (above the CPL's Vmin all
// along: no step is redone). The reference is RK4 at 64 steps per interval, converged where
// CVODE at rtol 1e-10 is not (1e-7 V off both). Measured: switched 5.7e-8 against 1.7e-7,
// averaged 3.4e-7 against 1.7e-6.
TEST_P(BatchedFidelity, IsMoreAccurateThanTwoRk4StepsPerInterval) {
  const int lanes = 5, periods = 1000;
  const PlantState start{5.0, 100.0, false};
  BatchedBuck b(lanes, GetParam(), 1, BatchedIntegrator::kTaylor5);
  run_batched(lanes, periods, b, start);
  std::vector<PlantState> ref, rk4;
  run_scalar(IntegratorKind::kRk4, GetParam(), lanes, periods, ref, start, 64);
  run_scalar(IntegratorKind::kRk4, GetParam(), lanes, periods, rk4, start);
  const double taylor_error = max_error(b, ref), rk4_error = max_error(rk4, ref);
  EXPECT_LT(taylor_error, 0.5 * rk4_error) << "Taylor " << taylor_error << ", RK4 " << rk4_error;
  for (int i = 0; i < lanes; ++i) EXPECT_GT(ref[i].vc_v, 50.0) << "lane " << i;
}

// A start-up from 0 V into a 100 W CPL crosses its Vmin (50 V), where one branch's series
// does not hold: the crossing steps are redone with RK4, so the lanes stay on CVODE's path.
TEST_P(BatchedFidelity, AStepAcrossTheCplsVminIsRedone) {
  const int lanes = 5, periods = 200;
  BatchedBuck b(lanes, GetParam(), 1, BatchedIntegrator::kTaylor5);
  run_batched(lanes, periods, b);
  std::vector<PlantState> cvode;
  run_scalar(IntegratorKind::kCvode, GetParam(), lanes, periods, cvode);
  // Measured: 1.2e-5 (switched), 2.2e-5 (averaged); without the redo 1e-2 and 4e-2.
  EXPECT_LT(max_error(b, cvode), 1e-4);
  for (int i = 0; i < lanes; ++i) EXPECT_GT(cvode[i].vc_v, 50.0) << "lane " << i;
}

TEST_P(BatchedFidelity, Rk4EqualsScalarRk4LaneByLane) {
  const int lanes = 5, periods = 1000;
  BatchedBuck b(lanes, GetParam(), 2, BatchedIntegrator::kRk4);
  run_batched(lanes, periods, b);
  std::vector<PlantState> ref;
  run_scalar(IntegratorKind::kRk4, GetParam(), lanes, periods, ref);
  for (int i = 0; i < lanes; ++i) {
    EXPECT_NEAR(b.vc_v()[i], ref[i].vc_v, 1e-9) << "lane " << i;
    EXPECT_NEAR(b.il_a()[i], ref[i].il_a, 1e-9) << "lane " << i;
  }
}

TEST_P(BatchedKernel, AgreesWithCvode) {
  const int lanes = 5, periods = 1000;
  BatchedBuck b = make(lanes);
  run_batched(lanes, periods, b);
  std::vector<PlantState> ref;
  run_scalar(IntegratorKind::kCvode, fidelity(), lanes, periods, ref);
  for (int i = 0; i < lanes; ++i) {
    EXPECT_NEAR(b.vc_v()[i], ref[i].vc_v, 2e-4) << "lane " << i;
    EXPECT_NEAR(b.il_a()[i], ref[i].il_a, 2e-4) << "lane " << i;
    EXPECT_GT(ref[i].vc_v, 50.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Both, BatchedFidelity,
                         ::testing::Values(Fidelity::kSwitched, Fidelity::kAveraged),
                         [](const auto& info) { return std::string(to_string(info.param)); });
INSTANTIATE_TEST_SUITE_P(Every, BatchedKernel,
                         ::testing::Values(Kernel{Fidelity::kSwitched, BatchedIntegrator::kRk4},
                                           Kernel{Fidelity::kAveraged, BatchedIntegrator::kRk4},
                                           Kernel{Fidelity::kSwitched, BatchedIntegrator::kTaylor5},
                                           Kernel{Fidelity::kAveraged,
                                                  BatchedIntegrator::kTaylor5}),
                         [](const auto& info) {
                           return std::string(to_string(info.param.fidelity)) + "_" +
                                  std::string(to_string(info.param.integrator));
                         });

// Every parasitic on (DCR, switch resistance, dead time with its body diode, ESR) and a CPL:
// the batched kernel, which averages dead time into its interval, against CVODE splitting the
// period at every dead-time edge. Duties from 0.02 (under the dead time: no conduction at all)
// to 1 (no edges) exercise both ends. Measured worst lane: 4e-4 V, 4e-5 A after 1000 periods.
TEST_P(BatchedKernel, AgreesWithCvodeWithEveryParasiticOn) {
  const int lanes = 5, periods = 1000;
  auto plant = [](int i) {
    PlantParams p = lane_plant(i);
    p.inductor_resistance_ohm = 0.05;
    p.switch_resistance_ohm = 0.02 + 0.02 * i;
    p.dead_time_s = 100e-9 + 100e-9 * i;
    p.body_diode_drop_v = 0.8 + 0.1 * i;
    p.capacitor_esr_ohm = 0.02 + 0.03 * i;
    return p;
  };
  auto duty = [](int k, int i) {
    return k % 97 == 0 ? 0.02 * (i % 2) + (i == 4 ? 1.0 : 0.0) : lane_duty(k, i);
  };
  BatchedBuck b = make(lanes);
  for (int i = 0; i < lanes; ++i) {
    b.set_plant(i, plant(i));
    b.set_load_w(i, 100.0);
  }
  Eigen::ArrayXd d(lanes);
  for (int k = 0; k < periods; ++k) {
    for (int i = 0; i < lanes; ++i) d[i] = duty(k, i);
    b.step(d);
  }
  SimulatorOptions o;
  o.fidelity = fidelity();
  for (int i = 0; i < lanes; ++i) {
    Simulator sim(plant(i), StepSchedule(100.0), {}, o);
    PlantState x;
    double t = 0.0;
    for (int k = 0; k < periods; ++k) ASSERT_TRUE(sim.step_period(duty(k, i), t, x, nullptr).ok());
    EXPECT_NEAR(b.vc_v()[i], x.vc_v, 1e-3) << "lane " << i;
    EXPECT_NEAR(b.il_a()[i], x.il_a, 1e-3) << "lane " << i;
    EXPECT_GT(x.vc_v, 50.0);
  }
}

// The sensor filters (first-order anti-alias RCs on vo, iL and Vin) the kernel runs per
// substep against a scalar SensorFilter fed every CVODE segment of the same plant, parasitics
// and ESR on (vo jumps at each load step), corners from fs / 20 to 2 fs; the load steps.
TEST_P(BatchedKernel, ItsSensorFiltersAgreeWithTheScalarSimulatorsFeedingASensorFilter) {
  const int lanes = 4, periods = 600;
  auto plant = [](int i) {
    PlantParams p = lane_plant(i);
    p.switch_resistance_ohm = 0.05;
    p.dead_time_s = 200e-9;
    p.capacitor_esr_ohm = 0.1;
    return p;
  };
  auto platform = [](int i) {
    PlatformConfig c;
    c.vo.filter_hz = 1e3 * (1 + 13 * i);
    c.il.filter_hz = 40e3 / (1 + i);
    c.vin.filter_hz = i == 3 ? 0.0 : 5e3;  // lane 3 reads its true input
    return c;
  };
  auto load = [](int k) { return k < 300 ? 100.0 : 600.0; };
  BatchedBuck b = make(lanes);
  for (int i = 0; i < lanes; ++i) {
    b.set_plant(i, plant(i));
    b.set_load_w(i, load(0));
    const PlatformConfig c = platform(i);
    b.set_sensor_filter(i, c.vo.filter_tau_s(), c.il.filter_tau_s(), c.vin.filter_tau_s());
  }
  Eigen::ArrayXd d(lanes);
  for (int k = 0; k < periods; ++k) {
    for (int i = 0; i < lanes; ++i) {
      b.set_load_w(i, load(k));
      d[i] = lane_duty(k, i);
    }
    b.step(d);
  }
  SimulatorOptions o;
  o.fidelity = fidelity();
  for (int i = 0; i < lanes; ++i) {
    const PlantParams p = plant(i);
    const StepSchedule loads(
        std::vector<StepSchedule::Step>{{0.0, load(0)}, {300 * p.period_s(), load(300)}});
    Simulator sim(p, loads, {}, o);
    SensorFilter f(platform(i));
    PlantState x, seen;
    double t = 0.0, t_seen = 0.0;
    f.reset({output_voltage(p, x, load(0)), 0.0, p.vin_v});
    const Observer feed = [&](double t_end, const PlantState& st, const SegmentInput& u) {
      f.advance({output_voltage(p, seen, u.p_cpl_w), seen.il_a, u.vin_v},
                {output_voltage(p, st, u.p_cpl_w), st.il_a, u.vin_v}, t_end - t_seen);
      seen = st;
      t_seen = t_end;
    };
    for (int k = 0; k < periods; ++k)
      ASSERT_TRUE(sim.step_period(lane_duty(k, i), t, x, &feed).ok());
    const AdcReading y = f.output({output_voltage(p, x, load(periods - 1)), x.il_a, p.vin_v});
    EXPECT_NEAR(b.sensed_vo_v()[i], y.vo_v, 1e-3) << "lane " << i;
    EXPECT_NEAR(b.sensed_il_a()[i], y.il_a, 1e-3) << "lane " << i;
    EXPECT_NEAR(b.sensed_vin_v()[i], y.vin_v, 1e-9) << "lane " << i;
    EXPECT_GT(std::fabs(b.sensed_il_a()[i] - b.il_a()[i]), 1e-3) << "lane " << i;  // filtered
  }
}

// A lane's model does not depend on its neighbours': a diode lane with a switch resistance
// steps the same whether or not another lane of the batch has dead time.
TEST_P(BatchedKernel, ALaneDoesNotDependOnItsNeighboursDeadTime) {
  PlantParams diode;
  diode.topology = Topology::kDiode;
  diode.load_resistance_ohm = 20.0;
  diode.switch_resistance_ohm = 0.5;
  PlantParams dead;
  dead.dead_time_s = 500e-9;
  BatchedBuck alone = make(2), mixed = make(2);
  alone.set_plant(0, diode);
  alone.set_plant(1, PlantParams{});
  mixed.set_plant(0, diode);
  mixed.set_plant(1, dead);
  Eigen::ArrayXd duty = Eigen::ArrayXd::Constant(2, 0.5);
  for (int k = 0; k < 200; ++k) {
    alone.step(duty);
    mixed.step(duty);
  }
  EXPECT_EQ(alone.il_a()[0], mixed.il_a()[0]);
  EXPECT_EQ(alone.vc_v()[0], mixed.vc_v()[0]);
}

// A lane's state does not depend on its place in the batch: each of 67 lanes (not a multiple
// of a vector: the loops' remainders) with dead time, body diodes, Ron, ESR, diode lanes,
// sensor filters and a restart from rest (the CPL's branch below Vmin, the RK4 redo) equals
// the same lane run alone, bit for bit. A build with FMA (BUCKRL_NATIVE) may contract a
// vector body and its scalar remainder differently: there they agree to 1e-9.
#if defined(__FMA__)
constexpr double kLaneTolerance = 1e-9;
#else
constexpr double kLaneTolerance = 0.0;
#endif
TEST_P(BatchedKernel, ALaneStepsTheSameInABatchAsAlone) {
  const int n = 67, periods = 3000;
  auto setup = [](BatchedBuck& b, int slot, int i) {
    PlantParams p = lane_plant(i % 5);
    if (i % 2) {
      p.dead_time_s = 200e-9;
      p.body_diode_drop_v = 1.0;
      p.capacitor_esr_ohm = 0.1;
      p.switch_resistance_ohm = 0.05;
    }
    if (i % 7 == 3) p.topology = Topology::kDiode;
    b.set_plant(slot, p);
    b.set_load_w(slot, 100.0 + 10.0 * i);
    if (i % 11 == 5) b.set_sensor_filter(slot, 5e-6, 2e-6, 0.0);
  };
  BatchedBuck batch = make(n);
  for (int i = 0; i < n; ++i) setup(batch, i, i);
  Eigen::ArrayXd duty(n);
  for (int k = 0; k < periods; ++k) {
    for (int i = 0; i < n; ++i) duty[i] = lane_duty(k, i);
    if (k == 1500)
      for (int i = 0; i < n; i += 3) batch.set_state(i, 0.0, 0.0);
    batch.step(duty);
  }
  for (int i : {0, 3, 5, 10, 38, 66}) {  // plain, diode, filtered, diode, both, the last
    BatchedBuck alone = make(1);
    setup(alone, 0, i);
    Eigen::ArrayXd d(1);
    for (int k = 0; k < periods; ++k) {
      d[0] = lane_duty(k, i);
      if (k == 1500 && i % 3 == 0) alone.set_state(0, 0.0, 0.0);
      alone.step(d);
    }
    ASSERT_NEAR(batch.il_a()[i], alone.il_a()[0], kLaneTolerance) << "lane " << i;
    ASSERT_NEAR(batch.vc_v()[i], alone.vc_v()[0], kLaneTolerance) << "lane " << i;
    if (i % 11 == 5) {  // lanes without a filter are not filtered alone (sensed_vo_v's contract)
      ASSERT_NEAR(batch.sensed_vo_v()[i], alone.sensed_vo_v()[0], kLaneTolerance) << "lane " << i;
    }
  }
  EXPECT_GT(batch.vc_v().maxCoeff(), 50.0) << "the lanes reached the CPL's branch above Vmin";
}

// kRk4: the fused lane loop and Eigen's passes run the same arithmetic: every lane's state is the
// same bit for bit, with dead time, body diodes, Ron, ESR, diode lanes, sensor filters and a
// restart from rest (the CPL's branch below Vmin) among 67 lanes (not a multiple of a vector).
// A build with FMA (BUCKRL_NATIVE) contracts the two differently: there they agree to 1e-9.
#if defined(__FMA__)
constexpr double kLoopsTolerance = 1e-9;
#else
constexpr double kLoopsTolerance = 0.0;
#endif
TEST_P(BatchedFidelity, Rk4sFusedLoopsComputeWhatEigensPassesDoBitForBit) {
  const int n = 67;
  BatchedBuck fused(n, GetParam(), 2, BatchedIntegrator::kRk4, BatchedBuck::Loops::kFused);
  BatchedBuck eigen(n, GetParam(), 2, BatchedIntegrator::kRk4, BatchedBuck::Loops::kEigen);
  for (BatchedBuck* b : {&fused, &eigen})
    for (int i = 0; i < n; ++i) {
      PlantParams p = lane_plant(i % 5);
      if (i % 2) {
        p.dead_time_s = 200e-9;
        p.body_diode_drop_v = 1.0;
        p.capacitor_esr_ohm = 0.1;
        p.switch_resistance_ohm = 0.05;
      }
      if (i % 7 == 3) p.topology = Topology::kDiode;
      b->set_plant(i, p);
      b->set_load_w(i, 100.0 + 10.0 * i);
      if (i % 11 == 5) b->set_sensor_filter(i, 5e-6, 2e-6, 0.0);
    }
  Eigen::ArrayXd duty(n);
  for (int k = 0; k < 3000; ++k) {
    for (int i = 0; i < n; ++i) duty[i] = lane_duty(k, i);
    if (k == 1500)
      for (BatchedBuck* b : {&fused, &eigen})
        for (int i = 0; i < n; i += 3) b->set_state(i, 0.0, 0.0);
    fused.step(duty);
    eigen.step(duty);
  }
  for (int i = 0; i < n; ++i) {
    ASSERT_NEAR(fused.il_a()[i], eigen.il_a()[i], kLoopsTolerance) << "lane " << i;
    ASSERT_NEAR(fused.vc_v()[i], eigen.vc_v()[i], kLoopsTolerance) << "lane " << i;
    ASSERT_NEAR(fused.sensed_vo_v()[i], eigen.sensed_vo_v()[i], kLoopsTolerance) << "lane " << i;
  }
  EXPECT_GT(fused.vc_v().maxCoeff(), 50.0) << "the lanes reached the CPL's branch above Vmin";
}

// A synchronous converter discharging its output through the low-side switch: iL turns
// negative, and each dead time's current then flows through the high-side body diode (the node
// at Vin + Vf instead of -Vf). Against CVODE; Vin set after the plant (set_vin_v) in one lane,
// which must move the dead time's node voltage with it.
TEST_P(BatchedKernel, AgreesWithCvodeWhileTheDeadTimeCurrentIsNegative) {
  const int lanes = 3, periods = 400;
  auto plant = [](int i) {
    PlantParams p = lane_plant(i);
    p.load_resistance_ohm = 40.0;
    p.dead_time_s = 300e-9;
    p.body_diode_drop_v = 1.0;
    p.switch_resistance_ohm = 0.05;
    return p;
  };
  BatchedBuck b = make(lanes);
  for (int i = 0; i < lanes; ++i) {
    PlantParams p = plant(i);
    if (i == 2) p.vin_v = 120.0;  // then set_vin_v to plant(2)'s
    b.set_plant(i, p);
    b.set_load_w(i, 0.0);
    b.set_state(i, 0.0, 150.0);
  }
  b.set_vin_v(2, plant(2).vin_v);
  const double duty = 0.25;  // about 50 V against the 150 V start: iL swings negative
  double il_min_a = 0.0;
  for (int k = 0; k < periods; ++k) {
    b.step(Eigen::ArrayXd::Constant(lanes, duty));
    il_min_a = std::min(il_min_a, b.il_a().minCoeff());
  }
  EXPECT_LT(il_min_a, -2.0) << "the dead times saw a negative current";
  SimulatorOptions o;
  o.fidelity = fidelity();
  for (int i = 0; i < lanes; ++i) {
    Simulator sim(plant(i), StepSchedule(0.0), {}, o);
    PlantState x{0.0, 150.0, false};
    double t = 0.0;
    for (int k = 0; k < periods; ++k) ASSERT_TRUE(sim.step_period(duty, t, x, nullptr).ok());
    EXPECT_NEAR(b.vc_v()[i], x.vc_v, 1e-3) << "lane " << i;
    EXPECT_NEAR(b.il_a()[i], x.il_a, 1e-3) << "lane " << i;
  }
}

TEST_P(BatchedKernel, ClampsDutyAndDiodeCurrent) {
  BatchedBuck b = make(2);
  PlantParams diode;
  diode.topology = Topology::kDiode;
  diode.load_resistance_ohm = 1000.0;
  b.set_plant(0, diode);
  b.set_plant(1, diode);
  b.set_state(0, 0.5, 100.0);
  b.set_state(1, 0.5, 100.0);
  Eigen::ArrayXd duty(2);
  duty << -3.0, 0.0;  // -3 clamps to 0: both lanes identical, off all period
  b.step(duty);
  EXPECT_EQ(b.il_a()[0], 0.0);
  EXPECT_EQ(b.il_a()[0], b.il_a()[1]);
  EXPECT_EQ(b.vc_v()[0], b.vc_v()[1]);
}

}  // namespace
}  // namespace buckrl::sim
