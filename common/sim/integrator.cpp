#include "sim/integrator.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <stdexcept>

namespace buckrl::sim {

namespace detail {
double conduction_event(const PlantParams& p, const SegmentInput& u, const PlantState& x) {
  if (!x.dcm) return x.il_a;
  return drive_voltage(u) - output_voltage(p, x, u.p_cpl_w);
}

void settle_conduction_mode(const PlantParams& p, const SegmentInput& u, PlantState& x) {
  if (p.topology != Topology::kDiode) {
    x.dcm = false;
    return;
  }
  const double inductor_v =
      drive_voltage(u) - output_voltage(p, x, u.p_cpl_w) - series_resistance(p, u) * x.il_a;
  if (x.dcm && inductor_v > 0.0) x.dcm = false;
  if (!x.dcm && x.il_a <= 0.0 && inductor_v <= 0.0) x.dcm = true;
  if (x.dcm || x.il_a < 0.0) x.il_a = 0.0;
}
}  // namespace detail

namespace {

/// Owned state shared by the SUNDIALS callbacks.
struct CallbackData {
  const PlantParams* p = nullptr;
  const SegmentInput* u = nullptr;
  bool dcm = false;
};

int sundials_rhs(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user) {
  const auto* d = static_cast<const CallbackData*>(user);
  const sunrealtype* yv = N_VGetArrayPointer(y);
  sunrealtype* dv = N_VGetArrayPointer(ydot);
  PlantState x{yv[0], yv[1], d->dcm};
  plant_rhs(*d->p, *d->u, x, dv[0], dv[1]);
  return 0;
}

int sundials_root(sunrealtype /*t*/, N_Vector y, sunrealtype* g, void* user) {
  const auto* d = static_cast<const CallbackData*>(user);
  const sunrealtype* yv = N_VGetArrayPointer(y);
  PlantState x{yv[0], yv[1], d->dcm};
  g[0] = detail::conduction_event(*d->p, *d->u, x);
  return 0;
}

/// CVODE and ARKODE's ERKStep take the same arguments in the calls a segment needs, so one
/// loop (advance) drives both through this table.
struct SundialsApi {
  const char* name;
  int (*root_init)(void* mem, int nroots, CVRootFn g);
  int (*restart)(void* mem, sunrealtype t0, N_Vector y0);  // then set_stop_time, always
  int (*set_stop_time)(void* mem, sunrealtype t_stop);
  int (*evolve)(void* mem, sunrealtype t_out, N_Vector y, sunrealtype* t_ret, int task);
  int normal_task, tstop_return, root_return;
};

/// RAII over the SUNDIALS context and a 2-vector; base of both SUNDIALS integrators.
class SundialsBase : public Integrator {
 protected:
  SundialsBase() {
    if (SUNContext_Create(nullptr, &ctx_) != 0)
      throw std::runtime_error("SUNContext_Create failed");
    y_ = N_VNew_Serial(2, ctx_);
    atol_ = N_VNew_Serial(2, ctx_);
    if (y_ == nullptr || atol_ == nullptr) throw std::runtime_error("N_VNew_Serial failed");
  }
  ~SundialsBase() override {
    N_VDestroy(atol_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  void load(const PlantState& x) {
    N_VGetArrayPointer(y_)[0] = x.il_a;
    N_VGetArrayPointer(y_)[1] = x.vc_v;
  }
  void store(PlantState& x) const {
    x.il_a = N_VGetArrayPointer(y_)[0];
    x.vc_v = N_VGetArrayPointer(y_)[1];
  }
  void set_atol(const IntegratorOptions& o) {
    N_VGetArrayPointer(atol_)[0] = o.atol_il_a;
    N_VGetArrayPointer(atol_)[1] = o.atol_vc_v;
  }

  explicit SundialsBase(const SundialsApi& api) : SundialsBase() { api_ = &api; }

  Status advance(const PlantParams& p, const SegmentInput& u, double duration_s,
                 PlantState& x) final {
    data_.p = &p;
    data_.u = &u;
    const bool diode = p.topology == Topology::kDiode;
    if (diode != roots_on_) {
      if (const int flag = api_->root_init(mem_, diode ? 1 : 0, diode ? sundials_root : nullptr);
          flag < 0)
        return Status::error(fmt::format("{} root setup failed with flag {}", api_->name, flag));
      roots_on_ = diode;
    }
    double t = 0.0;
    while (t < duration_s) {
      detail::settle_conduction_mode(p, u, x);
      data_.dcm = x.dcm;
      load(x);
      // After a restart CVODE keeps a stale stop time and ERKStep none: set it every time.
      int flag = api_->restart(mem_, t, y_);
      if (flag >= 0) flag = api_->set_stop_time(mem_, duration_s);
      if (flag < 0)
        return Status::error(fmt::format("{} restart failed with flag {}", api_->name, flag));
      sunrealtype t_reached = t;
      flag = api_->evolve(mem_, duration_s, y_, &t_reached, api_->normal_task);
      if (flag < 0)
        return Status::error(fmt::format("{} failed at t={} s with flag {}", api_->name, t, flag));
      store(x);
      t = (flag == api_->tstop_return || t_reached >= duration_s) ? duration_s : t_reached;
      if (flag == api_->root_return) {
        x.dcm = !x.dcm;  // crossing found: switch conduction mode
        if (x.dcm) x.il_a = 0.0;
      }
    }
    detail::settle_conduction_mode(p, u, x);
    return {};
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector atol_ = nullptr;
  CallbackData data_;
  void* mem_ = nullptr;  // the solver's memory, created and freed by the derived class
  bool roots_on_ = false;

 private:
  const SundialsApi* api_ = nullptr;
};

void check_flag(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(fmt::format("{} failed with flag {}", what, flag));
}

const SundialsApi kCvodeApi{"CVODE", CVodeRootInit, CVodeReInit,     CVodeSetStopTime,
                            CVode,   CV_NORMAL,     CV_TSTOP_RETURN, CV_ROOT_RETURN};
const SundialsApi kErkApi{"ERKStep",     ERKStepRootInit, ERKStepReset,     ERKStepSetStopTime,
                          ERKStepEvolve, ARK_NORMAL,      ARK_TSTOP_RETURN, ARK_ROOT_RETURN};

class CvodeIntegrator final : public SundialsBase {
 public:
  explicit CvodeIntegrator(const IntegratorOptions& o) : SundialsBase(kCvodeApi) {
    mem_ = CVodeCreate(CV_ADAMS, ctx_);
    if (mem_ == nullptr) throw std::runtime_error("CVodeCreate failed");
    load(PlantState{});
    check_flag(CVodeInit(mem_, sundials_rhs, 0.0, y_), "CVodeInit");
    set_atol(o);
    check_flag(CVodeSVtolerances(mem_, o.rtol, atol_), "CVodeSVtolerances");
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    if (nls_ == nullptr) throw std::runtime_error("SUNNonlinSol_FixedPoint failed");
    check_flag(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    check_flag(CVodeSetUserData(mem_, &data_), "CVodeSetUserData");
    check_flag(CVodeSetMaxNumSteps(mem_, 200000), "CVodeSetMaxNumSteps");
  }
  ~CvodeIntegrator() override {
    CVodeFree(&mem_);
    SUNNonlinSolFree(nls_);
  }
  IntegratorKind kind() const override { return IntegratorKind::kCvode; }

 private:
  SUNNonlinearSolver nls_ = nullptr;
};

class ErkIntegrator final : public SundialsBase {
 public:
  explicit ErkIntegrator(const IntegratorOptions& o) : SundialsBase(kErkApi) {
    load(PlantState{});
    mem_ = ERKStepCreate(sundials_rhs, 0.0, y_, ctx_);
    if (mem_ == nullptr) throw std::runtime_error("ERKStepCreate failed");
    set_atol(o);
    check_flag(ERKStepSVtolerances(mem_, o.rtol, atol_), "ERKStepSVtolerances");
    check_flag(ERKStepSetUserData(mem_, &data_), "ERKStepSetUserData");
    check_flag(ERKStepSetMaxNumSteps(mem_, 200000), "ERKStepSetMaxNumSteps");
  }
  ~ErkIntegrator() override { ERKStepFree(&mem_); }
  IntegratorKind kind() const override { return IntegratorKind::kErk; }
};

class Rk4Integrator final : public Integrator {
 public:
  explicit Rk4Integrator(const IntegratorOptions& o) : substeps_(o.rk4_substeps) {
    if (substeps_ < 1) throw std::invalid_argument("rk4_substeps must be >= 1");
  }
  IntegratorKind kind() const override { return IntegratorKind::kRk4; }

  Status advance(const PlantParams& p, const SegmentInput& u, double duration_s,
                 PlantState& x) override {
    const bool diode = p.topology == Topology::kDiode;
    const double h = duration_s / substeps_;
    detail::settle_conduction_mode(p, u, x);
    for (int i = 0; i < substeps_; ++i) {
      double remaining = h;
      // At most two mode switches per substep in practice; bound the loop regardless.
      for (int guard = 0; guard < 4 && remaining > 0.0; ++guard) {
        PlantState next = step(p, u, x, remaining);
        if (diode) {
          const double g0 = detail::conduction_event(p, u, x);
          const double g1 = detail::conduction_event(p, u, next);
          const bool crossed = x.dcm ? (g0 <= 0.0 && g1 > 0.0) : (g0 > 0.0 && g1 <= 0.0);
          if (crossed) {
            const double frac = g0 / (g0 - g1);  // linear interpolation of the event time
            const double h_event = remaining * frac;
            next = step(p, u, x, h_event);
            next.dcm = !x.dcm;
            if (next.dcm) next.il_a = 0.0;
            remaining -= h_event;
            x = next;
            continue;
          }
        }
        x = next;
        remaining = 0.0;
      }
    }
    detail::settle_conduction_mode(p, u, x);
    if (!std::isfinite(x.il_a) || !std::isfinite(x.vc_v))
      return Status::error("RK4 produced a non-finite state");
    return {};
  }

 private:
  static PlantState step(const PlantParams& p, const SegmentInput& u, const PlantState& x,
                         double h) {
    double k1i, k1v, k2i, k2v, k3i, k3v, k4i, k4v;
    plant_rhs(p, u, x, k1i, k1v);
    plant_rhs(p, u, {x.il_a + 0.5 * h * k1i, x.vc_v + 0.5 * h * k1v, x.dcm}, k2i, k2v);
    plant_rhs(p, u, {x.il_a + 0.5 * h * k2i, x.vc_v + 0.5 * h * k2v, x.dcm}, k3i, k3v);
    plant_rhs(p, u, {x.il_a + h * k3i, x.vc_v + h * k3v, x.dcm}, k4i, k4v);
    return {x.il_a + h / 6.0 * (k1i + 2 * k2i + 2 * k3i + k4i),
            x.vc_v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v), x.dcm};
  }
  int substeps_;
};

}  // namespace

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& options) {
  switch (kind) {
    case IntegratorKind::kCvode:
      return std::make_unique<CvodeIntegrator>(options);
    case IntegratorKind::kErk:
      return std::make_unique<ErkIntegrator>(options);
    case IntegratorKind::kRk4:
      return std::make_unique<Rk4Integrator>(options);
  }
  throw std::invalid_argument("unknown integrator kind");
}

}  // namespace buckrl::sim
