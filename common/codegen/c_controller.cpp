#include "codegen/c_controller.hpp"

#include <dlfcn.h>
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "codegen/firmware.hpp"
#include "config/toml_reader.hpp"

namespace buckrl::codegen {

namespace fs = std::filesystem;

std::string compile_shared(const std::string& source, const std::string& so_path) {
  const char* cc = std::getenv("CC");
  const std::string cmd = fmt::format("{} {} -O2 -fPIC -shared -o '{}' '{}'", cc && *cc ? cc : "cc",
                                      kCFlags, so_path, source);
  std::string out;
  const int rc = run_captured(cmd, out);
  if (rc == 0) return {};
  return fmt::format("{} failed ({}):\n{}", cmd, rc, out.empty() ? "no output" : out);
}

CController::CController(const std::string& dir, const std::string& variant) : variant_(variant) {
  if (variant != "f32" && variant != "q15")
    throw config::ConfigError(
        fmt::format("c:{}: variant must be f32 or q15, not \"{}\"", dir, variant));
  const fs::path source = fs::path(dir) / fmt::format("buckrl_controller_{}.c", variant);
  if (!fs::is_regular_file(source))
    throw config::ConfigError(
        fmt::format("c:{}: no {} (write it with buckrl export --policy CKPT --out {})", dir,
                    source.filename().string(), dir));
  std::string tmpl = (fs::temp_directory_path() / "buckrl-c-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("c: cannot make a temporary folder");
  tmp_dir_ = tmpl;
  const std::string so = (fs::path(tmp_dir_) / "controller.so").string();
  if (auto e = compile_shared(source.string(), so); !e.empty()) {
    fs::remove_all(tmp_dir_);
    throw std::runtime_error(fmt::format("c:{}: {}", dir, e));
  }
  lib_ = ::dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib_) {
    fs::remove_all(tmp_dir_);
    throw std::runtime_error(fmt::format("c:{}: dlopen: {}", dir, ::dlerror()));
  }
  auto sym = [&](const char* name) {
    void* s = ::dlsym(lib_, name);
    if (!s) throw std::runtime_error(fmt::format("c:{}: {} lacks {}", dir, source.string(), name));
    return s;
  };
  try {
    init_ = reinterpret_cast<void (*)(void*)>(sym("buckrl_init"));
    step_ = reinterpret_cast<float (*)(void*, float, float, float)>(sym("buckrl_step"));
    action_ = reinterpret_cast<std::int32_t (*)(const void*)>(sym("buckrl_action"));
    auto size = reinterpret_cast<std::uint32_t (*)()>(sym("buckrl_state_size"));
    state_bytes_ = size();
    state_.assign((state_bytes_ + 7) / 8, 0);
  } catch (...) {
    ::dlclose(lib_);
    fs::remove_all(tmp_dir_);
    throw;
  }
  reset();
}

CController::~CController() {
  if (lib_) ::dlclose(lib_);
  std::error_code ec;
  fs::remove_all(tmp_dir_, ec);
}

void CController::reset() { init_(state_.data()); }

double CController::update(const control::Measurement& m) {
  return step_(state_.data(), static_cast<float>(m.vo_v), static_cast<float>(m.il_a),
               static_cast<float>(m.vin_v));
}

int CController::last_action() const { return action_(state_.data()); }

ExportSpec split_export_spec(const std::string& spec) {
  const auto prefix = spec.find(':');
  ExportSpec out{spec.substr(prefix + 1), "f32"};
  // PREFIX:DIR:VARIANT, where the variant is the last ':' part when it names no path.
  if (const auto colon = out.dir.rfind(':');
      colon != std::string::npos && out.dir.find('/', colon) == std::string::npos) {
    out.variant = out.dir.substr(colon + 1);
    out.dir.resize(colon);
  }
  if (out.dir.empty())
    throw config::ConfigError(
        fmt::format("--controller {}DIR[:f32|:q15]: DIR is empty", spec.substr(0, prefix + 1)));
  return out;
}

std::unique_ptr<CController> make_c_controller(const std::string& spec) {
  if (!spec.starts_with("c:")) return nullptr;
  const ExportSpec e = split_export_spec(spec);
  return std::make_unique<CController>(e.dir, e.variant);
}

}  // namespace buckrl::codegen
