#pragma once
/// Processor in the loop: an exported controller cross-compiled for a Cortex-M4F
/// (codegen::build_image) and run inside `qemu-system-arm -M mps2-an386`, one exchange per
/// switching period over semihosting on a socket: the simulator stays on the host, the
/// emulated MCU computes every duty. QEMU runs with `-icount shift=10`, so its virtual clock
/// advances 1024 ns per instruction and the board's 25 MHz SysTick counts 25.6 ticks per
/// instruction; the image measures that figure at start (a block of 1000 NOPs) and the ticks
/// of every buckrl_step, so instructions per step are counted, not modelled.

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "codegen/c_controller.hpp"
#include "codegen/firmware.hpp"

namespace buckrl::codegen {

struct PilOptions {
  std::string opt = "O2";        ///< The image's optimization, O2 or Os.
  double reply_timeout_s = 5.0;  ///< An emulator silent this long is stopped and reported.
  CrossTarget target;
  std::string image_dir;  ///< Where the image is built; empty = a temporary folder.
};

/// The stack the emulated MCU's painted stack shows used, in bytes: below the main loop's
/// stack pointer at the buckrl_step call (the step's own), and in all since reset.
struct StackUse {
  std::uint32_t step_bytes = 0, total_bytes = 0;
};

/// Instructions per step over a run: the least, the median and the most.
struct InstructionStats {
  std::uint32_t min = 0, median = 0, max = 0;
  std::size_t steps = 0;
};
/// O(n log n); all zero for an empty `counts`.
InstructionStats instruction_stats(std::vector<std::uint32_t> counts);

/// Contract: as CController (`update` once per period after `reset`; not thread-safe); each
/// update blocks for one exchange with QEMU (about 60 us) and appends one count to
/// step_instructions (amortized allocation). Throws std::runtime_error naming the package when
/// qemu-system-arm or the cross toolchain is missing, and, stopping the emulator (no zombie),
/// when it gives no answer within reply_timeout_s, exits, faults or breaks the protocol.
class PilController final : public ExportedController {
 public:
  /// `dir` as export wrote it, `variant` "f32" or "q15". Builds the image and boots it.
  PilController(const std::string& dir, const std::string& variant, PilOptions o = {});
  ~PilController() override;
  PilController(const PilController&) = delete;
  PilController& operator=(const PilController&) = delete;
  void reset() override;
  double update(const control::Measurement& m) override;
  std::string name() const override { return "pil:" + variant_; }
  int last_action() const override { return action_; }

  /// Instructions of each buckrl_step since the last reset, in call order.
  const std::vector<std::uint32_t>& step_instructions() const { return instructions_; }
  /// Asks the MCU how deep its stack has been. Blocks for one exchange.
  StackUse stack_use();
  const Image& image() const { return image_; }
  /// SysTick ticks per instruction the image measured at start (25.6 expected).
  double ticks_per_instruction() const { return ticks_per_insn_; }
  /// The emulator's process id (it is stopped and reaped by the destructor).
  pid_t pid() const { return pid_; }

 private:
  void boot();
  void send(const void* data, std::size_t n);
  void receive(void* data, std::size_t n);
  void expect(char reply, const char* request);
  [[noreturn]] void fail(const std::string& why);
  void stop();

  std::string variant_, tmp_dir_;
  PilOptions opt_;
  Image image_;
  pid_t pid_ = -1;
  int fd_ = -1;
  std::uint32_t empty_ticks_ = 0;
  double ticks_per_insn_ = 0.0;
  int action_ = -1;
  std::vector<std::uint32_t> instructions_;
};

/// `pil:DIR`, `pil:DIR:q15` (or `:f32`) as a controller; nullptr if `spec` is not a pil:
/// spec.
std::unique_ptr<PilController> make_pil_controller(const std::string& spec);

/// An export's variant by name: "f32" and "q15" compiled for this host (CController),
/// "pil-f32" and "pil-q15" on the emulated Cortex-M4F (PilController, -O2), "pil-f32-Os" and
/// "pil-q15-Os" from -Os images.
std::unique_ptr<ExportedController> make_exported(const std::string& dir,
                                                  const std::string& variant);

}  // namespace buckrl::codegen
