#pragma once
/// An exported C controller (codegen::export_controller) run as a control::Controller: its
/// source compiled by the system C compiler into a shared object and loaded with dlopen, so
/// `buckrl eval -c c:DIR` scores exactly the code a microcontroller would run.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "control/controller.hpp"

namespace buckrl::codegen {

/// The C compiler's command line for the generated sources: C99, every warning an error.
inline constexpr const char* kCFlags = "-std=c99 -Wall -Wextra -Werror -pedantic";

/// Compiles `source` into a shared object `so_path` with `cc` (or $CC) and kCFlags. Returns
/// the compiler's output on failure, empty on success. Blocks for the compile (about 0.1 s).
std::string compile_shared(const std::string& source, const std::string& so_path);

/// An exported controller wherever it runs (compiled for this host, or on an emulated MCU):
/// a Controller that also tells the action of its last agent step.
class ExportedController : public control::Controller {
 public:
  /// The action of the last agent step (buckrl_action), -1 before the first.
  virtual int last_action() const = 0;
};

/// Contract: `update` once per switching period after `reset`, as every Controller; not
/// thread-safe; no allocation after construction. Throws std::runtime_error naming the file
/// when the source is missing, does not compile, or lacks the exported functions.
class CController final : public ExportedController {
 public:
  /// `dir` as export wrote it, `variant` "f32" or "q15".
  CController(const std::string& dir, const std::string& variant);
  ~CController() override;
  CController(const CController&) = delete;
  CController& operator=(const CController&) = delete;
  void reset() override;
  double update(const control::Measurement& m) override;
  std::string name() const override { return "c:" + variant_; }
  int last_action() const override;
  /// sizeof(buckrl_state) as compiled (bytes). O(1).
  std::size_t state_bytes() const { return state_bytes_; }

 private:
  std::string variant_, tmp_dir_;
  std::size_t state_bytes_ = 0;
  void* lib_ = nullptr;
  void (*init_)(void*) = nullptr;
  float (*step_)(void*, float, float, float) = nullptr;
  std::int32_t (*action_)(const void*) = nullptr;
  std::vector<std::uint64_t> state_;  // buckrl_state, 8-byte aligned
};

/// An export folder and variant from a controller spec PREFIX:DIR[:f32|:q15] (c:, pil:).
struct ExportSpec {
  std::string dir, variant;
};
/// Throws config::ConfigError when DIR is empty.
ExportSpec split_export_spec(const std::string& spec);

/// `c:DIR` or `c:DIR:q15` (controller specs of buckrl eval) as a controller; nullptr if `spec`
/// is not a c: spec.
std::unique_ptr<CController> make_c_controller(const std::string& spec);

}  // namespace buckrl::codegen
