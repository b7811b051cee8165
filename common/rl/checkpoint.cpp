#include "rl/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "util/fnv1a.hpp"

namespace buckrl::rl {

namespace {

constexpr char kMagic[8] = {'B', 'U', 'C', 'K', 'R', 'L', 'C', 'K'};

/// Appends to a caller's buffer, so a writer that checkpoints often reuses its memory (a
/// fresh 70 MB buffer costs more in page faults than the copy into it).
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : buf_(out) { buf_.clear(); }
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    buf_.insert(buf_.end(), p, p + sizeof(T));
  }
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    buf_.insert(buf_.end(), b, b + n);
  }
  void string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  template <class T>
  void array(const T* p, std::size_t n) {
    put<std::uint64_t>(n);
    bytes(p, n * sizeof(T));
  }
  std::vector<std::uint8_t>& buf() { return buf_; }
  void reserve(std::size_t n) { buf_.reserve(n); }
  /// A u64 count and room for `n` values of T, returned for the caller to fill in place.
  template <class T>
  T* array_in_place(std::size_t n) {
    put<std::uint64_t>(n);
    const std::size_t at = buf_.size();
    buf_.resize(at + n * sizeof(T));
    return reinterpret_cast<T*>(buf_.data() + at);
  }

 private:
  std::vector<std::uint8_t>& buf_;
};

class Reader {
 public:
  Reader(const std::vector<std::uint8_t>& b, std::size_t end, const std::string& path)
      : b_(b), end_(end), path_(path) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, &b_[pos_], sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(&b_[pos_]), n);
    pos_ += n;
    return s;
  }
  /// A counted array; its count must equal `expected` unless expected == npos.
  template <class T>
  std::vector<T> array(std::size_t expected, const char* what) {
    const auto n = get<std::uint64_t>();
    if (expected != std::string::npos && n != expected)
      throw CheckpointError(
          fmt::format("{}: {} holds {} values, expected {}", path_, what, n, expected));
    if (n > (end_ - pos_) / sizeof(T)) fail(fmt::format("{} is cut short", what));
    std::vector<T> v(n);
    std::memcpy(v.data(), &b_[pos_], n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError(fmt::format("{}: corrupt checkpoint: {}", path_, why));
  }
  std::size_t pos() const { return pos_; }

 private:
  void need(std::size_t n) {
    if (n > end_ - pos_) fail("truncated");
  }
  const std::vector<std::uint8_t>& b_;
  std::size_t end_;
  std::size_t pos_ = 0;
  const std::string& path_;
};

void put_arch(Writer& w, const Architecture& a) {
  w.put<std::uint32_t>(static_cast<std::uint32_t>(a.kind));
  w.put<std::int32_t>(a.obs_dim);
  w.put<std::int32_t>(a.num_actions);
  w.put<std::int32_t>(a.action_dim);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(a.hidden.size()));
  for (int h : a.hidden) w.put<std::int32_t>(h);
}

Architecture get_arch(Reader& r) {
  Architecture a;
  a.kind = static_cast<CriticKind>(r.get<std::uint32_t>());
  a.obs_dim = r.get<std::int32_t>();
  a.num_actions = r.get<std::int32_t>();
  a.action_dim = r.get<std::int32_t>();
  const auto n = r.get<std::uint32_t>();
  if (n > 64) r.fail("implausible hidden layer count");
  a.hidden.resize(n);
  for (auto& h : a.hidden) h = r.get<std::int32_t>();
  if (Status e = a.validate(); !e.ok()) r.fail("architecture: " + e.message());
  return a;
}

/// Reads the whole file and verifies its length, magic, version and checksum; returns the
/// bytes (parse_meta reads on from the start).
std::vector<std::uint8_t> read_verified(const std::string& path) {
  // The magic is checked before anything large is read: /dev/zero or a multi-GB stray file is
  // refused at once instead of being read whole.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw CheckpointError(fmt::format(
        "{}: {}", path, std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  const auto size = std::filesystem::file_size(path, ec);
  std::ifstream f(path, std::ios::binary);
  if (!f || ec) throw CheckpointError(fmt::format("{}: cannot open checkpoint", path));
  char head[sizeof(kMagic)] = {};
  if (!f.read(head, sizeof head) || std::memcmp(head, kMagic, sizeof(kMagic)) != 0)
    throw CheckpointError(fmt::format("{}: not a buckrl checkpoint (bad magic)", path));
  std::vector<std::uint8_t> b(size);
  std::memcpy(b.data(), head, sizeof head);
  f.read(reinterpret_cast<char*>(b.data()) + sizeof head,
         static_cast<std::streamsize>(size - sizeof head));
  if (static_cast<std::size_t>(f.gcount()) != size - sizeof head)
    throw CheckpointError(fmt::format("{}: corrupt checkpoint: could not read it whole", path));
  if (b.size() < sizeof(kMagic) + 8 + 8)
    throw CheckpointError(
        fmt::format("{}: corrupt checkpoint: truncated ({} bytes)", path, b.size()));
  if (std::memcmp(b.data(), kMagic, sizeof(kMagic)) != 0)
    throw CheckpointError(fmt::format("{}: not a buckrl checkpoint (bad magic)", path));
  std::uint32_t version;
  std::memcpy(&version, &b[8], 4);
  if (version != kCheckpointVersion)
    throw CheckpointError(
        fmt::format("{}: checkpoint format version {} is not supported (this build reads {})", path,
                    version, kCheckpointVersion));
  std::uint64_t stored;
  std::memcpy(&stored, &b[b.size() - 8], 8);
  if (util::fnv1a64(b.data(), b.size() - 8) != stored)
    throw CheckpointError(
        fmt::format("{}: corrupt checkpoint: checksum mismatch (truncated or damaged)", path));
  return b;
}

CheckpointMeta parse_meta(Reader& r) {
  r.get<std::uint64_t>();  // magic
  r.get<std::uint32_t>();  // version (checked)
  CheckpointMeta m;
  m.arch = get_arch(r);
  m.updates = r.get<std::uint64_t>();
  m.target_version = r.get<std::uint64_t>();
  m.env_steps = r.get<std::uint64_t>();
  m.has_replay = r.get<std::uint32_t>() != 0;
  m.config_toml = r.string();
  return m;
}

}  // namespace

namespace {

// Everything but the checksum, which the background writer adds off the training thread.
void serialize_body(const Dqn& dqn, const CheckpointMeta& meta, const PrioritizedReplay* replay,
                    std::vector<std::uint8_t>& out) {
  Writer w(out);
  // One allocation, for a full replay: a writer that reuses its buffer then never grows it
  // again as the replay fills (each growth costs a fresh buffer's page faults).
  const std::size_t row = replay ? 2 * replay->obs_dim() * sizeof(float) + 20 : 0;
  w.reserve(4096 + meta.config_toml.size() + 16 * dqn.online().num_params() +
            (replay ? replay->capacity() * row + replay->rng_state().size() + 64 : 0));
  w.bytes(kMagic, sizeof(kMagic));
  w.put<std::uint32_t>(kCheckpointVersion);
  put_arch(w, dqn.online().arch());
  w.put<std::uint64_t>(dqn.updates());
  w.put<std::uint64_t>(dqn.target_version());
  w.put<std::uint64_t>(meta.env_steps);
  w.put<std::uint32_t>(replay ? 1u : 0u);
  w.string(meta.config_toml);
  auto& d = const_cast<Dqn&>(dqn);  // moments are read only here
  w.array(dqn.online().params().data(), dqn.online().num_params());
  w.array(dqn.target().params().data(), dqn.target().num_params());
  w.array(d.adam_m().data(), static_cast<std::size_t>(d.adam_m().size()));
  w.array(d.adam_v().data(), static_cast<std::size_t>(d.adam_v().size()));
  if (replay) {
    const std::size_t n = replay->size(), dim = replay->obs_dim();
    w.put<std::uint64_t>(replay->capacity());
    w.put<std::uint64_t>(n);
    w.put<std::uint64_t>(replay->next_slot());
    w.put<std::uint64_t>(replay->inserted());
    w.put<double>(replay->max_priority());
    w.put<std::int32_t>(replay->obs_dim());
    // Gathered from the replay's rows straight into the output, column by column.
    auto column = [&](auto* out, auto&& get) {
      for (std::size_t i = 0; i < n; ++i) get(i, out);
    };
    float* obs = w.array_in_place<float>(n * dim);
    column(obs, [&](std::size_t i, float* o) {
      std::memcpy(o + i * dim, replay->row(i).obs.data(), dim * sizeof(float));
    });
    float* next = w.array_in_place<float>(n * dim);
    column(next, [&](std::size_t i, float* o) {
      std::memcpy(o + i * dim, replay->row(i).next_obs.data(), dim * sizeof(float));
    });
    std::int32_t* action = w.array_in_place<std::int32_t>(n);
    column(action, [&](std::size_t i, std::int32_t* o) { o[i] = replay->row(i).action; });
    float* reward = w.array_in_place<float>(n);
    column(reward, [&](std::size_t i, float* o) { o[i] = replay->row(i).reward; });
    float* discount = w.array_in_place<float>(n);
    column(discount, [&](std::size_t i, float* o) { o[i] = replay->row(i).discount; });
    double* pr = w.array_in_place<double>(n);
    column(pr, [&](std::size_t i, double* o) { o[i] = replay->leaf_priority(i); });
    w.string(replay->rng_state());
  }
}

void seal(std::vector<std::uint8_t>& bytes) {
  const std::uint64_t sum = util::fnv1a64(bytes.data(), bytes.size());
  const auto* p = reinterpret_cast<const std::uint8_t*>(&sum);
  bytes.insert(bytes.end(), p, p + sizeof sum);
}

}  // namespace

std::vector<std::uint8_t> serialize_checkpoint(const Dqn& dqn, const CheckpointMeta& meta,
                                               const PrioritizedReplay* replay) {
  std::vector<std::uint8_t> b;
  serialize_body(dqn, meta, replay, b);
  seal(b);
  return b;
}

void write_checkpoint_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f)
    throw std::runtime_error(
        fmt::format("{}: cannot write checkpoint: {}", tmp, std::strerror(errno)));
  errno = 0;
  const bool ok =
      std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0;
  int cause = errno;
  if (std::fclose(f) != 0 && cause == 0) cause = errno;
  if (!ok || cause != 0) {
    std::remove(tmp.c_str());
    // The cause names what to fix: "No space left on device" for a full disk.
    throw std::runtime_error(fmt::format("{}: error writing checkpoint: {}", tmp,
                                         cause ? std::strerror(cause) : "short write"));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error(fmt::format("{}: cannot rename to {}: {}", tmp, path, ec.message()));
}

void save_checkpoint(const std::string& path, const Dqn& dqn, const CheckpointMeta& meta,
                     const PrioritizedReplay* replay) {
  write_checkpoint_file(path, serialize_checkpoint(dqn, meta, replay));
}

CheckpointWriter::~CheckpointWriter() {
  if (thread_.joinable()) thread_.join();
}

void CheckpointWriter::wait() {
  if (thread_.joinable()) thread_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

double CheckpointWriter::save(const std::string& path, const Dqn& dqn, const CheckpointMeta& meta,
                              const PrioritizedReplay* replay) {
  wait();
  const auto t0 = std::chrono::steady_clock::now();
  serialize_body(dqn, meta, replay, bytes_);
  const double stall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  thread_ = std::thread([this, path] {
    try {
      seal(bytes_);
      write_checkpoint_file(path, bytes_);
    } catch (...) {
      error_ = std::current_exception();
    }
  });
  return stall;
}

CheckpointMeta read_checkpoint_meta(const std::string& path) {
  const auto b = read_verified(path);
  Reader r(b, b.size() - 8, path);
  return parse_meta(r);
}

CheckpointMeta load_checkpoint(const std::string& path, Dqn& dqn, PrioritizedReplay* replay) {
  const auto b = read_verified(path);
  Reader r(b, b.size() - 8, path);
  CheckpointMeta m = parse_meta(r);
  if (!(m.arch == dqn.online().arch()))
    throw CheckpointError(fmt::format("{}: architecture mismatch: file has [{}], this run has [{}]",
                                      path, m.arch.describe(), dqn.online().arch().describe()));
  const std::size_t np = dqn.online().num_params();
  auto online = r.array<float>(np, "online parameters");
  auto target = r.array<float>(np, "target parameters");
  auto am = r.array<float>(np, "Adam first moments");
  auto av = r.array<float>(np, "Adam second moments");
  struct ReplayData {
    std::uint64_t capacity, size, next, inserted;
    double max_priority;
    std::vector<float> obs, next_obs, reward, discount;
    std::vector<std::int32_t> action;
    std::vector<double> priority;
    std::string rng;
  } rd{};
  if (m.has_replay) {
    rd.capacity = r.get<std::uint64_t>();
    rd.size = r.get<std::uint64_t>();
    rd.next = r.get<std::uint64_t>();
    rd.inserted = r.get<std::uint64_t>();
    rd.max_priority = r.get<double>();
    const auto dim = static_cast<std::size_t>(r.get<std::int32_t>());
    rd.obs = r.array<float>(rd.size * dim, "replay observations");
    rd.next_obs = r.array<float>(rd.size * dim, "replay next observations");
    rd.action = r.array<std::int32_t>(rd.size, "replay actions");
    rd.reward = r.array<float>(rd.size, "replay rewards");
    rd.discount = r.array<float>(rd.size, "replay discounts");
    rd.priority = r.array<double>(rd.size, "replay priorities");
    rd.rng = r.string();
    if (replay &&
        (rd.capacity != replay->capacity() || dim != static_cast<std::size_t>(replay->obs_dim())))
      throw CheckpointError(
          fmt::format("{}: replay of capacity {} x {} does not fit this run's {} x {}", path,
                      rd.capacity, dim, replay->capacity(), replay->obs_dim()));
  }
  if (r.pos() != b.size() - 8) r.fail("trailing bytes");
  // Everything parsed: only now change the caller's objects.
  if (replay && m.has_replay) {
    Status s = replay->restore(rd.size, rd.next, rd.inserted, rd.max_priority, rd.obs, rd.next_obs,
                               rd.action, rd.reward, rd.discount, rd.priority, rd.rng);
    if (!s.ok()) throw CheckpointError(fmt::format("{}: {}", path, s.message()));
  }
  dqn.online().params() = Eigen::Map<const Vector>(online.data(), static_cast<Eigen::Index>(np));
  dqn.target().params() = Eigen::Map<const Vector>(target.data(), static_cast<Eigen::Index>(np));
  dqn.adam_m() = Eigen::Map<const Vector>(am.data(), static_cast<Eigen::Index>(np));
  dqn.adam_v() = Eigen::Map<const Vector>(av.data(), static_cast<Eigen::Index>(np));
  dqn.set_counters(m.updates, m.target_version);
  return m;
}

}  // namespace buckrl::rl
