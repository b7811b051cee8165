#pragma once
/// The C99 text an exported controller is made of, with @NAME@ placeholders that
/// codegen::export_controller fills in.

namespace buckrl::codegen {

/// buckrl_controller.h: the state struct, init, step, and what a loader needs.
extern const char* const kHeaderTemplate;
/// buckrl_controller_<variant>.c: the observation, the law, the modulator, and @CRITIC@.
extern const char* const kSourceTemplate;

}  // namespace buckrl::codegen
