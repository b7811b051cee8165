#include "rl/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace buckrl::rl {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  Architecture arch{CriticKind::kPaper, 6, 4, 2, {4, 8}};
  Matrix feats = (Matrix(4, 2) << 0.1f, 1.0f, 0.5f, 1.0f, 0.1f, 4.0f, 0.5f, 4.0f).finished();
  ReplayConfig rc;
  std::unique_ptr<Dqn> dqn;
  std::unique_ptr<PrioritizedReplay> replay;
  explicit Fixture(std::uint64_t seed) {
    rc.capacity = 16;
    dqn = std::make_unique<Dqn>(DqnConfig{}, make_critic(arch, feats, seed));
    replay = std::make_unique<PrioritizedReplay>(rc, 6, seed);
  }
  void train(int steps) {
    std::vector<float> o(6), x(6);
    for (int i = 0; i < 20; ++i) {
      for (int k = 0; k < 6; ++k) o[k] = 0.1f * (i + k), x[k] = -0.05f * (i - k);
      ASSERT_TRUE(replay->insert({o, i % 4, 0.1f * i, 0.9f, x}, 0.5 * i).ok());
    }
    Batch b;
    Vector td;
    for (int k = 0; k < steps; ++k) {
      ASSERT_TRUE(replay->sample(8, 0.5, b).ok());
      dqn->update(b, td);
      ASSERT_TRUE(replay->update_priorities(b.index, {td.data(), std::size_t(td.size())}).ok());
    }
  }
};

std::string temp(const std::string& name) {
  return ::testing::TempDir() + "/" + std::to_string(::getpid()) + "_" + name;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, RoundTripRestoresWeightsAdamCountersAndReplay) {
  Fixture a(1);
  a.train(30);
  const std::string path = temp("rt.ckpt");
  CheckpointMeta meta;
  meta.env_steps = 1234;
  meta.config_toml = "[run]\nseed = 1\n";
  save_checkpoint(path, *a.dqn, meta, a.replay.get());
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  Fixture b(2);  // different initial weights
  const CheckpointMeta got = load_checkpoint(path, *b.dqn, b.replay.get());
  EXPECT_EQ(got.env_steps, 1234u);
  EXPECT_EQ(got.config_toml, meta.config_toml);
  EXPECT_TRUE(got.has_replay);
  EXPECT_EQ(b.dqn->online().params(), a.dqn->online().params());
  EXPECT_EQ(b.dqn->target().params(), a.dqn->target().params());
  EXPECT_EQ(b.dqn->adam_m(), a.dqn->adam_m());
  EXPECT_EQ(b.dqn->updates(), a.dqn->updates());
  EXPECT_EQ(b.replay->size(), a.replay->size());
  EXPECT_EQ(b.replay->next_slot(), a.replay->next_slot());
  for (std::size_t i = 0; i < a.replay->size(); ++i)
    EXPECT_EQ(b.replay->leaf_priority(i), a.replay->leaf_priority(i));
  for (std::size_t i = 0; i < a.replay->size(); ++i) {
    const TransitionView x = a.replay->row(i), y = b.replay->row(i);
    EXPECT_TRUE(std::equal(x.obs.begin(), x.obs.end(), y.obs.begin()));
    EXPECT_TRUE(std::equal(x.next_obs.begin(), x.next_obs.end(), y.next_obs.begin()));
    EXPECT_EQ(x.action, y.action);
    EXPECT_EQ(x.reward, y.reward);
    EXPECT_EQ(x.discount, y.discount);
  }
  // Both continue identically.
  a.train(5);
  b.train(5);
  EXPECT_EQ(b.dqn->online().params(), a.dqn->online().params());
}

TEST(Checkpoint, CorruptTruncatedAndForeignFilesAreRefusedAndNothingChanges) {
  Fixture a(1);
  a.train(3);
  const std::string path = temp("bad.ckpt");
  save_checkpoint(path, *a.dqn, {}, nullptr);
  const std::string good = slurp(path);

  Fixture b(2);
  const Vector before = b.dqn->online().params();
  auto write = [&](const std::string& bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  };
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x5a;
  write(flipped);
  EXPECT_NE(error_of([&] { load_checkpoint(path, *b.dqn, nullptr); }).find("checksum"),
            std::string::npos);
  EXPECT_EQ(slurp(path), flipped);  // loading never rewrites the file
  write(good.substr(0, good.size() - 100));
  EXPECT_NE(error_of([&] { load_checkpoint(path, *b.dqn, nullptr); }).find(path),
            std::string::npos);
  write(good.substr(0, 10));
  EXPECT_NE(error_of([&] { load_checkpoint(path, *b.dqn, nullptr); }).find("truncated"),
            std::string::npos);
  write("hello, this is not a checkpoint at all");
  EXPECT_NE(error_of([&] { load_checkpoint(path, *b.dqn, nullptr); }).find("bad magic"),
            std::string::npos);
  std::string future = good;
  future[8] = 99;
  write(future);
  EXPECT_NE(error_of([&] { load_checkpoint(path, *b.dqn, nullptr); }).find("version 99"),
            std::string::npos);
  EXPECT_EQ(b.dqn->online().params(), before);

  write(good);
  Architecture other{CriticKind::kMlp, 6, 4, 1, {16}};
  Dqn mlp(DqnConfig{}, make_critic(other, Matrix::Zero(4, 1), 1));
  EXPECT_NE(error_of([&] { load_checkpoint(path, mlp, nullptr); }).find("architecture mismatch"),
            std::string::npos);
}

TEST(Checkpoint, FailedSaveLeavesThePreviousFileIntact) {
  Fixture a(1);
  const std::string dir = temp("ro_dir");
  fs::create_directories(dir);
  const std::string path = dir + "/p.ckpt";
  save_checkpoint(path, *a.dqn, {}, nullptr);
  const std::string before = slurp(path);
  // A directory squatting on the temporary name makes the write fail.
  fs::create_directories(path + ".tmp");
  a.train(2);
  EXPECT_THROW(save_checkpoint(path, *a.dqn, {}, nullptr), std::runtime_error);
  EXPECT_EQ(slurp(path), before);
}

// A full disk is named as such, with the file: the temporary name is linked to /dev/full,
// whose every write fails with ENOSPC.
TEST(Checkpoint, AFullDiskIsNamedWithTheFile) {
  Fixture a(1);
  const std::string dir = temp("full_disk");
  fs::create_directories(dir);
  const std::string path = dir + "/p.ckpt";
  fs::create_symlink("/dev/full", path + ".tmp");
  try {
    save_checkpoint(path, *a.dqn, {}, nullptr);
    ADD_FAILURE() << "wrote to /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("p.ckpt.tmp: error writing checkpoint: No space left on "
                                         "device"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace buckrl::rl

namespace buckrl::rl {
namespace {

// The background writer writes the very bytes save_checkpoint writes, again and again into the
// same file, and a failed write surfaces at the next wait.
TEST(CheckpointWriter, WritesWhatSaveWritesAndReportsFailures) {
  Fixture f(3);
  f.train(5);
  CheckpointMeta meta;
  meta.env_steps = 77;
  meta.config_toml = "x = 1\n";
  const std::string sync = temp("sync.ckpt"), bg = temp("bg.ckpt");
  save_checkpoint(sync, *f.dqn, meta, f.replay.get());
  CheckpointWriter w;
  for (int k = 0; k < 3; ++k) {
    const double stall = w.save(bg, *f.dqn, meta, f.replay.get());
    EXPECT_GE(stall, 0.0);
  }
  w.wait();
  EXPECT_EQ(slurp(bg), slurp(sync));
  EXPECT_EQ(serialize_checkpoint(*f.dqn, meta, f.replay.get()).size(), slurp(sync).size());
  w.save("/nonexistent-dir/x.ckpt", *f.dqn, meta, nullptr);
  EXPECT_THROW(w.wait(), std::runtime_error);
  EXPECT_NO_THROW(w.wait());          // reported once
  EXPECT_EQ(slurp(bg), slurp(sync));  // the earlier file is untouched
}

}  // namespace
}  // namespace buckrl::rl
