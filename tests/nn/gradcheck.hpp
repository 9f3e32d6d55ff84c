#pragma once
// Finite-difference gradient check for the tape ops (ggml's test-backend-ops
// habit): the loss is L = sum_k sum_i w_k[i] * out_k[i] with fixed random
// weights w_k, evaluated in double; the analytic gradient of every input comes
// from Tape::backward, the numeric one from central differences
//   dL/dx_j ~ (L(x + eps e_j) - L(x - eps e_j)) / (2 eps),
// and an element passes when |num - ana| <= atol + rtol * |num|.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "nn/ops.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"
#include "nn/tape.hpp"

namespace roctomap::nn::gradcheck {

// One differentiable input. Its tensor is perturbed in place during the check.
struct Input {
  std::string name;
  Tensor value;
  // Set for a parameter that the forward binds itself (through a Binder); its
  // analytic gradient is then read from the store.
  ParamStore* store = nullptr;
  int param = -1;
};
inline Input leaf(std::string name, Tensor value) { return {std::move(name), std::move(value)}; }
inline Input param(std::string name, ParamStore& store, int p) {
  return {std::move(name), store.value(p), &store, p};
}

// Builds the outputs. vars[i] is inputs[i]: a leaf of `tape` when tape is set,
// a constant otherwise (unused for parameters). Everything else the op needs
// (masks, targets, an Rng with a fixed seed) is captured by the closure.
using Forward = std::function<std::vector<Var>(Tape* tape, const std::vector<Var>& vars)>;

struct Case {
  std::vector<Input> inputs;
  Forward forward;
  float eps = 1e-2f;
  double atol = 2e-3;
  double rtol = 1e-2;
};

struct InputReport {
  std::string name;
  double max_abs_err = 0;
  int64_t worst = -1;  // the element closest to (or furthest past) its tolerance
  double numeric = 0, analytic = 0;
  bool ok = true;
};

struct Report {
  std::vector<InputReport> inputs;
  double max_abs_err = 0;
  bool ok = true;
  std::string str() const {
    std::string s;
    char buf[256];
    for (const InputReport& r : inputs) {
      std::snprintf(buf, sizeof buf, "  %-8s %s max|err| %.3g, worst [%lld]: numeric %.6g analytic %.6g\n",
                    r.name.c_str(), r.ok ? "ok  " : "FAIL", r.max_abs_err, static_cast<long long>(r.worst),
                    r.numeric, r.analytic);
      s += buf;
    }
    return s;
  }
};

namespace detail {

inline double weighted_sum(const std::vector<Var>& outs, const std::vector<Tensor>& w) {
  double L = 0;
  for (size_t k = 0; k < outs.size(); ++k) {
    const float* o = outs[k].value.data();
    const float* wk = w[k].data();
    for (int64_t i = 0; i < w[k].numel(); ++i) L += static_cast<double>(wk[i]) * o[i];
  }
  return L;
}

inline std::vector<Var> constants(const std::vector<Input>& inputs) {
  std::vector<Var> vars;
  for (const Input& in : inputs) vars.emplace_back(in.value);
  return vars;
}

}  // namespace detail

inline Report check(Case& c, uint64_t weight_seed = 12345) {
  // Output shapes, and the fixed loss weights w_k ~ N(0, 1).
  std::vector<Tensor> w;
  {
    NoGrad no_grad;
    Rng rng(weight_seed);
    for (const Var& o : c.forward(nullptr, detail::constants(c.inputs))) {
      Tensor wk = Tensor::empty(o.shape());
      for (int64_t i = 0; i < wk.numel(); ++i) wk.at(i) = rng.normal();
      w.push_back(wk);
    }
  }

  // Analytic gradients: the loss is its own node, so no op under test is part
  // of the seeding; its backward hands w_k * dL to each output.
  std::vector<Tensor> analytic;
  {
    std::set<ParamStore*> stores;
    for (const Input& in : c.inputs)
      if (in.store) stores.insert(in.store);
    for (ParamStore* s : stores) s->zero_grad();
    Tape tape;
    std::vector<Var> vars;
    for (const Input& in : c.inputs) vars.push_back(in.store ? Var(in.value) : tape.leaf(in.value));
    std::vector<Var> outs = c.forward(&tape, vars);
    const double L = detail::weighted_sum(outs, w);
    std::vector<int> ids;
    for (const Var& o : outs) ids.push_back(o.id);
    Var loss = tape.record(Tensor::full(Shape{1}, static_cast<float>(L)), [ids, w](Tape& t, const Tensor& g) {
      for (size_t k = 0; k < ids.size(); ++k) {
        if (ids[k] < 0) continue;
        Tensor gk = w[k].clone();
        gk.vec() *= g.at(0);
        t.accumulate(ids[k], std::move(gk));
      }
    });
    tape.backward(loss);
    for (size_t i = 0; i < c.inputs.size(); ++i) {
      const Input& in = c.inputs[i];
      analytic.push_back(in.store ? in.store->grad(in.param).clone() : tape.grad(vars[i].id).clone());
    }
  }

  // Central differences, each element in turn. The step actually taken is the
  // difference of the two rounded float values.
  Report rep;
  NoGrad no_grad;
  const std::vector<Var> consts = detail::constants(c.inputs);
  for (size_t i = 0; i < c.inputs.size(); ++i) {
    Tensor v = c.inputs[i].value;
    InputReport r;
    r.name = c.inputs[i].name;
    double worst_ratio = -1;
    for (int64_t j = 0; j < v.numel(); ++j) {
      const float x0 = v.at(j);
      const float xp = x0 + c.eps, xm = x0 - c.eps;
      v.at(j) = xp;
      const double Lp = detail::weighted_sum(c.forward(nullptr, consts), w);
      v.at(j) = xm;
      const double Lm = detail::weighted_sum(c.forward(nullptr, consts), w);
      v.at(j) = x0;
      const double num = (Lp - Lm) / (static_cast<double>(xp) - static_cast<double>(xm));
      const double ana = analytic[i].at(j);
      const double err = std::abs(num - ana);
      const double tol = c.atol + c.rtol * std::abs(num);
      const bool ok = err <= tol;  // false for NaN as well
      r.max_abs_err = std::max(r.max_abs_err, std::isfinite(err) ? err : INFINITY);
      const double ratio = std::isfinite(err) ? err / tol : INFINITY;
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        r.worst = j;
        r.numeric = num;
        r.analytic = ana;
      }
      r.ok = r.ok && ok;
    }
    rep.max_abs_err = std::max(rep.max_abs_err, r.max_abs_err);
    rep.ok = rep.ok && r.ok;
    rep.inputs.push_back(r);
  }
  return rep;
}

}  // namespace roctomap::nn::gradcheck
