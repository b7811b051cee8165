#pragma once
/// Versioned binary checkpoints of a DQN run.
///
/// Layout (little-endian): magic "BUCKRLCK", u32 format version; the architecture (u32 kind,
/// i32 obs_dim, num_actions, action_dim, u32 hidden count, i32 per hidden layer); u64 updates,
/// target version and env steps; u32 replay flag; the resolved config as text (u64 length,
/// bytes); online and target parameters, Adam moments (each u64 count, floats); optionally the
/// replay buffer; then a FNV-1a 64-bit checksum of all preceding bytes. Written to "PATH.tmp",
/// flushed and renamed over PATH, so a crash never leaves a half-written checkpoint under the real
/// name. Loading checks magic, version, length, checksum and architecture before touching anything,
/// and reports which failed.

#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rl/critic.hpp"
#include "rl/dqn.hpp"
#include "rl/replay.hpp"

namespace buckrl::rl {

inline constexpr std::uint32_t kCheckpointVersion = 1;

/// A checkpoint that cannot be used (missing, corrupt, truncated, foreign or mismatched); the
/// message names the file and the reason. Bad input: the CLI exits with 2.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CheckpointMeta {
  Architecture arch;
  std::uint64_t updates = 0;
  std::uint64_t target_version = 0;
  std::uint64_t env_steps = 0;
  std::string config_toml;  ///< The resolved run config that produced the weights.
  bool has_replay = false;
};

/// Writes `dqn` (and `replay` if non-null). Throws std::runtime_error naming the path on I/O
/// failure; the previous file under `path` is left intact.
void save_checkpoint(const std::string& path, const Dqn& dqn, const CheckpointMeta& meta,
                     const PrioritizedReplay* replay);

/// The bytes save_checkpoint writes (checksum included). O(parameters + replay size).
std::vector<std::uint8_t> serialize_checkpoint(const Dqn& dqn, const CheckpointMeta& meta,
                                               const PrioritizedReplay* replay);
/// Writes `bytes` to PATH.tmp, flushes and renames it over `path`. Throws std::runtime_error
/// naming the path; the previous file under `path` is left intact.
void write_checkpoint_file(const std::string& path, const std::vector<std::uint8_t>& bytes);

/// Checkpoints without stalling training on the disk: `save` serializes in the caller's thread
/// (the only stall: a copy of the weights and the replay) and writes in a background thread.
/// Contract: one writer per file; not thread-safe itself; a failed write is rethrown by the
/// next `save` or `wait`; the destructor waits for the write in flight.
class CheckpointWriter {
 public:
  CheckpointWriter() = default;
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;
  ~CheckpointWriter();
  /// Waits for the previous write, serializes, starts writing; returns the stall (s).
  double save(const std::string& path, const Dqn& dqn, const CheckpointMeta& meta,
              const PrioritizedReplay* replay);
  /// Waits for the write in flight; rethrows its failure.
  void wait();

 private:
  std::vector<std::uint8_t> bytes_;
  std::thread thread_;
  std::exception_ptr error_;
};

/// Reads only the metadata (architecture, counters, config) after verifying the whole file.
/// Throws CheckpointError with the path and the reason.
CheckpointMeta read_checkpoint_meta(const std::string& path);

/// Loads weights, Adam state and counters into `dqn` (whose architecture must match) and, if
/// `replay` is non-null and the file holds one, the replay. Throws std::runtime_error with the
/// path and the reason (CheckpointError); on failure `dqn` and `replay` are unchanged.
CheckpointMeta load_checkpoint(const std::string& path, Dqn& dqn, PrioritizedReplay* replay);

}  // namespace buckrl::rl
