#include "pendulum/sim/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pendulum::sim {
namespace {

using detail::dry_tanh;
using detail::force_of;

using Vec = std::array<double, 4>;  // x, xdot, theta, thetadot

// The right-hand side with everything that is constant over one dt folded in (the voltage is
// held), since the adaptive integrator calls it ~80 times per step.
struct HeldRhs {
  double inv_tau, dry, sharp, drive, noise, M, ml, mg, m, omega2, inv_l, k_nu;
  HeldRhs(const Parameters& p, double voltage, double force_noise)
      : inv_tau(p.inv_tau), dry(p.f_c), sharp(p.dry_sharpness),
        drive(voltage != 0.0 ? -p.f_d + p.kU_over_tau * voltage : 0.0), noise(force_noise),
        M(p.M_cart), ml(p.m_pole * p.length()), mg(p.m_pole * p.g), m(p.m_pole),
        omega2(p.omega * p.omega), inv_l(1.0 / p.length()), k_nu(p.k_nu) {}
  Vec operator()(const Vec& y) const {
    double f = M * (-y[1] * inv_tau - dry * dry_tanh(sharp * y[1]) + drive);
    if (noise != 0.0) f += noise * std::fabs(f);
    const auto [sn, cs] = sin_cos(y[2]);
    const double xddot = (f + ml * y[3] * y[3] * sn + mg * sn * cs) / (M + m * sn * sn);
    return {y[1], xddot, y[3], -omega2 * sn - xddot * inv_l * cs - k_nu * y[3]};
  }

  // The right-hand side and its Jacobian. Only the xddot and thetaddot rows are not constant
  // (d x/dt = xdot, d theta/dt = thetadot), so the Jacobian is six numbers: d(xddot, thetaddot) /
  // d(xdot, theta, thetadot).
  struct Jacobian {
    double vv, vt, vo, ov, ot, oo;
  };
  Vec operator()(const Vec& y, Jacobian& J) const {
    const double th = dry_tanh(sharp * y[1]);
    double f = M * (-y[1] * inv_tau - dry * th + drive);
    double df = M * (-inv_tau - dry * sharp * (1.0 - th * th));
    if (noise != 0.0) {
      df *= 1.0 + std::copysign(noise, f);
      f += noise * std::fabs(f);
    }
    const auto [sn, cs] = sin_cos(y[2]);
    const double den = M + m * sn * sn;
    const double xddot = (f + ml * y[3] * y[3] * sn + mg * sn * cs) / den;
    J.vv = df / den;
    J.vt = (ml * y[3] * y[3] * cs + mg * (cs * cs - sn * sn) - xddot * 2.0 * m * sn * cs) / den;
    J.vo = 2.0 * ml * y[3] * sn / den;
    J.ov = -inv_l * cs * J.vv;
    J.ot = -omega2 * cs - inv_l * (J.vt * cs - xddot * sn);
    J.oo = -inv_l * cs * J.vo - k_nu;
    return {y[1], xddot, y[3], -omega2 * sn - xddot * inv_l * cs - k_nu * y[3]};
  }
};

// (I/(h gamma) - J) k = r for the Jacobian's structure: the x and theta rows are eliminated by
// hand, which leaves a 2x2 system in (k_xdot, k_thetadot), inverted once per sub-step.
class StageSolver {
 public:
  StageSolver(const HeldRhs::Jacobian& J, double g) : inv_g_(1.0 / g), vt_(J.vt), ot_(J.ot) {
    const double a = g - J.vv, b = -(J.vo + J.vt * inv_g_), c = -J.ov, d = g - J.oo - J.ot * inv_g_;
    const double inv_det = 1.0 / (a * d - b * c);
    i00_ = d * inv_det;
    i01_ = -b * inv_det;
    i10_ = -c * inv_det;
    i11_ = a * inv_det;
  }
  Vec operator()(const Vec& r) const {
    const double rv = r[1] + vt_ * r[2] * inv_g_, ro = r[3] + ot_ * r[2] * inv_g_;
    const double kv = i00_ * rv + i01_ * ro, ko = i10_ * rv + i11_ * ro;
    return {(r[0] + kv) * inv_g_, kv, (r[2] + ko) * inv_g_, ko};
  }

 private:
  double inv_g_, vt_, ot_, i00_, i01_, i10_, i11_;
};

// A stiffly accurate Rosenbrock method in rodas.f's form: stage i (i = 2 .. kPoints) is evaluated
// at y + sum_j a[i][j] k_j, each later stage at the previous stage's point plus the previous
// correction; the stages' right-hand sides are r_i = f(point_i) + (1/h) sum_j c[i][j] k_j; the
// last correction is the error estimate and the step's end is the last point plus it.
template <int Stages, int Points>
struct RosenbrockTableau {
  static constexpr int kStages = Stages, kPoints = Points;
  double gamma;
  double a[Points][Points];   // a[i][j]: stage i + 1's point (rows 1 .. Points - 1)
  double c[Stages][Stages];   // c[i][j]: stage i + 1's right-hand side (rows 1 .. Stages - 1)
};
// RODAS4 (Hairer & Wanner, Solving ODEs II, and their rodas.f, METH = 1): six stages, order 4,
// embedded order 3, L-stable and stiffly accurate. Autonomous form (the voltage is held).
constexpr RosenbrockTableau<6, 5> kRodas4{
    0.25,
    {{},
     {1.544},
     {0.9466785280815826, 0.2557011698983284},
     {3.314825187068521, 2.896124015972201, 0.9986419139977817},
     {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950}},
    {{},
     {-5.6688},
     {-2.430093356833875, -0.2063599157091915},
     {-0.1073529058151375, -9.594562251023355, -20.47028614809616},
     {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160},
     {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054}}};
// Rodas5 (G. Di Marzo, "Rodas5(4) - Methodes de Rosenbrock d'ordre 5(4) adaptees aux problemes
// differentiels-algebriques", master's thesis, Univ. Geneva 1993): eight stages, order 5, embedded
// order 4, L-stable and stiffly accurate, in RODAS4's form: stages 7 and 8 add their corrections
// to the sixth stage's state, the 8th correction is the error estimate.
constexpr RosenbrockTableau<8, 6> kRodas5{
    0.19,
    {{},
     {2.0},
     {3.040894194418781, 1.041747909077569},
     {2.576417536461461, 1.622083060776640, -0.9089668560264532},
     {2.760842080225597, 1.446624659844071, -0.3036980084553738, 0.2877498600325443},
     {-14.09640773051259, 6.925207756232704, -41.47510893210728, 2.343771018586405, 24.13215229196062}},
    {{},
     {-10.31323885133993},
     {-21.04823117650003, -7.234992135176716},
     {32.22751541853323, -4.943732386540191, 19.44922031041879},
     {-20.69865579590063, -8.816374604402768, 1.260436877740897, -0.7495647613787146},
     {-46.22004352711257, -17.49534862857472, -289.6389582892057, 93.60855400400906, 318.3822534212147},
     {34.20013733472935, -14.15535402717690, 57.82335640988400, 25.83362985412365, 1.408950972071624,
      -6.551835421242162},
     {42.57076742291101, -13.80770672017997, 93.98938432427124, 18.77919633714503, -31.58359187223370,
      -6.685968952921985, -5.810979938412932}}};

// One sub-step of such a method with the exact Jacobian J (f0 = f(y)); returns the error estimate
// as a fraction of the tolerance. The sums run left to right, as in rodas.f. Inlined and unrolled
// into straight-line code, so that the compiler contracts the same multiply-adds as in the
// hand-unrolled stages this replaced: the results are those bits (checked on the stress set and
// 40-step rollouts from 2 000 of its states, both Rosenbrock methods).
template <class Tableau>
[[gnu::always_inline]] inline double rosenbrock_substep(const HeldRhs& f, const HeldRhs::Jacobian& J,
                                                        const Vec& y, const Vec& f0, double h,
                                                        const IntegratorTolerance& tol, const Tableau& m,
                                                        Vec& yn) {
  constexpr int S = Tableau::kStages, P = Tableau::kPoints;
  const StageSolver solve(J, 1.0 / (h * m.gamma));
  const double ih = 1.0 / h;
  Vec k[S], u, r;
  k[0] = solve(f0);
#pragma GCC unroll 8
  for (int s = 1; s < S; ++s) {
    for (int i = 0; i < 4; ++i) {
      if (s < P) {
        double point = y[i];
#pragma GCC unroll 8
        for (int j = 0; j < s; ++j) point += m.a[s][j] * k[j][i];
        u[i] = point;
      } else {
        u[i] += k[s - 1][i];
      }
    }
    const Vec fs = f(u);
    for (int i = 0; i < 4; ++i) {
      double sum = m.c[s][0] * k[0][i];
#pragma GCC unroll 8
      for (int j = 1; j < s; ++j) sum += m.c[s][j] * k[j][i];
      r[i] = fs[i] + ih * sum;
    }
    k[s] = solve(r);
  }
  double err = 0.0;
  for (int i = 0; i < 4; ++i) {  // the last stage's correction is the error estimate
    yn[i] = u[i] + k[S - 1][i];
    const double scale = tol.abs + tol.rel * std::max(std::fabs(y[i]), std::fabs(yn[i]));
    err = std::max(err, std::fabs(k[S - 1][i]) / scale);
  }
  return err;
}
// The switched integrator's constants (tuned on the mixed-action benchmark and the stress set).
// First sub-step, as a fraction of dt: in the band (switched-rodas4, switched-dopri5), outside
// it (the 8th-order method), in the band (switched).
constexpr double kFirstFraction = 0.1;
constexpr double kFirstFractionOutside = 0.5;
constexpr double kFirstFractionFifth = 0.2;
constexpr double kBandEdge = 19.5;       // |sharpness * xdot| beyond which dry_tanh is exactly +-1
constexpr double kBandLanding = 12.0;    // an explicit sub-step stopped at the edge ends here
constexpr double kBandEntrySteps = 2.0;  // first implicit sub-step: this many tanh widths
// The 8th-order explicit sub-steps are long enough to reach deep into the band without crossing
// zero, where tanh is no longer +-1 and the explicit error estimate misses its curvature: such a
// sub-step (a stage or the end below this, as a fraction of the landing level) is an event too.
constexpr double kExplicitFloor = 0.66;
constexpr double kGrowMax8 = 10.0;  // step growth limit of the 8th-order method (dop853 uses 6-10)
// Inside the band explicit sub-steps go on wherever the friction is not stiff at the sub-step that
// the tanh's curvature needs (a transit, a breakaway, the approach to sticking); Rodas5 (RODAS4 in
// the previous default) only where it is (the cart held). The rules of such an explicit sub-step,
// in the tanh's argument u = k xdot:
constexpr double kReach = 0.4;  // it moves u by at most this fraction of u's distance from tanh's
                                // nearest poles (+-i pi/2), where the Taylor expansion converges,
constexpr double kReachOutward = 2.0;  // or, moving away from the centre, this fraction of |u|;
constexpr double kReachSlack = 1.5;    // a stage beyond this many reaches is an event (halved);
constexpr double kExplicitStability = 3.0;  // h * stiffness at most this: half dop853's real
                                            // stability interval (-6.4, 0)
constexpr double kExplicitStability6 = 2.4;  // ... and half Verner 6(5)'s, (-4.9, 0)

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980), FSAL.
namespace dopri {
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
}  // namespace dopri
// One Dormand-Prince 5(4) sub-step from y (k1 = f(y)): the end point yn, its right-hand side fn
// (FSAL) and the error estimate as a fraction of the tolerance; `stage` sees every stage's point
// and the end point (the band's crossing event). Always inlined: which multiply-adds GCC fuses
// follows inlining, and inlined the results are the bits of the code written out at both call
// sites before (checked as for rosenbrock_substep).
template <class F, class Stage>
[[gnu::always_inline]] inline double dopri5_substep(const F& f, const Vec& y, const Vec& k1, double h,
                                                    const IntegratorTolerance& tol, Vec& yn, Vec& fn,
                                                    Stage&& stage) {
  using namespace dopri;
  Vec u;
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * a21 * k1[i];
  stage(u);
  const Vec k2 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
  stage(u);
  const Vec k3 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
  stage(u);
  const Vec k4 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
  stage(u);
  const Vec k5 = f(u);
  for (int i = 0; i < 4; ++i)
    u[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
  stage(u);
  const Vec k6 = f(u);
  for (int i = 0; i < 4; ++i)
    yn[i] = y[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
  stage(yn);
  fn = f(yn);
  double err = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * fn[i]);
    const double scale = tol.abs + tol.rel * std::max(std::fabs(y[i]), std::fabs(yn[i]));
    err = std::max(err, std::fabs(e) / scale);
  }
  return err;
}

// Dormand-Prince 8(5,3) (Hairer, Norsett & Wanner, Solving ODEs I, 2nd ed., II.10, and their dop853.f):
// 12 stages plus the FSAL evaluation at the end point, order 8, error estimated from the embedded 5th-
// and 3rd-order solutions as dop853 does. The values are the published tableau rounded to double.
namespace dop853 {
constexpr int kStages = 12;
constexpr double a[kStages][kStages] = {
    {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0},
    {0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0},
    {-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0},
    {2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0},
};
constexpr double b[kStages] = {0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259};
constexpr double e5[kStages + 1] = {0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0};
constexpr double e3[kStages + 1] = {-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0};
}  // namespace dop853

// One dop853 sub-step of y' = f(y) from y, with f0 = f(y): the solution yn, fn = f(yn) (FSAL) and
// the error relative to the tolerance (dop853's estimate). `stage` sees every stage's state and
// the end point, for events.
template <class F, class Stage>
double dop853_substep(const F& f, const Vec& y, const Vec& f0, double h, const IntegratorTolerance& tol,
                      Vec& yn, Vec& fn, Stage&& stage) {
  using namespace dop853;
  Vec K[kStages];
  K[0] = f0;
  for (int st = 1; st < kStages; ++st) {
    Vec u;
    for (int i = 0; i < 4; ++i) {
      double sum = 0.0;
      for (int j = 0; j < st; ++j) sum += a[st][j] * K[j][i];
      u[i] = y[i] + h * sum;
    }
    stage(u);
    K[st] = f(u);
  }
  for (int i = 0; i < 4; ++i) {
    double sum = 0.0;
    for (int j = 0; j < kStages; ++j) sum += b[j] * K[j][i];
    yn[i] = y[i] + h * sum;
  }
  stage(yn);
  fn = f(yn);
  double err = 0.0;
  for (int i = 0; i < 4; ++i) {
    double s5 = e5[kStages] * fn[i], s3 = e3[kStages] * fn[i];
    for (int j = 0; j < kStages; ++j) {
      s5 += e5[j] * K[j][i];
      s3 += e3[j] * K[j][i];
    }
    // dop853's estimate, per component: the 5th-order error, damped where the 3rd-order one
    // shows it is not yet asymptotic.
    const double d = std::sqrt(s5 * s5 + 0.01 * s3 * s3);
    const double e = d > 0.0 ? h * s5 * s5 / d : 0.0;
    const double scale = tol.abs + tol.rel * std::max(std::fabs(y[i]), std::fabs(yn[i]));
    err = std::max(err, e / scale);
  }
  return err;
}

// Verner's "most efficient" 6(5) pair (J. H. Verner, Numer. Algorithms 53 (2010), his published
// coefficients rounded to double): nine stages, the ninth at the solution (FSAL), order 6, error
// estimated from the embedded 5th-order solution. Real stability interval about (-4.9, 0).
namespace vern6 {
constexpr double a21 = 0.06, a31 = 0.019239962962962962, a32 = 0.07669337037037037, a41 = 0.035975,
                 a43 = 0.107925, a51 = 1.3186834152331484, a53 = -5.042058063628562,
                 a54 = 4.220674648395414, a61 = -41.87259166432751, a63 = 159.43256216313748,
                 a64 = -122.11921356501004, a65 = 5.531743066200053, a71 = -54.430156935316504,
                 a73 = 207.06725136501848, a74 = -158.61081378459, a75 = 6.991816585950242,
                 a76 = -0.01859723106220323, a81 = -54.66374178728198, a83 = 207.95280625538936,
                 a84 = -159.2889574744995, a85 = 7.018743740796944, a86 = -0.018338785905045722,
                 a87 = -0.0005119484997882099, a91 = 0.03438957868357036, a94 = 0.25826245556335037,
                 a95 = 0.4209371189673537, a96 = 4.40539646966931, a97 = -176.48311902429865,
                 a98 = 172.36413340141507;
constexpr double e1 = 0.008623404282200854, e4 = -0.019434029953152708, e5 = 0.028450072588037983,
                 e6 = -2.1097110610652914, e7 = 103.45854289996397, e8 = -101.39980461914912,
                 e9 = 0.03333333333333333;
}  // namespace vern6

// One Verner 6(5) sub-step, as dop853_substep (8 new evaluations instead of 12).
template <class F, class Stage>
double vern6_substep(const F& f, const Vec& y, const Vec& k1, double h, const IntegratorTolerance& tol,
                     Vec& yn, Vec& fn, Stage&& stage) {
  using namespace vern6;
  Vec u;
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * a21 * k1[i];
  stage(u);
  const Vec k2 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
  stage(u);
  const Vec k3 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a41 * k1[i] + a43 * k3[i]);
  stage(u);
  const Vec k4 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a51 * k1[i] + a53 * k3[i] + a54 * k4[i]);
  stage(u);
  const Vec k5 = f(u);
  for (int i = 0; i < 4; ++i) u[i] = y[i] + h * (a61 * k1[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
  stage(u);
  const Vec k6 = f(u);
  for (int i = 0; i < 4; ++i)
    u[i] = y[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
  stage(u);
  const Vec k7 = f(u);
  for (int i = 0; i < 4; ++i)
    u[i] = y[i] + h * (a81 * k1[i] + a83 * k3[i] + a84 * k4[i] + a85 * k5[i] + a86 * k6[i] + a87 * k7[i]);
  stage(u);
  const Vec k8 = f(u);
  for (int i = 0; i < 4; ++i)
    yn[i] = y[i] + h * (a91 * k1[i] + a94 * k4[i] + a95 * k5[i] + a96 * k6[i] + a97 * k7[i] + a98 * k8[i]);
  stage(yn);
  fn = f(yn);
  double err = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double e =
        h * (e1 * k1[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i] + e8 * k8[i] + e9 * fn[i]);
    const double scale = tol.abs + tol.rel * std::max(std::fabs(y[i]), std::fabs(yn[i]));
    err = std::max(err, std::fabs(e) / scale);
  }
  return err;
}

}  // namespace

std::string_view to_string(Integrator method) {
  switch (method) {
    case Integrator::switched: return "switched";
    case Integrator::switched_rodas4: return "switched-rodas4";
    case Integrator::switched_dopri5: return "switched-dopri5";
    case Integrator::dormand_prince: return "dormand-prince";
  }
  return "?";
}

Integrator parse_integrator(std::string_view name) {
  for (Integrator m : {Integrator::switched, Integrator::switched_rodas4, Integrator::switched_dopri5,
                       Integrator::dormand_prince})
    if (name == to_string(m)) return m;
  throw std::invalid_argument("integrator '" + std::string(name) +
                              "': expected switched, switched-rodas4, switched-dopri5 or dormand-prince");
}

double cart_force(const Parameters& p, double xdot, double voltage) {
  return force_of(p, xdot, voltage, 0.0);
}

StateRate rate(const Parameters& p, const State& s, double force) {
  const auto [sn, cs] = sin_cos(s.theta);
  const double l = p.length();
  const double xddot = (force + p.m_pole * l * s.thetadot * s.thetadot * sn + p.m_pole * p.g * sn * cs) /
                       (p.M_cart + p.m_pole * sn * sn);
  const double thetaddot = -p.omega * p.omega * sn - (xddot / l) * cs - p.k_nu * s.thetadot;
  return {s.xdot, xddot, s.thetadot, thetaddot};
}

Simulator::Simulator(const Parameters& p, IntegratorTolerance tol) : p_(p), tol_(tol), basic_(p) {
  validate(p_);
  if (!(tol_.abs > 0.0) || !(tol_.rel >= 0.0) || !std::isfinite(tol_.abs + tol_.rel))
    throw std::invalid_argument("integrator tolerance must be positive");
}

void Simulator::refuse_non_finite() {
  throw std::invalid_argument("Simulator::step: state, voltage and noise must be finite");
}

State Simulator::step_full(const State& s, double voltage, double force_noise, StepStats* stats) const {
  State next = tol_.method == Integrator::dormand_prince ? step_dormand_prince(s, voltage, force_noise, stats)
                                                       : step_switched(s, voltage, force_noise, stats);
  next.theta = wrap_angle(next.theta);
  return next;
}

// Why an adaptive explicit Dormand-Prince 5(4) rather than fixed-step RK4 or an implicit method:
// the tanh(1000 xdot) dry friction is stiff (|J| ~ 1.2e3 1/s) only while |xdot| < ~20 mm/s and
// switches sharply when xdot crosses zero. Error control puts small sub-steps exactly there and
// takes the whole 50 ms in a few sub-steps elsewhere; fixed-step RK4 must use the worst-case step
// everywhere and still errs by 3e-5 at 0.25 ms. The tolerances are set so that one 50 ms step
// matches the authors' LSODA solution to < 1e-7 in every component (tests/sim).
State Simulator::step_dormand_prince(const State& s, double voltage, double force_noise,
                                     StepStats* stats) const {
  Vec y{s.x, s.xdot, s.theta, s.thetadot};
  const double T = p_.dt;
  const HeldRhs rhs(p_, voltage, force_noise);
  Vec k1 = rhs(y);
  int evaluations = 1, accepted = 0, rejected = 0;

  // First sub-step from the local stiffness: the dry friction's slope plus the relaxation.
  const double th = std::tanh(p_.dry_sharpness * s.xdot);
  const double stiffness = p_.inv_tau + p_.dry_sharpness * p_.f_c * (1.0 - th * th) + p_.omega +
                           std::fabs(s.thetadot);
  double h = std::min(T, 2.5 / stiffness);
  constexpr double kLogErrFloor = -9.210340371976184;  // log(1e-4), Hairer's floor
  double t = 0.0, log_err_previous = kLogErrFloor;
  bool rejected_last = false;
  constexpr int kMaxSubsteps = 100000;
  constexpr double kBeta = 0.04, kAlpha = 0.2 - 0.75 * kBeta;

  while (t < T) {
    const bool last = t + h >= T * (1.0 - 1e-12);
    if (last) h = T - t;
    Vec y7, k7;
    const double err = dopri5_substep(rhs, y, k1, h, tol_, y7, k7, [](const Vec&) {});
    evaluations += 6;
    const bool give_up = accepted + rejected >= kMaxSubsteps;  // never hang a control loop
    if (err <= 1.0 || give_up) {
      t = last ? T : t + h;
      y = y7;
      k1 = k7;
      ++accepted;
      if (give_up) break;
      // PI step-size control (Hairer & Wanner's DOPRI5): the integral term damps the
      // accept/reject oscillation where the step is limited by stability, not accuracy.
      const double log_err = std::log(std::max(err, 1e-10));
      const double grow = std::clamp(0.9 * std::exp(kBeta * log_err_previous - kAlpha * log_err), 0.2, 5.0);
      log_err_previous = std::max(log_err, kLogErrFloor);
      h *= rejected_last ? std::min(1.0, grow) : grow;
      rejected_last = false;
    } else {
      ++rejected;
      rejected_last = true;
      h *= std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -kAlpha)) : 0.1;
    }
  }
  if (stats) *stats = {evaluations, accepted, rejected};
  return {y[0], y[1], y[2], y[3]};
}

// Why this integrator (sim/README.md has the figures): the system is stiff only through one scalar
// term, the dry friction tanh(1000 xdot), and only where the cart sits at the tanh's centre
// (stiffness k f_c sech^2(k xdot)); beyond |1000 xdot| = 19.5 (the band) tanh is exactly +-1 in
// double precision and the right-hand side is smooth and non-stiff (|J| ~ 20 1/s). So:
//  - outside the band: dop853, FSAL, error-controlled: 2-3 sub-steps per dt;
//  - inside the band, explicit sub-steps as well wherever they are stable at a sub-step that stays
//    within reach of the tanh's curvature (kReach: the stages stay where its Taylor series
//    converges, so the estimate sees the curvature): every passage through the band, which needs
//    short sub-steps for accuracy anyway; Verner 6(5) in a transit (reach-limited sub-steps, where
//    the cheaper pair costs no extra ones), dop853 where the cart may stick (accuracy-limited);
//  - Rodas5 (linearly implicit, order 5(4), exact Jacobian, L-stable; RODAS4 in switched-rodas4)
//    where such a sub-step would not be stable: the cart held, where the sub-step then follows
//    the pendulum, not the friction;
//  - the band edge from outside is an event: an explicit sub-step that would carry xdot across
//    the band or deep into it (the first integrator's failure: its error estimate did not see
//    the switch it stepped over) is retried so that it ends just inside, at the landing level.
State Simulator::step_switched(const State& s, double voltage, double force_noise, StepStats* stats) const {
  Vec y{s.x, s.xdot, s.theta, s.thetadot};
  const double T = p_.dt;
  const HeldRhs rhs(p_, voltage, force_noise);
  // Outside |xdot| < edge the friction term is exactly constant; without friction, no band at all.
  const bool has_band = p_.f_c > 0.0 && p_.dry_sharpness > 0.0;
  const double edge = has_band ? kBandEdge / p_.dry_sharpness : 0.0;
  const double landing = has_band ? kBandLanding / p_.dry_sharpness : 0.0;
  const auto in_band = [&](double v) { return has_band && std::fabs(v) < edge; };
  HeldRhs::Jacobian J{};
  bool band = in_band(y[1]);
  Vec f0 = band ? rhs(y, J) : rhs(y);
  bool jac_valid = band;
  int evaluations = 1, accepted = 0, rejected = 0;
  // eighth: Dormand-Prince 8(5,3) outside the band (switched, switched-rodas4); otherwise the
  // former 5(4) with its rules, kept for before/after comparisons.
  const bool eighth = tol_.method == Integrator::switched || tol_.method == Integrator::switched_rodas4;
  // fifth: Rodas5 where the friction holds the cart and Verner 6(5) through transits (the default);
  // otherwise RODAS4 and dop853.
  const bool fifth = tol_.method == Integrator::switched;
  double h = T * (eighth && !band ? kFirstFractionOutside : fifth ? kFirstFractionFifth : kFirstFraction);
  double t = 0.0;
  // Starting inside the band counts as entering it (a drive that breaks the cart away crosses the
  // tanh in a few widths: a long first sub-step would be rejected several times).
  bool rejected_last = false, band_previous = eighth ? false : band;
  double h_previous = 0.0, err_previous = 1.0;  // the last accepted sub-step inside the band
  constexpr int kMaxSubsteps = 100000;

  while (t < T) {
    if (band && !band_previous && f0[1] != 0.0)  // entering the band: a few tanh widths
      h = std::min(h, kBandEntrySteps / (p_.dry_sharpness * std::fabs(f0[1])));
    band_previous = band;
    if (eighth && !band && has_band && f0[1] * y[1] < 0.0) {
      // Heading into the band: end the sub-step at the landing level, since one that reached
      // into the band would be an event, retried at the cost of a whole sub-step. xdot relaxes
      // exponentially towards the drive's terminal velocity; inv_tau is near enough its rate.
      const double rate = p_.inv_tau, v_inf = (f0[1] + rate * y[1]) / rate;
      const double ratio = (std::copysign(landing, y[1]) - v_inf) / (y[1] - v_inf);
      if (ratio > 0.0 && ratio < 1.0) h = std::min(h, -std::log(ratio) / rate);
    }
    // Inside the band: an explicit sub-step where it, kept within reach of the tanh's curvature, is
    // stable; Rodas5 (RODAS4) otherwise (the friction's stiffness, k f_c sech^2 u, is that of the
    // nearest u the sub-step may come to).
    bool explicit_band = false, transit = false;
    double reach = 0.0;  // of this explicit sub-step, in u
    if (eighth && band) {
      // A transit: the rest of the cart's acceleration exceeds what the friction can oppose, so
      // the cart crosses the band (a reversal, a breakaway) rather than coming to rest in it. Its
      // sub-steps are limited by the reach rule below, not by accuracy, and there the 6th-order
      // pair is cheaper than the 8th; where the cart may stick, the sub-steps are limited by
      // accuracy (the approach to the stuck velocity), where the 8th-order pair is cheaper.
      if (fifth) {
        const double sn = sin_cos(y[2]).sin;
        const double friction = p_.M_cart * p_.f_c / (p_.M_cart + p_.m_pole * sn * sn);
        const double rest = f0[1] + friction * dry_tanh(p_.dry_sharpness * y[1]);
        transit = std::fabs(rest) > friction * (1.0 + std::fabs(force_noise));
      }
      const double u0 = p_.dry_sharpness * y[1];
      const bool outward = f0[1] * y[1] > 0.0;
      reach = kReach * std::sqrt(u0 * u0 + 2.4674011002723395);  // pi^2 / 4
      if (outward) reach = std::max(reach, kReachOutward * std::fabs(u0));
      const double speed = p_.dry_sharpness * std::fabs(f0[1]);
      const double h_explicit = speed > 0.0 ? std::min(h, reach / speed) : h;
      const double nearest = outward ? std::fabs(u0) : std::max(0.0, std::fabs(u0) - kReachSlack * reach);
      const double sech = 1.0 / std::cosh(nearest);
      const double stiffness = p_.dry_sharpness * p_.f_c * (1.0 + std::fabs(force_noise)) * sech * sech + p_.inv_tau;
      // A transit sub-step beyond Verner's stability interval but within dop853's takes dop853,
      // not the implicit branch (which has neither the reach rule nor the event).
      if (transit && h_explicit * stiffness > kExplicitStability6) transit = false;
      if (h_explicit * stiffness <= (transit ? kExplicitStability6 : kExplicitStability)) {
        explicit_band = true;
        h = h_explicit;
      }
    }
    if (band && !explicit_band && !jac_valid) {
      f0 = rhs(y, J);
      ++evaluations;
    }
    const bool last = t + 1.01 * h >= T;
    if (last) h = T - t;
    Vec yn, fn;
    double err = 0.0, exponent;
    bool crossed = false;
    if (band && !explicit_band) {
      if (fifth) {
        exponent = 0.2;
        err = rosenbrock_substep(rhs, J, y, f0, h, tol_, kRodas5, yn);
        evaluations += kRodas5.kStages - 1;
      } else {
        exponent = 0.25;
        err = rosenbrock_substep(rhs, J, y, f0, h, tol_, kRodas4, yn);
        evaluations += kRodas4.kStages - 1;
      }
    } else if (eighth) {
      exponent = 0.125;
      const double v = y[1], floor = kExplicitFloor * landing;
      const double reach_v = kReachSlack * reach / p_.dry_sharpness;
      const auto event = [&](const Vec& w) {
        if (explicit_band) crossed = crossed || std::fabs(w[1] - v) > reach_v;  // beyond the reach
        else if (has_band) crossed = crossed || w[1] * v <= 0.0 || std::fabs(w[1]) < floor;
      };
      if (explicit_band && transit) {
        exponent = 1.0 / 6;
        err = vern6_substep(rhs, y, f0, h, tol_, yn, fn, event);
        evaluations += 8;
      } else {
        err = dop853_substep(rhs, y, f0, h, tol_, yn, fn, event);
        evaluations += dop853::kStages;
      }
    } else {
      exponent = 0.2;
      // The event: xdot reached the other side of the band (at a stage or at the end).
      const double v = y[1];
      err = dopri5_substep(rhs, y, f0, h, tol_, yn, fn,
                           [&](const Vec& w) { crossed = crossed || (has_band && w[1] * v <= 0.0); });
      evaluations += 6;
    }

    const bool give_up = accepted + rejected >= kMaxSubsteps;  // never hang a control loop
    if ((err <= 1.0 && !crossed) || give_up) {
      y = yn;
      t = last ? T : t + h;
      ++accepted;
      if (give_up || t >= T) break;
      const bool was_band = band;
      band = in_band(y[1]);
      if (explicit_band || (!band && !was_band)) {
        f0 = fn;  // FSAL
        jac_valid = false;
      } else {
        f0 = band ? rhs(y, J) : rhs(y);
        jac_valid = band;
        ++evaluations;
      }
      double grow = std::isfinite(err) ? std::clamp(0.9 * std::pow(std::max(err, 1e-10), -exponent), 0.2,
                                                           eighth && !was_band ? kGrowMax8 : 5.0)
                                     : 0.2;
      if (eighth && was_band && !explicit_band) {
        // Gustafsson's predictive controller (rodas.f, PRED = 1): where the error grows from one
        // sub-step to the next (the cart nearing the tanh's centre), shrink before a rejection
        // (the exponent is 1/4 for RODAS4, 1/5 for Rodas5).
        if (h_previous > 0.0 && std::isfinite(err))
          grow = std::min(grow, std::clamp(0.9 * (h / h_previous) *
                                               std::pow(err_previous / std::max(err * err, 1e-20), exponent),
                                           0.2, 5.0));
        h_previous = h;
        err_previous = std::max(1e-2, err);
      } else {
        h_previous = 0.0;
      }
      h *= rejected_last ? std::min(1.0, grow) : grow;
      rejected_last = false;
    } else {
      ++rejected;
      rejected_last = true;
      if (crossed && explicit_band) {
        h *= 0.5;  // a stage went beyond the sub-step's reach
      } else if (crossed && err <= 1.0) {
        // Land just inside the band, at |xdot| = landing, from the acceleration at the start.
        const double a = std::fabs(f0[1]);
        const double to_landing = (std::fabs(y[1]) - landing) / std::max(a, 1e-300);
        h = std::clamp(to_landing, 0.05 * h, 0.5 * h);
      } else {
        h *= std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -exponent)) : 0.1;
      }
    }
  }
  if (stats) *stats = {evaluations, accepted, rejected};
  return {y[0], y[1], y[2], y[3]};
}

double energy(const Parameters& p, const State& s) {
  const double l = p.length();
  const double c = std::cos(s.theta);
  const double kinetic = 0.5 * p.M_cart * s.xdot * s.xdot +
                         0.5 * p.m_pole *
                             (s.xdot * s.xdot + 2.0 * l * s.xdot * s.thetadot * c +
                              l * l * s.thetadot * s.thetadot);
  return kinetic + p.m_pole * p.g * l * (1.0 - c);
}

double wrap_angle(double theta) {
  constexpr double kPi = 3.14159265358979323846, kTwoPi = 2.0 * kPi;
  if (theta > -kPi && theta <= kPi) return theta;
  // IEEE remainder is exact (no rounding at all), so no precision is lost however large theta is;
  // theta - 2 pi ceil(...) lost everything beyond 2^53 (1e300 gave -9.2e281).
  const double r = std::remainder(theta, kTwoPi);  // in [-pi, pi]
  return r <= -kPi ? r + kTwoPi : r;
}

}  // namespace pendulum::sim
