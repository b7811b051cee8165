#pragma once
/// `buckrl export --policy CKPT --out DIR`: the policy as C99 (codegen::export_controller),
/// each variant compiled back and checked in closed loop against the C++ policy
/// (codegen::verify_export), and DIR/EXPORT.md with the resources and the checks.

#include <string>

namespace buckrl::tools {

struct ExportArgs {
  std::string policy;
  std::string out;
  bool verify = true;  ///< Compile and run both variants on the paper scenarios.
};

/// Returns the exit code: 0, or 3 when the float32 build misses the 99.9 % agreement or a
/// metric. Throws what export_controller and verify_export throw.
int run_export(const ExportArgs& a);

}  // namespace buckrl::tools
