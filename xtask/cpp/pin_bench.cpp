// Pinocchio C++ side of `cargo xtask bench --peers`: times crba, rnea, nonLinearEffects, aba,
// computeRNEADerivatives, computeABADerivatives and the free-floating bundle (CRBA,
// J_bm = -H_b^-1 H_bm, H*, RNEA at the momentum-consistent base twist, c*, frame Jacobian,
// J_float) on a URDF with a free-flyer root, gravity zero, and prints one JSON object on stdout.
// Built by xtask/src/bench/peers.rs against the `pin` wheel.
//
// Usage:
//   pin_bench --urdf PATH --ee FRAME --joints j1,j2,.. --q v,.. --qd v,.. --tau v,.. --qdd v,..
//             --base px,py,pz,qw,qx,qy,qz [--payload LINK,mass,cx,cy,cz,Ixx,Ixy,Ixz,Iyy,Iyz,Izz]
//             [--min-batch-ms 1.0] [--batches 31]
//
// Conventions: the state is given in ffsm's conventions (joint order of --joints, base pose
// position + unit quaternion wxyz in the inertial frame). The base twist is the zero-momentum
// one, in Pinocchio's local base coordinates: v_b = J_bm qd (see xtask/py/pin_inspect.py). The
// base acceleration of rnea and its derivatives is ffsm's x_b'' = 0 (Sigma_I), which is
// a_b = [-w x v; 0] in Pinocchio's local coordinates; the base wrench of aba is zero.
//
// Pinocchio at its fastest: where Pinocchio offers a choice of computation (Convention::LOCAL
// or Convention::WORLD for crba and aba, and so for the bundle's crba; for the ABA derivatives
// the full computeABADerivatives(q, v, tau) or aba(WORLD) followed by the overload
// computeABADerivatives(model, data) that reuses aba's world-frame quantities), every variant
// is timed and the row reports the fastest, naming it in "<row>_variant" and giving all in
// "<row>_variants". rnea, nonLinearEffects and computeRNEADerivatives take no such choice.
//
// The "check" object returns, for every variant, what xtask compares with ffsm at the same
// state before comparing times: H*, c* and J_float (LOCAL_WORLD_ALIGNED = ffsm's Sigma_I axes);
// the mass matrix mapped to ffsm's base coordinates (M_ffsm = T' M T, T = diag(R', R', I), since
// Pinocchio's free-flyer velocity is [R' v_o; R' w]); the joint accelerations of aba and the
// joint torques of rnea; and the joint-joint blocks of the derivatives (base pose and base
// velocity held, where both libraries' coordinates coincide).
//
// Timing: each batch repeats the call often enough to last at least --min-batch-ms; the
// per-call time of each of --batches batches is recorded; median, p10, p90 and the median
// absolute deviation are reported in nanoseconds.

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pin = pinocchio;

namespace {

// Keeps the compiler from discarding a computation whose result is only stored in memory.
template <class T> inline void keep(T const &v) { asm volatile("" : : "r"(&v) : "memory"); }

struct Stats {
  double median, p10, p90, mad;
  long batch, batches;
};

double quantile(std::vector<double> s, double p) {
  std::sort(s.begin(), s.end());
  double pos = p * (s.size() - 1);
  size_t lo = static_cast<size_t>(std::floor(pos));
  size_t hi = std::min(lo + 1, s.size() - 1);
  double f = pos - lo;
  return s[lo] * (1.0 - f) + s[hi] * f;
}

template <class F> Stats measure(F &&f, double min_batch_s, long batches) {
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::duration d) { return std::chrono::duration<double>(d).count(); };
  // calibrate: double the batch until it lasts at least min_batch_s
  long batch = 1;
  for (;;) {
    auto t0 = clk::now();
    for (long i = 0; i < batch; ++i) f();
    double t = secs(clk::now() - t0);
    if (t >= min_batch_s) break;
    long grow = t > 0 ? static_cast<long>(std::ceil(1.2 * min_batch_s / t * batch)) : batch * 10;
    batch = std::max(batch * 2, std::min(grow, batch * 100));
  }
  for (long i = 0; i < batch; ++i) f();  // warm-up batch
  std::vector<double> per;
  per.reserve(batches);
  for (long b = 0; b < batches; ++b) {
    auto t0 = clk::now();
    for (long i = 0; i < batch; ++i) f();
    per.push_back(secs(clk::now() - t0) * 1e9 / batch);
  }
  Stats s;
  s.median = quantile(per, 0.5);
  s.p10 = quantile(per, 0.1);
  s.p90 = quantile(per, 0.9);
  std::vector<double> dev;
  for (double x : per) dev.push_back(std::fabs(x - s.median));
  s.mad = quantile(dev, 0.5);
  s.batch = batch;
  s.batches = batches;
  return s;
}

std::vector<std::string> split(const std::string &s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

std::vector<double> numbers(const std::string &flag, const std::string &s) {
  std::vector<double> out;
  for (auto &t : split(s, ',')) {
    char *end = nullptr;
    double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') throw std::runtime_error(flag + ": bad number '" + t + "'");
    out.push_back(v);
  }
  return out;
}

std::string stats_json(const Stats &s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"median_ns\":%.6g,\"p10_ns\":%.6g,\"p90_ns\":%.6g,\"mad_ns\":%.6g,\"batch\":%ld,"
                "\"batches\":%ld}",
                s.median, s.p10, s.p90, s.mad, s.batch, s.batches);
  return buf;
}

template <class M> std::string mat_json(const Eigen::MatrixBase<M> &m) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    o << (i ? "," : "") << "[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) o << (j ? "," : "") << m(i, j);
    o << "]";
  }
  o << "]";
  return o.str();
}

// Times every variant of one row (label, callable; the callables are passed as they are, no
// type erasure, so each is inlined into its timing loop as a single call would be); returns the
// JSON members of the row: the fastest variant's statistics under `name`, its label under
// `name_variant`, and every variant's under `name_variants`.
template <class... F>
std::string fastest(const std::string &name, double mb, long batches, std::pair<const char *, F>... variants) {
  std::string all, best_label;
  Stats best{};
  bool first = true;
  auto one = [&](auto &v) {
    Stats s = measure(v.second, mb, batches);
    all += (first ? "" : ",") + ("\"" + std::string(v.first) + "\":") + stats_json(s);
    if (first || s.median < best.median) {
      best = s;
      best_label = v.first;
    }
    first = false;
  };
  (one(variants), ...);
  return "\"" + name + "\":" + stats_json(best) + ",\"" + name + "_variant\":\"" + best_label + "\",\"" + name +
         "_variants\":{" + all + "}";
}

int run(int argc, char **argv) {
  std::string urdf, ee, joints_s, payload_s;
  std::vector<double> qv, qdv, tauv, qddv, base;
  double min_batch_ms = 1.0;
  long batches = 31;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--urdf") urdf = val();
    else if (a == "--ee") ee = val();
    else if (a == "--joints") joints_s = val();
    else if (a == "--q") qv = numbers(a, val());
    else if (a == "--qd") qdv = numbers(a, val());
    else if (a == "--tau") tauv = numbers(a, val());
    else if (a == "--qdd") qddv = numbers(a, val());
    else if (a == "--base") base = numbers(a, val());
    else if (a == "--payload") payload_s = val();
    else if (a == "--min-batch-ms") min_batch_ms = numbers(a, val()).at(0);
    else if (a == "--batches") batches = static_cast<long>(numbers(a, val()).at(0));
    else throw std::runtime_error("unknown flag " + a);
  }
  auto joints = split(joints_s, ',');
  const size_t n = joints.size();
  if (urdf.empty() || ee.empty() || n == 0) throw std::runtime_error("--urdf, --ee and --joints are required");
  if (qv.size() != n || qdv.size() != n || tauv.size() != n || qddv.size() != n)
    throw std::runtime_error("--q, --qd, --tau, --qdd need one value per joint");
  if (base.size() != 7) throw std::runtime_error("--base needs px,py,pz,qw,qx,qy,qz");
  if (batches < 15) throw std::runtime_error("--batches must be at least 15");

  pin::Model model;
  pin::urdf::buildModel(urdf, pin::JointModelFreeFlyer(), model);
  model.gravity.setZero();
  if (model.nv != static_cast<int>(6 + n)) throw std::runtime_error("model nv != 6 + number of joints");
  if (!payload_s.empty()) {
    auto parts = split(payload_s, ',');
    if (parts.size() != 11) throw std::runtime_error("--payload needs LINK and 10 numbers");
    std::string link = parts[0];
    std::vector<double> p;
    for (size_t k = 1; k < parts.size(); ++k) p.push_back(numbers("--payload", parts[k]).at(0));
    if (!model.existFrame(link)) throw std::runtime_error("payload link '" + link + "' not in the model");
    const pin::Frame &fr = model.frames[model.getFrameId(link)];
    Eigen::Matrix3d I;
    I << p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9];
    pin::Inertia pay(p[0], Eigen::Vector3d(p[1], p[2], p[3]), I);
    // same as pin_inspect.py: the payload, given in the link frame, mapped into its parent joint
    model.inertias[fr.parentJoint] = model.inertias[fr.parentJoint] + fr.placement.act(pay);
  }
  if (!model.existFrame(ee)) throw std::runtime_error("frame '" + ee + "' not in the model");
  const pin::FrameIndex fid = model.getFrameId(ee);
  pin::Data data(model);

  // configuration and velocity in Pinocchio's layout
  Eigen::VectorXd q = pin::neutral(model);
  q.head<3>() << base[0], base[1], base[2];
  Eigen::Vector4d quat(base[4], base[5], base[6], base[3]);  // x y z w
  q.segment<4>(3) = quat / quat.norm();
  std::vector<int> vidx(n);
  for (size_t i = 0; i < n; ++i) {
    if (!model.existJointName(joints[i])) throw std::runtime_error("joint '" + joints[i] + "' not in the model");
    const auto &jm = model.joints[model.getJointId(joints[i])];
    if (jm.nq() != 1 || jm.nv() != 1) throw std::runtime_error("joint '" + joints[i] + "' is not 1-DOF with nq = 1");
    q[jm.idx_q()] = qv[i];
    vidx[i] = jm.idx_v();
    if (vidx[i] != static_cast<int>(6 + i)) throw std::runtime_error("joint order differs from Pinocchio's");
  }
  Eigen::VectorXd qd = Eigen::Map<Eigen::VectorXd>(qdv.data(), n);

  // preallocated workspace of the bundle
  const int nn = static_cast<int>(n);
  Eigen::MatrixXd Hbm(6, nn), Jbm(6, nn), Hstar(nn, nn), J(6, 6 + nn), Jfloat(6, nn);
  Eigen::Matrix<double, 6, 6> Hb;
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(6 + nn), a0 = Eigen::VectorXd::Zero(6 + nn);
  Eigen::VectorXd cstar(nn);
  J.setZero();

  auto bundle_in = [&](pin::Convention conv) {
    pin::crba(model, data, q, conv);  // upper triangle of M
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    Hb = data.M.topLeftCorner<6, 6>();
    Hbm = data.M.topRightCorner(6, nn);
    llt.compute(Hb);
    Jbm.noalias() = -llt.solve(Hbm);                     // J_bm = -H_b^-1 H_bm (local base axes)
    Hstar = data.M.bottomRightCorner(nn, nn);
    Hstar.noalias() += Hbm.transpose() * Jbm;            // H* = H_m - H_bm^T H_b^-1 H_bm
    v.head<6>().noalias() = Jbm * qd;                    // zero-momentum base twist
    v.tail(nn) = qd;
    a0.head<3>() = -v.segment<3>(3).cross(v.head<3>());  // x_b'' = 0 in ffsm's (inertial) terms
    pin::rnea(model, data, q, v, a0);
    cstar = data.tau.tail(nn);
    cstar.noalias() += Jbm.transpose() * data.tau.head<6>();  // c* = c_m - H_bm^T H_b^-1 c_b
    pin::computeFrameJacobian(model, data, q, fid, pin::LOCAL_WORLD_ALIGNED, J);
    Jfloat = J.rightCols(nn);
    Jfloat.noalias() += J.leftCols<6>() * Jbm;           // J_float = J_m + J_b J_bm
    keep(Jfloat);
    keep(cstar);
    keep(Hstar);
  };
  auto bundle_check = [&]() {
    return "{\"H_star\":" + mat_json(Hstar) + ",\"c_star\":" + mat_json(cstar.transpose()) +
           ",\"J_float\":" + mat_json(Jfloat) + "}";
  };
  // the check values, before any timing
  bundle_in(pin::Convention::WORLD);
  std::string check_bundle_world = bundle_check();
  bundle_in(pin::Convention::LOCAL);
  std::string check_bundle_local = bundle_check();
  Eigen::VectorXd vzm = v;  // the zero-momentum velocity of the bundle
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(6 + nn), qdd = Eigen::VectorXd::Zero(6 + nn);
  tau.tail(nn) = Eigen::Map<Eigen::VectorXd>(tauv.data(), nn);
  qdd.head<3>() = -vzm.segment<3>(3).cross(vzm.head<3>());  // x_b'' = 0, as in the bundle
  qdd.tail(nn) = Eigen::Map<Eigen::VectorXd>(qddv.data(), nn);

  // M in ffsm's base coordinates: M_ffsm = T' M T with T = diag(R', R', I).
  const Eigen::Matrix3d R = Eigen::Quaterniond(quat[3], quat[0], quat[1], quat[2]).normalized().toRotationMatrix();
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(6 + nn, 6 + nn);
  T.topLeftCorner<3, 3>() = R.transpose();
  T.block<3, 3>(3, 3) = R.transpose();
  pin::crba(model, data, q, pin::Convention::LOCAL);
  Eigen::MatrixXd Msym = data.M;
  Msym.triangularView<Eigen::StrictlyLower>() = Msym.transpose().triangularView<Eigen::StrictlyLower>();
  const Eigen::MatrixXd Mffsm = T.transpose() * Msym * T;
  auto joints_of = [&](const Eigen::VectorXd &x) { return mat_json(x.tail(nn).transpose()); };
  auto jblock = [&](const Eigen::MatrixXd &m) { return mat_json(m.bottomRightCorner(nn, nn)); };
  auto symmetric = [](Eigen::MatrixXd m) {
    m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
    return m;
  };
  pin::aba(model, data, q, vzm, tau, pin::Convention::LOCAL);
  std::string qdd_local = joints_of(data.ddq);
  pin::aba(model, data, q, vzm, tau, pin::Convention::WORLD);
  std::string qdd_world = joints_of(data.ddq);
  pin::rnea(model, data, q, vzm, qdd);
  std::string rnea_tau = joints_of(data.tau);
  pin::computeRNEADerivatives(model, data, q, vzm, qdd);
  std::string drnea = "{\"dq\":" + jblock(data.dtau_dq) + ",\"dv\":" + jblock(data.dtau_dv) + "}";
  auto daba_check = [&]() {
    return "{\"dq\":" + jblock(data.ddq_dq) + ",\"dv\":" + jblock(data.ddq_dv) +
           ",\"dtau\":" + jblock(symmetric(data.Minv)) + ",\"qdd\":" + joints_of(data.ddq) + "}";
  };
  data.ddq_dq.setZero();
  data.ddq_dv.setZero();
  data.Minv.setZero();
  pin::computeABADerivatives(model, data, q, vzm, tau);
  std::string daba_full = daba_check();
  data.ddq_dq.setZero();
  data.ddq_dv.setZero();
  data.Minv.setZero();
  pin::aba(model, data, q, vzm, tau, pin::Convention::WORLD);
  pin::computeABADerivatives(model, data);
  std::string daba_after = daba_check();
  std::string check = "{\"LOCAL\":" + check_bundle_local + ",\"WORLD\":" + check_bundle_world +
                      ",\"M\":" + mat_json(Mffsm) + ",\"aba_qdd\":{\"LOCAL\":" + qdd_local +
                      ",\"WORLD\":" + qdd_world + "},\"rnea_tau\":" + rnea_tau + ",\"rnea_derivatives\":" + drnea +
                      ",\"aba_derivatives\":{\"full\":" + daba_full + ",\"after_aba_world\":" + daba_after + "}}";

  const double mb = min_batch_ms * 1e-3;
  auto var = [](const char *label, auto f) { return std::make_pair(label, f); };
  const auto L = pin::Convention::LOCAL, W = pin::Convention::WORLD;
  std::ostringstream out;
  out << "{\"pinocchio_version\":\"" << PINOCCHIO_VERSION << "\",\"nv\":" << model.nv;
  out << "," << fastest("bundle", mb, batches, var("LOCAL", [&]() { bundle_in(L); }), var("WORLD", [&]() { bundle_in(W); }));
  out << "," << fastest("aba", mb, batches,
                        var("LOCAL", [&]() { pin::aba(model, data, q, vzm, tau, L); keep(data.ddq); }),
                        var("WORLD", [&]() { pin::aba(model, data, q, vzm, tau, W); keep(data.ddq); }));
  out << "," << fastest("crba", mb, batches, var("LOCAL", [&]() { pin::crba(model, data, q, L); keep(data.M); }),
                        var("WORLD", [&]() { pin::crba(model, data, q, W); keep(data.M); }));
  out << "," << fastest("rnea", mb, batches, var("-", [&]() { pin::rnea(model, data, q, vzm, qdd); keep(data.tau); }));
  out << "," << fastest("nle", mb, batches, var("-", [&]() { pin::nonLinearEffects(model, data, q, vzm); keep(data.nle); }));
  out << "," << fastest("rnea_derivatives", mb, batches, var("-", [&]() {
                          pin::computeRNEADerivatives(model, data, q, vzm, qdd);
                          keep(data.dtau_dq);
                          keep(data.dtau_dv);
                        }));
  out << "," << fastest("aba_derivatives", mb, batches, var("full", [&]() {
                          pin::computeABADerivatives(model, data, q, vzm, tau);
                          keep(data.ddq_dq);
                          keep(data.ddq_dv);
                          keep(data.Minv);
                        }),
                        var("after_aba_world", [&]() {
                          pin::aba(model, data, q, vzm, tau, W);
                          pin::computeABADerivatives(model, data);
                          keep(data.ddq_dq);
                          keep(data.ddq_dv);
                          keep(data.Minv);
                        }));
  out << ",\"check\":" << check << "}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char **argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception &e) {
    std::cerr << "pin_bench: " << e.what() << std::endl;
    return 2;
  }
}
