#include "codegen/pil_controller.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "codegen/c_export.hpp"
#include "codegen/test_checkpoint.hpp"
#include "codegen/verify.hpp"
#include "util/test_files.hpp"

namespace buckrl::codegen {
namespace {

using util::slurp;
using util::temp_dir;

bool have_pil_tools() {
  return !find_program("arm-none-eabi-gcc").empty() && !find_program("qemu-system-arm").empty();
}
#define REQUIRE_PIL_TOOLS() \
  if (!have_pil_tools()) GTEST_SKIP() << "gcc-arm-none-eabi or qemu-system-arm is not installed"

control::Measurement sample(double vo_v) {
  control::Measurement m;
  m.vo_v = vo_v;
  m.il_a = 5.0;
  m.vin_v = 200.0;
  return m;
}

// The agreement on a trained policy, every duty computed inside QEMU: on the three
// paper scenarios f32 and Q15 take the C++ policy's action on >= 99.9 % of the agent steps
// whose action decides the duty, the float32 build ties it on every metric, and both compute
// the host C build's duty bit for bit (the same source on two instruction sets); each step fits
// the 20 kHz period at 168 MHz.
TEST(Pil, ATrainedPolicyRunsClosedLoopOnTheEmulatedMcuAsInC) {
  REQUIRE_PIL_TOOLS();
  const std::string dir = temp_dir("pil_trained");
  const std::string ckpt = trained_checkpoint(dir);
  export_controller(ckpt, dir + "/c", default_calibration());
  const auto checks = verify_export(ckpt, dir + "/c", {"paper-startup", "paper-500w", "paper-900w"},
                                    {"pil-f32", "pil-q15"});
  const std::string report = format_checks(checks);
  std::printf("%s", report.c_str());
  ASSERT_EQ(checks.size(), 6u);
  const CrossTarget t;
  for (const auto& k : checks) {
    EXPECT_GE(k.steps, 1000u) << k.scenario;
    EXPECT_GE(k.decided_agreement(), 0.999) << report;
    EXPECT_EQ(k.same_duty_as_host, k.periods) << report;
    EXPECT_EQ(k.instructions.steps, k.periods) << report;
    EXPECT_GT(k.instructions.min, 100u) << report;
    EXPECT_LE(k.instructions.max * t.cpi_high, 50e-6 * t.clock_hz) << report;
    EXPECT_GT(k.stack.step_bytes, 0u) << report;
    EXPECT_LT(k.stack.step_bytes, 4096u) << report;
    if (k.variant == "pil-f32") {
      EXPECT_TRUE(k.metrics_equal()) << report;
    }
    EXPECT_TRUE(k.metrics.complete) << report;
  }
}

// The count is of instructions: the image's calibration shows 25.6 SysTick ticks per
// instruction (25 MHz over 2^10 ns per instruction), and two runs count the same.
TEST(Pil, InstructionCountsAreCalibratedAndDeterministic) {
  REQUIRE_PIL_TOOLS();
  const std::string dir = temp_dir("pil_count");
  const std::string ckpt = random_checkpoint(default_config(), dir, 3);
  export_controller(ckpt, dir + "/c", {"paper-startup"});
  PilController p(dir + "/c", "f32");
  EXPECT_NEAR(p.ticks_per_instruction(), 25.6, 0.01);
  std::vector<std::uint32_t> first;
  for (int run = 0; run < 2; ++run) {
    p.reset();
    for (int i = 0; i < 200; ++i) {
      const double duty = p.update(sample(90.0 + 0.05 * i));
      ASSERT_TRUE(duty >= 0.0 && duty <= 1.0) << duty;
    }
    if (run == 0) first = p.step_instructions();
  }
  EXPECT_EQ(p.step_instructions(), first);
  EXPECT_EQ(first.size(), 200u);
  EXPECT_GE(p.last_action(), 0);
}

// Whether every thread of `pid` is in the stopped state ('T' in /proc/PID/task/*/stat) within
// `limit`: a group stop reaches each thread when it next runs.
bool stopped_within(pid_t pid, std::chrono::seconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  while (std::chrono::steady_clock::now() < until) {
    bool all = true;
    std::error_code ec;
    for (const auto& t : std::filesystem::directory_iterator(tasks, ec)) {
      std::ifstream f(t.path() / "stat");
      std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      const auto paren = stat.rfind(')');  // the name may hold spaces
      all = all && paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] == 'T';
    }
    if (all && !ec) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// A stopped (SIGSTOP) emulator is detected at the reply timeout, reported, and reaped.
TEST(Pil, AnEmulatorThatStopsAnsweringIsReportedWithinTheTimeoutAndReaped) {
  REQUIRE_PIL_TOOLS();
  const std::string dir = temp_dir("pil_hang");
  export_controller(random_checkpoint(default_config(), dir, 3), dir + "/c", {"paper-startup"});
  PilOptions o;
  o.reply_timeout_s = 1.5;
  PilController p(dir + "/c", "f32", o);
  const pid_t pid = p.pid();
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  // kill() returns before the stop takes hold: wait until /proc says it is stopped ('T'), or a
  // request sent at once can still be answered (seen once with every core busy).
  ASSERT_TRUE(stopped_within(pid, std::chrono::seconds(2)));
  const auto t0 = std::chrono::steady_clock::now();
  try {
    p.update(sample(50.0));
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer in 1.5 s"), std::string::npos) << e.what();
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 1.4);
  EXPECT_LT(waited, 5.0);
  EXPECT_EQ(::kill(pid, 0), -1);  // gone, not a zombie
  EXPECT_EQ(errno, ESRCH);
}

TEST(Pil, AnEmulatorKilledMidRunIsReportedWithItsSignal) {
  REQUIRE_PIL_TOOLS();
  const std::string dir = temp_dir("pil_kill");
  export_controller(random_checkpoint(default_config(), dir, 3), dir + "/c", {"paper-startup"});
  PilController p(dir + "/c", "q15");
  p.update(sample(10.0));
  ASSERT_EQ(::kill(p.pid(), SIGKILL), 0);
  try {
    for (int i = 0; i < 10; ++i) p.update(sample(10.0));
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("killed by signal 9"), std::string::npos) << e.what();
  }
}

// A controller that executes an undefined instruction: the image's fault handler names the pc.
TEST(Pil, AFaultOnTheMcuIsReportedWithItsProgramCounter) {
  REQUIRE_PIL_TOOLS();
  const std::string dir = temp_dir("pil_fault");
  export_controller(random_checkpoint(default_config(), dir, 3), dir + "/c", {"paper-startup"});
  std::string src = slurp(dir + "/c/buckrl_controller_f32.c");
  const std::string entry =
      "float buckrl_step(buckrl_state *s, float vo_v, float il_a, float vin_v) {";
  const auto at = src.find(entry);
  ASSERT_NE(at, std::string::npos);
  src.insert(at + entry.size(), "\n  if (vo_v > 99.0f) __asm volatile(\".short 0xde00\");");
  std::ofstream(dir + "/c/buckrl_controller_f32.c") << src;
  PilController p(dir + "/c", "f32");
  p.update(sample(10.0));
  try {
    p.update(sample(100.0));
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("faulted at pc 0x"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exited with code 3"), std::string::npos) << e.what();
  }
}

TEST(Pil, BadSpecsAreRefusedNamingWhatIsWrong) {
  EXPECT_EQ(make_pil_controller("c:/tmp"), nullptr);
  EXPECT_THROW(make_pil_controller("pil:"), std::exception);
  EXPECT_THROW(PilController("/tmp", "f64"), std::exception);
  if (!have_pil_tools()) return;
  try {
    make_pil_controller("pil:/nonexistent-export");
    FAIL() << "no throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("buckrl_controller.h"), std::string::npos) << e.what();
  }
}

TEST(Pil, InstructionStatsAreTheLeastTheMedianAndTheMost) {
  const InstructionStats s = instruction_stats({5, 1, 9, 3, 7});
  EXPECT_EQ(s.min, 1u);
  EXPECT_EQ(s.median, 5u);
  EXPECT_EQ(s.max, 9u);
  EXPECT_EQ(s.steps, 5u);
  EXPECT_EQ(instruction_stats({}).steps, 0u);
}

}  // namespace
}  // namespace buckrl::codegen
