#include "pendulum/sysid/fit.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <unsupported/Eigen/NonLinearOptimization>

namespace pendulum::sysid {

const std::vector<std::string>& identified_parameters() {
  static const std::vector<std::string> names{"omega", "k_nu", "inv_tau", "kU_over_tau", "f_c", "f_d"};
  return names;
}

namespace {

std::string describe(const Recording& r) { return fmt::format("{} ({})", r.experiment, r.file.string()); }

// The rows a fit uses: a swing starts where the hand let go, the last row of the stretch in which
// the pendulum was held at its highest (within 2 % of the angle, at least 0.01 rad: a hand is not
// a clamp). A twin's swing from a reset has no such stretch and starts at the reset.
std::size_t first_row(const Recording& r, std::size_t begin, std::size_t end) {
  if (r.experiment != "swing") return begin;
  std::size_t best = begin;
  for (std::size_t i = begin; i < end; ++i)
    if (std::fabs(r.samples[i].state.theta) > std::fabs(r.samples[best].state.theta)) best = i;
  const double highest = std::fabs(r.samples[best].state.theta);
  const double tolerance = std::max(0.01, 0.02 * highest);
  while (best + 1 < end && std::fabs(r.samples[best + 1].state.theta) >= highest - tolerance) ++best;
  return best;
}

struct SegmentRange {
  std::size_t begin, end;  // rows [begin, end)
};
std::vector<SegmentRange> segments(const Recording& r) {
  std::vector<SegmentRange> out;
  for (std::size_t i = 0; i < r.samples.size();) {
    std::size_t j = i;
    while (j < r.samples.size() && r.samples[j].segment == r.samples[i].segment) ++j;
    out.push_back({first_row(r, i, j), j});
    i = j;
  }
  return out;
}

// A stretch of one segment simulated from its own initial state (fitted with the parameters).
struct Window {
  std::string experiment;
  int recording = 0, segment = 0;
  std::vector<double> x, theta, t;   // measured, per row
  std::vector<int> row_period;       // periods from the window's start to each row
  std::vector<double> voltage;       // per period
  double voltage_before = 0.0;       // the period before the window (the delay looks back)
  sim::State guess{};
};

std::vector<Window> make_windows(const std::vector<Recording>& recs, double window_s) {
  std::vector<Window> out;
  for (std::size_t ri = 0; ri < recs.size(); ++ri) {
    const Recording& r = recs[ri];
    const auto v_after = voltage_after_rows(r);
    const int max_periods = std::max(4, int(std::lround(window_s / r.dt)));
    for (const auto& seg : segments(r)) {
      std::size_t i = seg.begin;
      while (i + 1 < seg.end) {
        // Rows of this window: up to max_periods periods; a short tail joins this window.
        std::size_t j = i;
        int periods = 0;
        while (j + 1 < seg.end && periods < max_periods) periods += int(r.samples[++j].gap) + 1;
        std::size_t rest = 0;
        for (std::size_t k = j + 1; k < seg.end; ++k) rest += r.samples[k].gap + 1;
        if (rest < std::size_t(max_periods / 2)) j = seg.end - 1;
        Window w;
        w.experiment = r.experiment;
        w.recording = int(ri);
        w.segment = r.samples[i].segment;
        w.voltage_before = i > seg.begin ? v_after[i - 1] : 0.0;  // a reset holds 0 V
        int p = 0;
        for (std::size_t k = i; k <= j; ++k) {
          if (k > i) p += int(r.samples[k].gap) + 1;
          w.row_period.push_back(p);
          w.x.push_back(r.samples[k].state.x);
          w.theta.push_back(r.samples[k].state.theta);
          w.t.push_back(p * r.dt);
          if (k < j)
            for (std::uint64_t g = 0; g <= r.samples[k + 1].gap; ++g) w.voltage.push_back(v_after[k]);
        }
        const auto& a = r.samples[i].state;
        const auto& b = r.samples[i + 1].state;
        const double h = (r.samples[i + 1].gap + 1) * r.dt;
        w.guess = {a.x, (b.x - a.x) / h, a.theta, sim::wrap_angle(b.theta - a.theta) / h};
        out.push_back(std::move(w));
        i = j;
      }
    }
  }
  return out;
}

// One period with the voltage reaching the plant `delay` late (as the twin's action delay): the
// previous voltage for the first `delay` seconds, then this period's.
class DelayedPlant {
 public:
  DelayedPlant(const sim::Parameters& p, double delay) {
    const double dt = p.dt;
    periods_ = int(std::floor(delay / dt + 1e-12));
    fraction_ = delay - periods_ * dt;
    if (fraction_ < 1e-12 * dt) fraction_ = 0.0;
    sim::Parameters a = p, b = p;
    a.dt = fraction_ > 0.0 ? fraction_ : dt;
    b.dt = dt - fraction_;
    first_.emplace(a);
    second_.emplace(b);
  }
  // Voltage of period j given the window's own voltages and what came before it.
  static double at(const Window& w, int j) {
    return j < 0 ? w.voltage_before : w.voltage[std::size_t(j)];
  }
  sim::State step(const sim::State& s, const Window& w, int j) const {
    if (fraction_ == 0.0) return first_->step(s, at(w, j - periods_));
    const sim::State m = first_->step(s, at(w, j - periods_ - 1));
    return second_->step(m, at(w, j - periods_));
  }

 private:
  int periods_ = 0;
  double fraction_ = 0.0;
  std::optional<sim::Simulator> first_, second_;
};

// The name under which the action delay is fitted (it is the twin's, not the model's: `twin.action_delay_s`).
constexpr const char* kDelayName = "action_delay_s";
constexpr double kMaxDelay = 1.0;  // s: beyond, the "delay" is a wrong start

struct Problem {
  std::vector<Window> windows;
  std::vector<std::string> names;
  std::vector<double> scale;  // parameter i = scale[i] * q[i]
  sim::Parameters base;
  double delay = 0.0, sigma_x = 1.0, sigma_theta = 1.0;
  std::vector<int> offset;    // first residual of each window
  int residuals = 0;

  int delay_index = -1;       // the action delay's place among the parameters, when fitted

  int unknowns() const { return int(names.size() + 4 * windows.size()); }

  sim::Parameters parameters(const Eigen::VectorXd& q) const {
    sim::Parameters p = base;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (int(i) != delay_index) sim::set_parameter(p, names[i], scale[i] * q[Eigen::Index(i)]);
    return p;
  }
  double delay_of(const Eigen::VectorXd& q) const {
    return delay_index < 0 ? delay : scale[std::size_t(delay_index)] * q[delay_index];
  }
  static sim::State state(const Eigen::VectorXd& q, std::size_t globals, std::size_t w) {
    const Eigen::Index o = Eigen::Index(globals + 4 * w);
    return {q[o], q[o + 1], q[o + 2], q[o + 3]};
  }

  // Weighted residuals of window w, 2 per row, into out; optionally the model's trajectory.
  // A model that cannot be simulated (non-physical parameters) gives large residuals.
  void window_residuals(const DelayedPlant& plant, const sim::State& s0, std::size_t wi, double* out,
                        std::vector<sim::State>* trajectory = nullptr) const {
    const Window& w = windows[wi];
    sim::State s = s0;
    int period = 0;
    bool failed = false;
    for (std::size_t k = 0; k < w.x.size(); ++k) {
      while (!failed && period < w.row_period[k]) {
        try {
          s = plant.step(s, w, period);
        } catch (const std::exception&) {
          failed = true;
        }
        if (!std::isfinite(s.x) || !std::isfinite(s.theta)) failed = true;
        ++period;
      }
      if (failed) {
        out[2 * k] = out[2 * k + 1] = 1e6;
        continue;
      }
      if (trajectory) trajectory->push_back(s);
      out[2 * k] = (s.x - w.x[k]) / sigma_x;
      out[2 * k + 1] = sim::wrap_angle(s.theta - w.theta[k]) / sigma_theta;
    }
  }

  void residual(const Eigen::VectorXd& q, Eigen::VectorXd& r) const {
    sim::Parameters p = parameters(q);
    bool valid = true;
    try {
      sim::validate(p);
    } catch (const std::exception&) {
      valid = false;
    }
    const double d = delay_of(q);
    if (!valid || !(d >= 0.0 && d < kMaxDelay)) {
      r.setConstant(1e6);
      return;
    }
    const DelayedPlant plant(p, d);
    for (std::size_t w = 0; w < windows.size(); ++w)
      window_residuals(plant, state(q, names.size(), w), w, r.data() + offset[w]);
  }

  // Central differences, window by window: a window depends only on the parameters and its own
  // initial state, so the Jacobian costs 2 (P + 4) simulations of the data, not 2 (P + 4 W).
  void jacobian(const Eigen::VectorXd& q, Eigen::MatrixXd& J) const {
    J.setZero();
    const std::size_t P = names.size();
    std::vector<double> plus, minus;
    for (std::size_t i = 0; i < P; ++i) {
      const double h = 1e-4 * std::max(1.0, std::fabs(q[Eigen::Index(i)]));
      Eigen::VectorXd qp = q, qm = q;
      qp[Eigen::Index(i)] += h;
      // A delay cannot be negative: one-sided next to 0.
      const bool one_sided = int(i) == delay_index && q[Eigen::Index(i)] - h < 0.0;
      if (!one_sided) qm[Eigen::Index(i)] -= h;
      Eigen::VectorXd rp(residuals), rm(residuals);
      residual(qp, rp);
      residual(qm, rm);
      J.col(Eigen::Index(i)) = (rp - rm) / (one_sided ? h : 2 * h);
    }
    const DelayedPlant plant(parameters(q), delay_of(q));
    const double steps[4] = {1e-5, 1e-4, 1e-5, 1e-4};  // m, m/s, rad, rad/s
    for (std::size_t w = 0; w < windows.size(); ++w) {
      const std::size_t n = 2 * windows[w].x.size();
      plus.resize(n);
      minus.resize(n);
      for (int c = 0; c < 4; ++c) {
        Eigen::VectorXd qp = q, qm = q;
        const Eigen::Index col = Eigen::Index(P + 4 * w + std::size_t(c));
        qp[col] += steps[c];
        qm[col] -= steps[c];
        window_residuals(plant, state(qp, P, w), w, plus.data());
        window_residuals(plant, state(qm, P, w), w, minus.data());
        for (std::size_t k = 0; k < n; ++k)
          J(offset[w] + Eigen::Index(k), col) = (plus[k] - minus[k]) / (2 * steps[c]);
      }
    }
  }
};

struct Functor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  const Problem& problem;
  int* evaluations;
  int* jacobians;
  int inputs() const { return problem.unknowns(); }
  int values() const { return problem.residuals; }
  int operator()(const Eigen::VectorXd& q, Eigen::VectorXd& r) const {
    ++*evaluations;
    problem.residual(q, r);
    return 0;
  }
  int df(const Eigen::VectorXd& q, Eigen::MatrixXd& J) const {
    ++*jacobians;
    problem.jacobian(q, J);
    return 0;
  }
};

const char* lm_status(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall: return "converged (relative reduction of the residual below ftol)";
    case RelativeErrorTooSmall: return "converged (relative change of the parameters below xtol)";
    case RelativeErrorAndReductionTooSmall: return "converged (parameters and residual)";
    case CosinusTooSmall: return "converged (residual orthogonal to the Jacobian)";
    case TooManyFunctionEvaluation: return "stopped: too many evaluations (raise --max-evaluations)";
    case FtolTooSmall: case XtolTooSmall: case GtolTooSmall: return "converged (at machine precision)";
    default: return "stopped (improper input)";
  }
}

double span(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

}  // namespace

void check_recording(const Recording& r) {
  const std::string name = describe(r);
  if (r.experiment != "swing" && r.experiment != "cart_steps" && r.experiment != "telemetry")
    throw RecordingError(fmt::format("{}: unknown experiment '{}'", name, r.experiment));
  const auto segs = segments(r);
  std::size_t rows = 0;
  for (const auto& s : segs) rows += s.end - s.begin;
  const std::size_t min_rows = r.experiment == "swing" ? std::size_t(std::ceil(3.0 / r.dt)) : std::size_t(std::ceil(1.0 / r.dt));
  if (rows < min_rows)
    throw RecordingError(fmt::format("{}: too short: {} usable rows ({:.2f} s), at least {} ({:.1f} s) needed",
                                     name, rows, rows * r.dt, min_rows, min_rows * r.dt));
  std::size_t altered = 0, driven = 0, faults = 0;
  for (const auto& s : r.samples) {
    if (s.flags.fault_latched) ++faults;
    if (s.flags.resetting) continue;
    ++driven;
    // The watchdog's 0 V (a late client) is recorded as applied and simulated as such; a clipped
    // command or the soft limit means the experiment did not do what it was designed to.
    if ((s.flags.clipped_command && !s.flags.watchdog_fired) || s.flags.limit_reached) ++altered;
  }
  if (faults)
    throw RecordingError(fmt::format("{}: the backend was in fault in {} rows: record it again", name, faults));
  if (altered * 20 > driven)
    throw RecordingError(fmt::format(
        "{}: saturated: the daemon changed {} of {} commands (clipped to its maximum voltage, or zeroed "
        "beyond the soft limit); lower the voltages or the distance", name,
        altered, driven));
  std::vector<double> theta, x;
  for (const auto& s : segs)
    for (std::size_t i = s.begin; i < s.end; ++i) {
      theta.push_back(r.samples[i].state.theta);
      x.push_back(r.samples[i].state.x);
    }
  if (r.experiment == "swing" && span(theta) < 0.1)
    throw RecordingError(fmt::format("{}: the pendulum never swung (theta spans {:.3f} rad; at least 0.1 "
                                     "needed): lift it further before letting go", name, span(theta)));
  if (r.experiment == "cart_steps") {
    for (const auto& s : segs) {
      std::vector<double> xs;
      double u = 0.0;
      const auto v = voltage_after_rows(r);
      for (std::size_t i = s.begin; i < s.end; ++i) {
        xs.push_back(r.samples[i].state.x);
        u = std::max(u, std::fabs(v[i]));
      }
      if (span(xs) < 0.005)
        throw RecordingError(fmt::format(
            "{}: the cart never moved in segment {} (x spans {:.1f} mm at up to {:.2f} V; at least 5 mm "
            "needed): is the motor powered, and is the voltage above the dry friction?",
            name, r.samples[s.begin].segment, 1e3 * span(xs), u));
    }
  }
}

PendulumGuess guess_pendulum(const Recording& swing) {
  const auto segs = segments(swing);
  if (segs.empty()) throw RecordingError(describe(swing) + ": no rows");
  const auto& s = segs.front();
  std::vector<double> t, th;
  double time = 0.0;
  for (std::size_t i = s.begin; i < s.end; ++i) {
    if (i > s.begin) time += double(swing.samples[i].gap + 1) * swing.dt;
    t.push_back(time);
    th.push_back(swing.samples[i].state.theta);
  }
  // Upward zero crossings (linear interpolation) give the damped period; the extremes between
  // them give the amplitude's decay.
  std::vector<double> crossings, peak_t, peak_a;
  for (std::size_t i = 1; i < th.size(); ++i)
    if (th[i - 1] < 0.0 && th[i] >= 0.0)
      crossings.push_back(t[i - 1] + (t[i] - t[i - 1]) * (-th[i - 1]) / (th[i] - th[i - 1]));
  for (std::size_t i = 1; i + 1 < th.size(); ++i) {
    const double a = std::fabs(th[i]);
    if (a >= std::fabs(th[i - 1]) && a > std::fabs(th[i + 1])) {
      // Parabola through three samples: the extreme between them.
      const double y0 = std::fabs(th[i - 1]), y1 = a, y2 = std::fabs(th[i + 1]);
      const double den = y0 - 2 * y1 + y2;
      const double d = den != 0.0 ? 0.5 * (y0 - y2) / den : 0.0;
      peak_t.push_back(t[i] + d * (t[i + 1] - t[i]));
      peak_a.push_back(y1 - 0.25 * (y0 - y2) * d);
    }
  }
  if (crossings.size() < 3 || peak_a.size() < 4)
    throw RecordingError(fmt::format("{}: the pendulum swung fewer than 2 periods: record longer", describe(swing)));
  const double Td = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  // ln A = a - (k_nu / 2) t
  const double n = double(peak_t.size());
  const double mt = std::accumulate(peak_t.begin(), peak_t.end(), 0.0) / n;
  double ml = 0.0;
  for (double a : peak_a) ml += std::log(a) / n;
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < peak_t.size(); ++i) {
    sxy += (peak_t[i] - mt) * (std::log(peak_a[i]) - ml);
    sxx += (peak_t[i] - mt) * (peak_t[i] - mt);
  }
  const double k_nu = std::max(0.0, -2.0 * sxy / sxx);
  // Between the first and last crossing the amplitude is about its mean; a pendulum of amplitude
  // A swings with the period T0 (1 + A^2/16 + 11 A^4/3072).
  double A = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < peak_t.size(); ++i)
    if (peak_t[i] >= crossings.front() && peak_t[i] <= crossings.back()) A += peak_a[i], ++count;
  A = count ? A / count : peak_a.front();
  const double T0 = Td / (1.0 + A * A / 16.0 + 11.0 * std::pow(A, 4) / 3072.0);
  const double wd = 2.0 * std::numbers::pi / T0;
  return {std::sqrt(wd * wd + 0.25 * k_nu * k_nu), k_nu};
}

namespace {
bool is_pendulum_parameter(const std::string& name) { return name == "omega" || name == "k_nu"; }

// One Levenberg-Marquardt solve of `names` over `recs`, every other parameter as in `base`.
struct Stage {
  Problem pb;
  Eigen::VectorXd q;
  Eigen::LevenbergMarquardtSpace::Status status{};
};
Stage solve(const std::vector<Recording>& recs, const std::vector<std::string>& names,
            const sim::Parameters& base, double delay, const FitOptions& options, FitResult& counters) {
  Stage st;
  Problem& pb = st.pb;
  pb.base = base;
  pb.names = names;
  pb.sigma_x = options.sigma_x;
  pb.sigma_theta = options.sigma_theta;
  pb.delay = delay;
  const sim::Parameters authors{};
  for (std::size_t i = 0; i < pb.names.size(); ++i) {
    if (pb.names[i] == kDelayName) {
      pb.delay_index = int(i);
      pb.scale.push_back(delay > 0.0 ? delay : 0.01);
      continue;
    }
    const double v = sim::get_parameter(base, pb.names[i]);
    pb.scale.push_back(v != 0.0 ? std::fabs(v) : std::fabs(sim::get_parameter(authors, pb.names[i])));
  }
  pb.windows = make_windows(recs, options.window_s);
  for (const auto& w : pb.windows) {
    pb.offset.push_back(pb.residuals);
    pb.residuals += int(2 * w.x.size());
  }
  const std::size_t P = pb.names.size();
  st.q.resize(pb.unknowns());
  for (std::size_t i = 0; i < P; ++i)
    st.q[Eigen::Index(i)] = (int(i) == pb.delay_index ? delay : sim::get_parameter(base, pb.names[i])) / pb.scale[i];
  for (std::size_t w = 0; w < pb.windows.size(); ++w) {
    const auto& g = pb.windows[w].guess;
    st.q.segment(Eigen::Index(P + 4 * w), 4) << g.x, g.xdot, g.theta, g.thetadot;
  }
  Functor f{pb, &counters.evaluations, &counters.jacobians};
  Eigen::LevenbergMarquardt<Functor> lm(f);
  lm.parameters.maxfev = options.max_evaluations;
  lm.parameters.ftol = 1e-12;
  lm.parameters.xtol = 1e-12;
  st.status = lm.minimize(st.q);
  return st;
}
}  // namespace

FitResult fit(const std::vector<Recording>& recordings, const FitOptions& options) {
  if (recordings.empty()) throw RecordingError("no recordings to fit");
  for (const auto& r : recordings) check_recording(r);
  for (const auto& r : recordings)
    if (std::fabs(r.dt - recordings.front().dt) > 1e-12)
      throw RecordingError(fmt::format("{}: dt {} differs from {}'s {}", describe(r), r.dt,
                                       describe(recordings.front()), recordings.front().dt));
  for (const auto& name : options.parameters)
    if (name != kDelayName &&
        std::find(sim::parameter_names().begin(), sim::parameter_names().end(), name) == sim::parameter_names().end())
      throw std::invalid_argument("unknown parameter '" + name + "'");

  sim::Parameters base = options.initial;
  base.model = sim::ModelKind::full;
  base.dt = recordings.front().dt;
  double delay = options.action_delay_s ? *options.action_delay_s : recordings.front().action_delay_s;
  const bool fit_delay = std::find(options.parameters.begin(), options.parameters.end(), kDelayName) != options.parameters.end();
  if (fit_delay && delay <= 0.0) delay = 0.1 * base.dt;  // a start inside, not at the bound
  std::vector<Recording> swings, carts;
  for (const auto& r : recordings) (r.experiment == "swing" ? swings : carts).push_back(r);
  // A parameter nobody excited cannot be identified: say so rather than return noise.
  for (const auto& name : options.parameters)
    if (!is_pendulum_parameter(name) && carts.empty())
      throw RecordingError("no recording moves the cart: '" + name + "' cannot be identified (record cart_steps, or do not fit it)");
  const auto fitted = [&options](const char* name) {
    return std::find(options.parameters.begin(), options.parameters.end(), name) != options.parameters.end();
  };
  if (options.guess_pendulum_from_swing && !swings.empty()) {
    const PendulumGuess g = guess_pendulum(swings.front());
    if (fitted("omega")) base.omega = g.omega;
    if (fitted("k_nu")) base.k_nu = g.k_nu;
  }
  const sim::Parameters start = base;
  const double start_delay = delay;

  // In stages, each from the previous one's result: the pendulum from the free swings, the cart
  // from the cart's experiments, then everything from everything. A joint fit straight from the
  // start can settle in a wrong minimum (seen on real-time recordings: k_nu driven to 0).
  FitResult res;
  std::vector<std::string> pendulum, cart;
  for (const auto& name : options.parameters) (is_pendulum_parameter(name) ? pendulum : cart).push_back(name);
  if (!swings.empty() && !pendulum.empty() && !cart.empty()) {
    const Stage s = solve(swings, pendulum, base, delay, options, res);
    base = s.pb.parameters(s.q);
  }
  if (!carts.empty() && !cart.empty() && !pendulum.empty()) {
    const Stage s = solve(carts, cart, base, delay, options, res);
    base = s.pb.parameters(s.q);
    delay = s.pb.delay_of(s.q);
  }
  const Stage stage = solve(recordings, options.parameters, base, delay, options, res);
  const Problem& pb = stage.pb;
  const Eigen::VectorXd& q = stage.q;
  res.status = lm_status(stage.status);

  // Uncertainties: covariance s^2 (J^T J)^-1 at the optimum, s^2 the residual variance per
  // degree of freedom (so the weights' absolute scale does not matter).
  Eigen::VectorXd r(pb.residuals);
  pb.residual(q, r);
  Eigen::MatrixXd J(pb.residuals, pb.unknowns());
  pb.jacobian(q, J);
  const double dof = std::max(1, pb.residuals - pb.unknowns());
  const double s2 = r.squaredNorm() / dof;
  const Eigen::MatrixXd cov = (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse() * s2;

  const std::size_t P = pb.names.size();
  res.model = pb.parameters(q);
  res.action_delay_s = pb.delay_of(q);
  res.delay_fitted = pb.delay_index >= 0;
  res.windows = pb.windows.size();
  const auto value_of = [&pb](const sim::Parameters& p, double d, std::size_t i) {
    return int(i) == pb.delay_index ? d : sim::get_parameter(p, pb.names[i]);
  };
  for (std::size_t i = 0; i < P; ++i)
    res.parameters.push_back({pb.names[i], value_of(start, start_delay, i), value_of(res.model, res.action_delay_s, i),
                              pb.scale[i] * std::sqrt(std::max(0.0, cov(Eigen::Index(i), Eigen::Index(i))))});
  // Residuals at the optimum, unweighted, for the plots.
  const DelayedPlant plant(res.model, res.action_delay_s);
  double sx = 0.0, st = 0.0;
  for (std::size_t w = 0; w < pb.windows.size(); ++w) {
    const Window& win = pb.windows[w];
    std::vector<double> out(2 * win.x.size());
    std::vector<sim::State> traj;
    pb.window_residuals(plant, Problem::state(q, P, w), w, out.data(), &traj);
    for (std::size_t k = 0; k < win.x.size() && k < traj.size(); ++k) {
      const int p = win.row_period[k];
      const double v = p < int(win.voltage.size()) ? win.voltage[std::size_t(p)] : 0.0;
      res.residuals.push_back({win.experiment, win.recording, win.segment, int(w), win.t[k], v, win.x[k],
                               traj[k].x, win.theta[k], traj[k].theta});
      sx += std::pow(traj[k].x - win.x[k], 2);
      st += std::pow(sim::wrap_angle(traj[k].theta - win.theta[k]), 2);
    }
  }
  res.samples = res.residuals.size();
  res.rms_x = std::sqrt(sx / std::max<std::size_t>(1, res.samples));
  res.rms_theta = std::sqrt(st / std::max<std::size_t>(1, res.samples));
  return res;
}

std::string model_yaml(const FitResult& r, const std::vector<std::string>& sources) {
  std::ostringstream o;
  o << "# Identified by pendulum-sysid fit from:";
  for (const auto& s : sources) o << " " << s;
  o << "\n# " << r.samples << " samples in " << r.windows << " windows; rms residual x "
    << fmt::format("{:.3g} m, theta {:.3g} rad; action delay {:.4g} s ({}); {}", r.rms_x, r.rms_theta,
                   r.action_delay_s, r.delay_fitted ? "fitted; pendulum-lli: twin.action_delay_s" : "given, not fitted",
                   r.status)
    << "\n# Uncertainties: one standard deviation from the Jacobian at the optimum.\n";
  o << "model:\n  kind: full\n" << fmt::format("  dt: {:.17g}\n", r.model.dt);
  for (const auto& p : r.parameters) {
    if (p.name == kDelayName) continue;  // not a model: key
    o << fmt::format("  {}: {:.10g}   # +- {:.3g} ({:.3f} %)\n", p.name, p.value, p.sigma,
                     p.value != 0.0 ? 100.0 * p.sigma / std::fabs(p.value) : 0.0);
  }
  return o.str();
}

}  // namespace pendulum::sysid
