// pybind11 bindings of the kinematics core: telemoma._kinematics.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <optional>

#include "base_mapping.hpp"
#include "benchmark.hpp"
#include "errors.hpp"
#include "global_ik.hpp"
#include "kdl_solvers.hpp"
#include "kinematics.hpp"
#include "tracking_ik.hpp"
#include "urdf_reader.hpp"

namespace py = pybind11;
using namespace telemoma;

namespace {

// Any Python sequence / numpy array -> 1-D double vector; wrong shapes and non-numbers -> ValueError.
Eigen::VectorXd vec_arg(const py::handle& obj, const std::string& what) {
  if (obj.is_none()) throw std::invalid_argument(what + " is required (got None)");
  auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!arr) {
    PyErr_Clear();
    throw std::invalid_argument(what + " must be a vector of numbers, got " +
                                std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  }
  if (arr.ndim() != 1) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < arr.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(arr.shape(i));
    shape += arr.ndim() == 1 ? ",)" : ")";
    throw std::invalid_argument(what + " must be a 1-D vector, got an array of shape " + shape);
  }
  return Eigen::Map<const Eigen::VectorXd>(arr.data(), arr.shape(0));
}

Vec3 vec3_arg(const Eigen::VectorXd& v, const std::string& what) {
  require_size(v, 3, what);
  require_finite(v, what);
  return Vec3(v[0], v[1], v[2]);
}

Mat3 quat_arg(const Eigen::VectorXd& v, const std::string& what) {
  require_size(v, 4, what + " (x, y, z, w)");
  require_finite(v, what);
  const double norm = v.norm();
  require(std::abs(norm - 1.0) <= 1e-2,
          what + " must be a unit quaternion (x, y, z, w); its norm is " + std::to_string(norm));
  return Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized().toRotationMatrix();
}

Eigen::Vector4d quat_xyzw(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
}

Eigen::Matrix4d to_matrix(const Mat3& R, const Vec3& p) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = p;
  return T;
}

// A joint vector for `model`: numbers, the chain's length, finite.
Eigen::VectorXd joint_arg(const Model& model, const py::object& obj, const char* what) {
  const Eigen::VectorXd q = vec_arg(obj, what);
  require_size(q, model.dof, std::string(what) + " (joint vector of " + model.base + " -> " + model.tip + ")");
  require_finite(q, what);
  return q;
}

class PyChain {
 public:
  PyChain(const std::string& urdf, const std::string& base, const std::string& tip, bool virtual_planar_base,
          double base_range, const py::object& base_velocity) {
    ChainOptions opt;
    opt.virtual_planar_base = virtual_planar_base;
    opt.base_range = base_range;
    opt.base_velocity = vec3_arg(vec_arg(base_velocity, "base_velocity"), "base_velocity");
    model_ = std::make_shared<Model>(build_model(urdf, base, tip, opt));
    data_.reset(new Data(*model_));
    ik_.reset(new GlobalIK(*model_, 1));
  }

  const Model& model() const { return *model_; }
  std::shared_ptr<Model> shared_model() const { return model_; }

  Eigen::VectorXd q_arg(const py::object& obj, const char* what = "q") const { return joint_arg(*model_, obj, what); }

  py::tuple fk(const py::object& q) {
    const Eigen::VectorXd qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    return py::make_tuple(Eigen::Vector3d(data_->p), quat_xyzw(data_->R));
  }
  Eigen::Matrix4d fk_matrix(const py::object& q) {
    const Eigen::VectorXd qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    return to_matrix(data_->R, data_->p);
  }
  Eigen::MatrixXd jac(const py::object& q) {
    const Eigen::VectorXd qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    Mat6X J(6, model_->dof);
    jacobian(*model_, *data_, J);
    return Eigen::MatrixXd(J);
  }
  Eigen::Matrix4d kdl_fk(const py::object& q) {
    const Eigen::VectorXd qq = q_arg(q);
    if (!kdl_chain_) kdl_chain_.reset(new KDL::Chain(to_kdl_chain(*model_)));
    Mat3 R;
    Vec3 p;
    kdl_forward(*model_, *kdl_chain_, qq.data(), R, p);
    return to_matrix(R, p);
  }
  py::tuple ik(const py::object& pos, const py::object& quat, const py::object& seed, double tol,
               double timeout_ms) {
    const Vec3 p = vec3_arg(vec_arg(pos, "pos"), "pos");
    const Mat3 R = quat_arg(vec_arg(quat, "quat_xyzw"), "quat_xyzw");
    const Eigen::VectorXd s = seed.is_none() ? model_->nominal() : q_arg(seed, "seed");
    require(std::isfinite(tol) && tol > 0, "tol must be a finite positive number");
    require(std::isfinite(timeout_ms) && timeout_ms > 0, "timeout_ms must be a finite positive number");
    Eigen::VectorXd q(model_->dof);
    GlobalIkStats st;
    bool ok;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(ik_mutex_);  // one solver workspace per Chain
      ok = ik_->solve(R, p, s.data(), tol, timeout_ms, q.data(), &st);
    }
    last_stats_ = st;
    return py::make_tuple(q, ok);
  }
  Eigen::MatrixXd random_configurations(int n, uint64_t seed) const {
    require(n >= 0, "n must be >= 0");
    Rng rng(seed);
    Eigen::MatrixXd Q(n, model_->dof);
    for (int r = 0; r < n; ++r)
      for (int i = 0; i < model_->dof; ++i) Q(r, i) = rng.uniform(model_->sample_lower(i), model_->sample_upper(i));
    return Q;
  }
  int ik_max_iterations() const { return ik_->max_iterations_per_attempt; }
  void set_ik_max_iterations(int n) {
    require(n >= 1, "ik_max_iterations must be >= 1");
    ik_->max_iterations_per_attempt = n;
  }
  GlobalIK& global_ik() { return *ik_; }
  py::dict last_ik_stats() const {
    py::dict d;
    d["iterations"] = last_stats_.iterations;
    d["restarts"] = last_stats_.restarts;
    d["max_error"] = last_stats_.max_error;
    return d;
  }

 private:
  std::shared_ptr<Model> model_;
  std::unique_ptr<Data> data_;
  std::unique_ptr<GlobalIK> ik_;
  std::mutex ik_mutex_;
  std::unique_ptr<KDL::Chain> kdl_chain_;
  GlobalIkStats last_stats_;
};

class PyTrackingIK {
 public:
  PyTrackingIK(const PyChain& chain, const py::object& weights, const py::object& posture,
               std::optional<double> damping, double error_damping, double posture_gain, double gain,
               double max_linear_speed, double max_angular_speed)
      : model_(chain.shared_model()) {
    TrackingOptions o;
    if (!weights.is_none()) o.weights = vec_arg(weights, "weights");
    if (!posture.is_none()) o.posture = vec_arg(posture, "posture");
    if (damping) o.damping = *damping;
    o.error_damping = error_damping;
    o.posture_gain = posture_gain;
    o.gain = gain;
    o.max_linear_speed = max_linear_speed;
    o.max_angular_speed = max_angular_speed;
    ik_.reset(new TrackingIK(*model_, o));
  }
  TrackingResult step(const py::object& q_obj, const py::object& pos_obj, const py::object& quat_obj, double dt) {
    const Eigen::VectorXd q = joint_arg(*model_, q_obj, "q");
    const Eigen::VectorXd pos = vec_arg(pos_obj, "target_pos");
    const Eigen::VectorXd quat = vec_arg(quat_obj, "target_quat_xyzw");
    const Vec3 p = vec3_arg(pos, "target_pos");
    const Mat3 R = quat_arg(quat, "target_quat_xyzw");
    require_positive_dt(dt);
    TrackingResult r;
    ik_->step(q.data(), R, p, dt, r);
    return r;
  }
  TrackingResult step_delta(const py::object& q_obj, const py::object& dpos_obj, const py::object& drot_obj,
                            double dt) {
    const Eigen::VectorXd q = joint_arg(*model_, q_obj, "q");
    const Eigen::VectorXd dpos = vec_arg(dpos_obj, "delta_pos");
    const Eigen::VectorXd drot = vec_arg(drot_obj, "delta_rotvec");
    const Vec3 d = vec3_arg(dpos, "delta_pos");
    const Vec3 w = vec3_arg(drot, "delta_rotvec");
    require_positive_dt(dt);
    Data data(*model_);
    forward(*model_, q.data(), data);
    const double angle = w.norm();
    const Mat3 dR = angle > 0 ? Mat3(Eigen::AngleAxisd(angle, w / angle)) : Mat3::Identity();
    TrackingResult r;
    ik_->step(q.data(), dR * data.R, data.p + d, dt, r);
    return r;
  }
  TrackingIK& impl() { return *ik_; }
  const Model& model() const { return *model_; }

 private:
  std::shared_ptr<Model> model_;
  std::unique_ptr<TrackingIK> ik_;
};

py::dict bench_to_dict(const BenchRun& b) {
  py::dict d;
  d["ms"] = py::array_t<double>(b.ms.size(), b.ms.data());
  std::vector<bool> ok(b.ok.begin(), b.ok.end());
  d["ok"] = py::cast(ok);
  return d;
}

}  // namespace

PYBIND11_MODULE(_kinematics, m) {
  m.doc() = "TeleMoMa C++ kinematics core: URDF chains, FK, Jacobians, global and tracking IK, base/torso mapping";

  py::class_<PyChain>(m, "Chain", "Serial kinematic chain from a URDF string, base link -> tip link.")
      .def(py::init<const std::string&, const std::string&, const std::string&, bool, double, const py::object&>(),
           py::arg("urdf_xml"), py::arg("base"), py::arg("tip"), py::kw_only(), py::arg("virtual_planar_base") = false,
           py::arg("base_range") = 2.0, py::arg("base_velocity") = py::make_tuple(0.3, 0.3, 1.0))
      .def_property_readonly("dof", [](const PyChain& c) { return c.model().dof; })
      .def_property_readonly("joint_names", [](const PyChain& c) { return c.model().names; })
      .def_property_readonly("lower", [](const PyChain& c) { return c.model().lower; })
      .def_property_readonly("upper", [](const PyChain& c) { return c.model().upper; })
      .def_property_readonly("velocity_limits", [](const PyChain& c) { return c.model().velocity; })
      .def_property_readonly("continuous", [](const PyChain& c) {
        std::vector<bool> v(c.model().continuous.begin(), c.model().continuous.end());
        return v;
      })
      .def_property_readonly("nominal", [](const PyChain& c) { return c.model().nominal(); },
                             "mid-limits configuration (0 for continuous joints)")
      .def_property_readonly("base", [](const PyChain& c) { return c.model().base; })
      .def_property_readonly("tip", [](const PyChain& c) { return c.model().tip; })
      .def_property_readonly("robot_name", [](const PyChain& c) { return c.model().robot_name; })
      .def_property_readonly("virtual_planar_base", [](const PyChain& c) { return c.model().virtual_base; })
      .def("fk", &PyChain::fk, py::arg("q"), "tip pose -> (pos (3,), quat_xyzw (4,)) in the chain base frame")
      .def("fk_matrix", &PyChain::fk_matrix, py::arg("q"))
      .def("jacobian", &PyChain::jac, py::arg("q"), "geometric Jacobian (6, dof): rows vx vy vz wx wy wz, base frame")
      .def("kdl_fk", &PyChain::kdl_fk, py::arg("q"), "tip pose from KDL's ChainFkSolverPos_recursive (cross-check)")
      .def("ik", &PyChain::ik, py::arg("pos"), py::arg("quat_xyzw"), py::arg("seed") = py::none(),
           py::arg("tol") = 1e-5, py::arg("timeout_ms") = 5.0,
           "global IK -> (q, ok); seed defaults to mid-limits")
      .def("random_configurations", &PyChain::random_configurations, py::arg("n"), py::arg("seed") = 0)
      .def("last_ik_stats", &PyChain::last_ik_stats)
      .def_property("ik_max_iterations", &PyChain::ik_max_iterations, &PyChain::set_ik_max_iterations,
                    "local iterations of the global IK before a random restart");

  py::class_<TrackingResult>(m, "TrackingResult")
      .def_readonly("q", &TrackingResult::q)
      .def_readonly("dq", &TrackingResult::dq)
      .def_readonly("clamped", &TrackingResult::clamped)
      .def_readonly("pos_error", &TrackingResult::pos_error)
      .def_readonly("rot_error", &TrackingResult::rot_error)
      .def_readonly("base_twist", &TrackingResult::base_twist)
      .def("__repr__", [](const TrackingResult& r) {
        return "TrackingResult(clamped=" + std::string(r.clamped ? "True" : "False") +
               ", pos_error=" + std::to_string(r.pos_error) + ", rot_error=" + std::to_string(r.rot_error) + ")";
      });

  py::class_<PyTrackingIK>(m, "TrackingIK", "Per-tick tracking IK (weighted DLS, limits, posture in the null space).")
      .def(py::init<const PyChain&, const py::object&, const py::object&, std::optional<double>, double, double,
                    double, double, double>(),
           py::arg("chain"), py::arg("weights") = py::none(), py::arg("posture") = py::none(),
           py::arg("damping") = py::none(), py::kw_only(), py::arg("error_damping") = 0.5,
           py::arg("posture_gain") = 0.5, py::arg("gain") = 1.0, py::arg("max_linear_speed") = 1.0,
           py::arg("max_angular_speed") = 3.0)
      .def("step", &PyTrackingIK::step, py::arg("q"), py::arg("target_pos"), py::arg("target_quat_xyzw"), py::arg("dt"))
      .def("step_delta", &PyTrackingIK::step_delta, py::arg("q"), py::arg("delta_pos"), py::arg("delta_rotvec"),
           py::arg("dt"), "target = FK(q) moved by delta_pos and rotated by delta_rotvec (base frame)")
      .def_property_readonly("weights", [](PyTrackingIK& t) { return t.impl().options().weights; })
      .def_property_readonly("posture", [](PyTrackingIK& t) { return t.impl().options().posture; })
      .def_property_readonly("damping", [](PyTrackingIK& t) { return t.impl().options().damping; });

  py::class_<BaseMapper>(m, "BaseMapper", "Holonomic twist -> omni or diff-drive command with limits.")
      .def(py::init([](const std::string& kind, const py::object& max_vel, const py::object& max_acc,
                       const std::string& lateral, double lateral_gain, const py::object& max_reverse) {
             const double rev = max_reverse.is_none() ? 0.0 : max_reverse.cast<double>();
             require(max_reverse.is_none() || rev > 0, "max_reverse must be > 0 (or None for max_vel vx)");
             return BaseMapper(kind, vec3_arg(vec_arg(max_vel, "max_vel"), "max_vel"),
                               vec3_arg(vec_arg(max_acc, "max_acc"), "max_acc"), lateral, lateral_gain, rev);
           }),
           py::arg("kind"), py::arg("max_vel"), py::arg("max_acc"), py::arg("lateral") = "refuse",
           py::arg("lateral_gain") = 1.0, py::arg("max_reverse") = py::none())
      .def("step", [](BaseMapper& b, const py::object& twist, double dt) {
             return Eigen::Vector3d(b.step(vec3_arg(vec_arg(twist, "twist_xyw"), "twist_xyw"), dt));
           }, py::arg("twist_xyw"), py::arg("dt"))
      .def("reset", &BaseMapper::reset)
      .def_property_readonly("last_command", [](const BaseMapper& b) { return Eigen::Vector3d(b.last_command()); })
      .def_property_readonly("lateral_refused", &BaseMapper::lateral_refused)
      .def_property_readonly("saturated", &BaseMapper::saturated)
      .def_property_readonly("kind", &BaseMapper::kind_name)
      .def_property_readonly("lateral", &BaseMapper::lateral_name)
      .def_property_readonly("max_vel", [](const BaseMapper& b) { return Eigen::Vector3d(b.max_vel()); })
      .def_property_readonly("max_acc", [](const BaseMapper& b) { return Eigen::Vector3d(b.max_acc()); })
      .def_property_readonly("max_reverse", &BaseMapper::max_reverse);

  py::class_<TorsoMapper>(m, "TorsoMapper", "Torso height delta -> limited target.")
      .def(py::init<double, double, double>(), py::arg("lower"), py::arg("upper"), py::arg("max_vel"))
      .def("step", &TorsoMapper::step, py::arg("current"), py::arg("delta"), py::arg("dt"))
      .def_property_readonly("lower", &TorsoMapper::lower)
      .def_property_readonly("upper", &TorsoMapper::upper)
      .def_property_readonly("max_vel", &TorsoMapper::max_vel);

  m.def("bench_global", [](PyChain& c, const std::string& solver, const Eigen::MatrixXd& targets,
                           const Eigen::MatrixXd& seeds, double tol, double timeout_ms, uint64_t rng_seed) {
          BenchRun r;
          {
            py::gil_scoped_release release;
            r = bench_global(c.model(), solver, targets, seeds, tol, timeout_ms, rng_seed, c.ik_max_iterations());
          }
          return bench_to_dict(r);
        }, py::arg("chain"), py::arg("solver"), py::arg("targets"), py::arg("seeds"), py::arg("tol") = 1e-5,
        py::arg("timeout_ms") = 5.0, py::arg("rng_seed") = 1);
  m.def("bench_tracking", [](PyTrackingIK& t, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& seeds, double dt,
                             int max_ticks, double pos_tol, double rot_tol) {
          TrackingBench r;
          {
            py::gil_scoped_release release;
            r = bench_tracking(t.impl(), targets, seeds, dt, max_ticks, pos_tol, rot_tol);
          }
          py::dict d;
          d["first_tick_us"] = py::array_t<double>(r.first_tick_us.size(), r.first_tick_us.data());
          d["tick_us"] = py::array_t<double>(r.tick_us.size(), r.tick_us.data());
          d["ticks"] = py::array_t<int>(r.ticks.size(), r.ticks.data());
          d["final_pos_error"] = py::array_t<double>(r.final_pos_error.size(), r.final_pos_error.data());
          d["final_rot_error"] = py::array_t<double>(r.final_rot_error.size(), r.final_rot_error.data());
          return d;
        }, py::arg("tracker"), py::arg("targets"), py::arg("seeds"), py::arg("dt") = 0.01, py::arg("max_ticks") = 200,
        py::arg("pos_tol") = 1e-4, py::arg("rot_tol") = 1e-3);
}
