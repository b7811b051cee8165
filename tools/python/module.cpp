// `import buckrl`: a thin pybind11 layer over the batched C++ core (EnvPool's pattern). Numpy
// arrays in and out, the GIL released while the kernel runs, no per-environment Python work.
#include <fmt/format.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "config/toml_reader.hpp"
#include "controllers/registry.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "vector_env.hpp"

namespace py = pybind11;

namespace buckrl::python {

namespace {

template <class T>
py::array_t<T> copy_1d(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

py::array_t<float> copy_2d(const std::vector<float>& v, int rows, int cols) {
  py::array_t<float> a({rows, cols});
  std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(float));
  return a;
}

py::array_t<bool> copy_mask(const std::vector<std::uint8_t>& v) {
  py::array_t<bool> a(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a.mutable_data()[i] = v[i] != 0;
  return a;
}

py::dict info_of(const VectorEnv& e) {
  const Outputs& o = e.outputs();
  py::dict plant;
  plant["inductance_h"] = copy_1d(o.inductance_h);
  plant["capacitance_f"] = copy_1d(o.capacitance_f);
  plant["vin_v"] = copy_1d(o.plant_vin_v);
  plant["load_resistance_ohm"] = copy_1d(o.load_resistance_ohm);
  plant["p_cpl_w"] = copy_1d(o.p_cpl_w);
  py::dict info;
  info["final_obs"] = copy_2d(o.final_obs, e.num_envs(), e.obs_dim());
  info["vo_v"] = copy_1d(o.vo_v);
  info["il_a"] = copy_1d(o.il_a);
  info["vin_v"] = copy_1d(o.vin_v);
  info["plant"] = plant;
  info["d1_a_per_s"] = copy_1d(o.d1_a_per_s);
  info["d2_v_per_s"] = copy_1d(o.d2_v_per_s);
  return info;
}

py::tuple step(VectorEnv& e, const py::array& actions) {
  if (actions.ndim() != 1 || actions.shape(0) != e.num_envs())
    throw py::value_error(fmt::format("actions: expected shape ({},), got {} dimension(s)",
                                      e.num_envs(), actions.ndim()));
  if (e.action_kind() == ActionKind::kDiscrete) {
    if (actions.dtype().kind() != 'i' && actions.dtype().kind() != 'u')
      throw py::value_error("actions: the discrete action is an integer array");
    const auto a = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>(actions);
    py::gil_scoped_release free;
    e.step_discrete(a.data());
  } else {
    const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>(actions);
    py::gil_scoped_release free;
    e.step_duty(d.data());
  }
  const Outputs& o = e.outputs();
  return py::make_tuple(copy_2d(o.obs, e.num_envs(), e.obs_dim()), copy_1d(o.reward),
                        copy_mask(o.terminated), copy_mask(o.truncated), info_of(e));
}

// A Python callable f(t, vo, il, vin) -> duty as a controller; errors carry the time.
class CallableController final : public control::Controller {
 public:
  CallableController(py::function f, std::string name) : f_(std::move(f)), name_(std::move(name)) {}
  void reset() override {}
  double update(const control::Measurement& m) override {
    py::gil_scoped_acquire hold;
    try {
      return f_(m.time_s, m.vo_v, m.il_a, m.vin_v).cast<double>();
    } catch (py::error_already_set& e) {
      throw std::runtime_error(
          fmt::format("controller {} raised at t = {:.6f} s: {}", name_, m.time_s, e.what()));
    } catch (const py::cast_error&) {
      throw std::runtime_error(
          fmt::format("controller {} returned no number at t = {:.6f} s", name_, m.time_s));
    }
  }
  std::string name() const override { return name_; }

 private:
  py::function f_;
  std::string name_;
};

std::unique_ptr<control::Controller> controller_of(const py::handle& c, const eval::Scenario& s,
                                                   std::size_t index) {
  if (py::isinstance<py::str>(c)) return controllers::make_controller(c.cast<std::string>(), s);
  if (!PyCallable_Check(c.ptr()))
    throw py::value_error(fmt::format(
        "controllers[{}]: a name as -c takes it or a callable f(t, vo, il, vin)", index));
  std::string name = py::hasattr(c, "__name__") ? c.attr("__name__").cast<std::string>()
                                                : fmt::format("python{}", index);
  if (name == "<lambda>") name = fmt::format("python{}", index);
  return std::make_unique<CallableController>(py::reinterpret_borrow<py::function>(c), name);
}

py::dict trace_of(const eval::RunResult& r) {
  const std::size_t n = r.trace.size();
  py::array_t<double> t(n), vo(n), il(n), duty(n), p(n), vin(n);
  for (std::size_t k = 0; k < n; ++k) {
    const eval::TracePoint& x = r.trace[k];
    t.mutable_data()[k] = x.t_s;
    vo.mutable_data()[k] = x.vo_v;
    il.mutable_data()[k] = x.il_a;
    duty.mutable_data()[k] = x.duty;
    p.mutable_data()[k] = x.p_cpl_w;
    vin.mutable_data()[k] = x.vin_v;
  }
  py::dict d;
  d["t_s"] = t;
  d["vo_v"] = vo;
  d["il_a"] = il;
  d["duty"] = duty;
  d["p_cpl_w"] = p;
  d["vin_v"] = vin;
  return d;
}

py::dict evaluate(const std::string& scenario, const py::list& controllers,
                  const std::vector<std::string>& sets, bool traces) {
  const eval::Scenario s = eval::load_scenario(scenario, eval::parse_overrides(sets));
  std::vector<std::unique_ptr<control::Controller>> cs;
  for (std::size_t i = 0; i < controllers.size(); ++i)
    cs.push_back(controller_of(controllers[i], s, i));
  std::vector<eval::Evaluated> results;
  {
    py::gil_scoped_release free;  // a callable takes it back for its own call
    for (auto& c : cs) results.push_back(eval::evaluate(s, *c, {}));
  }
  py::dict out = py::module_::import("json").attr("loads")(eval::to_json(s, results).dump());
  if (traces) {
    py::list list;
    for (const auto& r : results) list.append(trace_of(r.run));
    out["traces"] = list;
  }
  return out;
}

// The C++ rate of the same steps with no Python in the loop, for the benchmark's ratio.
double cpp_steps_per_s(int num_envs, int steps, const std::string& action) {
  VectorEnv e("", num_envs, 0, {}, action);
  e.reset(std::nullopt);
  std::vector<std::int32_t> a(static_cast<std::size_t>(num_envs), 0);
  std::vector<double> d(static_cast<std::size_t>(num_envs), 0.5);
  py::gil_scoped_release free;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < num_envs; ++i) a[i] = (i + k) % e.num_actions();
    if (e.action_kind() == ActionKind::kDiscrete)
      e.step_discrete(a.data());
    else
      e.step_duty(d.data());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return static_cast<double>(steps) * num_envs / s;
}

}  // namespace

}  // namespace buckrl::python

PYBIND11_MODULE(buckrl, m) {
  using namespace buckrl;
  using namespace buckrl::python;
  m.doc() = "buckrl: the batched buck-converter simulator, its MDP, scorer and baselines";
  py::register_exception<config::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::class_<VectorEnv>(m, "VectorEnv")
      .def(py::init([](const std::optional<std::string>& config, int num_envs, std::uint64_t seed,
                       const std::optional<std::vector<std::string>>& sets,
                       const std::string& action) {
             return std::make_unique<VectorEnv>(config.value_or(""), num_envs, seed,
                                                sets.value_or(std::vector<std::string>{}), action);
           }),
           py::arg("config") = py::none(), py::arg("num_envs") = 16, py::arg("seed") = 0,
           py::arg("sets") = py::none(), py::arg("action") = "discrete")
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("obs_dim", &VectorEnv::obs_dim)
      .def_property_readonly("num_actions", &VectorEnv::num_actions)
      .def_property_readonly("agent_dt_s", &VectorEnv::agent_dt_s)
      .def_property_readonly("action",
                             [](const VectorEnv& e) {
                               return e.action_kind() == ActionKind::kDuty ? "duty" : "discrete";
                             })
      .def(
          "reset",
          [](VectorEnv& e, std::optional<std::uint64_t> seed) {
            {
              py::gil_scoped_release free;
              e.reset(seed);
            }
            return py::make_tuple(copy_2d(e.outputs().obs, e.num_envs(), e.obs_dim()), info_of(e));
          },
          py::arg("seed") = py::none())
      .def("step", &step, py::arg("actions"));
  m.def(
      "evaluate",
      [](const std::string& scenario, const py::list& controllers,
         const std::optional<std::vector<std::string>>& sets, bool traces) {
        return evaluate(scenario, controllers, sets.value_or(std::vector<std::string>{}), traces);
      },
      py::arg("scenario"), py::arg("controllers"), py::arg("sets") = py::none(),
      py::arg("traces") = true);
  m.def("_cpp_steps_per_s", &cpp_steps_per_s, py::arg("num_envs"), py::arg("steps"),
        py::arg("action") = "discrete");
}
