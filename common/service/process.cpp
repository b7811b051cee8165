#include "service/process.hpp"

#include <sys/prctl.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <string>

namespace buckrl::service {

std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
extern "C" void on_stop_signal(int) { stop_flag().store(true); }
}  // namespace

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void die_with_parent() {
  const char* parent = std::getenv(kParentPidEnv);
  if (!parent || !*parent) return;
  const long expected = std::strtol(parent, nullptr, 10);
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  // The parent may have died before prctl: then this process is already an orphan.
  if (getppid() != static_cast<pid_t>(expected)) raise(SIGTERM);
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace buckrl::service
