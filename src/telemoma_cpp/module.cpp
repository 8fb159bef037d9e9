// pybind11 bindings of the kinematics core: telemoma._kinematics.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include "base_mapping.hpp"
#include "benchmark.hpp"
#include "errors.hpp"
#include "global_ik.hpp"
#include "kdl_solvers.hpp"
#include "kinematics.hpp"
#include "collision.hpp"
#include "tracking_ik.hpp"
#include "urdf_reader.hpp"
#include "urdf_tree.hpp"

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

// A numpy float64 vector (or any sequence) of exactly N numbers -> fixed-size vector, no heap copy.
template <int N>
Eigen::Matrix<double, N, 1> fixed_arg(const py::handle& obj, const char* what) {
  if (obj.is_none()) throw std::invalid_argument(std::string(what) + " is required (got None)");
  using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
  // a float64 C-contiguous array is used in place (ensure() would wrap it in a new array: heap allocations)
  Arr arr = Arr::check_(obj) ? py::reinterpret_borrow<Arr>(obj) : Arr::ensure(obj);
  if (!arr || arr.ndim() != 1 || arr.shape(0) != N) {
    PyErr_Clear();
    const Eigen::VectorXd v = vec_arg(obj, what);  // raises for non-vectors
    require_size(v, N, std::string(what) + (N == 4 ? " (x, y, z, w)" : ""));
    return v.template head<N>();
  }
  Eigen::Matrix<double, N, 1> v = Eigen::Map<const Eigen::Matrix<double, N, 1>>(arr.data());
  if (!v.allFinite()) require_finite(v, what);
  return v;
}

Vec3 vec3_arg(const Eigen::VectorXd& v, const std::string& what) {
  require_size(v, 3, what);
  require_finite(v, what);
  return Vec3(v[0], v[1], v[2]);
}

// Messages are built only on failure: the per-tick path allocates no strings.
template <typename V>
Mat3 quat_arg(const V& v, const char* what) {
  if (v.size() != 4) require_size(v, 4, std::string(what) + " (x, y, z, w)");
  if (!v.allFinite()) require_finite(v, what);
  const double norm = v.norm();
  if (!(std::abs(norm - 1.0) <= 1e-2))
    throw std::invalid_argument(std::string(what) + " must be a unit quaternion (x, y, z, w); its norm is " +
                                std::to_string(norm));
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

// A joint vector for `model`: numbers, the chain's length, finite. Stack storage (no heap) for float64 input.
VecX joint_arg(const Model& model, const py::handle& obj, const char* what) {
  using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
  Arr arr;
  if (!obj.is_none()) arr = Arr::check_(obj) ? py::reinterpret_borrow<Arr>(obj) : Arr::ensure(obj);
  if (!arr || arr.ndim() != 1 || arr.shape(0) != model.dof) {
    PyErr_Clear();
    const Eigen::VectorXd q = vec_arg(obj, what);
    require_size(q, model.dof, std::string(what) + " (joint vector of " + model.base + " -> " + model.tip + ")");
    require_finite(q, what);
    return q;
  }
  VecX q = Eigen::Map<const Eigen::VectorXd>(arr.data(), model.dof);
  if (!q.allFinite()) require_finite(q, what);
  return q;
}

class PyChain {
 public:
  PyChain(const std::string& urdf, const std::string& base, const std::string& tip, bool virtual_planar_base,
          double base_range, const py::object& base_velocity, bool soft_limits) {
    ChainOptions opt;
    opt.soft_limits = soft_limits;
    opt.virtual_planar_base = virtual_planar_base;
    opt.base_range = base_range;
    opt.base_velocity = vec3_arg(vec_arg(base_velocity, "base_velocity"), "base_velocity");
    model_ = std::make_shared<const Model>(build_model(urdf, base, tip, opt));
    data_.reset(new Data(*model_));
    ik_.reset(new GlobalIK(model_, 1));
  }

  const Model& model() const { return *model_; }
  const ModelPtr& shared_model() const { return model_; }

  VecX q_arg(const py::object& obj, const char* what = "q") const { return joint_arg(*model_, obj, what); }

  py::tuple fk(const py::object& q) {
    const VecX qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    return py::make_tuple(Eigen::Vector3d(data_->p), quat_xyzw(data_->R));
  }
  Eigen::Matrix4d fk_matrix(const py::object& q) {
    const VecX qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    return to_matrix(data_->R, data_->p);
  }
  Eigen::MatrixXd jac(const py::object& q) {
    const VecX qq = q_arg(q);
    forward(*model_, qq.data(), *data_);
    Mat6X J(6, model_->dof);
    jacobian(*model_, *data_, J);
    return Eigen::MatrixXd(J);
  }
  Eigen::Matrix4d kdl_fk(const py::object& q) {
    const VecX qq = q_arg(q);
    if (!kdl_chain_) kdl_chain_.reset(new KDL::Chain(to_kdl_chain(*model_)));
    Mat3 R;
    Vec3 p;
    kdl_forward(*model_, *kdl_chain_, qq.data(), R, p);
    return to_matrix(R, p);
  }
  py::tuple ik(const py::object& pos, const py::object& quat, const py::object& seed, double tol,
               double timeout_ms) {
    const Vec3 p = fixed_arg<3>(pos, "pos");
    const Mat3 R = quat_arg(fixed_arg<4>(quat, "quat_xyzw"), "quat_xyzw");
    const VecX s = seed.is_none() ? VecX(model_->nominal()) : q_arg(seed, "seed");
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
  py::tuple kdl_ik(const py::object& pos, const py::object& quat, const py::object& seed, const std::string& kind,
                   double tol, double timeout_ms) {
    const Vec3 p = fixed_arg<3>(pos, "pos");
    const Mat3 R = quat_arg(fixed_arg<4>(quat, "quat_xyzw"), "quat_xyzw");
    const VecX s = seed.is_none() ? VecX(model_->nominal()) : q_arg(seed, "seed");
    require(std::isfinite(tol) && tol > 0, "tol must be a finite positive number");
    require(std::isfinite(timeout_ms) && timeout_ms > 0, "timeout_ms must be a finite positive number");
    require(kind == "nr_jl" || kind == "lma", "kind must be 'nr_jl' or 'lma'");
    KdlIK::Kind k = kind == "nr_jl" ? KdlIK::Kind::NR_JL : KdlIK::Kind::LMA;
    std::unique_ptr<KdlIK>& solver = k == KdlIK::Kind::NR_JL ? kdl_nrjl_ : kdl_lma_;
    if (!solver || kdl_tol_[k == KdlIK::Kind::LMA] != tol) {
      solver.reset(new KdlIK(model_, k, tol, 7));
      kdl_tol_[k == KdlIK::Kind::LMA] = tol;
    }
    Eigen::VectorXd q(model_->dof);
    bool ok;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(ik_mutex_);
      ok = solver->solve(R, p, s.data(), timeout_ms, q.data());
    }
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
  ModelPtr model_;
  std::unique_ptr<Data> data_;
  std::unique_ptr<GlobalIK> ik_;
  std::mutex ik_mutex_;
  std::unique_ptr<KDL::Chain> kdl_chain_;
  std::unique_ptr<KdlIK> kdl_nrjl_, kdl_lma_;
  double kdl_tol_[2] = {0, 0};
  GlobalIkStats last_stats_;
};

class PyTree {
 public:
  PyTree(const std::string& urdf, bool soft_limits) : tree_(build_tree(urdf, soft_limits)) {}
  const TreePtr& tree() const { return tree_; }

 private:
  TreePtr tree_;
};

CollisionSpec spec_arg(const std::vector<py::tuple>& shapes, const std::vector<std::pair<std::string, std::string>>& pairs,
                       double margin, double influence) {
  CollisionSpec spec;
  for (const auto& t : shapes) {
    require(t.size() == 4, "a collision shape is (link, point_a, point_b, radius)");
    CollisionShape sh;
    sh.link = t[0].cast<std::string>();
    sh.a = fixed_arg<3>(t[1], "shape point a");
    sh.b = fixed_arg<3>(t[2], "shape point b");
    sh.radius = t[3].cast<double>();
    spec.shapes.push_back(sh);
  }
  spec.pairs = pairs;
  spec.margin = margin;
  spec.influence = influence;
  return spec;
}

class PyTreeCollision {
 public:
  PyTreeCollision(const PyTree& tree, const std::vector<py::tuple>& shapes,
                  const std::vector<std::pair<std::string, std::string>>& pairs)
      : impl_(tree.tree(), spec_arg(shapes, pairs, 0.0, 1.0)) {}
  py::tuple check(const py::object& values) {
    const Eigen::VectorXd v = vec_arg(values, "positions");
    require_size(v, static_cast<long>(impl_.tree().joints.size()), "positions (one per UrdfTree.joints entry)");
    buf_.assign(v.data(), v.data() + v.size());
    int pair = -1;
    const double d = impl_.min_distance(buf_, &pair);
    if (pair < 0) return py::make_tuple(d, py::none());
    return py::make_tuple(d, py::make_tuple(impl_.pair_links(pair).first, impl_.pair_links(pair).second));
  }
  int num_pairs() const { return impl_.num_pairs(); }

 private:
  TreeCollision impl_;
  std::vector<double> buf_;
};

class PySelfCollision {
 public:
  PySelfCollision(const PyTree& tree, const PyChain& chain, const std::vector<py::tuple>& shapes,
                  const std::vector<std::pair<std::string, std::string>>& pairs, double margin, double influence) {
    impl_ = std::make_shared<SelfCollision>(tree.tree(), chain.shared_model(), spec_arg(shapes, pairs, margin, influence));
    data_.reset(new Data(chain.model()));
  }
  const std::shared_ptr<SelfCollision>& impl() const { return impl_; }
  std::vector<int> joint_indices(const std::vector<std::string>& names) const {
    std::vector<int> out;
    for (const auto& n : names) out.push_back(impl_->tree().joint(n));
    return out;
  }
  void set_positions(const std::map<std::string, double>& values) {
    for (const auto& kv : values) impl_->set_position(impl_->tree().joint(kv.first), kv.second);
    impl_->update();
  }
  void set_positions_at(const std::vector<int>& idx, const py::object& values) {
    // A list of floats (what the per-tick environment passes) is read in place: no numpy array made
    // from it, no heap copy. Anything else goes through vec_arg (same checks and messages).
    PyObject* list = values.ptr();
    if (PyList_CheckExact(list) && PyList_GET_SIZE(list) == static_cast<Py_ssize_t>(idx.size())) {
      bool floats = true;
      for (Py_ssize_t i = 0; i < PyList_GET_SIZE(list) && floats; ++i) floats = PyFloat_CheckExact(PyList_GET_ITEM(list, i));
      if (floats) {
        for (size_t i = 0; i < idx.size(); ++i)
          impl_->set_position(idx[i], PyFloat_AS_DOUBLE(PyList_GET_ITEM(list, static_cast<Py_ssize_t>(i))));
        impl_->update();
        return;
      }
    }
    const Eigen::VectorXd v = vec_arg(values, "values");
    require_size(v, static_cast<long>(idx.size()), "values");
    for (size_t i = 0; i < idx.size(); ++i) impl_->set_position(idx[i], v[static_cast<long>(i)]);
    impl_->update();
  }
  py::tuple distance(const py::object& q) {
    const VecX qq = joint_arg(impl_->chain(), q, "q");
    forward(impl_->chain(), qq.data(), *data_);
    int pair = -1;
    const double d = impl_->min_distance(*data_, &pair);
    if (pair < 0) return py::make_tuple(d, py::none());
    return py::make_tuple(d, py::make_tuple(impl_->pair_links(pair).first, impl_->pair_links(pair).second));
  }
  py::tuple closest(const py::object& q) {
    const VecX qq = joint_arg(impl_->chain(), q, "q");
    forward(impl_->chain(), qq.data(), *data_);
    int pair = -1;
    impl_->min_distance(*data_, &pair);
    require(pair >= 0, "no checked pair");
    Vec3 c1, c2;
    const double d = impl_->closest_points(*data_, pair, c1, c2);
    return py::make_tuple(d, py::make_tuple(impl_->pair_links(pair).first, impl_->pair_links(pair).second),
                          Eigen::Vector3d(c1), Eigen::Vector3d(c2));
  }

 private:
  std::shared_ptr<SelfCollision> impl_;
  std::unique_ptr<Data> data_;
};

class PyTrackingIK {
 public:
  PyTrackingIK(const PyChain& chain, const py::object& weights, const py::object& posture,
               std::optional<double> damping, double error_damping, double posture_gain, double gain,
               double max_linear_speed, double max_angular_speed, const py::object& collision,
               double collision_damping)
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
    o.collision_damping = collision_damping;
    std::shared_ptr<SelfCollision> sc;
    if (!collision.is_none()) {
      collision_ = collision;
      sc = collision.cast<PySelfCollision&>().impl();
    }
    ik_.reset(new TrackingIK(model_, o, sc));
  }
  // One tick. `out`: a TrackingResult to fill and return (no allocation); None: a new one.
  py::object step(const py::object& q_obj, const py::object& pos_obj, const py::object& quat_obj, double dt,
                  const py::object& out) {
    const VecX q = joint_arg(*model_, q_obj, "q");
    const Vec3 p = fixed_arg<3>(pos_obj, "target_pos");
    const Mat3 R = quat_arg(fixed_arg<4>(quat_obj, "target_quat_xyzw"), "target_quat_xyzw");
    require_positive_dt(dt);
    py::object res = out.is_none() ? py::cast(TrackingResult()) : out;
    ik_->step(q.data(), R, p, dt, res.cast<TrackingResult&>());
    return res;
  }
  py::object step_delta(const py::object& q_obj, const py::object& dpos_obj, const py::object& drot_obj, double dt,
                        const py::object& out) {
    const VecX q = joint_arg(*model_, q_obj, "q");
    const Vec3 d = fixed_arg<3>(dpos_obj, "delta_pos");
    const Vec3 w = fixed_arg<3>(drot_obj, "delta_rotvec");
    require_positive_dt(dt);
    py::object res = out.is_none() ? py::cast(TrackingResult()) : out;
    ik_->step_delta(q.data(), d, w, dt, res.cast<TrackingResult&>());
    return res;
  }
  TrackingIK& impl() { return *ik_; }
  const Model& model() const { return *model_; }
  py::object collision() const { return collision_; }

 private:
  ModelPtr model_;
  std::unique_ptr<TrackingIK> ik_;
  py::object collision_ = py::none();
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
      .def(py::init<const std::string&, const std::string&, const std::string&, bool, double, const py::object&,
                    bool>(),
           py::arg("urdf_xml"), py::arg("base"), py::arg("tip"), py::kw_only(), py::arg("virtual_planar_base") = false,
           py::arg("base_range") = 2.0, py::arg("base_velocity") = py::make_tuple(0.3, 0.3, 1.0),
           py::arg("soft_limits") = true)
      .def_property_readonly("dof", [](const PyChain& c) { return c.model().dof; })
      .def_property_readonly("joint_names", [](const PyChain& c) { return c.model().names; })
      .def_property_readonly("lower", [](const PyChain& c) { return c.model().lower; })
      .def_property_readonly("upper", [](const PyChain& c) { return c.model().upper; })
      .def_property_readonly("hard_lower", [](const PyChain& c) { return c.model().hard_lower; },
                             "the URDF's <limit> lower bounds (lower: soft limits where the URDF has them)")
      .def_property_readonly("hard_upper", [](const PyChain& c) { return c.model().hard_upper; })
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
      .def("kdl_ik", &PyChain::kdl_ik, py::arg("pos"), py::arg("quat_xyzw"), py::arg("seed") = py::none(),
           py::arg("kind") = "nr_jl", py::arg("tol") = 1e-5, py::arg("timeout_ms") = 5.0,
           "KDL's NR_JL or LMA IK with one deadline per query (benchmark baseline) -> (q, ok)")
      .def("random_configurations", &PyChain::random_configurations, py::arg("n"), py::arg("seed") = 0)
      .def("last_ik_stats", &PyChain::last_ik_stats)
      .def_property("ik_max_iterations", &PyChain::ik_max_iterations, &PyChain::set_ik_max_iterations,
                    "local iterations of the global IK before a random restart");

  py::class_<TrackingResult>(m, "TrackingResult")
      .def(py::init<>(), "an empty result, to pass as `out=` to TrackingIK.step (reused, no allocation)")
      .def_readonly("q", &TrackingResult::q)
      .def_readonly("dq", &TrackingResult::dq)
      .def_readonly("clamped", &TrackingResult::clamped)
      .def_readonly("pos_error", &TrackingResult::pos_error)
      .def_readonly("rot_error", &TrackingResult::rot_error)
      .def_readonly("collision", &TrackingResult::collision)
      .def_readonly("min_distance", &TrackingResult::min_distance)
      .def_readonly("min_pair", &TrackingResult::min_pair)
      .def_readonly("base_twist", &TrackingResult::base_twist)
      .def("__repr__", [](const TrackingResult& r) {
        return "TrackingResult(clamped=" + std::string(r.clamped ? "True" : "False") +
               ", pos_error=" + std::to_string(r.pos_error) + ", rot_error=" + std::to_string(r.rot_error) + ")";
      });

  py::class_<PyTrackingIK>(m, "TrackingIK", "Per-tick tracking IK (weighted DLS, limits, posture in the null space).")
      .def(py::init<const PyChain&, const py::object&, const py::object&, std::optional<double>, double, double,
                    double, double, double, const py::object&, double>(),
           py::arg("chain"), py::arg("weights") = py::none(), py::arg("posture") = py::none(),
           py::arg("damping") = py::none(), py::kw_only(), py::arg("error_damping") = 0.5,
           py::arg("posture_gain") = 0.5, py::arg("gain") = 1.0, py::arg("max_linear_speed") = 1.0,
           py::arg("max_angular_speed") = 3.0, py::arg("collision") = py::none(), py::arg("collision_damping") = 1e-3)
      .def("step", &PyTrackingIK::step, py::arg("q"), py::arg("target_pos"), py::arg("target_quat_xyzw"), py::arg("dt"),
           py::arg("out") = py::none(), "one tick -> TrackingResult (`out` is filled and returned when given)")
      .def("step_delta", &PyTrackingIK::step_delta, py::arg("q"), py::arg("delta_pos"), py::arg("delta_rotvec"),
           py::arg("dt"), py::arg("out") = py::none(),
           "target = FK(q) moved by delta_pos and rotated by delta_rotvec (base frame)")
      .def_property_readonly("collision", &PyTrackingIK::collision, "the SelfCollision model, or None")
      .def_property_readonly("weights", [](PyTrackingIK& t) { return t.impl().options().weights; })
      .def_property_readonly("posture", [](PyTrackingIK& t) { return t.impl().options().posture; })
      .def_property_readonly("damping", [](PyTrackingIK& t) { return t.impl().options().damping; });

  py::class_<TreeJoint>(m, "UrdfJoint", "One joint of a URDF tree (limits: soft limits where present).")
      .def_readonly("name", &TreeJoint::name)
      .def_readonly("parent", &TreeJoint::parent)
      .def_readonly("child", &TreeJoint::child)
      .def_property_readonly("type", [](const TreeJoint& j) {
        switch (j.type) {
          case TreeJointType::Revolute: return std::string("revolute");
          case TreeJointType::Continuous: return std::string("continuous");
          case TreeJointType::Prismatic: return std::string("prismatic");
          default: return std::string("fixed");
        }
      }, "revolute, continuous, prismatic or fixed (zero-range revolute, floating and planar read as fixed)")
      .def_readonly("urdf_type", &TreeJoint::urdf_type)
      .def_property_readonly("xyz", [](const TreeJoint& j) { return Eigen::Vector3d(j.t); })
      .def_property_readonly("quat_xyzw", [](const TreeJoint& j) { return quat_xyzw(j.R); })
      .def_property_readonly("axis", [](const TreeJoint& j) { return Eigen::Vector3d(j.axis); })
      .def_readonly("lower", &TreeJoint::lower)
      .def_readonly("upper", &TreeJoint::upper)
      .def_readonly("hard_lower", &TreeJoint::hard_lower)
      .def_readonly("hard_upper", &TreeJoint::hard_upper)
      .def_readonly("has_soft_limits", &TreeJoint::has_soft_limits)
      .def_readonly("soft_lower", &TreeJoint::soft_lower)
      .def_readonly("soft_upper", &TreeJoint::soft_upper)
      .def_readonly("velocity", &TreeJoint::velocity)
      .def_readonly("effort", &TreeJoint::effort)
      .def_property_readonly("mimic", [](const TreeJoint& j) -> py::object {
        if (j.mimic.empty()) return py::none();
        return py::make_tuple(j.mimic, j.multiplier, j.offset);
      }, "(master joint, multiplier, offset) or None");

  py::class_<PyTree>(m, "UrdfTree", "Every link and joint of a URDF (urdfdom), with soft limits and collision primitives.")
      .def(py::init<const std::string&, bool>(), py::arg("urdf_xml"), py::kw_only(), py::arg("soft_limits") = true)
      .def_property_readonly("robot_name", [](const PyTree& t) { return t.tree()->robot_name; })
      .def_property_readonly("root", [](const PyTree& t) { return t.tree()->root; })
      .def_property_readonly("links", [](const PyTree& t) {
        std::vector<std::string> v;
        for (const auto& l : t.tree()->links) v.push_back(l.name);
        return v;
      })
      .def_property_readonly("joints", [](const PyTree& t) { return t.tree()->joints; }, "UrdfJoint list (sorted by name)")
      .def("joint", [](const PyTree& t, const std::string& n) { return t.tree()->joints[t.tree()->joint(n)]; },
           py::arg("name"))
      .def("collision", [](const PyTree& t, const std::string& link) {
        py::list out;
        for (const auto& p : t.tree()->links[t.tree()->link(link)].collision)
          out.append(py::make_tuple(p.kind, Eigen::Vector3d(p.t), quat_xyzw(p.R), Eigen::Vector3d(p.size)));
        return out;
      }, py::arg("link"), "collision primitives of `link`: (kind, xyz, quat_xyzw, size)")
      .def("link_poses", [](const PyTree& t, const std::map<std::string, double>& positions) {
        const TreeModel& tm = *t.tree();
        std::vector<double> q(tm.joints.size(), std::numeric_limits<double>::quiet_NaN());
        for (const auto& kv : positions) {
          require(std::isfinite(kv.second), "position of '" + kv.first + "' is not finite");
          q[tm.joint(kv.first)] = kv.second;
        }
        tm.complete(q);
        std::vector<Mat3> R;
        std::vector<Vec3> p;
        tm.link_poses(q, R, p);
        py::dict d;
        for (size_t i = 0; i < tm.links.size(); ++i) d[py::str(tm.links[i].name)] = to_matrix(R[i], p[i]);
        return d;
      }, py::arg("positions"), "link -> 4x4 pose in the root frame (unset joints: 0 clamped into the limits)");

  py::class_<PySelfCollision>(m, "SelfCollision",
                              "Capsules on links, pairs to keep apart: distances for one chain (see TrackingIK collision=).")
      .def(py::init<const PyTree&, const PyChain&, const std::vector<py::tuple>&,
                    const std::vector<std::pair<std::string, std::string>>&, double, double>(),
           py::arg("tree"), py::arg("chain"), py::arg("shapes"), py::arg("pairs"), py::kw_only(),
           py::arg("margin") = 0.03, py::arg("influence") = 0.05)
      .def_property_readonly("margin", [](const PySelfCollision& c) { return c.impl()->spec().margin; })
      .def_property_readonly("num_pairs", [](const PySelfCollision& c) { return c.impl()->num_pairs(); })
      .def("pair_links", [](const PySelfCollision& c, int i) { return c.impl()->pair_links(i); }, py::arg("index"))
      .def("joint_indices", &PySelfCollision::joint_indices, py::arg("names"))
      .def("set_positions", &PySelfCollision::set_positions, py::arg("positions"),
           "positions of joints outside the chain (the other arm, torso, head, grippers) by name")
      .def("set_positions_at", &PySelfCollision::set_positions_at, py::arg("indices"), py::arg("values"))
      .def("distance", &PySelfCollision::distance, py::arg("q"),
           "nearest checked pair at chain configuration q -> (surface distance m, (link, link)) or (inf, None)")
      .def("closest", &PySelfCollision::closest, py::arg("q"),
           "nearest checked pair -> (distance, (link, link), point on the first, point on the second), chain base frame");

  py::class_<PyTreeCollision>(m, "TreeCollision", "The collision shapes and pairs for the whole robot (no chain).")
      .def(py::init<const PyTree&, const std::vector<py::tuple>&, const std::vector<std::pair<std::string, std::string>>&>(),
           py::arg("tree"), py::arg("shapes"), py::arg("pairs"))
      .def_property_readonly("num_pairs", &PyTreeCollision::num_pairs)
      .def("check", &PyTreeCollision::check, py::arg("positions"),
           "positions: one per UrdfTree.joints entry (NaN: 0 clamped into the limits) -> (distance, (link, link))");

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
             // a float64 array is read in place (vec_arg made a heap copy every tick); same checks
             return Eigen::Vector3d(b.step(fixed_arg<3>(twist, "twist_xyw"), dt));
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
            r = bench_global(c.shared_model(), solver, targets, seeds, tol, timeout_ms, rng_seed, c.ik_max_iterations());
          }
          return bench_to_dict(r);
        }, py::arg("chain"), py::arg("solver"), py::arg("targets"), py::arg("seeds"), py::arg("tol") = 1e-5,
        py::arg("timeout_ms") = 5.0, py::arg("rng_seed") = 1);
  m.def("_tracking_steps", [](PyTrackingIK& t, const py::object& q_obj, const py::object& pos, const py::object& quat,
                              double dt, int n, TrackingResult& out) {
          // n ticks from the same q into `out`, GIL released: lets a test count heap allocations per tick
          const VecX q = joint_arg(t.model(), q_obj, "q");
          const Vec3 p = fixed_arg<3>(pos, "target_pos");
          const Mat3 R = quat_arg(fixed_arg<4>(quat, "target_quat_xyzw"), "target_quat_xyzw");
          require_positive_dt(dt);
          py::gil_scoped_release release;
          for (int i = 0; i < n; ++i) t.impl().step(q.data(), R, p, dt, out);
        }, py::arg("tracker"), py::arg("q"), py::arg("target_pos"), py::arg("target_quat_xyzw"), py::arg("dt"),
        py::arg("n"), py::arg("out"));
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
          d["tick_cpu_us"] = py::array_t<double>(r.tick_cpu_us.size(), r.tick_cpu_us.data());
          d["ticks"] = py::array_t<int>(r.ticks.size(), r.ticks.data());
          d["final_pos_error"] = py::array_t<double>(r.final_pos_error.size(), r.final_pos_error.data());
          d["final_rot_error"] = py::array_t<double>(r.final_rot_error.size(), r.final_rot_error.data());
          return d;
        }, py::arg("tracker"), py::arg("targets"), py::arg("seeds"), py::arg("dt") = 0.01, py::arg("max_ticks") = 200,
        py::arg("pos_tol") = 1e-4, py::arg("rot_tol") = 1e-3);
}
