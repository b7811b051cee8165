#include "codegen/pil_controller.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "config/toml_reader.hpp"

extern char** environ;

namespace buckrl::codegen {

namespace fs = std::filesystem;

namespace {

constexpr const char* kQemu = "qemu-system-arm";

// QEMU's command line: the board, no display, devices or monitor; semihosting on its stdio
// (the socket); one virtual-time unit of 2^10 ns per instruction.
std::vector<std::string> qemu_args(const std::string& qemu, const std::string& elf,
                                   const std::string& board) {
  return {qemu,
          "-M",
          board,
          "-cpu",
          "cortex-m4",
          "-nodefaults",
          "-display",
          "none",
          "-monitor",
          "none",
          "-serial",
          "none",
          "-semihosting-config",
          "enable=on,target=native",
          "-icount",
          "shift=10",
          "-kernel",
          elf};
}

// The last lines of the emulator's stderr, for an error message.
std::string log_tail(const std::string& path) {
  std::ifstream f(path);
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (all.size() > 600) all = "..." + all.substr(all.size() - 600);
  while (!all.empty() && (all.back() == '\n' || all.back() == ' ')) all.pop_back();
  return all.empty() ? "nothing on its stderr" : "its stderr: " + all;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("was killed by signal {}", WTERMSIG(status));
  return "stopped";
}

// Waits up to `timeout` for `pid` to end; returns its status, or -1 if it has not ended.
int wait_for(pid_t pid, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid || (r < 0 && errno == ECHILD)) return status;
    if (std::chrono::steady_clock::now() >= until) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

pid_t spawn_qemu(const std::vector<std::string>& args, int child_fd, const std::string& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, child_fd, STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&fa, child_fd, STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0)
    throw std::runtime_error(fmt::format("cannot start {}: {}", args[0], std::strerror(rc)));
  return pid;
}

}  // namespace

PilController::PilController(const std::string& dir, const std::string& variant, PilOptions o)
    : variant_(variant), opt_(std::move(o)) {
  if (variant != "f32" && variant != "q15")
    throw config::ConfigError(
        fmt::format("pil:{}: variant must be f32 or q15, not \"{}\"", dir, variant));
  if (find_program(kQemu).empty())
    throw std::runtime_error(fmt::format(
        "pil:{}: {} not found: processor-in-the-loop runs need Debian's qemu-system-arm "
        "(./buckrl.sh deps mcu installs it)",
        dir, kQemu));
  std::string tmpl = (fs::temp_directory_path() / "buckrl-pil-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("pil: cannot make a temporary folder");
  tmp_dir_ = tmpl;
  try {
    image_ = build_image(dir, variant, opt_.opt, opt_.image_dir.empty() ? tmp_dir_ : opt_.image_dir,
                         opt_.target);
    boot();
  } catch (...) {
    stop();
    throw;
  }
}

PilController::~PilController() { stop(); }

void PilController::boot() {
  std::array<int, 2> sv{};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv.data()) != 0)
    throw std::runtime_error(fmt::format("pil: socketpair: {}", std::strerror(errno)));
  fd_ = sv[0];
  const std::string log = (fs::path(tmp_dir_) / "qemu.log").string();
  try {
    pid_ = spawn_qemu(qemu_args(find_program(kQemu), image_.elf, opt_.target.board), sv[1], log);
  } catch (...) {
    ::close(sv[1]);
    throw;
  }
  ::close(sv[1]);
  send("H", 1);
  expect('h', "H");
  std::array<std::uint32_t, 3> w{};
  std::array<char, 4> v{};
  receive(w.data(), sizeof w);
  receive(v.data(), v.size());
  empty_ticks_ = w[1];
  ticks_per_insn_ = (static_cast<double>(w[2]) - w[1]) / 1000.0;
  if (std::string(v.data(), strnlen(v.data(), v.size())) != variant_)
    fail(fmt::format("the image says it holds variant \"{}\"", std::string(v.data(), 3)));
  if (!(ticks_per_insn_ > 1.0))
    fail(fmt::format("SysTick counts {} ticks per instruction: QEMU is not in -icount mode",
                     ticks_per_insn_));
  reset();
}

void PilController::send(const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::send(fd_, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail(fmt::format("cannot write to it: {}", std::strerror(errno)));
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void PilController::receive(void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(opt_.reply_timeout_s);
  while (n > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    pollfd pfd{fd_, POLLIN, 0};
    const int r = ::poll(&pfd, 1, static_cast<int>(std::max<long>(0, left.count())));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0)
      fail(fmt::format("it gave no answer in {} s (stopped, or hung)", opt_.reply_timeout_s));
    const ssize_t got = ::recv(fd_, p, n, 0);
    if (got < 0 && errno == EINTR) continue;
    if (got == 0) fail("it closed its console");
    if (got < 0) fail(fmt::format("cannot read from it: {}", std::strerror(errno)));
    p += got;
    n -= static_cast<std::size_t>(got);
  }
}

void PilController::expect(char reply, const char* request) {
  char c = 0;
  receive(&c, 1);
  if (c == reply) return;
  if (c == 'F') {
    std::array<std::uint32_t, 3> w{};
    receive(w.data(), sizeof w);
    fail(fmt::format("the emulated MCU faulted at pc 0x{:08x} (CFSR 0x{:08x}, HFSR 0x{:08x})", w[0],
                     w[1], w[2]));
  }
  fail(fmt::format("it answered '{}' (0x{:02x}) to '{}', not '{}'", c, c, request, reply));
}

void PilController::fail(const std::string& why) {
  const pid_t pid = pid_;
  std::string status = "still ran";
  if (pid_ > 0) {
    // An image that faulted ends by itself with code 3; anything else is killed.
    int st = wait_for(pid_, std::chrono::milliseconds(500));
    if (st < 0) {
      ::kill(pid_, SIGKILL);
      st = wait_for(pid_, std::chrono::seconds(5));
    }
    status = st < 0 ? "did not end after SIGKILL" : describe_status(st);
    pid_ = -1;
  }
  const std::string tail = log_tail((fs::path(tmp_dir_) / "qemu.log").string());
  stop();
  throw std::runtime_error(fmt::format("pil:{} ({} {}, pid {}): {}; the emulator {}; {}", variant_,
                                       kQemu, opt_.target.board, pid, why, status, tail));
}

void PilController::stop() {
  if (pid_ > 0) {
    (void)::send(fd_, "Q", 1, MSG_NOSIGNAL);
    if (wait_for(pid_, std::chrono::seconds(2)) < 0) {
      ::kill(pid_, SIGKILL);
      (void)wait_for(pid_, std::chrono::seconds(5));
    }
    pid_ = -1;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!tmp_dir_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_dir_, ec);
    tmp_dir_.clear();
  }
}

void PilController::reset() {
  send("R", 1);
  expect('r', "R");
  action_ = -1;
  instructions_.clear();
}

double PilController::update(const control::Measurement& m) {
  std::array<char, 13> req{'S'};
  const std::array<float, 3> in{static_cast<float>(m.vo_v), static_cast<float>(m.il_a),
                                static_cast<float>(m.vin_v)};
  std::memcpy(req.data() + 1, in.data(), sizeof in);
  send(req.data(), req.size());
  expect('s', "S");
  float duty = 0.0f;
  std::int32_t action = 0;
  std::uint32_t ticks = 0;
  receive(&duty, 4);
  receive(&action, 4);
  receive(&ticks, 4);
  action_ = action;
  instructions_.push_back(static_cast<std::uint32_t>(
      std::lround((static_cast<double>(ticks) - empty_ticks_) / ticks_per_insn_)));
  return duty;
}

StackUse PilController::stack_use() {
  send("M", 1);
  expect('m', "M");
  StackUse s;
  receive(&s.step_bytes, 4);
  receive(&s.total_bytes, 4);
  return s;
}

InstructionStats instruction_stats(std::vector<std::uint32_t> counts) {
  InstructionStats s;
  s.steps = counts.size();
  if (counts.empty()) return s;
  std::sort(counts.begin(), counts.end());
  s.min = counts.front();
  s.max = counts.back();
  s.median = counts[counts.size() / 2];
  return s;
}

std::unique_ptr<PilController> make_pil_controller(const std::string& spec) {
  if (!spec.starts_with("pil:")) return nullptr;
  const ExportSpec e = split_export_spec(spec);
  return std::make_unique<PilController>(e.dir, e.variant);
}

std::unique_ptr<ExportedController> make_exported(const std::string& dir,
                                                  const std::string& variant) {
  if (variant.starts_with("pil-")) {
    // pil-VARIANT or pil-VARIANT-OPT
    PilOptions o;
    std::string v = variant.substr(4);
    if (const auto dash = v.find('-'); dash != std::string::npos) {
      o.opt = v.substr(dash + 1);
      v.resize(dash);
    }
    return std::make_unique<PilController>(dir, v, o);
  }
  return std::make_unique<CController>(dir, variant);
}

}  // namespace buckrl::codegen
